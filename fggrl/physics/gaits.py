"""The gaits walked in physics: speed, cost of transport and fall rate of fixed cycles on randomised robots.

Each gait is a cycle of states of the discrete model walked at its speed, iteration after iteration, in
the paper's phases (fggrl.physics.robot), on N robots drawn within the spec's tolerances
(fggrl.physics.variation), each with the spec's indefiniteness:

- the classic gaits (fggrl.agents.classic): the tripod at v = 4 and the ripple at v = 2 on six legs; with a
  leg failed, the tripod, the ripple and the five-legged wave at v = 1;
- the exact optimum cycle (fggrl.optimum, ``fggrl optimum``: the largest minimum margin) at each speed on
  six legs, at v = 1 with a leg failed (its "model" space: every legal move of the working legs);
- the paper's learned five-legged cycles, leg 6 deficient: Fig. 4's (simulation) and section 7's (the
  robot's, Fig. 7), walked whatever the failure asked for;
- FGGRL's own learned cycle (``fggrl-learned``): the first pattern learned by an episode of the robot study
  (fggrl.physics.study.learned_cycle: the literal readings, leg 6 deficient, seeded by ``seed``) on the
  model's robot, walked in physics.

A failed leg is ``deficient`` (held in the return position: it never supports, section 5) or ``locked``
(held at a support position relative to the body: planted and dragged along, bearing weight, as
``benchmark faults --locked`` models it). A fall (the spec's fall rule) counts, and the robot is stood up
at the state the move was going to (the stand-up's place and push put its feet there; the stand-up itself
is not simulated and takes no time), so every move of the cycle is tried equally often and the fall rate
is the cycle's, not that of the one move a robot cannot make.

Per robot: the distance its body advanced along the floor (iterations that fell add none), the
simulated time of every iteration, and the servos' work, the sum of |torque x joint speed| dt over every
joint (the torque net of the motor's back-EMF line). Per gait: the fall rate over every iteration of every
robot with its 95 % Wilson interval; speed (cm/s and body lengths/s) and cost of transport (work / (m g
distance)), each the mean over the robots with a 95 % bootstrap interval (fggrl.agents.metrics).
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from fggrl.backends.base import Iteration
from fggrl.batch.runner import worker_pool
from fggrl.batch.stats import wilson
from fggrl.errors import UsageError
from fggrl.hardware.spec import Hardware
from fggrl.model.geometry import Robot
from fggrl.model.state import RETURN, decode, encode, fmt
from fggrl.physics.robot import PhysicsRobot
from fggrl.physics.spec import Physics
from fggrl.physics.variation import draw, robot_stream

PAPER_LEG = 6  # the paper's five-legged cycles have leg 6 deficient (section 6, Fig. 4; section 7, Fig. 7)
# leg 6 left out, as printed: Fig. 4 (simulation, section 6) and Fig. 7 (the robot, section 7)
PAPER_CYCLES = {
    "fig4": ((4, 3, 0, 4, 0), (5, 4, 0, 5, 2), (0, 5, 3, 0, 3), (2, 0, 4, 2, 4), (3, 2, 5, 3, 5)),
    "fig7": ((0, 5, 0, 3, 5), (4, 0, 2, 4, 0), (5, 0, 3, 0, 4)),
}
WALK_STREAM = 0x6A  # spawn key of a walk's indefiniteness and backlash, under its robot's stream


@dataclass(frozen=True)
class Gait:
    name: str
    speed: int
    cycle: tuple[int, ...]  # state codes in walking order
    deficient: tuple[int, ...] = ()
    locked: tuple[tuple[int, int], ...] = ()  # (leg, support position)

    def shown(self) -> list[str]:
        return [fmt(c, deficient=self.deficient + tuple(leg for leg, _ in self.locked)) for c in self.cycle]


def catalogue(tables, deficient: int = 0, locked: int = 0, locked_at: int = 3) -> list[Gait]:
    """Every gait ``physics gaits`` can walk with this failure (module doc)."""
    from fggrl.agents.classic import classic_gaits
    from fggrl.optimum import best_cycle, gait_graph

    failed = deficient or locked
    d = (deficient,) if deficient else ()
    lk = ((locked, locked_at),) if locked else ()
    out: list[Gait] = []
    if not failed:
        out.append(Gait("tripod", 4, classic_gaits(0, 4)["tripod"]))
        out.append(Gait("ripple", 2, classic_gaits(0, 2)["ripple"]))
        for v in (1, 2, 3, 4):
            best = best_cycle(gait_graph(tables, v, 0, RETURN, "fggrl"), "min-margin")
            if best is not None:
                out.append(Gait(f"optimum-v{v}", v, best.cycle))
    else:
        for name, cycle in classic_gaits(failed, 1).items():
            out.append(Gait(name, 1, cycle, d, lk))
        best = best_cycle(gait_graph(tables, 1, failed, RETURN if deficient else locked_at, "model"), "min-margin")
        if best is not None:
            out.append(Gait("optimum-v1", 1, best.cycle, d, lk))
    for name, cycle in PAPER_CYCLES.items():
        out.append(Gait(name, 1, tuple(encode((*s, RETURN)) for s in cycle), (PAPER_LEG,)))
    return out


def learned_gaits(seed: int = 1) -> list[Gait]:
    """FGGRL's learned five-legged cycle on the model's robot (module doc); none if no episode learns one."""
    from fggrl.physics.study import learned_cycle

    found = learned_cycle(seed, PAPER_LEG)
    return [] if found is None else [Gait("fggrl-learned", 1, found[1], (PAPER_LEG,))]


def select(gaits: list[Gait], names: tuple[str, ...] | None) -> list[Gait]:
    if not names:
        return gaits
    known = {g.name for g in gaits}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise UsageError(f"--gaits: no gait {', '.join(unknown)} here (expected some of: {', '.join(sorted(known))})")
    return [g for g in gaits if g.name in names]


# ----- one walk


def walk(pr: PhysicsRobot, gait: Gait, steps: int, on_iteration=None) -> dict:
    """``steps`` iterations of ``gait`` on ``pr``: falls, distance (m), simulated time (s), servo work (J).
    ``on_iteration(step, before, after)`` is called before each iteration, and with ``after`` None after a fall
    (a clip's captions)."""
    cycle = [decode(int(c)) for c in gait.cycle]
    locked = dict(gait.locked)
    pr.stand(cycle[0], gait.deficient, locked)
    k, falls, distance, seconds, fell_by = 0, 0, 0.0, 0.0, Counter()
    pr.energy_j = 0.0
    try:
        for step in range(1, steps + 1):
            before, after = cycle[k], cycle[(k + 1) % len(cycle)]
            y0, t0 = float(pr.data.qpos[1]), pr.time_s
            if on_iteration is not None:
                on_iteration(step, before, after)
            poses = pr.play(Iteration(step, 1, before, after, gait.speed, pr.robot.landing_rule))
            last = poses[list(poses)[-1]]
            seconds += pr.time_s - t0
            k = (k + 1) % len(cycle)
            if last.fell:
                falls += 1
                fell_by[str(last.fell_by)] += 1
                if on_iteration is not None:
                    on_iteration(step, before, None)
                pr.stand(after, gait.deficient, locked)  # stood up where the move was going: every move is tried
                continue
            distance += float(pr.data.qpos[1]) - y0
        energy = pr.energy_j
    finally:
        pr.energy_j = None
    mass = float(pr.model.body_subtreemass[pr.model.body("body").id])
    return {"falls": falls, "steps": steps, "distance_m": distance, "seconds": seconds, "energy_j": energy,
            "mass_kg": mass, "fell_by": dict(fell_by)}


# ----- the worker side


_WORKER: dict = {}


def _init(robot: Robot, hw: Hardware, phys: Physics, seed: int) -> None:
    _WORKER.update(robot=robot, hw=hw, phys=phys, seed=seed)


def _walk_task(args) -> dict:
    gait, index, steps = args
    w = _WORKER
    stream = robot_stream(w["seed"], index)
    pr = PhysicsRobot(w["robot"], w["hw"], w["phys"], variation=draw(w["phys"].tolerances, w["seed"], index))
    pr.reseed(np.random.SeedSequence(stream.entropy, spawn_key=(*stream.spawn_key, WALK_STREAM)))
    return walk(pr, gait, steps)


# ----- the driver side


@dataclass
class GaitRow:
    gait: Gait
    walks: list[dict] = field(default_factory=list)  # one per robot

    def as_dict(self, body_length_m: float) -> dict:
        from fggrl.agents.metrics import bootstrap_mean

        falls = sum(w["falls"] for w in self.walks)
        trials = sum(w["steps"] for w in self.walks)
        lo, hi = wilson(falls, trials)

        def mean(values: list[float | None], k: int = 4) -> dict:
            xs = [x for x in values if x is not None]
            if not xs:
                return {"mean": None, "ci95": [None, None], "robots": 0}
            m, a, b = bootstrap_mean(xs)
            return {"mean": round(m, k), "ci95": [round(a, k), round(b, k)], "robots": len(xs)}

        speed = [w["distance_m"] / w["seconds"] if w["seconds"] > 0 else None for w in self.walks]
        cot = [w["energy_j"] / (w["mass_kg"] * 9.81 * w["distance_m"]) if w["distance_m"] > 1e-3 else None
               for w in self.walks]
        fell_by: Counter = Counter()
        for w in self.walks:
            fell_by.update(w["fell_by"])
        g = self.gait
        return {"gait": g.name, "speed": g.speed, "cycle": g.shown(), "deficient": list(g.deficient),
                "locked": [{"leg": leg, "at": s} for leg, s in g.locked], "robots": len(self.walks),
                "steps": trials, "falls": falls,
                "fall_rate": {"rate": round(falls / trials, 6) if trials else None, "ci95": [round(lo, 6), round(hi, 6)]},
                "fell_by": dict(sorted(fell_by.items())),
                "cm_per_s": mean([None if v is None else v * 100 for v in speed], 3),
                "body_lengths_per_s": mean([None if v is None else v / body_length_m for v in speed], 4),
                "cost_of_transport": mean(cot, 3)}


def walk_gaits(robot: Robot, hw: Hardware, phys: Physics, gaits: list[Gait], *, robots: int, steps: int,
               seed: int = 1, jobs: int = 1) -> list[GaitRow]:
    """Each of ``gaits`` walked ``steps`` iterations on robots 0 .. ``robots`` - 1 of ``seed``."""
    tasks = [(g, k, steps) for g in gaits for k in range(robots)]
    init = (robot, hw, phys, seed)
    if jobs <= 1:
        _init(*init)
        results = [_walk_task(t) for t in tasks]
    else:
        with worker_pool(jobs, _init, init) as pool:
            results = list(pool.map(_walk_task, tasks))
    rows = [GaitRow(g) for g in gaits]
    for (g, _, _), r in zip(tasks, results):
        rows[gaits.index(g)].walks.append(r)
    return rows


__all__ = ["Gait", "GaitRow", "catalogue", "select", "walk", "walk_gaits", "PAPER_CYCLES"]
