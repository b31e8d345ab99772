"""Every agent on the same tasks, budgets, seeds and action sets, against the exact optimum of each task.

Tasks (one speed each, so that the optimum is one number):
- ``six-v1``: ``fggrl/FreeGait-v0`` at v = 1 (section 4, epoch A's speed);
- ``five-leg6``: ``fggrl/FiveLegged-v0`` with leg 6 deficient (section 5, epoch E), with its six-legged
  prologue for every agent (``prologue=True``): the robot does not know the leg failed and is paid
  Eq. (1) until its first fall, then Eq. (5), as FGGRL walks epoch E (section 6). One task per row.
The optimum of a task is the best cycle by margin (largest minimum, largest mean) on the graph an
agent of the environment may walk (every legal move, stable states; ``fggrl.optimum.gait_graph(space
="model")``). It is the optimum of the margins, not of the return: the best mean reward per step of a
cycle (``optimum_return``, the same reward as the environment's) is computed beside it, with the
margins of its cycle, and the return per step of the margin-optimal cycles.

Action sets (``ACTION_SETS``): every agent runs under ``legal`` (every legal move) and ``good`` (only
moves to states good at the speed: what free state generation outputs, section 3.2); FGGRL under
``legal`` is the ablation of ``fggrl.agents.fggrl_agent.EveryLegalSuccessor``. The budget of every
agent is the same: ``steps`` robot steps from [1 1 1 1 1 1], learning from nothing (a fall is not a
step; the environment steps each run spent are reported); PPO's is ``ppo_steps`` environment steps
over vectorised copies (fggrl.agents.ppo). Each run is judged twice: on its last ``tail`` training
steps (fggrl.agents.metrics), and as a final policy on held-out episodes with learning frozen
(fggrl.agents.evaluation), also at a few checkpoints of its training (the learning curves).
``fggrl-section6`` is FGGRL under ``specs/learning-section6.toml`` (docs/reproduction.md). Run i of a
benchmark with seed S uses ``SeedSequence(S).spawn(N)[i]`` for every agent, action set and task, so
that two agents' runs pair by seed (``vs_random``, ``vs_fggrl``: paired differences).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from fggrl.agents.evaluation import METRICS as EVAL_METRICS, Protocol
from fggrl.agents.fggrl_agent import ACTION_SETS
from fggrl.agents.metrics import BOOTSTRAP, PAIRED, WILSON, Step, bootstrap_mean, paired_bootstrap, recorded_step, score
from fggrl.errors import UsageError

AGENTS = ("fggrl", "fggrl-section6", "q-learning", "sarsa", "random", "ppo")
DEFAULT_AGENTS = ("fggrl", "fggrl-section6", "q-learning", "sarsa", "random")
FGGRL_AGENTS = {"fggrl": None, "fggrl-section6": "learning-section6.toml"}  # agent: its learning spec in specs/
CURVE_FRACTIONS = (0.1, 0.25, 0.5)  # checkpoints of the learning curves, besides the end of training
CURVE_MIN_STEPS = 1000  # a shorter run's curve is its final evaluation alone
TASKS = {"six-v1": (1, 0), "five-leg6": (1, 6)}  # name: (speed, deficient leg)
BUDGETS = {  # what each agent is given, beside the same robot steps for all (docs/optimum.md)
    "fggrl": "the paper's learner, the literal readings (specs/learning.toml); learns within the run",
    "fggrl-section6": "the paper's learner under specs/learning-section6.toml; learns within the run",
    "q-learning": "tabular, alpha 0.2, gamma 0.9, epsilon 0.2 -> 0 over 80% of the run; learns within the run",
    "sarsa": "tabular, as q-learning, on-policy",
    "random": "no learning: a uniform choice among the action set",
    "ppo": "sb3-contrib MaskablePPO, per-leg head under legal (flat under good), 32 copies x n_steps 64, "
           "ent_coef 0, lr 3e-4, 10 epochs of batches of 256; its own budget of environment steps",
}
PAID_FOR = {  # the signal each agent learns from (docs/optimum.md)
    "fggrl": "its utilities: Eq. (1) on six legs, Eq. (5) on five, spread by Eq. (3); a fall with attempts left "
             "removes the transition (section 5, Step 3)",
    "q-learning": "the environment's return: Eq. (1) / Eq. (5), -1.5 per fall, discounted by 0.9",
    "sarsa": "the environment's return: Eq. (1) / Eq. (5), -1.5 per fall, discounted by 0.9",
    "random": "nothing",
    "ppo": "the environment's return: Eq. (1) / Eq. (5), -1.5 per fall, discounted by 0.99",
}
PAID_FOR["fggrl-section6"] = PAID_FOR["fggrl"]
TRAINING_METRICS = ("regret_mean", "regret_min", "tail_mean_margin", "tail_min_margin", "tail_return",
                    "tail_share_at_least_7cm", "falls_per_100")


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


def prologue_reward(task, setup):
    """Five-leg6's prologue (fggrl.gym.envs, ``prologue=True``): Eq. (1) on the six-legged margin of the
    state entered, at the five-legged speed; None on six legs."""
    from fggrl.learning import reward_eq1

    if not task.deficient:
        return None
    six = setup.tables.margins_with_deficient(())[1]
    v, nominal, slowdown = setup.learning.five_speed, setup.robot.nominal_margin_cm, setup.learning.slowdown_reward
    return lambda q: reward_eq1(six[q], v, v, nominal, slowdown)


def criterion(task, setup) -> tuple[str, int, float | None]:
    """Section 6's criterion for the task: epoch A's on six legs, E's on five (the experiment spec)."""
    for e in setup.experiment.epochs:
        if e.success is not None and bool(e.deficient_legs) == bool(task.deficient):
            kind = "margin-above" if e.success.kind == "margin-above" else "five-legged"
            return kind, e.success.last_steps, e.success.margin_cm
    raise UsageError(f"the experiment {setup.experiment.name} has no success criterion for {task.name}")


