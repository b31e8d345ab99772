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
