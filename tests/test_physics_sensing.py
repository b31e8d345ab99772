"""Falls sensed as the robot senses them, servos within their limits, robots drawn within the spec's tolerances."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fggrl.cli import main
from fggrl.model.geometry import margin_table
from fggrl.model.state import decode
from fggrl.physics.mjcf import joint_name, mjcf, switch_name
from fggrl.physics.robot import FallCriterion, PhysicsRobot, fall_criterion
from fggrl.physics.spec import FallRule
from fggrl.physics.variation import NOMINAL, draw


def test_the_switches_are_touch_sensors_beneath_the_body_one_per_input(physics, specs):
    hw, phys = specs
    m = physics.model
    body = m.body("body").id
    underside = -phys.body_size_m[2] / 2
    for k in range(1, len(hw.switches.inputs) + 1):
        sensor = m.sensor(switch_name(k))
        assert sensor.type == mujoco.mjtSensor.mjSENS_TOUCH
        site = m.site(switch_name(k))
        geom = m.geom(switch_name(k))
        assert m.site_bodyid[site.id] == body and np.allclose(m.site_pos[site.id], m.geom_pos[geom.id])
        lowest = m.geom_pos[geom.id][2] - m.geom_size[geom.id][0]  # the roller hangs reach_cm below the underside
        assert lowest == pytest.approx(underside - phys.switch_reach_m)
        assert m.site_size[site.id][0] > m.geom_size[geom.id][0]  # the sensor's zone encloses the roller
    assert m.nsensor == len(hw.switches.inputs) + 6  # and one on each foot


def test_a_tipping_body_lands_on_its_switches_before_a_lifted_foot(physics, specs, robot):
    """The rollers hang below the lifted feet (2.5 cm up), and nearer the body's centre line: a body tipping about
    the line of one side's feet reaches the floor with a roller first (docs/physics.md)."""
    hw, phys = specs
    from fggrl.hardware.poses import air_target, ground_target
    from fggrl.physics.mjcf import hip_height_m, switch_centre_z_m

    floor = -hip_height_m(hw, phys) * 100  # the floor, in the body frame of a standing robot, cm
    roller = (switch_centre_z_m(phys) - phys.switch_radius_m) * 100 - floor
    lifted = air_target(robot, hw, 2, 0)[2] - phys.foot_radius_m * 100 - floor
    pivot = ground_target(robot, hw, 5, 3)[0]  # the right feet's line
    x_switch = min(x for x, _ in phys.switches_m) * 100
    assert 0 < roller < lifted
    assert roller / (pivot - x_switch) < lifted / (pivot - air_target(robot, hw, 2, 0)[0])  # the smaller tip angle


def test_physics_mjcf_prints_the_model_a_run_uses(robot, specs, physics, capsys, tmp_path):
    assert main(["physics", "mjcf"]) == 0
    text = capsys.readouterr().out
    assert text == physics.xml
    path = tmp_path / "robot.xml"
    path.write_text(text)
    m = mujoco.MjModel.from_xml_path(str(path))  # what MuJoCo's own viewer opens
    assert (m.nu, m.nsensor) == (18, physics.model.nsensor)


def test_the_tuck_rests_the_body_on_its_switches_and_the_stand_up_lifts_it_off(physics, specs):
    """The hardware spec's stand-up, commanded: ``tuck`` (every foot to the return position) lets the body down
    onto its four switches, no foot on the floor; ``place`` and ``push`` raise it onto the target's feet."""
    hw, phys = specs
    assert [p.name for p in hw.stand_up][0] == "tuck" and hw.stand_up[0].state == (0,) * 6
    pose = physics.stands((3, 3, 3, 3, 3, 3))
    assert not pose.switches and not pose.fell
    tuck, *_, stood = physics.stand_up((4, 0, 5, 4, 0, 5))
    assert tuck.switches == (1, 2, 3, 4) and tuck.feet_down == () and tuck.fell_by is FallCriterion.SWITCH
    assert tuck.position_cm[2] < pose.position_cm[2] - 0.5  # the body came down
    assert not stood.switches and not stood.fell and set(stood.feet_down) == {1, 3, 4, 6}


def test_a_robot_with_every_leg_lifted_drops_onto_its_switches(physics):
    pose = physics.stands((0, 0, 0, 0, 0, 0))  # it drops level: the settle must not take it for a body at rest
    assert pose.fell_by is FallCriterion.SWITCH and pose.switches == (1, 2, 3, 4) and pose.feet_down == ()
    assert pose.tilt_deg < 1


@given(switch=st.booleans(), settled=st.booleans(), tilt=st.floats(0, 0.2), feet=st.sets(st.integers(1, 6)),
       supporting=st.sets(st.integers(1, 6)), rule=st.sampled_from(FallRule))
