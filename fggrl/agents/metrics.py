"""What one run of an agent is judged by, and intervals over seeds.

A run is the list of its robot steps (attempts that fell are not steps, section 5): the state
entered, its margin, and the falls before it. Against the optimum of the task:

- regret in mean margin: optimum mean margin - the mean margin of the last ``tail`` steps;
- regret in min margin: optimum min margin - the smallest margin of the last ``tail`` steps;
- return per step: the environment's reward (Eq. (1) or Eq. (5), -1.5 per fall) over the last
  ``tail`` steps, per step: what the tabular agents, random and PPO maximise, beside the margins
  they are judged on;
- falls per 100 steps over the whole run; environment steps (robot steps and falls, the budget an
  agent of the environments spends);
- steps to a stable cycle: the first step from which, to the end, the walk repeats one cycle of
  states (seen at least twice) with no fall and no reinitialisation; None if it never settles.

Intervals over seeds respect the bounds of what they estimate: a percentile bootstrap of the mean
(``bootstrap_mean``: never outside the values seen, so never below 0 for a count) and, for the
share of runs that settle, Wilson's (fggrl.batch.stats.wilson, within [0, 1]).
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass
from typing import Callable

import numpy as np

BOOTSTRAP_RESAMPLES = 10_000  # resamples of the seeds per interval (the percentiles move by < 1% of the range)
BOOTSTRAP = "percentile bootstrap over seeds"
WILSON = "Wilson"


@dataclass(frozen=True)
class Step:
    state: int  # the state entered
    margin: float | None  # its margin (cm), None when a side has no support
    falls: int  # failed attempts before this step
    reset: bool  # Step 6: reinitialised to [1 1 1 1 1 1]


@dataclass(frozen=True)
class RunScore:
    steps: int
    env_steps: int  # robot steps and falls, minus the give-ups (each is its last fall)
    falls_per_100: float
    tail_mean_margin: float
    tail_min_margin: float
    tail_return: float  # the environment's reward per robot step over the tail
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


def step_return(step: Step, stood: Callable[[float], float], fall: float) -> float:
    """The environment's reward over one robot step: ``stood(margin)`` for the stable step it ends
    with (none for a give-up), ``fall`` for each fall before it (fggrl.gym.envs)."""
    base = 0.0 if step.reset else stood(step.margin)
    return base + fall * step.falls


def score(run: list[Step], optimum_min: float, optimum_mean: float, tail: int,
          stood: Callable[[float], float] | None = None, fall: float = 0.0) -> RunScore:
    """``stood``, ``fall``: the environment's rewards (``step_return``); without them the return is 0."""
    last = run[-tail:]
    margins = [0.0 if s.margin is None or s.reset else s.margin for s in last]
    mean, low = statistics.fmean(margins), min(margins)
    ret = statistics.fmean(step_return(s, stood, fall) for s in last) if stood else 0.0
    falls = sum(s.falls for s in run)
    env_steps = len(run) + falls - sum(s.reset for s in run)
    return RunScore(len(run), env_steps, 100.0 * falls / len(run), mean, low, ret,
                    optimum_mean - mean, optimum_min - low, cycle_step(run))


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