def make_env(task: Task, steps: int, learning=None, action_set: str = "legal"):
    import gymnasium

    import fggrl.gym  # noqa: F401 - registers the environments

    if task.deficient:
        return gymnasium.make("fggrl/FiveLegged-v0", deficient_leg=task.deficient, max_steps=steps, learning=learning,
                              mask=action_set, prologue=True)
    return gymnasium.make("fggrl/FreeGait-v0", speed=task.speed, max_steps=steps, learning=learning, mask=action_set)


def run_masked(agent, env, steps: int, seed: int, checkpoints=(), at_checkpoint=None) -> list[Step]:
    """Drive ``agent`` (``act``, ``learn``: the tabular agents, random) on ``env`` for ``steps`` robot
    steps; the steps walked. ``at_checkpoint(robot_steps, env_steps)`` runs after each of ``checkpoints``
    robot steps (the agent's next action is already chosen, so what it does there changes no draw)."""
    run: list[Step] = []
    marks = sorted(set(checkpoints))
    obs, info = env.reset(seed=seed)
    action, falls, env_steps = agent.act(info), 0, 0
    while len(run) < steps:
        obs, reward, terminated, truncated, nxt = env.step(action)
        env_steps += 1
        falls += nxt["fell"]
        if nxt["step_completed"]:
            run.append(recorded_step(nxt, falls))
            falls = 0
            if marks and len(run) == marks[0]:
                marks.pop(0)
                if at_checkpoint is not None:
                    at_checkpoint(len(run), env_steps)
        action = agent.learn(info, action, reward, nxt, terminated)
        info = nxt
        if terminated or truncated:
            obs, info = env.reset()
            action = agent.act(info)
    return run