def test_the_fall_rule_tries_switch_then_lifted_foot_then_tilt(switch, settled, tilt, feet, supporting, rule):
    limit = math.radians(3)
    by = fall_criterion(switch, settled, tilt, limit, feet, supporting, rule)
    if switch:
        assert by is FallCriterion.SWITCH
    elif not settled or rule is FallRule.SWITCH:
        assert by is None  # a statically unstable instant inside the iteration is compensated (section 5.1)
    elif feet - supporting:
        assert by is FallCriterion.LIFTED_FOOT
    else:
        assert by is (FallCriterion.TILT if tilt > limit else None)


def test_a_servo_turns_no_faster_than_its_no_load_speed_and_the_move_waits_for_it(physics, specs):
    hw, phys = specs
    physics.stand((0, 5, 0, 5, 0, 5))
    m, d = physics.model, physics.data
    coxa = m.jnt_qposadr[m.joint(joint_name(1, "coxa")).id]
    start = float(d.qpos[coxa])
    fx, fy, fz = physics.foot_positions_cm()[1]
    mx, my, _ = hw.leg(1).mount
    a = -0.9  # leg 1 is lifted: turn its foot about the hip by 0.9 rad (52 deg) at once
    far = (mx + (fx - mx) * math.cos(a) - (fy - my) * math.sin(a),
           my + (fx - mx) * math.sin(a) + (fy - my) * math.cos(a), fz)
    goal = physics.angles(1, far)[0]
    t0 = physics.time_s
    physics.move({1: far}, 0.02)  # commanded in one servo frame
    elapsed = physics.time_s - t0
    turned = abs(goal - start)
    assert turned > math.radians(30)
    assert elapsed >= turned / phys.no_load_speed_rad_s - 0.02  # it took the time the servo needs, not 20 ms
    assert abs(d.qpos[coxa] - goal) <= phys.saturation_rad  # and waited until the servo got there
    # the torque-speed line: no joint of the robot ever outruns the no-load speed
    speeds = []
    physics.stand((0, 5, 0, 5, 0, 5))
    d.ctrl[m.actuator(joint_name(1, "coxa")).id] = goal
    for _ in range(40):
        physics._step(physics._frame // 4 or 1)
        speeds.append(np.abs(d.qvel[6:]).max())
        assert np.abs(d.actuator_force).max() <= phys.stall_torque_nm + 1e-9
    assert max(speeds) <= phys.no_load_speed_rad_s * 1.05


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), index=st.integers(0, 50))
def test_a_randomised_robot_lies_within_the_spec_tolerances(specs, seed, index):
    hw, phys = specs
    t = phys.tolerances
    v = draw(t, seed, index)
    assert v == draw(t, seed, index) and v.index == index
    assert np.abs(v.link_cm).max() <= t.link_m * 100
    assert np.abs(np.array(v.mass_scale) - 1).max() <= t.mass_fraction
    assert abs(v.friction) <= t.friction
    assert np.abs(v.servo_offset_rad).max() <= t.servo_offset_rad
    assert np.min(v.backlash_rad) >= 0 and np.max(v.backlash_rad) <= t.backlash_rad
    assert 0 <= v.floor_slope_rad <= t.floor_slope_rad
    assert np.abs(v.com_offset_m).max() <= t.com_offset_m
    assert v.battery_v is None or t.battery_v[0] <= v.battery_v <= t.battery_v[1]
    assert np.abs(np.array(v.gain_scale) - 1).max() <= t.gain_fraction
    assert np.min(v.deadband_rad) >= 0 and np.max(v.deadband_rad) <= t.deadband_rad
    assert 0 <= v.latency_s <= t.latency_s and abs(v.contact_scale - 1) <= t.contact_softness
    assert len(v.switch_force_scale) == 4 and np.abs(np.array(v.switch_force_scale) - 1).max() <= t.switch_force_fraction
    g = np.array(v.gravity())
    assert np.linalg.norm(g) == pytest.approx(9.81)
    assert math.atan2(math.hypot(g[0], g[1]), -g[2]) == pytest.approx(v.floor_slope_rad, abs=1e-12)


