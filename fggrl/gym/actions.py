"""The action encoding of the fggrl environments: one choice per leg, packed in one integer.

At speed v a leg's moves are ``fggrl.model.stepping.leg_options(s, v, rule)`` in that order:
a supporting leg (retract v, lift) or (lift,) when the lift is forced; a lifted leg (stay, land at
the first touchdown, the next, ...). The successor set of a state is the Cartesian product of its
legs' options (section 2), so an action is six option indices k_1..k_6, packed as
``a = sum(k_i * RADIX ** (6 - i))`` with leg 1 the most significant digit and RADIX the largest
number of options a leg can have (5: a lifted leg at v = 1 stays or lands at 2, 3, 4 or 5).

An index past a leg's last option means its last option (a supporting leg: lift; a lifted leg: the
furthest landing), so every action of the space is a move: the canonical action of a move (each
k_i below the leg's number of options) is the one ``action_mask`` marks.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from fggrl.model.state import LEG_STATES, LEGS, SPEEDS
from fggrl.model.stepping import LANDING_RULES, leg_options

RADIX = max(len(leg_options(s, v, rule)) for s in range(LEG_STATES) for v in SPEEDS for rule in LANDING_RULES)
N_ACTIONS = RADIX**LEGS
_PLACE = RADIX ** np.arange(LEGS - 1, -1, -1)
_STATE_PLACE = LEG_STATES ** np.arange(LEGS - 1, -1, -1)


@lru_cache(maxsize=None)
def _table(v: int, rule: str) -> tuple[np.ndarray, np.ndarray]:
    """target[s, k]: the leg-state after option k (clipped to the last); count[s]: options of s."""
    target = np.zeros((LEG_STATES, RADIX), dtype=np.int64)
    count = np.zeros(LEG_STATES, dtype=np.int64)
    for s in range(LEG_STATES):
        opts = leg_options(s, v, rule)
        count[s] = len(opts)
        target[s] = [opts[min(k, len(opts) - 1)] for k in range(RADIX)]
    return target, count


_PLACES = tuple(int(p) for p in _PLACE)
_STATE_PLACES = tuple(int(w) for w in _STATE_PLACE)


def option_indices(action: int) -> tuple[int, ...]:
    return tuple(int(action) // p % RADIX for p in _PLACES)


@lru_cache(maxsize=None)
def _targets(v: int, rule: str) -> tuple[tuple[int, ...], ...]:
    """``_table``'s targets as plain tuples, for the per-step path."""
    return tuple(tuple(int(x) for x in row) for row in _table(v, rule)[0])


def next_state(legs, v: int, rule: str, action: int) -> int:
    """The code of the state the action leads to from ``legs`` (six leg-states) at speed v."""
    target = _targets(v, rule)
    a, code = int(action), 0
    for s, p, w in zip(legs, _PLACES, _STATE_PLACES):
        code += target[s][a // p % RADIX] * w
    return code


def canonical_action(legs, v: int, rule: str, next_legs) -> int | None:
    """The canonical action that takes ``legs`` to ``next_legs`` at speed v; None if it is not a move."""
    a = 0
    for s, q, p in zip(legs, next_legs, _PLACE):
        opts = leg_options(s, v, rule)
        if q not in opts:
            return None
        a += opts.index(q) * int(p)
    return a


def _grid(per_leg: list[np.ndarray], combine) -> np.ndarray:
    """Combine six per-leg vectors of length RADIX over the action grid (leg 1 the slowest axis)."""
    out = per_leg[0].reshape((RADIX,) + (1,) * (LEGS - 1))
    for i in range(1, LEGS):
        shape = [1] * LEGS
        shape[i] = RADIX
        out = combine(out, per_leg[i].reshape(shape))
    return out.reshape(N_ACTIONS)


def canonical_mask(legs, v: int, rule: str) -> np.ndarray:
    """bool[N_ACTIONS]: the canonical actions from ``legs`` at v (one per successor)."""
    _, count = _table(v, rule)
    ks = np.arange(RADIX)
    return _grid([ks < count[s] for s in legs], np.logical_and)


def successor_grid(legs, v: int, rule: str) -> np.ndarray:
    """int64[N_ACTIONS]: the next-state code of every action from ``legs`` at v."""
    target, _ = _table(v, rule)
    return _grid([target[s] * int(w) for s, w in zip(legs, _STATE_PLACE)], np.add)


# -- the per-leg head: one choice per leg (a MultiDiscrete([RADIX] * 6) action space)

def pack(options) -> int:
    """The integer action of six option indices k_1..k_6 (leg 1 the most significant digit)."""
    a = 0
    for k, p in zip(options, _PLACES):
        a += int(k) * p
    return a


def leg_masks(legs, v: int, rule: str) -> np.ndarray:
    """bool[LEGS, RADIX]: for each leg, the option indices that are moves of that leg from ``legs`` at v.

    Under the legal action set the successors are the Cartesian product of the legs' options
    (section 2), so these masks are exact: a choice allowed for every leg is a canonical legal action,
    and every canonical legal action is such a choice (``canonical_mask`` is their outer product).
    Under ``good`` they are not (a good successor set is no product), so the per-leg head serves
    ``legal`` only (fggrl.gym.envs.PerLegActions)."""
    _, count = _table(v, rule)
    return np.arange(RADIX)[None, :] < count[np.asarray(legs)][:, None]
