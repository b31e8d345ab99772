"""The model's stability against rigid-body physics: every state (or a stratified sample) stood and settled.

With deficient legs only the physically distinct states are stood (a deficient leg's command is taken
as 0, the return position it is held in): 7,776 of them for one deficient leg.

For each state the physics robot is put at rest in it (supporting feet on their positions, the other
legs lifted, deficient legs held up), left alone for the settle time, and judged (fggrl.physics.robot).
For transitions P -> Q at a speed, the robot stands in P and plays the iteration's phases. By default
this is the nominal robot, with no indefiniteness; with ``robots = N`` each sample is stood on N robots
drawn within the spec's tolerances (fggrl.physics.variation), each with its centre of mass as drawn and
the spec's per-iteration indefiniteness, so a row counts N trials per state. Rows are grouped by the model's margin value (section 2; None when one
side has no support), each with its fall rate and a 95 % Wilson interval (never outside [0, 1]; the
trials of one state on several robots are not independent, so the interval is narrower than a
cluster-aware one would be), so one reads at which margin physics starts to fall, where the fall rate
crosses 50 % (``crossing``: a logistic fit with a cluster bootstrap, fggrl.physics.border), and where
physics and the model's 2 cm minimum disagree. Every sensor judges (the rule ``sensors``); each fall
counts the criterion that decided it (switch, lifted_foot, tilt: fggrl.physics.robot), and
``switch_only`` gives the same trials judged by the switches alone, the paper's robot's sense.

The work is split into chunks of (robot, states) over processes; each process builds each robot's
model once and reuses it (a stand is an mj_resetData plus setting qpos directly). Each chunk draws its
backlash from its own stream, so the result does not depend on --jobs.
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter, defaultdict
from dataclasses import dataclass, field

import numpy as np

from fggrl.backends.base import Iteration
from fggrl.batch.runner import worker_pool
from fggrl.batch.stats import wilson
from fggrl.hardware.spec import Hardware
from fggrl.model.geometry import Robot, is_stable, margin_table
from fggrl.model.state import DIGITS, N_STATES, RETURN, decode, encode, fmt
from fggrl.model.stepping import successors
from fggrl.physics.border import fitted_border
from fggrl.physics.robot import FallCriterion, PhysicsRobot, Pose
from fggrl.physics.spec import FallRule, Physics
from fggrl.physics.variation import NOMINAL, draw, robot_stream

CHUNK = 512
CHUNK_STREAM = 0xC4  # spawn key of a chunk's backlash draws, under its robot's stream


@dataclass
class Row:
    margin: float | None
    states: int = 0  # distinct states (or transitions) of this margin
    trials: int = 0  # states x robots
    fell: int = 0

    @property
    def rate(self) -> float:
        return self.fell / self.trials if self.trials else 0.0

    @property
    def ci95(self) -> tuple[float, float]:
        """The 95 % Wilson interval of the fall rate (within [0, 1])."""
        return wilson(self.fell, self.trials)


@dataclass
class Comparison:
    """Physics verdicts grouped by the model's margin; disagreements with the model's minimum margin."""

    samples: int
    rows: list[Row]
    min_margin_cm: float
    examples: dict[str, list[str]] = field(default_factory=dict)  # a few states per kind of disagreement
    robots: int = 1
    randomised: bool = False
    fell_by: dict[str, int] = field(default_factory=dict)  # criterion -> falls it decided
    on_lifted_foot: int = 0  # falls where a foot that should be lifted was down, whatever decided them
    sample_margins: np.ndarray | None = field(default=None, repr=False)  # the margin of each sample (NaN: none)
    fell_matrix: np.ndarray | None = field(default=None, repr=False)  # [robot, sample]: it fell
    seed: int = 1
    switch_only: Comparison | None = None  # the same trials judged by the switches alone (the paper's sense)
    _crossings: dict = field(default_factory=dict, repr=False)

    def crossing(self, level: float = 0.5) -> dict:
        """Where the fall rate, falling with the margin, crosses ``level``: the logistic fit's margin and its
        cluster-bootstrap band (fggrl.physics.border), and, for reference, the margin linear between the two
        rows around it (``interpolated_cm``)."""
        if level not in self._crossings:
            rows = sorted((r for r in self.rows if r.margin is not None), key=lambda r: r.margin)
            ms = [r.margin for r in rows]
            fitted = (fitted_border(self.sample_margins, self.fell_matrix, level, self.seed)
                      if self.fell_matrix is not None else {"level": level, "margin_cm": None, "band_cm": [None, None]})
            self._crossings[level] = {**fitted, "interpolated_cm": crossing(ms, [r.rate for r in rows], level)}
        return self._crossings[level]

    @property
    def physics_falls_below(self) -> float | None:
        """The smallest margin from which on every state stood in physics (None if a supported one fell at the top)."""
        bound = None
        for row in sorted((r for r in self.rows if r.margin is not None), key=lambda r: -r.margin):
            if row.fell:
                break
            bound = row.margin
        return bound

    @property
    def highest_fall_margin(self) -> float | None:
        fell = [r.margin for r in self.rows if r.margin is not None and r.fell]
        return max(fell) if fell else None

    def disagreements(self) -> tuple[int, int]:
        """(model stable but physics fell, model unstable but physics stood), counted over trials."""
        stable_fell = sum(r.fell for r in self.rows if r.margin is not None and r.margin >= self.min_margin_cm - 1e-9)
        unstable_stood = sum(r.trials - r.fell for r in self.rows
                             if r.margin is None or r.margin < self.min_margin_cm - 1e-9)
        return stable_fell, unstable_stood

    def as_dict(self) -> dict:
        a, b = self.disagreements()
        out = {"samples": self.samples, "robots": self.robots, "randomised": self.randomised,
               "by_margin": [{"margin": r.margin, "states": r.states, "trials": r.trials, "fell": r.fell,
                              "rate": round(r.rate, 6), "ci95": [round(x, 6) for x in r.ci95]} for r in self.rows],
               "fell_by": self.fell_by, "falls_on_a_lifted_foot": self.on_lifted_foot,
               "fall_rate_50": self.crossing(0.5),
               "physics_stands_from_cm": self.physics_falls_below,
               "highest_margin_that_fell_cm": self.highest_fall_margin,
               "model_stable_physics_fell": a, "model_unstable_physics_stood": b,
               "examples": self.examples}
        if self.switch_only is not None:
            s = self.switch_only
            sa, sb = s.disagreements()
            out["switch_only"] = {
                "rule": "a fall is a body switch closed, at any moment (section 7); tilt and lifted feet ignored",
                "by_margin": [{"margin": r.margin, "trials": r.trials, "fell": r.fell, "rate": round(r.rate, 6),
                               "ci95": [round(x, 6) for x in r.ci95]} for r in s.rows],
                "fell": sum(r.fell for r in s.rows), "fall_rate_50": s.crossing(0.5),
                "physics_stands_from_cm": s.physics_falls_below, "highest_margin_that_fell_cm": s.highest_fall_margin,
                "model_stable_physics_fell": sa, "model_unstable_physics_stood": sb}
        return out


def crossing(margins: list[float], values: list[float], level: float) -> float | None:
    """The margin at which ``values`` (by ascending ``margins``) last fall from ``level`` or above to below it,
    linear between the two margins around it; None if they never do."""
    found = None
    for (m0, v0), (m1, v1) in zip(zip(margins, values), zip(margins[1:], values[1:])):
        if v0 >= level > v1:
            found = m0 + (m1 - m0) * (v0 - level) / (v0 - v1)
    return None if found is None else round(found, 4)


# ----- the worker side: each robot's PhysicsRobot built once per process


_WORKER: dict = {}


def _init(robot: Robot, hw: Hardware, phys: Physics, seed: int, randomised: bool, variations=None) -> None:
    # every sensor judges (switch_only is read off the same trials); the nominal robot is the spec's, with no
    # indefiniteness; a randomised one keeps its centre-of-mass offset and the spec's per-iteration draw
    phys = dataclasses.replace(phys, fall_rule=FallRule.SENSORS, com_sd_m=phys.com_sd_m if randomised else 0.0)
    if variations is not None:  # robots given one by one (fggrl.physics.sensitivity): no indefiniteness
        phys = dataclasses.replace(phys, com_sd_m=0.0)
    _WORKER.update(robot=robot, hw=hw, phys=phys, seed=seed, randomised=randomised, robots={}, variations=variations)


def _robot(index: int, chunk: int) -> PhysicsRobot:
    """Robot ``index`` (the nominal one unless randomised), its backlash stream that of ``chunk``."""
    w = _WORKER
    if index not in w["robots"]:
        variation = (w["variations"][index] if w["variations"] is not None else
                     draw(w["phys"].tolerances, w["seed"], index) if w["randomised"] else NOMINAL)
        w["robots"][index] = PhysicsRobot(w["robot"], w["hw"], w["phys"], variation=variation)
    pr = w["robots"][index]
    pr.reseed(np.random.SeedSequence(robot_stream(w["seed"], index).entropy,
                                     spawn_key=(*robot_stream(w["seed"], index).spawn_key, CHUNK_STREAM, chunk)))
    return pr


def _verdict(pose: Pose, pr: PhysicsRobot, legs) -> tuple[str | None, bool]:
    """(what decided the fall or None, whether a foot that should be lifted was down)."""
    return (None if pose.fell_by is None else str(pose.fell_by)), bool(set(pose.feet_down) - set(pr.supporting(legs)))


def _stand_chunk(args) -> list[tuple[str | None, bool]]:
    index, chunk, codes, deficient = args
    pr = _robot(index, chunk)
    out = []
    for c in codes:
        legs = decode(int(c))
        pr.perturb()  # the spec's indefiniteness (none on the nominal robot)
        out.append(_verdict(pr.stands(legs, deficient), pr, legs))
    return out


def _transition_chunk(args) -> list[tuple[str | None, bool]]:
    index, chunk, pairs, v, deficient = args
    pr = _robot(index, chunk)
    out = []
    for p, q in pairs:
        pr.stand(decode(int(p)), deficient)
        poses = pr.play(Iteration(1, 1, decode(int(p)), decode(int(q)), v, pr.robot.landing_rule))
        out.append(_verdict(poses[list(poses)[-1]], pr, decode(int(q))))
    return out


def _map(fn, items: list, size: int, extra: tuple, robots: int, init: tuple, jobs: int) -> list[list]:
    """``fn`` over chunks of ``items`` on every robot; per robot, the verdicts in the order of ``items``."""
    from fggrl.progress import track

    tasks = [(k, i // size, items[i:i + size], *extra) for k in range(robots) for i in range(0, len(items), size)]
    what = "states" if fn is _stand_chunk else "transitions"
    if jobs <= 1:
        _init(*init)
        parts = list(track((fn(t) for t in tasks), robots * len(items), what, desc="physics", size=len))
    else:
        with worker_pool(jobs, _init, init) as pool:
            parts = list(track(pool.map(fn, tasks), robots * len(items), what, desc="physics", size=len))
    per = -(-len(items) // size) if items else 0
    return [[x for part in parts[k * per:(k + 1) * per] for x in part] for k in range(robots)]


# ----- the driver side


def _key(m: float) -> float | None:
    return None if np.isnan(m) else float(m) + 0.0  # + 0.0: no "-0" row


def distinct_states(deficient=()) -> np.ndarray:
    """Codes of the physically distinct states: a deficient leg's command changes nothing, so it is taken as 0."""
    keep = np.ones(N_STATES, dtype=bool)
    for leg in deficient:
        keep &= DIGITS[:, leg - 1] == RETURN
    return np.flatnonzero(keep)


