"""Free state generation (paper section 3.2, Steps 1-4).

Given a state P that is good at speed v (SSRN, neither -1 nor -2), returns a successor at v that
satisfies the rule of neighbourhood and is neither -1 nor -2, and how many cycles of Steps 1-4
it took. Randomness comes from a seeded uniform stream (fggrl.rng).

The order of the draws (per cycle: Step 1 one touchdown per lifted leg of P, Step 2 one uniform per
supporting leg of P', Step 3 one per restorable lifted leg and pass, leg 1 first) is stated with the
rest of an episode's in docs/kernel.md; fggrl.kernel.rules is the compiled second form.
"""

from __future__ import annotations

from dataclasses import dataclass

from fggrl.model.state import LEGS, decode, encode
from fggrl.model.stepping import landing_targets, retract
from fggrl.model.tables import Tables, rule_of_neighbourhood

_W = tuple(6 ** (LEGS - 1 - i) for i in range(LEGS))  # base-6 digit weights, leg 1 first
_BIT = tuple(1 << i for i in range(LEGS))


def _violations() -> tuple[bool, ...]:
    """For each bit mask of lifted legs, whether it breaks the rule of neighbourhood (the model's rule)."""
    rn = rule_of_neighbourhood()
    return tuple(not rn[encode([0 if m & _BIT[i] else 1 for i in range(LEGS)])] for m in range(1 << LEGS))


_VIOLATES = _violations()  # indexed by the bit mask of the lifted legs
_LEGS_IN = tuple(tuple(i for i in range(LEGS) if m & _BIT[i]) for m in range(1 << LEGS))  # bit mask -> legs


@dataclass(frozen=True)
class FsgParams:
    lift_probability: tuple[float, ...]  # Step 2, for leg-states 1..5 (0.2 .. 0.6)
    restore_probability: float  # Step 3 (0.5)


class NotGood(ValueError):
    """Free state generation was asked to start from a state that is -1 or -2 at that speed."""


_PLANS: dict[tuple[int, str], dict[int, tuple]] = {}


def _plan(state: int, v: int, rule: str) -> tuple:
    """What Step 1 fixes for ``state`` at v: P' with the landing legs left open, and who draws when."""
    legs = decode(state)
    p1 = [retract(s, v) if s else 0 for s in legs]
    landing = tuple(i for i, s in enumerate(legs) if s == 0)
    forced = sum(_BIT[i] for i, s in enumerate(legs) if s and not p1[i])
    drawing = _LEGS_IN[~forced & ((1 << LEGS) - 1)]  # Step 2: every supporting leg of P'
    code = sum(x * w for x, w in zip(p1, _W))
    return p1, landing, forced, drawing, code, len(landing) + len(drawing)


def free_state_generation(state: int, v: int, tables: Tables, params: FsgParams, uniform) -> tuple[int, int]:
    """One free state generation from ``state`` at speed ``v``: (next state code, cycles)."""
    good = tables.good_lookup[v]
    if not good[state]:
        raise NotGood(f"free state generation needs a state good at v={v}")
    rule = tables.rule
    plans = _PLANS.get((v, rule))
    if plans is None:
        plans = _PLANS[(v, rule)] = {}
    plan = plans.get(state)
    if plan is None:
        plan = plans[state] = _plan(state, v, rule)
    base, landing, forced, drawing, base_code, n_draws = plan
    targets = landing_targets(v, rule)
    n_targets = len(targets)
    lift_p = (0.0,) + tuple(params.lift_probability)
    restore_p = params.restore_probability
    take = getattr(uniform, "take", None)
    n_land = len(landing)
    violates, bit, w, legs_in = _VIOLATES, _BIT, _W, _LEGS_IN
    cycles = 0
    while True:
        cycles += 1
        u = take(n_draws) if take is not None else [uniform() for _ in range(n_draws)]
        # Step 1: every leg that can support supports (forced lift when s + v > 5; landing at a random touchdown)
        if n_land:
            p1 = base[:]
            code = base_code
            for i, x in zip(landing, u):
                t = p1[i] = targets[int(x * n_targets)]
                code += t * w[i]
        else:
            p1, code = base, base_code
        # Step 2: lift supporting legs with a probability that grows towards the rear of the stroke
        lifted = forced
        for i, x in zip(drawing, u[n_land:]):
            if x < lift_p[p1[i]]:
                lifted |= bit[i]
                code -= p1[i] * w[i]
        # Step 3: restore lifted legs with probability 0.5, a pass at a time, until the rule of neighbourhood holds
        while violates[lifted]:
            restorable = legs_in[lifted & ~forced]
            for i, x in zip(restorable, take(len(restorable)) if take is not None else
                            [uniform() for _ in restorable]):
                if x < restore_p:
                    lifted &= ~bit[i]
                    code += p1[i] * w[i]
        # Step 4: reject -1 and -2 states
        if good[code]:
            return code, cycles
