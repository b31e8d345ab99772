"""Tables over all 46,656 states, built once per robot spec (docs/design.md sections 3 and 5).

Successor sets are Cartesian products of per-leg options, so "some successor lies in S" is
separable: apply the leg option matrix along each of the six axes of S viewed as a 6x6x6x6x6x6
array. That makes every exhaustive question a handful of tensor products.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from fggrl.model.geometry import Robot, margin_table
from fggrl.model.state import DIGITS, LEGS, N_STATES, RETURN, SPEEDS
from fggrl.model.stepping import option_matrix

SHAPE = (6,) * LEGS


def _apply_along_legs(values: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """out[x1..x6] = sum over y of prod_k matrix[x_k, y_k] * values[y1..y6]."""
    t = values.reshape(SHAPE)
    for axis in range(LEGS):
        t = np.moveaxis(np.tensordot(matrix, t, axes=([1], [axis])), 0, axis)
    return t.reshape(N_STATES)


def count_successors_in(member: np.ndarray, v: int, rule: str) -> np.ndarray:
    """For every state, how many of its successors at speed v lie in ``member``."""
    return _apply_along_legs(member.astype(np.int64), option_matrix(v, rule))


def exists_successor_in(member: np.ndarray, v: int, rule: str) -> np.ndarray:
    """For every state, whether some successor at speed v lies in ``member``."""
    return count_successors_in(member, v, rule) > 0


def image(frontier: np.ndarray, v: int, rule: str) -> np.ndarray:
    """Every state that is a successor at speed v of some state in ``frontier``."""
    return _apply_along_legs(frontier.astype(np.int64), option_matrix(v, rule).T) > 0


def rule_of_neighbourhood() -> np.ndarray:
    """Section 3.1: on the circle 1-2-3-4-5-6-1 a lifted leg has both neighbours supporting."""
    lifted = DIGITS == RETURN
    return ~(lifted & np.roll(lifted, -1, axis=1)).any(axis=1)


def neighbourhood_violations() -> np.ndarray:
    """For each bit mask of lifted legs (bit i: leg i + 1), whether it breaks the rule of neighbourhood: the
    lookup free state generation's Step 3 restores legs against (section 3.2)."""
    rn = rule_of_neighbourhood()
    codes = [sum((RETURN if m >> i & 1 else 1) * 6 ** (5 - i) for i in range(6)) for m in range(64)]
    return ~rn[codes]


@dataclass(frozen=True)
class SpeedClasses:
    """The classification of section 3.1 at one speed: -1, -2, -3 states and good states."""

    minus1: np.ndarray  # SSRN that leads to no SSRN (dead end)
    minus2: np.ndarray  # SSRN, not -1, that leads to no SSRN which is not -1
    minus3: np.ndarray  # SSRN, neither -1 nor -2, whose SSRN successors are all -1 or -2 (Theorem 4: none)
    good: np.ndarray  # SSRN, neither -1 nor -2: what free state generation may output


def classify(ssrn: np.ndarray, v: int, rule: str) -> SpeedClasses:
    """The -1/-2/-3 definitions of section 3.1, computed exactly from successor sets."""
    m1 = ssrn & ~exists_successor_in(ssrn, v, rule)
    m2 = ssrn & ~m1 & ~exists_successor_in(ssrn & ~m1, v, rule)
    good = ssrn & ~m1 & ~m2
    m3 = good & ~exists_successor_in(good, v, rule)
    return SpeedClasses(m1, m2, m3, good)


@dataclass
class Tables:
    """Everything the model knows about every state, for one robot spec."""

    robot: Robot
    margin: np.ndarray  # six-legged stability margin (cm), NaN when one side has no support
    stable: np.ndarray  # margin >= robot.min_margin_cm
    ssrn: np.ndarray  # satisfies the rule of neighbourhood
    speeds: dict[int, SpeedClasses]
    good_lookup: dict[int, bytes] = field(default_factory=dict)  # fast per-state lookups for the hot paths
    _deficient: dict = field(default_factory=dict, repr=False)

    @property
    def rule(self) -> str:
        return self.robot.landing_rule

    def is_good(self, code: int, v: int) -> bool:
        return bool(self.good_lookup[v][code])

    def margins_with_deficient(self, deficient) -> tuple[np.ndarray, list]:
        """Margins with the ``deficient`` legs removed: the array and a list of float-or-None."""
        key = tuple(sorted(deficient))
        if key not in self._deficient:
            m = self.margin if not key else margin_table(self.robot, key)
            self._deficient[key] = (m, [None if x != x else x for x in m.tolist()])  # NaN -> None
        return self._deficient[key]


@lru_cache(maxsize=8)
def build_tables(robot: Robot) -> Tables:
    margin = margin_table(robot)
    with np.errstate(invalid="ignore"):
        stable = margin >= robot.stable_floor_cm
    ssrn = rule_of_neighbourhood()
    speeds = {v: classify(ssrn, v, robot.landing_rule) for v in SPEEDS}
    t = Tables(robot, margin, stable, ssrn, speeds)
    t.good_lookup = {v: speeds[v].good.astype(np.uint8).tobytes() for v in SPEEDS}
    t.margins_with_deficient(())
    return t


class SuccessorSets:
    """Successor sets of visited states, built on demand and kept (the hot paths ask often)."""

    def __init__(self, tables: Tables):
        self.tables = tables
        self._cache: dict[tuple[int, int, bool], frozenset[int]] = {}

    def get(self, state: int, v: int, good_only: bool) -> frozenset[int]:
        key = (state, v, good_only)
        s = self._cache.get(key)
        if s is None:
            succ = successor_codes(state, v, self.tables.rule)
            if good_only:
                succ = succ[self.tables.speeds[v].good[succ]]
            s = self._cache[key] = frozenset(succ.tolist())
        return s


_DIGIT_WEIGHTS = 6 ** np.arange(LEGS - 1, -1, -1)


def successor_codes(state: int, v: int, rule: str) -> np.ndarray:
    """Codes of every successor of ``state`` at speed v, as one array (a product of per-leg options)."""
    from fggrl.model.stepping import leg_options

    codes = np.zeros(1, dtype=np.int64)
    for s, w in zip(DIGITS[state].tolist(), _DIGIT_WEIGHTS.tolist()):
        codes = (codes[:, None] + np.array(leg_options(s, v, rule), dtype=np.int64) * w).ravel()
    return codes