@dataclass
class RunResult:
    run: list[Step]  # the training run's robot steps
    evaluation: list[dict]  # the final policy's evaluation episodes (fggrl.agents.evaluation.walk_metrics)
    curve: list[tuple[int, list[dict]]]  # (environment steps of training, evaluation episodes) per checkpoint
    train_cpu: float = 0.0  # CPU seconds of the training run alone (no evaluation, no curve)


def curve_points(steps: int) -> list[int]:
    """The checkpoints (robot steps) of a run's learning curve, the end of training excluded."""
    if steps < CURVE_MIN_STEPS:
        return []
    return sorted({max(1, round(f * steps)) for f in CURVE_FRACTIONS} - {steps})


def _fggrl_learning(agent: str, learning):
    from fggrl.specs.paths import SPECS_DIR

    spec = FGGRL_AGENTS[agent]
    return learning if spec is None else str(SPECS_DIR / spec)


def run_one(agent: str, task: Task, steps: int, seed_seq, learning=None, action_set: str = "legal",
            protocol: Protocol | None = None, curve: bool = False, ppo_steps: int | None = None,
            ppo_head: str = "auto", ppo_params=None) -> RunResult:
    """One run of ``agent`` on ``task`` under ``action_set``, then its final policy evaluated by
    ``protocol`` (None: not evaluated) and, with ``curve``, at the checkpoints of ``curve_points``.
    ``learning``: a learning spec (FGGRL's constants and readings, the environments' rewards and
    attempts), default the shipped one; ``fggrl-section6`` always takes specs/learning-section6.toml."""
    import time

    from fggrl.agents import evaluation as E
    from fggrl.episode import Setup

    env_setup = _loaded(learning)
    stood, prologue = stood_reward(TASKS[task.name], env_setup), prologue_reward(task, env_setup)
    judge = (stood, env_setup.learning.give_up_reward, prologue, env_setup.robot.nominal_margin_cm,
             criterion(task, env_setup))
    starts = E.start_states(env_setup.tables, task.speed, task.deficient, protocol.episodes) if protocol else []
    seed = int(seed_seq.generate_state(1)[0])
    points = curve_points(steps) if curve and protocol else []

    if agent in FGGRL_AGENTS:
        from fggrl.agents.fggrl_agent import as_steps, fggrl_episode, task_setup

        base = _loaded(_fggrl_learning(agent, learning))

        def trained(n):
            setup = task_setup(base, task.speed, n, task.deficient)
            learned: list = []
            records = fggrl_episode(setup, seed_seq, action_set=action_set, learned=learned)
            return setup, learned[0], as_steps(records)

        def evaluate(setup, table):
            return [E.walk_metrics(E.frozen_walk(setup, table, E.eval_seed(seed_seq, k), start, protocol.steps,
                                                 action_set), *judge) for k, start in enumerate(starts)]

        t0 = time.process_time()
        setup, table, run = trained(steps)
        train_cpu = time.process_time() - t0
        result = RunResult(run, evaluate(setup, table) if protocol else [], [], train_cpu)
        for n in points:  # a run of n steps is the first n steps of this one (the same draws)
            setup_n, table_n, _ = trained(n)
            result.curve.append((_env_steps(run[:n]), evaluate(setup_n, table_n)))
        if protocol:
            result.curve.append((_env_steps(run), result.evaluation))
        return result

    evaluating = [0.0]  # CPU seconds spent evaluating at checkpoints, taken off the training time
    eval_env: list = []  # made once per run

    def evaluate_env(policy):
        t0 = time.process_time()
        if not eval_env:
            eval_env.append(make_env(task, protocol.steps, learning, action_set))
        env = eval_env[0]
        saved = getattr(policy, "rng", None)
        try:
            out = []
            for k, start in enumerate(starts):
                if saved is not None:  # the frozen policy's own draws come from the evaluation seed
                    policy.rng = np.random.default_rng(E.eval_seed(seed_seq, k))
                out.append(E.walk_metrics(E.env_walk(policy, env, protocol.steps, E.eval_seed(seed_seq, k),
                                                     start), *judge))
            return out
        finally:
            if saved is not None:
                policy.rng = saved
            evaluating[0] += time.process_time() - t0

    if agent == "ppo":
        from fggrl.agents.ppo import PPO, PPO_BUDGET, resolve_head, train_ppo

        budget = ppo_steps or PPO_BUDGET
        head = resolve_head(ppo_head, action_set)
        curve_at: list = []
        t0 = time.process_time()
        params = ppo_params or PPO
        run, policy, done = train_ppo(lambda: make_env(task, params.episode_steps, learning, action_set), budget,
                                      seed, head, params,
                                      checkpoints=[round(f * budget) for f in CURVE_FRACTIONS] if points else (),
                                      at_checkpoint=(lambda n, pol: curve_at.append((n, evaluate_env(pol))))
                                      if points else None)
        train_cpu = time.process_time() - t0 - evaluating[0]
        result = RunResult(run, evaluate_env(policy) if protocol else [], curve_at, train_cpu)
        if protocol:
            result.curve.append((done, result.evaluation))
        for e in eval_env:
            e.close()
        return result

    env = make_env(task, steps, learning, action_set)
    try:
        if agent == "random":
            from fggrl.agents.random_agent import RandomAgent

            learner = RandomAgent(seed)
        else:
            from fggrl.agents.tabular import TabularAgent

            learner = TabularAgent(agent == "sarsa", steps, seed)
        curve_at = []

        def checkpoint(n, env_steps):
            learner.frozen = True
            curve_at.append((env_steps, evaluate_env(learner)))
            learner.frozen = False

        t0 = time.process_time()
        run = run_masked(learner, env, steps, seed, points, checkpoint)
        result = RunResult(run, [], curve_at, time.process_time() - t0 - evaluating[0])
        if protocol:
            learner.frozen = True
            result.evaluation = evaluate_env(learner)
            result.curve.append((_env_steps(run), result.evaluation))
        return result
    finally:
        env.close()
        for e in eval_env:
            e.close()


