"""Every agent on the same tasks, budgets and seeds, against the exact optimum of each task.

Tasks (one speed each, so that the optimum is one number):
- ``six-v1``: ``fggrl/FreeGait-v0`` at v = 1 (section 4, epoch A's speed);
- ``five-leg6``: ``fggrl/FiveLegged-v0`` with leg 6 deficient (section 5, epoch E).
The optimum of a task is the best cycle on the graph an agent of the environment may walk (every
legal move, stable states; ``fggrl.optimum.gait_graph(space="model")``). A run walks ``steps``
robot steps from [1 1 1 1 1 1]; it is judged on its last ``tail`` steps (fggrl.agents.metrics).
Run i of a benchmark with seed S uses ``SeedSequence(S).spawn(N)[i]`` for every agent and task.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from fggrl.agents.metrics import Step, mean_interval, score
from fggrl.errors import UsageError

AGENTS = ("fggrl", "q-learning", "sarsa", "ppo")
TASKS = {"six-v1": (1, 0), "five-leg6": (1, 6)}  # name: (speed, deficient leg)


@dataclass(frozen=True)
class Task:
    name: str
    speed: int
    deficient: int
    optimum_min: float
    optimum_mean: float


def tasks(tables) -> list[Task]:
    from fggrl.optimum import best_cycle, gait_graph

    out = []
    for name, (v, d) in TASKS.items():
        g = gait_graph(tables, v, d, space="model")
        out.append(Task(name, v, d, best_cycle(g, "min-margin").value, best_cycle(g, "mean-margin").value))
    return out


def make_env(task: Task, steps: int, learning=None):
    import gymnasium

    import fggrl.gym  # noqa: F401 - registers the environments

    if task.deficient:
        return gymnasium.make("fggrl/FiveLegged-v0", deficient_leg=task.deficient, max_steps=steps, learning=learning)
    return gymnasium.make("fggrl/FreeGait-v0", speed=task.speed, max_steps=steps, learning=learning)


def run_tabular(agent, env, steps: int, seed: int) -> list[Step]:
    """Drive ``agent`` on ``env`` for ``steps`` robot steps; the steps walked."""
    run: list[Step] = []
    obs, info = env.reset(seed=seed)
    action, falls = agent.act(info), 0
    while len(run) < steps:
        obs, reward, terminated, truncated, nxt = env.step(action)
        falls += nxt["fell"]
        if nxt["step_completed"]:
            run.append(Step(nxt["state"], None if nxt["reset"] else nxt["margin"], falls, nxt["reset"]))
            falls = 0
        action = agent.learn(info, action, reward, nxt, terminated)
        info = nxt
        if terminated or truncated:
            obs, info = env.reset()
            action = agent.act(info)
    return run


def run_one(agent: str, task: Task, steps: int, seed_seq, learning=None) -> list[Step]:
    """One run of ``agent`` on ``task``; ``learning``: a learning spec (FGGRL's constants and readings,
    the environments' rewards and attempts), default the shipped one."""
    seed = int(seed_seq.generate_state(1)[0])
    if agent == "fggrl":
        from fggrl.agents.fggrl_agent import as_steps, fggrl_episode, task_setup
        from fggrl.episode import Setup

        setup = task_setup(Setup.load(learning=learning), task.speed, steps, task.deficient)
        return as_steps(fggrl_episode(setup, seed_seq))
    env = make_env(task, steps, learning)
    try:
        if agent == "ppo":
            from fggrl.agents.ppo import train_ppo

            return train_ppo(env, steps, seed)
        from fggrl.agents.tabular import TabularAgent

        return run_tabular(TabularAgent(agent == "sarsa", steps, seed), env, steps, seed)
    finally:
        env.close()


def _job(args) -> tuple[str, str, int, dict, list]:
    agent, task, steps, tail, i, seed_seq, learning = args
    run = run_one(agent, task, steps, seed_seq, learning)
    s = score(run, task.optimum_min, task.optimum_mean, tail)
    margins = [0.0 if x.margin is None or x.reset else x.margin for x in run]
    return agent, task.name, i, asdict(s), margins


@dataclass
class Benchmark:
    agents: tuple[str, ...]
    tasks: list[Task]
    seeds: int
    steps: int
    tail: int
    seed: int
    scores: dict  # (agent, task) -> list of RunScore dicts, by seed
    curves: dict  # (agent, task) -> mean margin per step over seeds
    seconds: float = 0.0
    learning: str | None = None  # the learning spec, None for the shipped one

    def summary(self) -> list[dict]:
        rows = []
        for t in self.tasks:
            for a in self.agents:
                runs = self.scores[(a, t.name)]
                found = [r["cycle_step"] for r in runs if r["cycle_step"] is not None]
                row = {"agent": a, "task": t.name, "optimum_min": t.optimum_min, "optimum_mean": t.optimum_mean}
                for k in ("regret_mean", "regret_min", "falls_per_100", "tail_mean_margin"):
                    m, lo, hi = mean_interval([r[k] for r in runs])
                    row[k] = {"mean": m, "ci95": [lo, hi]}
                if found:
                    m, lo, hi = mean_interval(found)
                    row["cycle_step"] = {"found": len(found), "of": len(runs), "mean": m, "ci95": [lo, hi]}
                else:
                    row["cycle_step"] = {"found": 0, "of": len(runs), "mean": None, "ci95": None}
                rows.append(row)
        return rows

    def to_json(self) -> dict:
        return {"seeds": self.seeds, "steps": self.steps, "tail": self.tail, "seed": self.seed,
                "seconds": round(self.seconds, 1), "learning": self.learning, "tasks": [asdict(t) for t in self.tasks],
                "results": self.summary()}


def run_benchmark(agents, seeds: int, steps: int, seed: int, jobs: int, tail: int | None = None,
                  learning=None) -> Benchmark:
    import time
    from fggrl.batch.runner import worker_pool
    from fggrl.episode import Setup

    for a in agents:
        if a not in AGENTS:
            raise UsageError(f"unknown agent {a!r} (expected some of: {', '.join(AGENTS)})")
    if "ppo" in agents:
        from fggrl.agents.ppo import require_sb3_contrib

        require_sb3_contrib()
    if seeds < 1 or steps < 20 or jobs < 1:
        raise UsageError("--seeds and --jobs must be at least 1, --steps at least 20")
    tail = tail or max(10, min(100, steps // 10))
    t0 = time.perf_counter()
    task_list = tasks(Setup.load().tables)
    seed_seqs = np.random.SeedSequence(seed).spawn(seeds)
    jobs_args = [(a, t, steps, tail, i, seed_seqs[i], learning) for t in task_list for a in agents
                 for i in range(seeds)]
    if jobs > 1:
        with worker_pool(jobs) as pool:
            done = list(pool.map(_job, jobs_args))
    else:
        done = [_job(j) for j in jobs_args]
    scores: dict = {}
    curves: dict = {}
    for agent, task, i, s, margins in sorted(done, key=lambda d: (d[0], d[1], d[2])):
        scores.setdefault((agent, task), []).append(s)
        curves.setdefault((agent, task), []).append(margins)
    curves = {k: np.mean(np.array(v), axis=0) for k, v in curves.items()}
    return Benchmark(tuple(agents), task_list, seeds, steps, tail, seed, scores, curves, time.perf_counter() - t0,
                     None if learning is None else str(learning))


def format_report(b: Benchmark) -> str:
    lines = [f"{b.seeds} seeds x {b.steps} steps per agent and task (judged on the last {b.tail} steps), "
             f"{b.seconds:.0f} s; 95% t-intervals over seeds"]
    for t in b.tasks:
        lines.append(f"\n{t.name}: optimum min margin {t.optimum_min:g} cm, mean margin {t.optimum_mean:g} cm")
        lines.append(f"  {'agent':<11} {'regret mean (cm)':>22} {'regret min (cm)':>22} {'falls/100 steps':>22} "
                     f"{'steps to a stable cycle':>30}")
        for row in (r for r in b.summary() if r["task"] == t.name):
            def cell(d):
                return f"{d['mean']:.2f} [{d['ci95'][0]:.2f}, {d['ci95'][1]:.2f}]"
            c = row["cycle_step"]
            cyc = (f"{c['found']}/{c['of']} runs, {c['mean']:.0f} [{c['ci95'][0]:.0f}, {c['ci95'][1]:.0f}]"
                   if c["found"] else f"0/{c['of']} runs")
            lines.append(f"  {row['agent']:<11} {cell(row['regret_mean']):>22} {cell(row['regret_min']):>22} "
                         f"{cell(row['falls_per_100']):>22} {cyc:>30}")
    return "\n".join(lines)


def plot(b: Benchmark, path) -> None:
    """Mean margin per step (over seeds, smoothed) against the optimum, one panel per task."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(b.tasks), figsize=(6 * len(b.tasks), 4), squeeze=False)
    window = max(1, b.steps // 50)
    for ax, t in zip(axes[0], b.tasks):
        for a in b.agents:
            y = b.curves[(a, t.name)]
            smooth = np.convolve(y, np.ones(window) / window, mode="valid")
            ax.plot(np.arange(len(smooth)) + window, smooth, label=a)
        ax.axhline(t.optimum_mean, color="k", ls="--", lw=1, label="optimum (mean margin)")
        ax.axhline(t.optimum_min, color="k", ls=":", lw=1, label="optimum (min margin)")
        ax.set_title(f"{t.name}: mean margin over {b.seeds} seeds", fontsize=10)
        ax.set_xlabel("step (robot iterations)")
        ax.set_ylabel(f"margin (cm), {window}-step mean; a reset counts 0")
    from fggrl.figures import save_png

    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.1, 1, 0.94))
    save_png(fig, path, f"agents against the exact optimum: {b.steps} steps per run", dpi=110)
    plt.close(fig)

