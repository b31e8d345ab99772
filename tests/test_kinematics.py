"""Leg kinematics, foot targets, servo calibration and the hardware spec (fggrl.hardware)."""

import dataclasses
import math
from pathlib import Path

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from fggrl.errors import SpecError
from fggrl.hardware import ReachError, check_reach, load_hardware
from fggrl.hardware.kinematics import forward, inverse
from fggrl.hardware.poses import air_target, foot_from_pulses, foot_target, ground_target, leg_pulses
from fggrl.specs.paths import SPECS_DIR

TOL_CM = 0.01  # 0.1 mm


HW = load_hardware()


@pytest.fixture(scope="module")
def hw():
    return HW


def _dist(a, b):
    return math.dist(a, b)


@settings(max_examples=300, deadline=None)
@given(leg=st.integers(1, 6), u=st.floats(0, 1), v=st.floats(0, 1), w=st.floats(0, 1))
def test_forward_then_inverse_round_trip_over_the_joint_space(leg, u, v, w):
    lh = HW.leg(leg)
    angles = [lo + (hi - lo) * t for (lo, hi), t in zip(lh.limits, (u, v, w))]
    r = lh.coxa_cm + lh.femur_cm * math.cos(angles[1]) + lh.tibia_cm * math.cos(angles[1] + angles[2])
    assume(r > 1e-3)  # a foot behind the coxa axis is the other coxa branch
    foot = forward(lh, angles)
    back = inverse(lh, foot)
    assert _dist(forward(lh, back), foot) < TOL_CM
    assert all(abs(a - b) < 1e-6 for a, b in zip(angles, back))


@settings(max_examples=300, deadline=None)
@given(leg=st.integers(1, 6), dx=st.floats(-1.5, 1.5), dy=st.floats(-5.0, 5.0), dz=st.floats(-0.5, 3.0))
def test_inverse_then_forward_round_trip_over_the_walking_workspace(robot, leg, dx, dy, dz):
    """Around every stroke line, from just below the ground to above the step height."""
    lg, lh = robot.leg(leg), HW.leg(leg)
    foot = (lg.x_cm + dx, lg.y_cm + dy, -HW.standing_height_cm + dz)
    assert _dist(forward(lh, inverse(lh, foot)), foot) < TOL_CM


def test_out_of_reach_names_leg_and_target(hw):
    with pytest.raises(ReachError) as exc:
        inverse(hw.leg(3), (-40.0, 17.0, -7.0))
    msg = str(exc.value)
    assert msg.startswith("leg 3: foot target (-40.00, 17.00, -7.00) cm is out of reach")
    assert "\n" not in msg and exc.value.leg == 3


def test_joint_limits_are_enforced(hw):
    lg = hw.leg(4)  # front right: pointing along +x
    with pytest.raises(ReachError, match="coxa .* beyond its limits"):
        inverse(lg, (5.0, 17.0 + 6.0, -7.0))  # straight ahead of the hip: coxa 90 deg
    with pytest.raises(ReachError, match="folds to|femur|tibia"):
        inverse(lg, (7.0, 17.0, -0.5))  # too close to the femur joint


def test_support_positions_lie_on_the_stability_geometry(robot, hw):
    for lg in robot.legs:
        for s in range(1, 6):
            x, y, z = ground_target(robot, hw, lg.number, s)
            assert (x, y, z) == (lg.x_cm, lg.y_cm + (3 - s) * robot.unit_cm, -hw.standing_height_cm)
        assert foot_target(robot, hw, lg.number, 0) == (lg.x_cm, lg.y_cm, -hw.standing_height_cm + hw.step_height_cm)
        assert air_target(robot, hw, lg.number, 5)[2] == -hw.standing_height_cm + hw.step_height_cm


def test_pulses_reach_the_targets_within_pulse_rounding(robot, hw):
    for lg in robot.legs:
        for s in range(6):
            foot = foot_target(robot, hw, lg.number, s)
            pulses = leg_pulses(hw, lg.number, foot)
            assert all(hw.limits[ch][0] <= p <= hw.limits[ch][1] for ch, p in pulses.items())
            assert _dist(foot_from_pulses(hw, lg.number, pulses), foot) < 0.05  # 1 us ~ 0.2 mm


def test_servo_calibration_inverts(hw):
    for servo in hw.servos:
        for a in (-1.0, -0.3, 0.0, 0.7):
            assert servo.angle(servo.pulse(a)) == pytest.approx(a)
    assert hw.leg(1).servos[0].direction == -1 and hw.leg(6).servos[0].direction == 1


def test_shipped_specs_agree(robot, hw):
    assert check_reach(robot, hw) == []


def test_check_reach_lists_every_unreachable_position(robot, hw):
    short = dataclasses.replace(hw.leg(2), tibia_cm=3.0)
    bad = dataclasses.replace(hw, legs=hw.legs[:1] + (short,) + hw.legs[2:])
    problems = check_reach(robot, bad)
    assert problems and all(p.startswith("leg 2 (middle-left) ") for p in problems)
    assert any("support position 1 at (-10.00, 4.00, -7.00) cm" in p for p in problems)
    assert len([p for p in problems if p.startswith("leg 2 (middle-left) support position")]) == 5


def test_pulse_limit_makes_a_position_unreachable(robot, hw):
    coxa = dataclasses.replace(hw.leg(5).servos[0], max_us=1600)
    leg5 = dataclasses.replace(hw.leg(5), servos=(coxa,) + hw.leg(5).servos[1:])
    bad = dataclasses.replace(hw, legs=hw.legs[:4] + (leg5,) + hw.legs[5:])
    problems = check_reach(robot, bad)
    assert any("leg 5 (middle-right) support position 1" in p and "limits 600..1600 us" in p for p in problems)
    assert not any("support position 5 " in p and "lifted" not in p for p in problems)


def _write_spec(tmp_path: Path, old: str, new: str) -> Path:
    text = (SPECS_DIR / "ea308-hardware.toml").read_text()
    assert old in text
    path = tmp_path / "hw.toml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old, new, key", [
    ("channel = 17", "channel = 16", "legs[0].femur.channel"),
    ("tip_ms = 150", "tip_ms = 400", "virtual.tip_ms"),
    ('on_fault = "release"', 'on_fault = "panic"', "safety.on_fault"),
    ("baud = 115200", "baud = 12345", "serial.baud"),
    ('state = "0-0-0-0-0-0"', 'state = "7-7"', "stand_up[0].state"),
    ('inputs = ["A", "B", "C", "D"]', 'inputs = ["A", "Z"]', "switches.inputs[1]"),
    ("min_us = 600", "min_us = 100", "legs[0].coxa.min_us"),
    ("coxa = [-60.0, 60.0]", "coxa = [60.0, -60.0]", "joint_limits_deg.coxa"),
])
def test_spec_errors_name_file_and_key(tmp_path, old, new, key):
    path = _write_spec(tmp_path, old, new)
    with pytest.raises(SpecError) as exc:
        load_hardware(path)
    assert exc.value.key == key and str(path) in str(exc.value) and "\n" not in str(exc.value)


def test_missing_spec_is_a_spec_error(tmp_path):
    with pytest.raises(SpecError, match="no such file"):
        load_hardware(tmp_path / "nope.toml")