_LOADED: dict = {}


def _loaded(learning):
    """``Setup.load(learning=learning)``, once per process (a benchmark loads the same specs for every run)."""
    from fggrl.episode import Setup

    key = None if learning is None else str(learning)
    if key not in _LOADED:
        _LOADED[key] = Setup.load(learning=learning)
    return _LOADED[key]


def _env_steps(run: list[Step]) -> int:
    return len(run) + sum(s.falls for s in run) - sum(s.reset for s in run)


def _job(args) -> tuple:
    agent, action_set, task, steps, tail, i, seed_seq, learning, protocol, curve, ppo_steps, ppo_head = args
    from fggrl.agents.evaluation import run_metrics
    from fggrl.episode import Setup

    result = run_one(agent, task, steps, seed_seq, learning, action_set, protocol, curve, ppo_steps, ppo_head)
    cpu = result.train_cpu
    setup = _loaded(learning)
    s = score(result.run, task.optimum_min, task.optimum_mean, tail, stood_reward(TASKS[task.name], setup),
              setup.learning.give_up_reward, setup.robot.nominal_margin_cm, prologue_reward(task, setup))
    if agent == "ppo":  # its budget is environment steps over all its copies, not copy 0's
        s = replace(s, env_steps=result.curve[-1][0] if result.curve else s.env_steps)
    evaluation = run_metrics(result.evaluation) if result.evaluation else None
    curve_pts = [(n, run_metrics(eps)) for n, eps in result.curve]
    return agent, action_set, task.name, i, asdict(s), evaluation, curve_pts, cpu


def _interval(values) -> dict:
    m, lo, hi = bootstrap_mean(values)
    return {"mean": m, "ci95": [lo, hi], "method": BOOTSTRAP}


