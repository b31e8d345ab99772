"""Final policies evaluated apart: held-out episodes with learning frozen, from stated starts and seeds.

After its training run, each agent's policy walks ``episodes`` (K) episodes of ``steps`` robot
steps each on the same task (fggrl.agents.benchmark), learning frozen:

- Q-learning, SARSA: greedy on the learned table (an action not tried yet is worth ``initial``; a
  tie among untried actions is broken by the agent's generator);
- random: its uniform choice (it has nothing to freeze);
- PPO: the deterministic policy (the most probable action within the mask, fggrl.agents.ppo);
- FGGRL: its selection (section 4.2 on six legs, section 5's Step 1 on five) on the utility table
  its training run left, frozen: no evaporation, no reward, no removal after a fall
  (``frozen_walk``). The episode flow is the training one: the section 4.3 slowdown, the first fall
  that starts the five-legged algorithm, Steps 2-6 of section 5.

Starts (``start_states``): episode 0 from [1 1 1 1 1 1] (where every training run starts); episodes
1..K-1 from the first states of one permutation by ``START_SEED`` among the states the task can
start from (good at its speed on six legs, section 4.3, and stable on the task's legs), the same for
every agent and run. Seeds: episode k of run i draws from the child ``(EVAL_KEY, k)`` of run i's
seed, never used in training. The environment is deterministic, so a greedy policy from one start
always walks the same episode: the starts are what varies.

Each episode is judged over all its steps: mean and min margin, the share at or above Eq. (1)'s
nominal margin, the environment's return per step, falls per 100 steps, and section 6's criterion
over its last ten steps (epoch A's on six legs, E's on five: fggrl.agents.metrics.section6_success).
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass

import numpy as np

from fggrl.agents.metrics import Step, judged_margins, section6_success, share_at_least, step_return

EVAL_EPISODES = 10  # K, per run
EVAL_STEPS = 100  # robot steps per evaluation episode
START_SEED = 27  # draws the evaluation starts once, for every agent and run
EVAL_KEY = 1_000_000  # the evaluation episodes' seeds: children (EVAL_KEY, k) of the run's seed


@dataclass(frozen=True)
class Protocol:
    episodes: int = EVAL_EPISODES
    steps: int = EVAL_STEPS


def eval_seed(seed_seq: np.random.SeedSequence, k: int) -> np.random.SeedSequence:
    """The seed of evaluation episode k of a run (module doc): no training draw uses it."""
    return np.random.SeedSequence(seed_seq.entropy, spawn_key=(*seed_seq.spawn_key, EVAL_KEY, k))


def start_states(tables, speed: int, deficient: int, episodes: int) -> list[int]:
    """The evaluation starts of a task (module doc): [1 1 1 1 1 1], then states drawn by START_SEED."""
    from fggrl.learning import INITIAL

    good = np.frombuffer(tables.good_lookup[speed], dtype=np.uint8).astype(bool)
    m = tables.margins_with_deficient((deficient,) if deficient else ())[0]
    ok = good & ~np.isnan(m) & (np.nan_to_num(m, nan=-1.0) >= tables.robot.stable_floor_cm)
    ok[INITIAL] = False
    pool = np.flatnonzero(ok)
    rng = np.random.default_rng(START_SEED)
    drawn = rng.permutation(pool)[:max(0, episodes - 1)]  # a prefix: episode k's start does not depend on K
    return [INITIAL, *(int(x) for x in drawn)]


def frozen_walk(setup, table, seed, start: int, steps: int, action_set: str = "good") -> list[Step]:
    """FGGRL's selection on ``table`` (the transitions (P, Q, utility) a training episode left,
    fggrl.agents.fggrl_agent.fggrl_episode's ``learned``), frozen, for ``steps`` robot steps from ``start``
    on ``setup``'s one-epoch task (fggrl.agents.fggrl_agent.task_setup): the episode flow of training with
    no update of the table (module doc). The selection is the compiled one training used."""
    from fggrl.kernel.learner import Learner, NotGood
    from fggrl.learning import INITIAL
    from fggrl.specs.learning import FiveLeggedStart

    tables, L = setup.tables, setup.learning
    (epoch,) = setup.experiment.epochs
    selector = Learner(setup, seed, every_legal=action_set == "legal")
    selector.load(table)
    margins = tables.margins_with_deficient(epoch.deficient_legs)[1]
    good = tables.good_lookup
    min_margin = setup.robot.stable_floor_cm
    from_initial = L.readings.five_legged_start is FiveLeggedStart.FROM_INITIAL
    n_attempts, v_cmd = L.attempts, epoch.speed
    p, five, walk = start, False, []

    def stable(q):
        return margins[q] is not None and margins[q] >= min_margin

    while len(walk) < steps:
        attempts = falls = 0
        if not five:
            q = selector.six_legged(p, v_cmd)[0] if good[v_cmd][p] else selector.slowdown(p)[0]
            if stable(q):
                walk.append(Step(q, margins[q], 0, False, True))
                p = q
                continue
            five, attempts, falls = True, 1, 1  # the first fall (section 6, epoch E)
            if from_initial:
                attempts = n_attempts
        while attempts < n_attempts:  # section 5, Steps 1-5; a fall removes nothing: the table is frozen
            attempts += 1
            try:
                q = selector.five_legged(p)[0]
            except NotGood:  # no successor can be generated: give up at once, as in training
                attempts = n_attempts
                continue
            if stable(q):
                walk.append(Step(q, margins[q], falls, False))
                p = q
                break
            falls += 1
        else:  # Step 6
            walk.append(Step(INITIAL, margins[INITIAL], falls, True))
            p = INITIAL
    return walk


def env_walk(agent, env, steps: int, seed, start: int) -> list[Step]:
    """``agent`` (frozen: ``act(info)``, or ``policy(obs, info)`` for PPO) for ``steps`` robot steps of
    ``env`` from ``start``."""
    from fggrl.agents.metrics import recorded_step

    obs, info = env.reset(seed=int(seed.generate_state(1)[0]), options={"state": _legs(start)})
    choose = getattr(agent, "policy", None)
    walk: list[Step] = []
    falls = 0
    while len(walk) < steps:
        obs, reward, terminated, truncated, info = env.step(choose(obs, info) if choose else agent.act(info))
        falls += info["fell"]
        if info["step_completed"]:
            walk.append(recorded_step(info, falls))
            falls = 0
        if terminated or truncated:
            break
    return walk


def _legs(code: int) -> list[int]:
    from fggrl.model.state import decode

    return list(decode(code))


def walk_metrics(walk: list[Step], stood, fall: float, prologue, nominal: float, criterion) -> dict:
    """One evaluation episode's figures (module doc); ``criterion``: (kind, last steps, margin)."""
    margins = judged_margins(walk)
    kind, last, margin = criterion
    return {"mean_margin": statistics.fmean(margins), "min_margin": min(margins),
            "share_at_least_7cm": share_at_least(margins, nominal),
            "return": statistics.fmean(step_return(s, stood, fall, prologue) for s in walk),
            "falls_per_100": 100.0 * sum(s.falls for s in walk) / len(walk),
            "section6": section6_success(walk, kind, last, margin)}


METRICS = ("mean_margin", "min_margin", "share_at_least_7cm", "return", "falls_per_100")


def run_metrics(episodes: list[dict]) -> dict:
    """A run's evaluation: the mean of each figure over its episodes, and the section-6 count."""
    out = {k: statistics.fmean(e[k] for e in episodes) for k in METRICS}
    out["section6_successes"] = sum(e["section6"] for e in episodes)
    out["section6_share"] = out["section6_successes"] / len(episodes)
    out["episodes"] = len(episodes)
    return out
