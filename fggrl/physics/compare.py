"""The model's stability against rigid-body physics: every state (or a stratified sample) stood and settled.

With deficient legs only the physically distinct states are stood (a deficient leg's command is taken
as 0, the return position it is held in): 7,776 of them for one deficient leg.

For each state the physics robot is put at rest in it (supporting feet on their positions, the other
legs lifted, deficient legs held up), left alone for the settle time, and judged (fggrl.physics.robot).
For transitions P -> Q at a speed, the robot stands in P and plays the iteration's phases. This is the
nominal robot: the spec's indefiniteness is left out. Rows are
grouped by the model's margin value (section 2; None when one side has no support), so one reads at
which margin physics starts to fall, and where physics and the model's 2 cm minimum disagree.

The work is split into chunks over processes; each process builds its model once and reuses it (a
stand is an mj_resetData plus setting qpos directly).
"""

from __future__ import annotations

import dataclasses
import math
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from fggrl.backends.base import Iteration
from fggrl.batch.runner import worker_pool
from fggrl.hardware.spec import Hardware
from fggrl.model.geometry import Robot, is_stable, margin_table
from fggrl.model.state import DIGITS, N_STATES, RETURN, decode, encode, fmt
from fggrl.model.stepping import successors
from fggrl.physics.robot import PhysicsRobot
from fggrl.physics.spec import Physics

CHUNK = 512


@dataclass
class Row:
    margin: float | None
    states: int = 0
    fell: int = 0


@dataclass
class Comparison:
    """Physics verdicts grouped by the model's margin; disagreements with the model's minimum margin."""

    samples: int
    rows: list[Row]
    min_margin_cm: float
    examples: dict[str, list[str]] = field(default_factory=dict)  # a few states per kind of disagreement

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
        """(model stable but physics fell, model unstable but physics stood), counted over states."""
        stable_fell = sum(r.fell for r in self.rows if r.margin is not None and r.margin >= self.min_margin_cm - 1e-9)
        unstable_stood = sum(r.states - r.fell for r in self.rows
                             if r.margin is None or r.margin < self.min_margin_cm - 1e-9)
        return stable_fell, unstable_stood

    def as_dict(self) -> dict:
        a, b = self.disagreements()
        return {"samples": self.samples,
                "by_margin": [{"margin": r.margin, "states": r.states, "fell": r.fell} for r in self.rows],
                "physics_stands_from_cm": self.physics_falls_below,
                "highest_margin_that_fell_cm": self.highest_fall_margin,
                "model_stable_physics_fell": a, "model_unstable_physics_stood": b,
                "examples": self.examples}


# ----- the worker side: one PhysicsRobot per process


_WORKER: dict = {}


def _init(robot: Robot, hw: Hardware, phys: Physics) -> None:
    _WORKER["robot"] = PhysicsRobot(robot, hw, dataclasses.replace(phys, com_sd_m=0.0))  # the nominal robot


def _stand_chunk(args) -> list[bool]:
    codes, deficient = args
    pr = _WORKER["robot"]
    return [pr.stands(decode(int(c)), deficient).fell for c in codes]


def _transition_chunk(args) -> list[bool]:
    pairs, v, deficient = args
    pr = _WORKER["robot"]
    out = []
    for p, q in pairs:
        pr.stand(decode(int(p)), deficient)
        poses = pr.play(Iteration(1, 1, decode(int(p)), decode(int(q)), v, pr.robot.landing_rule))
        out.append(poses[list(poses)[-1]].fell)
    return out


def _map(fn, tasks, robot, hw, phys, jobs: int) -> list:
    if jobs <= 1:
        _init(robot, hw, phys)
        return [x for t in tasks for x in fn(t)]
    with worker_pool(jobs, _init, (robot, hw, phys)) as pool:
        return [x for part in pool.map(fn, tasks) for x in part]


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


def _group(codes, fell, margins, robot: Robot, deficient, what=fmt) -> Comparison:
    rows: dict = {}
    examples: dict[str, list[str]] = {"model_stable_physics_fell": [], "model_unstable_physics_stood": []}
    for c, f in zip(codes, fell):
        k = _key(margins[c])
        row = rows.setdefault(k, Row(k))
        row.states += 1
        row.fell += bool(f)
        stable = is_stable(margins[c], robot)
        kind = "model_stable_physics_fell" if stable and f else "model_unstable_physics_stood" if not stable and not f \
            else None
        if kind and len(examples[kind]) < 5:
            examples[kind].append(f"{what(c)} ({'no support on one side' if k is None else f'{k:g} cm'})")
    ordered = [rows[k] for k in sorted(rows, key=lambda k: -math.inf if k is None else k)]
    return Comparison(len(codes), ordered, robot.min_margin_cm, examples)


def compare_states(robot: Robot, hw: Hardware, phys: Physics, *, samples: int | None = None, seed: int = 1,
                   deficient=(), jobs: int = 1) -> Comparison:
    """Stand every state (or a stratified sample) in physics; group the falls by the model's margin."""
    margins = margin_table(robot, deficient)
    codes = stratified_sample(margins, samples, seed, distinct_states(deficient))
    tasks = [(codes[i:i + CHUNK], tuple(deficient)) for i in range(0, len(codes), CHUNK)]
    fell = _map(_stand_chunk, tasks, robot, hw, phys, jobs)
    return _group(codes, fell, margins, robot, deficient, lambda c: fmt(int(c), deficient=deficient))


def compare_transitions(robot: Robot, hw: Hardware, phys: Physics, *, v: int, samples: int, seed: int = 1,
                        deficient=(), jobs: int = 1) -> Comparison:
    """Transitions P -> Q at speed ``v``: P drawn among states stable in the model (stratified by the margin
    of a uniformly drawn legal successor Q), the robot stood in P, the iteration played; rows by Q's margin."""
    margins = margin_table(robot, deficient)
    rng = np.random.default_rng(seed)
    distinct = distinct_states(deficient)
    stable = distinct[[is_stable(margins[c], robot) for c in distinct]]
    pairs = []
    for p in rng.choice(stable, min(samples, len(stable)), replace=False):
        succ = successors(decode(int(p)), v, robot.landing_rule)
        q = decode(int(rng.choice(succ)))
        pairs.append((int(p), encode(tuple(RETURN if i in deficient else s for i, s in enumerate(q, start=1)))))
    tasks = [(pairs[i:i + CHUNK // 4], v, tuple(deficient)) for i in range(0, len(pairs), CHUNK // 4)]
    fell = _map(_transition_chunk, tasks, robot, hw, phys, jobs)
    qs = [q for _, q in pairs]
    return _group(qs, fell, margins, robot, deficient, lambda c: fmt(int(c), deficient=deficient))


__all__ = ["Comparison", "Row", "compare_states", "compare_transitions", "stratified_sample"]