def stratified_sample(margins: np.ndarray, n: int | None, seed: int, codes: np.ndarray | None = None) -> np.ndarray:
    """All of ``codes`` (default: every state) when ``n`` is None, or about ``n`` of them drawn evenly from
    each margin value (seeded)."""
    codes = np.arange(len(margins)) if codes is None else codes
    if n is None or n >= len(codes):
        return codes
    rng = np.random.default_rng(seed)
    groups = defaultdict(list)
    for code in codes:
        groups[_key(margins[code])].append(code)
    per = max(1, n // len(groups))
    picked = [rng.choice(codes, min(per, len(codes)), replace=False) for _, codes in sorted(groups.items(), key=_order)]
    return np.sort(np.concatenate(picked))


def _order(item):
    k = item[0]
    return -math.inf if k is None else k


def _group(codes, verdicts: list[list], margins, robot: Robot, randomised: bool, what=fmt, seed: int = 1,
           switch_only: bool = False) -> Comparison:
    """``verdicts[k][i]``: robot k on ``codes[i]``; with ``switch_only`` a trial fell only if a switch decided it."""
    rows: dict = {}
    examples: dict[str, list[str]] = {"model_stable_physics_fell": [], "model_unstable_physics_stood": []}
    fell_by: Counter = Counter()
    lifted = 0
    matrix = np.zeros((len(verdicts), len(codes)), dtype=bool)
    for i, c in enumerate(codes):
        k = _key(margins[c])
        row = rows.setdefault(k, Row(k))
        row.states += 1
        stable = is_stable(margins[c], robot)
        for r, per_robot in enumerate(verdicts):
            by, foot = per_robot[i]
            if switch_only and by != str(FallCriterion.SWITCH):
                by = None
            f = by is not None
            matrix[r, i] = f
            row.trials += 1
            row.fell += f
            fell_by[by] += f
            lifted += f and foot
            kind = "model_stable_physics_fell" if stable and f else \
                "model_unstable_physics_stood" if not stable and not f else None
            label = f"{what(c)} ({'no support on one side' if k is None else f'{k:g} cm'})"
            if kind and len(examples[kind]) < 5 and label not in examples[kind]:
                examples[kind].append(label)
    ordered = [rows[k] for k in sorted(rows, key=lambda k: -math.inf if k is None else k)]
    out = Comparison(len(codes), ordered, robot.min_margin_cm, examples, len(verdicts), randomised,
                     {str(c): fell_by.get(str(c), 0) for c in FallCriterion}, lifted,
                     np.array([margins[c] for c in codes], dtype=float), matrix, seed)
    if not switch_only:
        out.switch_only = _group(codes, verdicts, margins, robot, randomised, what, seed, switch_only=True)
    return out


def _robots(robots: int | None, variations=None) -> tuple[int, bool]:
    if variations is not None:
        return len(variations), True
    if robots is not None and robots < 1:
        raise ValueError(f"robots must be at least 1, got {robots}")
    return (1, False) if robots is None else (robots, True)


def compare_states(robot: Robot, hw: Hardware, phys: Physics, *, samples: int | None = None, seed: int = 1,
                   deficient=(), jobs: int = 1, robots: int | None = None, variations=None) -> Comparison:
    """Stand every state (or a stratified sample) in physics, on the nominal robot or on ``robots`` robots
    drawn within the spec's tolerances (or on the robots ``variations``, without indefiniteness); group the
    falls by the model's margin."""
    n, randomised = _robots(robots, variations)
    margins = margin_table(robot, deficient)
    codes = stratified_sample(margins, samples, seed, distinct_states(deficient))
    verdicts = _map(_stand_chunk, list(codes), CHUNK, (tuple(deficient),), n,
                    (robot, hw, phys, seed, randomised, variations), jobs)
    return _group(codes, verdicts, margins, robot, randomised, lambda c: fmt(int(c), deficient=deficient), seed)


def compare_transitions(robot: Robot, hw: Hardware, phys: Physics, *, v: int, samples: int, seed: int = 1,
                        deficient=(), jobs: int = 1, robots: int | None = None, variations=None) -> Comparison:
    """Transitions P -> Q at speed ``v``: P drawn among states stable in the model (stratified by the margin
    of a uniformly drawn legal successor Q), the robot stood in P, the iteration played; rows by Q's margin.
    ``robots`` and ``variations`` as for compare_states."""
    n, randomised = _robots(robots, variations)
    margins = margin_table(robot, deficient)
    rng = np.random.default_rng(seed)
    distinct = distinct_states(deficient)
    stable = distinct[[is_stable(margins[c], robot) for c in distinct]]
    pairs = []
    for p in rng.choice(stable, min(samples, len(stable)), replace=False):
        succ = successors(decode(int(p)), v, robot.landing_rule)
        q = decode(int(rng.choice(succ)))
        pairs.append((int(p), encode(tuple(RETURN if i in deficient else s for i, s in enumerate(q, start=1)))))
    verdicts = _map(_transition_chunk, pairs, CHUNK // 16, (v, tuple(deficient)), n,
                    (robot, hw, phys, seed, randomised, variations), jobs)
    qs = [q for _, q in pairs]
    return _group(qs, verdicts, margins, robot, randomised, lambda c: fmt(int(c), deficient=deficient), seed)


__all__ = ["Comparison", "Row", "compare_states", "compare_transitions", "stratified_sample", "crossing"]
