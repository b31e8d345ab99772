"""Robot states: six leg-states 0..5, encoded as one base-6 integer (docs/design.md section 1).

Leg 1 is the most significant digit, so the code of ``[4 3 0 4 0 5]`` is ``int("430405", 6)``
and tables over all 6**6 = 46,656 states can be indexed by it.
"""

from __future__ import annotations

import re
from itertools import product

import numpy as np

from fggrl.errors import UsageError

LEGS = 6
LEG_STATES = 6  # 0 = return (lifted) position, 1..5 = support positions, 1 the most anterior
RETURN = 0
SUPPORT_POSITIONS = (1, 2, 3, 4, 5)
N_STATES = LEG_STATES**LEGS  # 46,656 (section 2)
SPEEDS = (1, 2, 3, 4)
INITIAL_STATE = (1, 1, 1, 1, 1, 1)  # the initialisation state P_i of section 5

_WEIGHTS = tuple(LEG_STATES ** (LEGS - 1 - i) for i in range(LEGS))

# DIGITS[code] -> the six leg-states of that code (row-major: leg 1 first); product() counts in that order
DIGITS = np.ascontiguousarray(np.indices((LEG_STATES,) * LEGS, dtype=np.int8).reshape(LEGS, -1).T)
DIGIT_TUPLES: tuple[tuple[int, ...], ...] = tuple(product(range(LEG_STATES), repeat=LEGS))


def encode(legs) -> int:
    """Code of a state given as six leg-states."""
    w = _WEIGHTS
    return legs[0] * w[0] + legs[1] * w[1] + legs[2] * w[2] + legs[3] * w[3] + legs[4] * w[4] + legs[5]


def decode(code: int) -> tuple[int, ...]:
    return DIGIT_TUPLES[code]


def fmt(state, style: str = "brackets", deficient=()) -> str:
    """The paper's printed forms: ``[4 3 0 4 0 5]`` or ``4-3-0-4-0-5``; deficient legs print as X."""
    legs = decode(state) if isinstance(state, (int, np.integer)) else tuple(state)
    parts = ["X" if i + 1 in deficient else str(s) for i, s in enumerate(legs)]
    return "[" + " ".join(parts) + "]" if style == "brackets" else "-".join(parts)


_STATE_RE = re.compile(r"^\s*\[?\s*([0-5])[\s,-]*([0-5])[\s,-]*([0-5])[\s,-]*([0-5])[\s,-]*([0-5])[\s,-]*([0-5])\s*\]?\s*$")


def parse(text: str) -> tuple[int, ...]:
    """Parse ``430405``, ``4-3-0-4-0-5`` or ``[4 3 0 4 0 5]``; a clear error otherwise."""
    m = _STATE_RE.match(str(text))
    if not m:
        raise UsageError(f"not a robot state: {text!r} (expected six leg-states 0-5, e.g. 4-3-0-4-0-5)")
    return tuple(int(g) for g in m.groups())


def check_speed(v) -> int:
    try:
        iv = int(v)
    except (TypeError, ValueError):
        iv = None
    if iv is None or iv not in SPEEDS or str(v).strip() not in {str(iv)}:
        raise UsageError(f"unknown speed {v!r}: the model has speeds 1, 2, 3, 4 units per iteration")
    return iv
