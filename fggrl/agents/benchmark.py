"""Every agent on the same tasks, budgets, seeds and action sets, against the exact optimum of each task.

Tasks (one speed each, so that the optimum is one number):
- ``six-v1``: ``fggrl/FreeGait-v0`` at v = 1 (section 4, epoch A's speed);
- ``five-leg6``: ``fggrl/FiveLegged-v0`` with leg 6 deficient (section 5, epoch E).
The optimum of a task is the best cycle by margin (largest minimum, largest mean) on the graph an
agent of the environment may walk (every legal move, stable states; ``fggrl.optimum.gait_graph(space
="model")``). It is the optimum of the margins, not of the return: the best mean reward per step of a
cycle (``optimum_return``, the same reward as the environment's) is computed beside it, with the
margins of its cycle, and the return per step of the margin-optimal cycles.

Action sets (``ACTION_SETS``): every agent runs under ``legal`` (every legal move) and ``good`` (only
moves to states good at the speed: what free state generation outputs, section 3.2); FGGRL under
``legal`` is the ablation of ``fggrl.agents.fggrl_agent.EveryLegalSuccessor``. The budget of every
agent is the same: ``steps`` robot steps from [1 1 1 1 1 1], learning from nothing (a fall is not a
step; the environment steps each run spent are reported); it is judged on its last ``tail`` steps
(fggrl.agents.metrics). Run i of a benchmark with seed S uses ``SeedSequence(S).spawn(N)[i]`` for
every agent, action set and task.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from fggrl.agents.fggrl_agent import ACTION_SETS
from fggrl.agents.metrics import BOOTSTRAP, WILSON, Step, bootstrap_mean, score
from fggrl.errors import UsageError

AGENTS = ("fggrl", "q-learning", "sarsa", "random", "ppo")
TASKS = {"six-v1": (1, 0), "five-leg6": (1, 6)}  # name: (speed, deficient leg)
BUDGETS = {  # what each agent is given, beside the same robot steps for all (docs/optimum.md)
    "fggrl": "the paper's learner, specs as shipped; learns within the run",
    "q-learning": "tabular, alpha 0.2, gamma 0.9, epsilon 0.2 -> 0 over 80% of the run; learns within the run",
    "sarsa": "tabular, as q-learning, on-policy",
    "random": "no learning: a uniform choice among the action set",
    "ppo": "sb3-contrib MaskablePPO, library defaults; trains until it has walked the run's steps",
}


@dataclass(frozen=True)
class Task:
    name: str
    speed: int
    deficient: int
    optimum_min: float
    optimum_mean: float
    optimum_return: float | None = None  # the largest mean reward per step of a cycle
    optimum_return_margins: tuple[float, float] | None = None  # (min, mean) margin of that cycle
    margin_optima_return: tuple[float, float] | None = None  # return per step of the min- and mean-margin cycles


def _cycle_return(reward: np.ndarray, cycle) -> float:
    return float(np.mean(reward[list(cycle)]))


def tasks(setup) -> list[Task]:
    """The benchmark's tasks with their optima by margin and by return (module doc)."""
    from dataclasses import replace

    from fggrl.optimum import best_cycle, gait_graph, max_mean_cycle

    tables = setup.tables
    out = []
    for name, (v, d) in TASKS.items():
        g = gait_graph(tables, v, d, space="model")
        lo, mean = best_cycle(g, "min-margin"), best_cycle(g, "mean-margin")
        stood = stood_reward((v, d), setup)
        levels, where = np.unique(g.weight[g.nodes], return_inverse=True)  # a few distinct margins
        reward = np.full(len(g.weight), -np.inf)  # the environment's reward for entering each stable state
        reward[g.nodes] = np.array([stood(float(m)) for m in levels])[where]
        value, cycle = max_mean_cycle(replace(g, weight=reward), g.nodes)
        m = g.weight[cycle]
        out.append(Task(name, v, d, lo.value, mean.value, value, (float(m.min()), float(m.mean())),
                        (_cycle_return(reward, lo.cycle), _cycle_return(reward, mean.cycle))))
    return out


def stood_reward(task_key: tuple[int, int], setup):
    """The environment's reward for a stable step into a state of margin m (fggrl.gym.envs): Eq. (1) at
    the commanded speed on six legs, Eq. (5) on five."""
    from fggrl.learning import reward_eq1, reward_eq5

    v, deficient = task_key
    if deficient:
        r = reward_eq5(True, setup.learning)
        return lambda m: r
    nominal, slowdown = setup.robot.nominal_margin_cm, setup.learning.slowdown_reward
    return lambda m: reward_eq1(m, v, v, nominal, slowdown)


def make_env(task: Task, steps: int, learning=None, action_set: str = "legal"):
    import gymnasium

    import fggrl.gym  # noqa: F401 - registers the environments

    if task.deficient:
        return gymnasium.make("fggrl/FiveLegged-v0", deficient_leg=task.deficient, max_steps=steps, learning=learning,
                              mask=action_set)
    return gymnasium.make("fggrl/FreeGait-v0", speed=task.speed, max_steps=steps, learning=learning, mask=action_set)


