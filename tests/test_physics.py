"""The MuJoCo hexapod against the spec and against the model: sanity that cannot pass by construction."""

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fggrl.backends.base import BackendFault, Iteration
from fggrl.backends.mujoco import MujocoBackend
from fggrl.hardware.kinematics import forward
from fggrl.hardware.poses import air_target, ground_target
from fggrl.hardware.spec import JOINTS
from fggrl.model.geometry import margin_table
from fggrl.model.state import decode
from fggrl.physics.mjcf import joint_name
from fggrl.physics.robot import PhysicsDiverged, PhysicsRobot


@pytest.fixture(scope="module")
def margins(robot):
    return margin_table(robot)


def test_mjcf_loads_with_the_spec_joint_limits_and_link_lengths(physics, specs):
    hw, _ = specs
    m = mujoco.MjModel.from_xml_string(physics.xml)
    assert (m.njnt, m.nu) == (1 + 18, 18)
    for leg in hw.legs:
        for k, j in enumerate(JOINTS):
            jid = m.joint(joint_name(leg.number, j)).id
            assert m.jnt_limited[jid]
            assert np.allclose(m.jnt_range[jid], leg.limits[k], atol=1e-9)
            assert np.allclose(m.actuator_ctrlrange[m.actuator(joint_name(leg.number, j)).id], leg.limits[k])
        femur = m.body(joint_name(leg.number, "femur")).id
        tibia = m.body(joint_name(leg.number, "tibia")).id
        foot = m.site(f"foot{leg.number}").id
        assert np.linalg.norm(m.body_pos[femur]) * 100 == pytest.approx(leg.coxa_cm)
        assert np.linalg.norm(m.body_pos[tibia]) * 100 == pytest.approx(leg.femur_cm)
        assert np.linalg.norm(m.site_pos[foot]) * 100 == pytest.approx(leg.tibia_cm)
        assert m.body_pos[m.body(joint_name(leg.number, "coxa")).id] * 100 == pytest.approx(leg.mount)


@settings(max_examples=25, deadline=None)
@given(legs=st.tuples(*[st.integers(0, 5)] * 6))
def test_forward_kinematics_equals_mujoco_feet_within_1_mm(physics, specs, robot, legs):
    """Joint angles from the serial robot's inverse kinematics; MuJoCo's feet where fggrl's forward kinematics says."""
    hw, _ = specs
    physics.stand(legs)
    feet = physics.foot_positions_cm()
    for n, s in enumerate(legs, start=1):
        angles = physics.data.qpos[physics._qadr[n - 1]]
        want = forward(hw.leg(n), angles)
        assert math.dist(feet[n], want) < 0.1
        target = ground_target(robot, hw, n, s) if s else air_target(robot, hw, n, 0)
        assert math.dist(feet[n], target) < 0.1


def _some(margins, pick, n, seed):
    codes = np.flatnonzero(pick(margins))
    return np.random.default_rng(seed).choice(codes, n, replace=False)


def test_states_with_the_centre_of_gravity_outside_the_support_polygon_fall(physics, margins):
    with np.errstate(invalid="ignore"):
        codes = _some(margins, lambda m: m < -0.5, 12, 1)
    unsupported = _some(margins, np.isnan, 4, 2)
    for c in [*codes, *unsupported]:
        assert physics.stands(decode(int(c))).fell, decode(int(c))


def test_states_with_margin_of_theorem_1_or_more_stand(physics, margins):
    with np.errstate(invalid="ignore"):
        codes = _some(margins, lambda m: m >= 4.5, 16, 3)
    for c in codes:
        pose = physics.stands(decode(int(c)))
        assert not pose.fell and pose.tilt_deg < 1.5, (decode(int(c)), pose)
        assert set(pose.feet_down) == {i + 1 for i, s in enumerate(decode(int(c))) if s}


def test_a_deficient_leg_never_touches_the_floor(physics):
    pose = physics.stands((3, 3, 3, 3, 3, 3), deficient=(6,))
    assert 6 not in pose.feet_down and not pose.fell


def test_the_tripod_walks_at_v4_in_its_phases(physics, robot):
    physics.stand((0, 5, 0, 5, 0, 5))
    a, b = (0, 5, 0, 5, 0, 5), (5, 0, 5, 0, 5, 0)
    y0 = physics.judge().position_cm[1]
    for k in range(4):
        poses = physics.play(Iteration(k + 1, 1, a, b, 4, robot.landing_rule))
        assert list(poses) == ["touchdown", "lift", "retract"] and not poses["retract"].fell
        a, b = b, a
    assert physics.judge().position_cm[1] - y0 == pytest.approx(4 * 4 * robot.unit_cm, abs=1.5)  # it advances


def test_a_diverging_simulation_is_one_line_and_a_backend_fault(robot, specs):
    import dataclasses

    hw, phys = specs
    # gains and a time step far past stability: it diverges whatever the seeded indefiniteness draws (milder
    # values diverged for most seeds only, and the test failed on the others); switches that never close, so a
    # body slammed onto them does not end the settle before the simulation blows up
    wild = dataclasses.replace(phys, timestep_s=0.05, armature_kgm2=0.0, stall_torque_nm=1e4, saturation_rad=1e-3,
                               no_load_speed_rad_s=1e3, switch_force_n=1e12)
    with pytest.raises(PhysicsDiverged, match="diverged"):
        PhysicsRobot(robot, hw, wild, seed=0).stands((3, 3, 3, 0, 0, 5))
    backend = MujocoBackend(robot, hw, wild, seed=0)
    with pytest.raises(BackendFault) as err:
        backend.start((3, 3, 3, 0, 0, 5))
        backend.execute(Iteration(1, 1, (3, 3, 3, 0, 0, 5), (4, 4, 4, 0, 0, 0), 1, robot.landing_rule))
    assert "\n" not in str(err.value) and "physics robot" in str(err.value)


def test_the_indefiniteness_is_seeded(robot, specs):
    hw, phys = specs
    a, b, c = (PhysicsRobot(robot, hw, phys, seed=s) for s in (5, 5, 6))
    draws = []
    for r in (a, b, c):
        r.stand((3, 3, 3, 3, 3, 3))
        r.perturb()
        mujoco.mj_forward(r.model, r.data)
        draws.append(r.data.xipos[r._body] - r.data.xpos[r._body])  # where the dynamics put the centre of mass
    assert np.array_equal(draws[0], draws[1]) and not np.array_equal(draws[0], draws[2])
    assert 0 < np.abs(draws[0][:2]).max() < 5 * phys.com_sd_m and draws[0][2] == pytest.approx(0)
