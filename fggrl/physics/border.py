"""Where physics's fall rate crosses 50 %: a logistic fit of falls against the model's margin, with a cluster bootstrap.

Every trial of ``physics compare`` is one state stood (or one transition played) on one robot: it fell or it
did not. The fit is a logistic regression of the fall on the margin (section 2's stability margin),
P(fall | m) = 1 / (1 + exp(-(a + b m))), by maximum likelihood over the grouped counts (Newton's method).
Its 50 % crossing is m50 = -a / b. A tiny ridge on the slope (``RIDGE``) keeps the fit finite when the
trials separate perfectly (every state below some margin fell, every one above stood: the crossing then
lies between the two, where the ridge puts it), which a small compare often gives.

The trials are not independent: the same state is stood on every robot, and every state on the same
robot. So the band of m50 comes from a cluster bootstrap: each replicate resamples the states (with
replacement, within each margin value, as the stratified sample drew them) and the robots (with
replacement), keeps every trial of a chosen (state, robot) pair, and refits; the band is the 2.5th and
97.5th percentiles of the replicates' m50 (replicates whose fit has no crossing, all falls or none, are
left out and counted). The bootstrap's draws come from their own stream of the compare's seed, so the
band does not depend on --jobs.
"""

from __future__ import annotations

import numpy as np

RIDGE = 1e-3  # penalty on the slope (per unit of margin, squared): a separated fit stays finite
REPLICATES = 400  # bootstrap replicates of the band
STREAM = 0xB0  # spawn key of the bootstrap's draws (any fixed number)
METHOD = "logistic"


def fit(margins: np.ndarray, fell: np.ndarray, trials: np.ndarray) -> tuple[float, float] | None:
    """(a, b) of the logistic fit of ``fell`` of ``trials`` at each of ``margins``; None when every trial fell or
    none did (no crossing to fit)."""
    x = np.asarray(margins, float)
    k = np.asarray(fell, float)
    n = np.asarray(trials, float)
    keep = n > 0
    x, k, n = x[keep], k[keep], n[keep]
    if k.sum() <= 0 or k.sum() >= n.sum():
        return None
    centre = float(np.average(x, weights=n))
    z = x - centre  # centred: Newton's steps are better conditioned
    p0 = k.sum() / n.sum()
    beta = np.array([np.log(p0 / (1 - p0)), 0.0])
    X = np.column_stack([np.ones_like(z), z])
    penalty = np.diag([0.0, RIDGE * n.sum()])
    for _ in range(100):
        eta = np.clip(X @ beta, -30, 30)
        p = 1 / (1 + np.exp(-eta))
        grad = X.T @ (k - n * p) - penalty @ beta
        hess = X.T @ (X * (n * p * (1 - p))[:, None]) + penalty
        step = np.linalg.solve(hess, grad)
        beta = beta + step
        if np.abs(step).max() < 1e-10:
            break
    a, b = float(beta[0] - beta[1] * centre), float(beta[1])
    return (a, b) if b != 0 else None


def crossing_of(params: tuple[float, float] | None, level: float = 0.5) -> float | None:
    """The margin at which the fitted fall rate equals ``level``."""
    if params is None:
        return None
    a, b = params
    return (np.log(level / (1 - level)) - a) / b