def run_masked(agent, env, steps: int, seed: int) -> list[Step]:
    """Drive ``agent`` (``act``, ``learn``: the tabular agents, random) on ``env`` for ``steps`` robot
    steps; the steps walked."""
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


def run_one(agent: str, task: Task, steps: int, seed_seq, learning=None, action_set: str = "legal") -> list[Step]:
    """One run of ``agent`` on ``task`` under ``action_set``; ``learning``: a learning spec (FGGRL's
    constants and readings, the environments' rewards and attempts), default the shipped one."""
    seed = int(seed_seq.generate_state(1)[0])
    if agent == "fggrl":
        from fggrl.agents.fggrl_agent import as_steps, fggrl_episode, task_setup
        from fggrl.episode import Setup

        setup = task_setup(Setup.load(learning=learning), task.speed, steps, task.deficient)
        return as_steps(fggrl_episode(setup, seed_seq, action_set=action_set))
    env = make_env(task, steps, learning, action_set)
    try:
        if agent == "ppo":
            from fggrl.agents.ppo import train_ppo

            return train_ppo(env, steps, seed)
        if agent == "random":
            from fggrl.agents.random_agent import RandomAgent

            return run_masked(RandomAgent(seed), env, steps, seed)
        from fggrl.agents.tabular import TabularAgent

        return run_masked(TabularAgent(agent == "sarsa", steps, seed), env, steps, seed)
    finally:
        env.close()


def _job(args) -> tuple[str, str, str, int, dict, list]:
    agent, action_set, task, steps, tail, i, seed_seq, learning = args
    from fggrl.episode import Setup

    run = run_one(agent, task, steps, seed_seq, learning, action_set)
    setup = Setup.load(learning=learning)
    s = score(run, task.optimum_min, task.optimum_mean, tail, stood_reward(TASKS[task.name], setup),
              setup.learning.give_up_reward)
    margins = [0.0 if x.margin is None or x.reset else x.margin for x in run]
    return agent, action_set, task.name, i, asdict(s), margins


def _interval(values) -> dict:
    m, lo, hi = bootstrap_mean(values)
    return {"mean": m, "ci95": [lo, hi], "method": BOOTSTRAP}


@dataclass
class Benchmark:
    agents: tuple[str, ...]
    tasks: list[Task]
    seeds: int
    steps: int
    tail: int
    seed: int
    scores: dict  # (agent, action set, task) -> list of RunScore dicts, by seed
    curves: dict  # (agent, action set, task) -> mean margin per step over seeds
    seconds: float = 0.0
    learning: str | None = None  # the learning spec, None for the shipped one
    action_sets: tuple[str, ...] = ACTION_SETS

    def summary(self) -> list[dict]:
        from fggrl.batch.stats import wilson

        rows = []
        for t in self.tasks:
            for a in self.agents:
                for aset in self.action_sets:
                    runs = self.scores[(a, aset, t.name)]
                    found = [r["cycle_step"] for r in runs if r["cycle_step"] is not None]
                    row = {"agent": a, "action_set": aset, "task": t.name, "optimum_min": t.optimum_min,
                           "optimum_mean": t.optimum_mean, "optimum_return": t.optimum_return,
                           "budget": {"robot_steps": self.steps, "env_steps": _interval([r["env_steps"] for r in runs]),
                                      "agent": BUDGETS[a]}}
                    for k in ("regret_mean", "regret_min", "tail_mean_margin", "tail_min_margin", "tail_return",
                              "falls_per_100"):
                        row[k] = _interval([r[k] for r in runs])
                    row["cycle_step"] = {"found": len(found), "of": len(runs), "rate": len(found) / len(runs),
                                         "rate_ci95": list(wilson(len(found), len(runs))), "rate_method": WILSON,
                                         **({"mean": None, "ci95": None, "method": None} if not found else
                                            _interval(found))}
                    rows.append(row)
        return rows

    def to_json(self) -> dict:
        return {"seeds": self.seeds, "steps": self.steps, "tail": self.tail, "seed": self.seed,
                "seconds": round(self.seconds, 1), "learning": self.learning, "action_sets": list(self.action_sets),
                "intervals": {"means": f"95% {BOOTSTRAP}", "share of runs ending in a cycle": f"95% {WILSON}"},
                "optimum_is_of": "the margins: the best cycle by min and by mean margin (optimum_min, optimum_mean);"
                                 " optimum_return is the best mean reward per step of a cycle",
                "tasks": [asdict(t) for t in self.tasks], "results": self.summary()}