def test_the_mjcf_of_a_randomised_robot_is_built_as_drawn(robot, specs):
    hw, phys = specs
    v = draw(phys.tolerances, 7, 3)
    assert not v.nominal and NOMINAL.nominal and v != draw(phys.tolerances, 7, 4)
    m = mujoco.MjModel.from_xml_string(mjcf(hw, phys, robot.name, v))
    nominal = mujoco.MjModel.from_xml_string(mjcf(hw, phys, robot.name))
    for n in range(1, 7):
        tibia = m.body(joint_name(n, "tibia")).id
        assert np.linalg.norm(m.body_pos[tibia]) * 100 == pytest.approx(hw.leg(n).femur_cm + v.link_cm[n - 1][1])
    assert m.body_mass[m.body("body").id] == pytest.approx(phys.body_mass_kg * v.mass_scale[0])
    assert not np.allclose(m.opt.gravity, nominal.opt.gravity) and np.allclose(nominal.opt.gravity, (0, 0, -9.81))
    torque, speed = phys.servo_at(v.battery_v)
    assert phys.stall_torque_nm < torque < phys.stall_torque_6v_nm  # its battery between 4.8 and 6 V
    for n in range(1, 7):
        for k, j in enumerate(("coxa", "femur", "tibia")):
            a = m.actuator(joint_name(n, j)).id
            assert m.actuator_gainprm[a][0] == pytest.approx(torque / phys.saturation_rad * v.gain_scale[n - 1][k])
            assert m.actuator_forcerange[a][1] == pytest.approx(torque)
            assert m.dof_damping[m.jnt_dofadr[m.joint(joint_name(n, j)).id]] == pytest.approx(torque / speed)
    floor = m.geom("floor").id
    assert m.geom_solref[floor][0] == pytest.approx(phys.contact_timeconst_s * v.contact_scale)
    assert m.geom_solimp[floor][2] == pytest.approx(phys.contact_width_m * v.contact_scale)
    pose = PhysicsRobot(robot, hw, phys, variation=v).stands((3, 3, 3, 3, 3, 3))
    assert not pose.fell and pose.tilt_deg < 2  # a robot within tolerance still stands well inside its polygon


def test_a_randomised_robots_feet_meet_the_floor_with_their_drawn_friction(robot, specs):
    """MuJoCo takes the larger of two geoms' friction unless one has priority: the feet have it, so a foot drawn
    below the floor's friction keeps its own (read from the contacts, not from the draw)."""
    hw, phys = specs
    seen = []
    for k in range(6):
        v = draw(phys.tolerances, 1, k)
        pr = PhysicsRobot(robot, hw, phys, variation=v)
        pr.stands((3, 3, 3, 3, 3, 3))
        m, d = pr.model, pr.data
        feet = {m.geom(f"foot{n}").id for n in range(1, 7)}
        floor = m.geom("floor").id
        contacts = [d.contact[i] for i in range(d.ncon) if {d.contact[i].geom1, d.contact[i].geom2} & feet]
        assert len(contacts) >= 3  # a drawn robot's legs differ: it may stand on five
        for c in contacts:
            assert floor in (c.geom1, c.geom2) and c.dim == 3
            assert c.friction[0] == pytest.approx(phys.foot_friction + v.friction)
        seen.append(phys.foot_friction + v.friction)
    assert min(seen) < phys.foot_friction < max(seen)  # draws on both sides of the floor's own friction


def test_the_settle_ends_early_only_at_rest(robot, specs):
    """Border states (margins 0..2 cm), judged after the early end and after the whole settle: same verdicts."""
    hw, phys = specs
    margins = margin_table(robot)
    with np.errstate(invalid="ignore"):
        border = np.flatnonzero((margins >= 0) & (margins <= 2))
    codes = np.random.default_rng(5).choice(border, 24, replace=False)
    early = PhysicsRobot(robot, hw, phys)
    whole = PhysicsRobot(robot, hw, dataclasses.replace(phys, rest_rad_s=0.0))
    for c in codes:
        a, b = early.stands(decode(int(c))), whole.stands(decode(int(c)))
        assert a.fell_by == b.fell_by and abs(a.tilt_deg - b.tilt_deg) < 0.5, (decode(int(c)), a, b)
        assert a.time_s == pytest.approx(b.time_s)  # the clock counts the whole settle


def test_the_gears_rest_within_their_play_at_every_iteration_and_never_wander(robot, specs):
    """Backlash and deadband are redrawn at each stand and iteration around the commanded angle: however many
    draws, a servo's error stays within half its backlash plus half its deadband."""
    hw, phys = specs
    for v in (dataclasses.replace(NOMINAL, deadband_rad=((0.01,) * 3,) * 6),
              dataclasses.replace(NOMINAL, backlash_rad=((0.02,) * 3,) * 6, deadband_rad=((0.01,) * 3,) * 6)):
        pr = PhysicsRobot(robot, hw, phys, seed=1, variation=v)
        bound = (np.array(v.backlash_rad) + np.array(v.deadband_rad)) / 2
        for _ in range(300):
            pr._draw_play()
            assert (np.abs(pr._play) <= bound + 1e-12).all()
