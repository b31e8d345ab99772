"""Free state generation (paper section 3.2, Steps 1-4).

Given a state P that is good at speed v (SSRN, neither -1 nor -2), returns a successor at v that
satisfies the rule of neighbourhood and is neither -1 nor -2, and how many cycles of Steps 1-4
it took. Randomness comes from a seeded uniform stream (fggrl.rng).
"""

from __future__ import annotations

from dataclasses import dataclass

from fggrl.model.state import decode, encode
from fggrl.model.stepping import landing_targets, retract
from fggrl.model.tables import Tables


@dataclass(frozen=True)
class FsgParams:
    lift_probability: tuple[float, ...]  # Step 2, for leg-states 1..5 (0.2 .. 0.6)
    restore_probability: float  # Step 3 (0.5)


class NotGood(ValueError):
    """Free state generation was asked to start from a state that is -1 or -2 at that speed."""


def _violates_neighbourhood(p) -> bool:
    return ((not p[0] and not p[1]) or (not p[1] and not p[2]) or (not p[2] and not p[3])
            or (not p[3] and not p[4]) or (not p[4] and not p[5]) or (not p[5] and not p[0]))


def free_state_generation(state: int, v: int, tables: Tables, params: FsgParams, uniform) -> tuple[int, int]:
    """One free state generation from ``state`` at speed ``v``: (next state code, cycles)."""
    good = tables.good_lookup[v]
    if not good[state]:
        raise NotGood(f"free state generation needs a state good at v={v}")
    legs = decode(state)
    targets = landing_targets(v, tables.rule)
    n_targets = len(targets)
    lift_p = (0.0,) + tuple(params.lift_probability)
    restore_p = params.restore_probability
    cycles = 0
    while True:
        cycles += 1
        # Step 1: every leg that can support supports (forced lift when s + v > 5; landing at a random touchdown)
        p1 = [retract(s, v) if s else targets[int(uniform() * n_targets)] for s in legs]
        # Step 2: lift supporting legs with a probability that grows towards the rear of the stroke
        p2 = [0 if s and uniform() < lift_p[s] else s for s in p1]
        # Step 3: restore lifted legs with probability 0.5, a pass at a time, until the rule of neighbourhood holds
        while _violates_neighbourhood(p2):
            for i in range(6):
                if not p2[i] and p1[i] and uniform() < restore_p:
                    p2[i] = p1[i]
        # Step 4: reject -1 and -2 states
        code = encode(p2)
        if good[code]:
            return code, cycles
