"""Stability geometry of the support polygon (paper section 2, Figs. 2-3; docs/design.md section 2).

y is forward, the centre of gravity is at the origin, x is lateral (left < 0 < right).
The foot of a supporting leg at position s stands at y = y_mid + (3 - s) * unit.
The stability margin is min(front, rear) where front and rear are the distances from the
centre of gravity to where the support polygon crosses the centre line x = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fggrl.model.state import DIGITS, LEGS, N_STATES, RETURN

STROKE_MIDDLE_POSITION = 3  # position 3 is the middle of positions 1..5
EPS = 1e-9
STABLE_BOUNDS = ("inclusive", "strict")


@dataclass(frozen=True)
class Leg:
    number: int  # 1..6, clockwise from the rear left (docs/design.md section 1)
    name: str
    side: str  # "left" or "right"
    row: str  # "rear", "middle" or "front"
    x_cm: float  # lateral offset of the stroke line
    y_cm: float  # middle of the stroke line


@dataclass(frozen=True)
class Robot:
    """The stability geometry of a hexapod; built from a robot spec (specs/*.toml)."""

    name: str
    unit_cm: float  # one unit of the discrete model (2 cm on the Robot-EA308)
    min_margin_cm: float  # smallest margin of a stable state (2 cm, section 2)
    nominal_margin_cm: float  # the nominal margin of Eq. (1) (7 cm)
    landing_rule: str
    legs: tuple[Leg, ...]
    stable_bound: str = "inclusive"  # section 2's "minimum margin" as margin >= 2 cm, or "strict": > 2 cm
    source: str = field(default="", compare=False)
    raw: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def stroke_cm(self) -> float:
        """Stroke R: positions 1..5 span four units (8 cm on the Robot-EA308)."""
        return 4 * self.unit_cm

    @property
    def pitch_cm(self) -> float:
        """Pitch P: the smallest distance between stroke middles of neighbouring legs on one side."""
        gaps = []
        for side in ("left", "right"):
            ys = sorted(leg.y_cm for leg in self.legs if leg.side == side)
            gaps += [b - a for a, b in zip(ys, ys[1:])]
        return min(gaps)

    @property
    def theorem1_bound_cm(self) -> float:
        """Theorem 1: an SSRN has margin >= (P - R) / 2 (4.5 cm on the Robot-EA308)."""
        return (self.pitch_cm - self.stroke_cm) / 2

    @property
    def stable_floor_cm(self) -> float:
        """The margin a state needs to be stable (section 2: "the minimum margin for a stable walk is 2 cm"),
        nudged by EPS so that float margins compare as the bound reads: >= 2 cm, or > 2 cm when strict."""
        return self.min_margin_cm + (EPS if self.stable_bound == "strict" else -EPS)

    def foot_y(self, leg: Leg, s: int) -> float:
        return leg.y_cm + (STROKE_MIDDLE_POSITION - s) * self.unit_cm

    def leg(self, number: int) -> Leg:
        return self.legs[number - 1]


def support_margin(feet) -> float | None:
    """Margin of the support polygon of ``feet`` [(x, y), ...] in cm; None if one side has no foot.

    The polygon meets the centre line x = 0 in the segment spanned by the crossings of all
    segments joining a left foot to a right foot (a foot on the line counts for both sides);
    front margin = the highest crossing, rear margin = minus the lowest. With equal lateral
    offsets a crossing is exactly the mean of the two feet's y (docs/design.md section 2).
    """
    left = [(x, y) for x, y in feet if x <= 0]
    right = [(x, y) for x, y in feet if x >= 0]
    if not left or not right:
        return None
    crossings = [_crossing(a, b) for a in left for b in right]
    return min(max(crossings), -min(crossings))


def _crossing(a, b) -> float:
    (xa, ya), (xb, yb) = a, b
    if xa == xb:  # both on the centre line
        return max(ya, yb)
    t = xa / (xa - xb)
    return ya + (yb - ya) * t


def pair_crossings(robot: Robot, deficient=()) -> tuple[list[tuple[int, int]], np.ndarray]:
    """For each (left leg, right leg) pair, a 6x6 table of the crossing y for leg-states (sa, sb).

    NaN where either leg does not support (leg-state 0, or the leg is deficient).
    """
    pairs, tables = [], []
    lefts = [lg for lg in robot.legs if lg.side == "left"]
    rights = [lg for lg in robot.legs if lg.side == "right"]
    for a in lefts:
        for b in rights:
            t = np.full((6, 6), np.nan)
            if a.number not in deficient and b.number not in deficient:
                for sa in range(1, 6):
                    for sb in range(1, 6):
                        t[sa, sb] = _crossing((a.x_cm, robot.foot_y(a, sa)), (b.x_cm, robot.foot_y(b, sb)))
            pairs.append((a.number, b.number))
            tables.append(t)
    return pairs, np.array(tables)


def margin_table(robot: Robot, deficient=()) -> np.ndarray:
    """Stability margin (cm) of every one of the 46,656 states; NaN when one side has no support.

    Deficient legs never support, whatever they are commanded (docs/design.md section 2).
    """
    pairs, tables = pair_crossings(robot, deficient)
    cross = np.empty((len(pairs), N_STATES))
    for k, (a, b) in enumerate(pairs):
        cross[k] = tables[k][DIGITS[:, a - 1], DIGITS[:, b - 1]]
    valid = ~np.isnan(cross)
    any_valid = valid.any(axis=0)
    with np.errstate(all="ignore"):
        front = np.where(valid, cross, -np.inf).max(axis=0)
        rear = -np.where(valid, cross, np.inf).min(axis=0)
    margin = np.minimum(front, rear)
    margin[~any_valid] = np.nan
    return margin


def state_margin(robot: Robot, legs, deficient=()) -> float | None:
    """Margin of one state from first principles (used by the log checker and tests)."""
    feet = [(lg.x_cm, robot.foot_y(lg, s)) for lg, s in zip(robot.legs, legs)
            if s != RETURN and lg.number not in deficient]
    return support_margin(feet)


def is_stable(margin, robot: Robot) -> bool:
    return margin is not None and not np.isnan(margin) and margin >= robot.stable_floor_cm


__all__ = ["Leg", "Robot", "support_margin", "margin_table", "state_margin", "is_stable", "LEGS"]