def run_benchmark(agents, seeds: int, steps: int, seed: int, jobs: int, tail: int | None = None,
                  learning=None, action_sets=ACTION_SETS) -> Benchmark:
    import time
    from fggrl.batch.runner import worker_pool
    from fggrl.episode import Setup
    from fggrl.progress import track

    for a in agents:
        if a not in AGENTS:
            raise UsageError(f"unknown agent {a!r} (expected some of: {', '.join(AGENTS)})")
    for s in action_sets:
        if s not in ACTION_SETS:
            raise UsageError(f"unknown action set {s!r} (expected some of: {', '.join(ACTION_SETS)})")
    if not action_sets or len(set(action_sets)) != len(action_sets):
        raise UsageError(f"--action-sets: name each of {', '.join(ACTION_SETS)} at most once, at least one")
    if "ppo" in agents:
        from fggrl.agents.ppo import require_sb3_contrib

        require_sb3_contrib()
    if seeds < 1 or steps < 20 or jobs < 1:
        raise UsageError("--seeds and --jobs must be at least 1, --steps at least 20")
    tail = tail or max(10, min(100, steps // 10))
    t0 = time.perf_counter()
    task_list = tasks(Setup.load(learning=learning))
    seed_seqs = np.random.SeedSequence(seed).spawn(seeds)
    jobs_args = [(a, s, t, steps, tail, i, seed_seqs[i], learning) for t in task_list for a in agents
                 for s in action_sets for i in range(seeds)]
    if jobs > 1:
        with worker_pool(jobs) as pool:
            done = list(track(pool.map(_job, jobs_args), len(jobs_args), "runs", desc="benchmark"))
    else:
        done = list(track((_job(j) for j in jobs_args), len(jobs_args), "runs", desc="benchmark"))
    scores: dict = {}
    curves: dict = {}
    for agent, aset, task, i, s, margins in sorted(done, key=lambda d: d[:4]):
        scores.setdefault((agent, aset, task), []).append(s)
        curves.setdefault((agent, aset, task), []).append(margins)
    curves = {k: np.mean(np.array(v), axis=0) for k, v in curves.items()}
    return Benchmark(tuple(agents), task_list, seeds, steps, tail, seed, scores, curves, time.perf_counter() - t0,
                     None if learning is None else str(learning), tuple(action_sets))


def format_report(b: Benchmark) -> str:
    lines = [f"{b.seeds} seeds x {b.steps} robot steps per agent, action set and task (judged on the last {b.tail} "
             f"steps), {b.seconds:.0f} s. 95% intervals: {BOOTSTRAP} for the means, {WILSON} for the share of "
             f"runs ending in a stable cycle.",
             "The optimum is the optimum of the margins (the best cycle by min and by mean margin); return = the "
             "environment's reward per step (Eq. (1) or (5), -1.5 per fall), what the tabular agents maximise."]
    lines += [f"  budget of {a}: {b.steps} robot steps; {BUDGETS[a]}" for a in b.agents]

    def cell(d, f=".2f"):
        return f"{d['mean']:{f}} [{d['ci95'][0]:{f}}, {d['ci95'][1]:{f}}]"

    for t in b.tasks:
        lo, mean = t.margin_optima_return or (None, None)
        lines.append(f"\n{t.name}: optimum min margin {t.optimum_min:g} cm (return {lo:.3f}/step), mean margin "
                     f"{t.optimum_mean:g} cm (return {mean:.3f}/step); best return {t.optimum_return:.3f}/step, "
                     f"on a cycle of min {t.optimum_return_margins[0]:g} / mean {t.optimum_return_margins[1]:.2f} cm")
        lines.append(f"  {'agent':<11} {'set':<5} {'regret mean (cm)':>21} {'regret min (cm)':>21} "
                     f"{'return / step':>23} {'falls/100 steps':>23} {'env steps':>8} {'ends in a cycle (step)':>30}")
        for row in (r for r in b.summary() if r["task"] == t.name):
            c = row["cycle_step"]
            share = f"{c['found']}/{c['of']} [{c['rate_ci95'][0]:.2f}, {c['rate_ci95'][1]:.2f}]"
            cyc = f"{share} ({c['mean']:.0f})" if c["found"] else share
            lines.append(f"  {row['agent']:<11} {row['action_set']:<5} {cell(row['regret_mean']):>21} "
                         f"{cell(row['regret_min']):>21} {cell(row['tail_return'], '.3f'):>23} "
                         f"{cell(row['falls_per_100'], '.1f'):>23} {row['budget']['env_steps']['mean']:>9.0f} "
                         f"{cyc:>30}")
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
            for aset in b.action_sets:
                y = b.curves[(a, aset, t.name)]
                smooth = np.convolve(y, np.ones(window) / window, mode="valid")
                ax.plot(np.arange(len(smooth)) + window, smooth, label=f"{a} ({aset})",
                        ls="-" if aset == "good" else "--")
        ax.axhline(t.optimum_mean, color="k", ls="--", lw=1, label="optimum (mean margin)")
        ax.axhline(t.optimum_min, color="k", ls=":", lw=1, label="optimum (min margin)")
        ax.set_title(f"{t.name}: mean margin over {b.seeds} seeds", fontsize=10)
        ax.set_xlabel("step (robot iterations)")
        ax.set_ylabel(f"margin (cm), {window}-step mean\n(a reset counts 0)")
    from fggrl.figures import legend_below, save_png

    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.tight_layout(rect=(0, legend_below(fig, handles, labels), 1, 0.94))
    save_png(fig, path, f"agents against the exact optimum: {b.steps} steps per run", dpi=110)
    plt.close(fig)

