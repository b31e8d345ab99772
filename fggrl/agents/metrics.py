"""What one run of an agent is judged by, and intervals over seeds.

A run is the list of its robot steps (attempts that fell are not steps, section 5): the state
entered, its margin, and the falls before it. Against the optimum of the task:

- regret in mean margin: optimum mean margin - the mean margin of the last ``tail`` steps;
- regret in min margin: optimum min margin - the smallest margin of the last ``tail`` steps;
- return per step: the environment's reward (Eq. (1) or Eq. (5), -1.5 per fall) over the last
  ``tail`` steps, per step: what the tabular agents, random and PPO maximise, beside the margins
  they are judged on;
- the share of the last ``tail`` steps at or above Eq. (1)'s nominal margin (7 cm): what Eq. (1)
  pays for, whatever the mean (``tail_share_at_least_7cm``; a reset or a side without support
  counts below);
- falls per 100 steps over the whole run; environment steps (robot steps and falls, the budget an
  agent of the environments spends);
- steps to a stable cycle: the first step from which, to the end, the walk repeats one cycle of
  states (seen at least twice) with no fall and no reinitialisation; None if it never settles.

Intervals over seeds respect the bounds of what they estimate: a percentile bootstrap of the mean
(``bootstrap_mean``: never outside the values seen, so never below 0 for a count) and, for the
share of runs that settle, Wilson's (fggrl.batch.stats.wilson, within [0, 1]). A difference between
two agents is paired by seed (run i of both used the same seed): ``paired_bootstrap`` resamples the
seeds' differences.

``section6_success`` is section 6's criterion on one walk: epoch A's (each of the last ten steps
walked without a fall, margin above 6 cm) or epoch E's (each of the last ten steps walked at its first
attempt), as ``fggrl.episode.epoch_succeeded`` reads them by default.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass
from typing import Callable

import numpy as np

BOOTSTRAP_RESAMPLES = 10_000  # resamples of the seeds per interval (the percentiles move by < 1% of the range)
BOOTSTRAP = "percentile bootstrap over seeds"
PAIRED = "paired percentile bootstrap over seeds (the per-seed differences resampled)"
WILSON = "Wilson"


@dataclass(frozen=True)
class Step:
    state: int  # the state entered
    margin: float | None  # its margin (cm), None when a side has no support
    falls: int  # failed attempts before this step
    reset: bool  # Step 6: reinitialised to [1 1 1 1 1 1]
    six_legged: bool = False  # walked as on six legs, no deficient leg known (five-leg6's prologue: to the first fall)


@dataclass(frozen=True)
class RunScore:
    steps: int
    env_steps: int  # robot steps and falls, minus the give-ups (each is its last fall)
    falls_per_100: float
    tail_mean_margin: float
    tail_min_margin: float
    tail_return: float  # the environment's reward per robot step over the tail
    tail_share_at_least_7cm: float  # share of the tail's steps at or above Eq. (1)'s nominal margin
    regret_mean: float
    regret_min: float
    cycle_step: int | None  # 1-based


def cycle_step(run: list[Step], max_period: int = 60) -> int | None:
    """1-based step from which the walk repeats one cycle to the end (module doc)."""
    c = len(run)
    while c > 0 and run[c - 1].falls == 0 and not run[c - 1].reset:
        c -= 1
    states = [s.state for s in run[c:]]
    n, best = len(states), None
    for k in range(1, min(max_period, n // 2) + 1):
        t = n - k - 1
        while t >= 0 and states[t] == states[t + k]:
            t -= 1
        s = t + 1
        if n - s >= 2 * k and (best is None or s < best):
            best = s
    return None if best is None else c + best + 1


def step_return(step: Step, stood: Callable[[float], float], fall: float,
                prologue: Callable[[int], float] | None = None) -> float:
    """The environment's reward over one robot step: ``stood(margin)`` for the stable step it ends
    with (none for a give-up), ``fall`` for each fall before it (fggrl.gym.envs); ``prologue(state)``
    for a step walked as on six legs where the task has a prologue (five-leg6: Eq. (1) on the
    six-legged margin)."""
    if step.reset:
        base = 0.0
    elif prologue is not None and step.six_legged:
        base = prologue(step.state)
    else:
        base = stood(step.margin)
    return base + fall * step.falls


def judged_margins(steps: list[Step]) -> list[float]:
    """The margins a walk is judged by: a reset or a side without support counts 0."""
    return [0.0 if s.margin is None or s.reset else s.margin for s in steps]


def share_at_least(margins: list[float], threshold: float) -> float:
    """The share of ``margins`` at or above ``threshold`` (Eq. (1)'s nominal margin), with the geometry's
    tolerance (fggrl.model.geometry.EPS): 7 - 1e-9 counts as 7."""
    from fggrl.model.geometry import EPS

    return sum(m >= threshold - EPS for m in margins) / len(margins)


def score(run: list[Step], optimum_min: float, optimum_mean: float, tail: int,
          stood: Callable[[float], float] | None = None, fall: float = 0.0, nominal: float = 7.0,
          prologue: Callable[[int], float] | None = None) -> RunScore:
    """``stood``, ``fall``: the environment's rewards (``step_return``); without them the return is 0.
    ``nominal``: Eq. (1)'s nominal margin (the robot spec's ``nominal_margin_cm``)."""
    last = run[-tail:]
    margins = judged_margins(last)
    mean, low = statistics.fmean(margins), min(margins)
    ret = statistics.fmean(step_return(s, stood, fall, prologue) for s in last) if stood else 0.0
    falls = sum(s.falls for s in run)
    env_steps = len(run) + falls - sum(s.reset for s in run)
    return RunScore(len(run), env_steps, 100.0 * falls / len(run), mean, low, ret, share_at_least(margins, nominal),
                    optimum_mean - mean, optimum_min - low, cycle_step(run))


def section6_success(walk: list[Step], kind: str, last_steps: int = 10, margin_cm: float | None = None) -> bool:
    """Section 6's criterion on the last ``last_steps`` steps of ``walk`` (module doc): ``kind``
    "margin-above" (epochs A and C: each walked without a fall, margin above ``margin_cm``) or
    "five-legged" (epoch E: each walked at its first attempt, no reset)."""
    tail = walk[-last_steps:]
    if len(tail) < last_steps:
        return False
    if not all(s.falls == 0 and not s.reset for s in tail):
        return False
    if kind == "margin-above":
        return all(s.margin is not None and s.margin > margin_cm for s in tail)
    return True


def paired_bootstrap(a: list[float], b: list[float], level: float = 0.95,
                     resamples: int = BOOTSTRAP_RESAMPLES, seed: int = 0) -> tuple[float, float, float]:
    """The mean of the per-seed differences a_i - b_i and its percentile-bootstrap interval (the
    seeds resampled as pairs)."""
    if len(a) != len(b):
        raise ValueError(f"paired differences need as many runs on each side ({len(a)} against {len(b)})")
    return bootstrap_mean([x - y for x, y in zip(a, b)], level, resamples, seed)


def bootstrap_mean(values: list[float], level: float = 0.95, resamples: int = BOOTSTRAP_RESAMPLES,
                   seed: int = 0) -> tuple[float, float, float]:
    """The mean over seeds and its percentile-bootstrap interval (the mean itself for one value). The
    interval lies within the smallest and largest value, so it keeps any bound the values keep."""
    x = np.asarray(values, dtype=float)
    low, high = x.min(), x.max()  # a mean can round past them (of three equal values, by 1 ulp)
    m = float(np.clip(x.mean(), low, high))
    if len(x) < 2:
        return m, m, m
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, len(x), size=(resamples, len(x)))].mean(axis=1)
    lo, hi = np.clip(np.quantile(means, [(1 - level) / 2, (1 + level) / 2]), low, high)
    return m, float(lo), float(hi)


def recorded_step(info, falls: int) -> Step:
    """The robot step an environment's ``info`` completes, after ``falls`` failed attempts."""
    return Step(info["state"], None if info["reset"] else info["margin"], falls, info["reset"],
                not info["deficient_known"])