def _paired(a, b) -> dict:
    m, lo, hi = paired_bootstrap(a, b)
    return {"mean": m, "ci95": [lo, hi], "method": PAIRED}


@dataclass
class Benchmark:
    agents: tuple[str, ...]
    tasks: list[Task]
    seeds: int
    steps: int
    tail: int
    seed: int
    scores: dict  # (agent, action set, task) -> list of RunScore dicts, by seed
    evaluations: dict  # (agent, action set, task) -> list of run evaluations (fggrl.agents.evaluation.run_metrics)
    curves: dict  # (agent, action set, task) -> list over seeds of [(environment steps, run evaluation)]
    seconds: float = 0.0
    learning: str | None = None  # the learning spec, None for the shipped one
    action_sets: tuple[str, ...] = ACTION_SETS
    protocol: Protocol | None = None
    starts: dict | None = None  # task -> the evaluation start states, as the paper prints them
    cpu: dict | None = None  # (agent, action set, task) -> CPU seconds of each training run
    ppo_steps: int | None = None
    ppo_head: str = "auto"

    def keys(self):
        return [(a, s, t.name) for t in self.tasks for a in self.agents for s in self.action_sets
                if (a, s, t.name) in self.scores]

    def _per_seed(self, key) -> dict[str, list[float]]:
        """Every metric of a row, one value per seed (training tail and evaluation)."""
        out = {k: [r[k] for r in self.scores[key]] for k in TRAINING_METRICS}
        if self.evaluations.get(key):
            for k in EVAL_METRICS + ("section6_share",):
                out[f"eval_{k}"] = [e[k] for e in self.evaluations[key]]
        return out

    def _versus(self, key, other: str) -> dict | None:
        a, s, t = key
        theirs = (other, s, t)
        if a == other or theirs not in self.scores:
            return None
        mine, base = self._per_seed(key), self._per_seed(theirs)
        return {k: _paired(mine[k], base[k]) for k in mine if k in base}

    def summary(self) -> list[dict]:
        from fggrl.batch.stats import wilson

        rows = []
        for key in self.keys():
            a, aset, tname = key
            t = next(x for x in self.tasks if x.name == tname)
            runs = self.scores[key]
            found = [r["cycle_step"] for r in runs if r["cycle_step"] is not None]
            env_steps = _interval([r["env_steps"] for r in runs])
            cpu = (self.cpu or {}).get(key)
            row = {"agent": a, "action_set": aset, "task": t.name, "optimum_min": t.optimum_min,
                   "optimum_mean": t.optimum_mean, "optimum_return": t.optimum_return,
                   "paid_for": PAID_FOR[a],
                   "budget": {"robot_steps": None if a == "ppo" else self.steps,
                              "env_steps": env_steps, "agent": BUDGETS[a]},
                   "env_steps_per_second": None if not cpu else env_steps["mean"] * len(cpu) / sum(cpu)}
            for k in TRAINING_METRICS:
                row[k] = _interval([r[k] for r in runs])
            row["cycle_step"] = {"found": len(found), "of": len(runs), "rate": len(found) / len(runs),
                                 "rate_ci95": list(wilson(len(found), len(runs))), "rate_method": WILSON,
                                 **({"mean": None, "ci95": None, "method": None} if not found else
                                    _interval(found))}
            evals = self.evaluations.get(key)
            if evals:
                succ, n = sum(e["section6_successes"] for e in evals), sum(e["episodes"] for e in evals)
                row["evaluation"] = {k: _interval([e[k] for e in evals]) for k in EVAL_METRICS}
                row["evaluation"]["section6"] = {
                    "successes": succ, "episodes": n, "share": succ / n, "ci95": list(wilson(succ, n)),
                    "method": f"{WILSON}, over every evaluation episode of every seed"}
            for other, name in (("random", "vs_random"), ("fggrl", "vs_fggrl")):
                d = self._versus(key, other)
                if d is not None:
                    row[name] = d
            rows.append(row)
        return rows

    def curve_table(self) -> list[dict]:
        """Per row and checkpoint: mean environment steps and the evaluation metrics over seeds."""
        out = []
        for key, per_seed in sorted(self.curves.items()):
            if not per_seed or not per_seed[0]:
                continue
            for j in range(len(per_seed[0])):
                pts = [c[j] for c in per_seed]
                out.append({"agent": key[0], "action_set": key[1], "task": key[2],
                            "env_steps": float(np.mean([n for n, _ in pts])),
                            **{k: _interval([m[k] for _, m in pts]) for k in EVAL_METRICS + ("section6_share",)}})
        return out

    def to_json(self) -> dict:
        from fggrl.agents import evaluation as E
        from fggrl.model.state import fmt

        p = self.protocol
        return {"seeds": self.seeds, "steps": self.steps, "tail": self.tail, "seed": self.seed,
                "seconds": round(self.seconds, 1), "learning": self.learning, "action_sets": list(self.action_sets),
                "ppo": None if "ppo" not in self.agents else {"env_steps": self.ppo_steps, "head": self.ppo_head},
                "intervals": {"means": f"95% {BOOTSTRAP}", "share of runs ending in a cycle": f"95% {WILSON}",
                              "differences": f"95% {PAIRED}",
                              "section-6 share of evaluation episodes": f"95% {WILSON}, pooled over seeds"},
                "optimum_is_of": "the margins: the best cycle by min and by mean margin (optimum_min, optimum_mean);"
                                 " optimum_return is the best mean reward per step of a cycle",
                "five_leg6": "every agent gets the six-legged prologue: paid Eq. (1) until its first fall, then "
                             "Eq. (5) (section 6, epoch E)",
                "evaluation": None if p is None else {
                    "episodes": p.episodes, "steps": p.steps, "start_seed": E.START_SEED,
                    "starts": {t: [fmt(q) for q in qs] for t, qs in (self.starts or {}).items()},
                    "seeds": "episode k of run i: SeedSequence child (run i's spawn key, 1000000, k)",
                    "learning": "frozen: greedy (Q-learning, SARSA), deterministic (PPO), FGGRL's selection on "
                                "its final utility table with no update; random as in training"},
                "tasks": [asdict(t) for t in self.tasks], "results": self.summary(),
                "curves": self.curve_table()}