def fitted_border(margins: np.ndarray, fell: np.ndarray, level: float = 0.5, seed: int = 1,
                  replicates: int = REPLICATES) -> dict:
    """The fitted crossing of ``level`` and its cluster-bootstrap band.

    ``margins[i]``: the margin of sample i (NaN: no support on one side, left out of the fit);
    ``fell[r, i]``: whether sample i fell on robot r."""
    margins = np.asarray(margins, float)
    fell = np.asarray(fell, bool)
    keep = ~np.isnan(margins)
    m, f = margins[keep], fell[:, keep]
    robots = f.shape[0]
    values, group = np.unique(m, return_inverse=True)
    per_state = f.sum(axis=0)  # falls of each sample over the robots

    def estimate(state_w: np.ndarray, robot_w: np.ndarray) -> float | None:
        falls = (robot_w @ f) * state_w
        k = np.bincount(group, falls, len(values))
        n = np.bincount(group, state_w * robot_w.sum(), len(values))
        return crossing_of(fit(values, k, n), level)

    out = {"level": level, "method": METHOD, "margin_cm": None, "band_cm": [None, None],
           "slope_per_cm": None, "replicates": 0, "replicates_without_crossing": 0,
           "bootstrap": "clusters: states within their margin value, and robots"}
    if m.size == 0:
        return out
    params = fit(values, np.bincount(group, per_state, len(values)), np.bincount(group, None, len(values)) * robots)
    m50 = crossing_of(params, level)
    if m50 is None:
        return out
    out["margin_cm"] = round(float(m50), 4)
    out["slope_per_cm"] = round(float(params[1]), 4)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(STREAM,)))
    strata = [np.flatnonzero(group == g) for g in range(len(values))]
    found, missing = [], 0
    for _ in range(replicates):
        state_w = _resampled(rng, strata, m.size)
        robot_w = np.bincount(rng.integers(0, robots, robots), minlength=robots).astype(float)
        x = estimate(state_w, robot_w)
        if x is None:
            missing += 1
        else:
            found.append(x)
    out["replicates"] = replicates
    out["replicates_without_crossing"] = missing
    if found:
        lo, hi = np.percentile(found, [2.5, 97.5])
        out["band_cm"] = [round(float(lo), 4), round(float(hi), 4)]
    return out


def _resampled(rng, strata: list[np.ndarray], size: int) -> np.ndarray:
    """One bootstrap replicate's weight of each sample: each stratum (the samples of one margin value) drawn
    again with replacement, within itself."""
    w = np.zeros(size)
    for idx in strata:
        np.add.at(w, rng.choice(idx, idx.size), 1.0)
    return w


def fitted_shift(margins: np.ndarray, base: np.ndarray, moved: np.ndarray, level: float = 0.5, seed: int = 1,
                 replicates: int = REPLICATES) -> dict:
    """How far the fitted crossing moves from the trials ``base`` to the trials ``moved`` of the same samples (one
    robot each: ``fell[i]``): the shift of the point estimates, and a paired bootstrap band (the same states
    resampled, within their margin values, for both)."""
    margins = np.asarray(margins, float)
    keep = ~np.isnan(margins)
    m = margins[keep]
    a, b = np.asarray(base, bool)[keep].astype(float), np.asarray(moved, bool)[keep].astype(float)
    values, group = np.unique(m, return_inverse=True)

    def m50(f: np.ndarray, w: np.ndarray) -> float | None:
        return crossing_of(fit(values, np.bincount(group, f * w, len(values)), np.bincount(group, w, len(values))),
                           level)

    ones = np.ones(m.size)
    x0, x1 = m50(a, ones), m50(b, ones)
    out = {"level": level, "method": METHOD, "shift_cm": None, "band_cm": [None, None], "replicates": 0,
           "replicates_without_crossing": 0}
    if x0 is None or x1 is None:
        return out
    out["shift_cm"] = round(float(x1 - x0), 4)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(STREAM, 1)))
    strata = [np.flatnonzero(group == g) for g in range(len(values))]
    found, missing = [], 0
    for _ in range(replicates):
        w = _resampled(rng, strata, m.size)
        y0, y1 = m50(a, w), m50(b, w)
        if y0 is None or y1 is None:
            missing += 1
        else:
            found.append(y1 - y0)
    out["replicates"], out["replicates_without_crossing"] = replicates, missing
    if found:
        lo, hi = np.percentile(found, [2.5, 97.5])
        out["band_cm"] = [round(float(lo), 4), round(float(hi), 4)]
    return out


__all__ = ["fit", "fitted_border", "fitted_shift", "crossing_of", "METHOD", "REPLICATES"]
