"""The registry of readings (fggrl.specs.grades): the model's and the supervisor's readings beside the
learning rules', each a spec key that changes what it names, and the readings the text fixes."""

import dataclasses

import numpy as np
import pytest

from fggrl.model.geometry import state_margin
from fggrl.model.state import SPEEDS
from fggrl.model.tables import build_tables
from fggrl.model.theorems import theorem2_pattern, theorem3_pattern
from fggrl.specs.grades import FIXED, ROBOT_GRADES, grade_of
from fggrl.specs.robot import ROBOT_SCHEMA, load_robot


def test_every_value_of_every_robot_reading_is_graded_and_is_a_value_the_spec_takes():
    for key, table in ROBOT_GRADES.items():
        assert set(table) == set(ROBOT_SCHEMA[key].choices), key
        for value, g in table.items():
            assert grade_of(f"robot.{key}", value) is g and g.quote and g.section
    robot = load_robot()  # the shipped robot is the literal one
    assert all(grade_of(f"robot.{key}", getattr(robot, key)).grade == "literal" for key in ROBOT_GRADES)


def test_theorem_patterns_as_the_test_of_step_4_mark_the_same_states_as_the_definitions():
    # FIXED's claim: Theorems 2 and 3's patterns, used as the -1/-2 test, are not another reading here
    tables = build_tables(load_robot())
    for v in SPEEDS:
        by_pattern = tables.ssrn & ~theorem2_pattern(v) & ~theorem3_pattern(v)
        assert np.array_equal(by_pattern, tables.speeds[v].good), v
    assert "the -1 and -2 classification" in FIXED


def test_a_strict_minimum_margin_loses_the_states_of_exactly_2_cm():
    # section 2: 41,510 states with margin >= 2 cm; a strict bound drops every state of exactly 2 cm, among
    # them states of the paper's learned five-legged cycle ([4 3 0 4 0 X], 2 cm): why "strict" departs
    inclusive = load_robot()
    strict = dataclasses.replace(inclusive, stable_bound="strict")
    n_in, n_strict = int(build_tables(inclusive).stable.sum()), int(build_tables(strict).stable.sum())
    exactly_2 = int(np.isclose(build_tables(inclusive).margin, 2.0).sum())
    assert n_in == 41510 and exactly_2 > 0 and n_strict == n_in - exactly_2
    m = state_margin(inclusive, (4, 3, 0, 4, 0, 0), deficient=(6,))
    assert m == pytest.approx(2.0)
    assert m >= inclusive.stable_floor_cm and not m >= strict.stable_floor_cm


def test_step_4_keeping_the_touchdowns_would_never_end_from_some_good_states():
    # FIXED's claim: "goto step 1" must draw the touchdowns anew. With them kept, P''' ranges over P' with any
    # rule-satisfying set of lifted legs (the forced lifts among them); from these good states some draw of
    # touchdowns leaves no such P''' good, so free state generation would loop for ever (section 3.2: "The
    # random generation of the next state is guaranteed to stop in finite number of cycles")
    import itertools

    from fggrl.model.state import DIGITS
    from fggrl.model.stepping import landing_targets

    tables = build_tables(load_robot())
    weights = 6 ** np.arange(5, -1, -1)
    masks = np.arange(64)
    lifted = (masks[:, None] >> np.arange(6)) & 1
    rule = ~(lifted.astype(bool) & np.roll(lifted, -1, axis=1).astype(bool)).any(axis=1)
    stuck = {}
    for v in SPEEDS:
        good = tables.speeds[v].good
        stuck[v] = 0
        for p in np.flatnonzero(good):
            d = DIGITS[p]
            landing = [i for i in range(6) if d[i] == 0]
            forced = sum(1 << i for i in range(6) if d[i] and d[i] + v > 5)
            allowed = lifted[masks[rule & ((masks & forced) == forced)]]
            base = np.array([d[i] + v if d[i] and d[i] + v <= 5 else 0 for i in range(6)])
            for touchdowns in itertools.product(landing_targets(v, tables.rule), repeat=len(landing)):
                p1 = base.copy()
                p1[landing] = touchdowns
                if not good[((p1 * (1 - allowed)) * weights).sum(axis=1)].any():
                    stuck[v] += 1
                    break
    assert stuck == {1: 264, 2: 864, 3: 0, 4: 0}
    assert "264" in FIXED["Step 4's return to Step 1"].note