def run_benchmark(agents, seeds: int, steps: int, seed: int, jobs: int, tail: int | None = None,
                  learning=None, action_sets=ACTION_SETS, protocol: Protocol | None = Protocol(),
                  curve: bool = True, ppo_steps: int | None = None, ppo_head: str = "auto") -> Benchmark:
    import time
    from fggrl.agents import evaluation as E
    from fggrl.batch.runner import worker_pool
    from fggrl.episode import Setup
    from fggrl.progress import track

    for a in agents:
        if a not in AGENTS:
            raise UsageError(f"unknown agent {a!r} (expected some of: {', '.join(AGENTS)})")
    if not agents or len(set(agents)) != len(agents):
        raise UsageError(f"--agents: name each of {', '.join(AGENTS)} at most once, at least one")
    for s in action_sets:
        if s not in ACTION_SETS:
            raise UsageError(f"unknown action set {s!r} (expected some of: {', '.join(ACTION_SETS)})")
    if not action_sets or len(set(action_sets)) != len(action_sets):
        raise UsageError(f"--action-sets: name each of {', '.join(ACTION_SETS)} at most once, at least one")
    if "ppo" in agents:
        from fggrl.agents.ppo import require_sb3_contrib, resolve_head

        for s in action_sets:
            resolve_head(ppo_head, s)
        require_sb3_contrib()
    if seeds < 1 or steps < 20 or jobs < 1:
        raise UsageError("--seeds and --jobs must be at least 1, --steps at least 20")
    tail = tail or max(10, min(100, steps // 10))
    t0 = time.perf_counter()
    setup = Setup.load(learning=learning)
    task_list = tasks(setup)
    seed_seqs = np.random.SeedSequence(seed).spawn(seeds)
    jobs_args = [(a, s, t, steps, tail, i, seed_seqs[i], learning, protocol, curve, ppo_steps, ppo_head)
                 for t in task_list for a in agents for s in action_sets for i in range(seeds)]
    jobs_args.sort(key=lambda j: j[0] != "ppo")  # the longest first, so that no worker waits on it at the end
    if jobs > 1:
        with worker_pool(jobs) as pool:
            done = list(track(pool.map(_job, jobs_args), len(jobs_args), "runs", desc="benchmark"))
    else:
        done = list(track((_job(j) for j in jobs_args), len(jobs_args), "runs", desc="benchmark"))
    scores: dict = {}
    evaluations: dict = {}
    curves: dict = {}
    cpu: dict = {}
    for agent, aset, task, i, s, ev, cv, sec in sorted(done, key=lambda d: d[:4]):
        scores.setdefault((agent, aset, task), []).append(s)
        if ev is not None:
            evaluations.setdefault((agent, aset, task), []).append(ev)
        curves.setdefault((agent, aset, task), []).append(cv)
        cpu.setdefault((agent, aset, task), []).append(sec)
    starts = None if protocol is None else {
        t.name: E.start_states(setup.tables, t.speed, t.deficient, protocol.episodes) for t in task_list}
    return Benchmark(tuple(agents), task_list, seeds, steps, tail, seed, scores, evaluations, curves,
                     time.perf_counter() - t0, None if learning is None else str(learning), tuple(action_sets),
                     protocol, starts, cpu, ppo_steps, ppo_head)


def format_report(b: Benchmark) -> str:
    p = b.protocol
    lines = [f"{b.seeds} seeds x {b.steps} robot steps per agent, action set and task (judged on the last {b.tail} "
             f"steps), {b.seconds:.0f} s. 95% intervals: {BOOTSTRAP} for the means, {WILSON} for the shares, "
             f"{PAIRED} for the differences.",
             "The optimum is the optimum of the margins (the best cycle by min and by mean margin); return = the "
             "environment's reward per step (Eq. (1) or (5), -1.5 per fall). five-leg6: every agent gets the "
             "six-legged prologue (Eq. (1) until its first fall, then Eq. (5))."]
    if p is not None:
        lines.append(f"Evaluation: {p.episodes} held-out episodes x {p.steps} robot steps per run, learning frozen "
                     f"(starts: [1 1 1 1 1 1] and {p.episodes - 1} drawn by seed {_start_seed()}); section 6 = "
                     "epoch A's criterion on six legs, E's on five, over each episode's last ten steps.")
    lines += [f"  {a}: {BUDGETS[a]}; paid for {PAID_FOR[a]}" for a in b.agents]

    def cell(d, f=".2f"):
        return f"{d['mean']:{f}} [{d['ci95'][0]:{f}}, {d['ci95'][1]:{f}}]"

    rows = b.summary()
    for t in b.tasks:
        lo, mean = t.margin_optima_return or (None, None)
        lines.append(f"\n{t.name}: optimum min margin {t.optimum_min:g} cm (return {lo:.3f}/step), mean margin "
                     f"{t.optimum_mean:g} cm (return {mean:.3f}/step); best return {t.optimum_return:.3f}/step, "
                     f"on a cycle of min {t.optimum_return_margins[0]:g} / mean {t.optimum_return_margins[1]:.2f} cm")
        lines.append(f"  {'agent':<15} {'set':<5} {'regret mean':>19} {'share>=7cm':>19} {'return/step':>22} "
                     f"{'falls/100':>19} {'env steps':>9} {'steps/s':>7} {'eval mean margin':>19} "
                     f"{'eval share>=7cm':>19} {'eval section 6':>22} {'vs random: eval mean margin':>28}")
        for row in (r for r in rows if r["task"] == t.name):
            ev = row.get("evaluation")
            if ev:
                s6 = ev["section6"]
                evs = (cell(ev["mean_margin"]), cell(ev["share_at_least_7cm"]),
                       f"{s6['successes']}/{s6['episodes']} [{s6['ci95'][0]:.2f}, {s6['ci95'][1]:.2f}]")
            else:
                evs = ("", "", "")
            vs = cell(row["vs_random"]["eval_mean_margin"]) if "vs_random" in row and ev else ""
            rate = row["env_steps_per_second"]
            lines.append(f"  {row['agent']:<15} {row['action_set']:<5} {cell(row['regret_mean']):>19} "
                         f"{cell(row['tail_share_at_least_7cm']):>19} {cell(row['tail_return'], '.3f'):>22} "
                         f"{cell(row['falls_per_100'], '.1f'):>19} {row['budget']['env_steps']['mean']:>9.0f} "
                         f"{(f'{rate:.0f}' if rate else ''):>7} {evs[0]:>19} {evs[1]:>19} {evs[2]:>22} {vs:>28}")
    return "\n".join(lines)


def _start_seed() -> int:
    from fggrl.agents.evaluation import START_SEED

    return START_SEED


def plot(b: Benchmark, path) -> None:
    """The learning curves of ``b`` (``plot_curves``)."""
    plot_curves([b.to_json()], path)


def plot_curves(outputs: list[dict], path) -> None:
    """The learning curves: each row's evaluation (mean margin, share at or above 7 cm, share of episodes
    meeting section 6's criterion) against the environment steps of its training, mean over seeds; one
    column per task. ``outputs``: ``--json``
    outputs of one or more benchmarks (PPO's runs beside the others'), drawn together."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = [c | {"seeds": o["seeds"]} for o in outputs for c in o["curves"]]
    task_list = outputs[0]["tasks"]
    rows = list(dict.fromkeys((c["agent"], c["action_set"], c["seeds"]) for c in table))
    metrics = (("mean_margin", "evaluation mean margin (cm)"), ("share_at_least_7cm", "evaluation share >= 7 cm"),
               ("section6_share", "evaluation episodes meeting section 6"))
    fig, axes = plt.subplots(len(metrics), len(task_list), figsize=(6.5 * len(task_list), 3.6 * len(metrics)),
                             squeeze=False)
    colours = {a: f"C{i}" for i, a in enumerate(AGENTS)}
    for j, t in enumerate(task_list):
        for i, (metric, label) in enumerate(metrics):
            ax = axes[i][j]
            for a, aset, n in rows:
                pts = [c for c in table if (c["agent"], c["action_set"], c["seeds"], c["task"]) == (a, aset, n,
                                                                                                    t["name"])]
                if pts:
                    ax.plot([c["env_steps"] for c in pts], [c[metric]["mean"] for c in pts], marker="o", ms=3,
                            color=colours[a], ls="-" if aset == "good" else "--", label=f"{a} ({aset}, {n} seeds)")
            if metric == "mean_margin":
                ax.axhline(t["optimum_mean"], color="k", ls="--", lw=1, label="optimum (mean margin)")
                ax.axhline(t["optimum_min"], color="k", ls=":", lw=1, label="optimum (min margin)")
            ax.set_xscale("log")
            ax.set_title(f"{t['name']}: {label}", fontsize=10)
            ax.set_xlabel("environment steps of training (log)")
            ax.set_ylabel(label)
    from fggrl.figures import save_png

    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.09, 1, 0.96))
    ev = outputs[0]["evaluation"] or {}
    save_png(fig, path, f"learning curves: final policies evaluated apart ({ev.get('episodes')} episodes x "
                        f"{ev.get('steps')} steps, learning frozen) at checkpoints of training; mean over seeds",
             dpi=110)
    plt.close(fig)
