"""A MuJoCo hexapod that stands in leg-states, moves its feet like the serial robot, and says whether it fell.

The feet go where the serial robot puts them (fggrl.hardware.poses: the same foot targets and the
same inverse kinematics), and each move is a linear ramp of the joint targets over the move's time,
as the SSC-32 interpolates a group move, updated once per servo frame. A deficient leg is held in the
return position whatever it is commanded (it never supports, section 5). A move lasts its commanded
time, and longer if the servos need it: it ends when every moved joint is within the servo's
proportional band of its target (the servo's torque and speed limits, fggrl.physics.mjcf), at most
the serial robot's move timeout. ``stand`` puts the robot directly in a state (the tuck / place / push
of the real stand-up is not simulated).

Falls are sensed as the robot senses them (``fall_criterion``, the spec's ``fall_rule``): the body's
switches are touch sensors on the rollers of levers beneath the body, latched (as the SSC-32's AL..DL
inputs latch a closure), so a switch closed at any moment of an iteration is a fall (``switch``, the
only criterion of the paper's robot and of the rule ``switch``); under the rule ``sensors``, after the
settle a body resting on the foot of a leg that should be lifted (``lifted_foot``: a foot's touch
sensor) or tilted past the spec's limit (``tilt``) has fallen too. Each fall records the criterion that
decided it, the first of these that holds.
The settle ends early once the body has come to rest (turning slower than ``physics.rest_deg_s``, and
not speeding up by that much within a servo frame, its centre moving and speeding up no more than its
ends would at that rate, at two frames in a row); the simulated clock still counts the whole settle.

Each iteration the body's centre of mass may be moved by a seeded draw (the spec's indefiniteness);
a randomised robot (fggrl.physics.variation) adds its servo offsets to every target and redraws each
servo's backlash at each stand and each iteration. A simulation that diverges (NaN, a reset for a bad
acceleration) raises PhysicsDiverged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Mapping

import mujoco
import numpy as np

from fggrl.backends.base import Iteration
from fggrl.errors import FggrlError
from fggrl.hardware.kinematics import inverse
from fggrl.hardware.poses import Foot, air_target, foot_target, ground_target
from fggrl.hardware.spec import JOINTS, Hardware
from fggrl.model.geometry import Robot
from fggrl.model.state import RETURN
from fggrl.physics.mjcf import hip_height_m, joint_name, mjcf, switch_name
from fggrl.physics.spec import FallRule, Physics
from fggrl.physics.variation import NOMINAL, Variation

SERVO_FRAME_S = 0.020  # hobby servos take a new pulse every 20 ms (50 Hz): the target's update period
CM = 0.01
INDEFINITENESS_STREAM = 0x9E  # spawn key of the indefiniteness's random stream (any fixed number)


class PhysicsDiverged(FggrlError):
    """The simulation blew up (NaN or an exploding contact): the run stops safely."""


class FallCriterion(StrEnum):
    """What decided a fall, in the order the rule tries them."""

    SWITCH = "switch"  # a body switch closed (the paper's robot senses a fall so, section 7)
    LIFTED_FOOT = "lifted_foot"  # after the settle: the body rests on the foot of a leg that should be lifted
    TILT = "tilt"  # after the settle: the body tilted past physics.tilt_limit_deg


def fall_criterion(switch_closed: bool, settled: bool, tilt_rad: float, tilt_limit_rad: float,
                   feet_down, supporting, rule: FallRule = FallRule.SENSORS) -> FallCriterion | None:
    """The fall rule: a body switch closed at any moment; with ``FallRule.SENSORS``, after the settle also a foot
    down that should be lifted, or a tilt past the limit. The first criterion that holds, or None (it stands).
    ``FallRule.SWITCH`` is the paper's robot's own sense (section 7: "when one of these switches is closed, the
    robot is considered to fall down")."""
    if switch_closed:
        return FallCriterion.SWITCH
    if not settled or rule is FallRule.SWITCH:
        return None
    if set(feet_down) - set(supporting):
        return FallCriterion.LIFTED_FOOT
    if tilt_rad > tilt_limit_rad:
        return FallCriterion.TILT
    return None


@dataclass(frozen=True)
class Pose:
    """What the physics shows at one instant."""

    position_cm: tuple[float, float, float]  # body origin in the world (floor z = 0)
    tilt_deg: float  # angle between the body's z axis and the floor's normal
    feet_down: tuple[int, ...]  # legs whose foot's touch sensor reads a force
    switches: tuple[int, ...]  # body switches closed (latched) since the iteration began, 1.. in spec order
    fell_by: FallCriterion | None  # what decided the fall; None: no fall
    time_s: float = 0.0  # simulated time since the robot last stood up

    @property
    def fell(self) -> bool:
        return self.fell_by is not None

    @property
    def body_down(self) -> bool:
        return bool(self.switches)

    def message(self) -> dict:
        return {"position_cm": list(self.position_cm), "tilt_deg": self.tilt_deg,
                "feet_down": list(self.feet_down), "switches": list(self.switches), "body_down": self.body_down,
                "fell": self.fell, "fell_by": None if self.fell_by is None else str(self.fell_by)}


class PhysicsRobot:
    """One MuJoCo hexapod of ``hw`` and ``phys``; the foot targets of ``robot``'s stability geometry."""

    def __init__(self, robot: Robot, hw: Hardware, phys: Physics, seed=None, variation: Variation = NOMINAL):
        self.robot, self.hw, self.phys, self.variation = robot, hw, phys, variation
        self.rng = np.random.default_rng(_stream(seed))
        mujoco.set_mju_user_warning(_remember_warning)  # MuJoCo's warnings go into PhysicsDiverged, not stderr
        self.xml = mjcf(hw, phys, robot.name, variation)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._qadr = np.array([[m.jnt_qposadr[m.joint(joint_name(n, j)).id] for j in JOINTS] for n in range(1, 7)])
        self._act = np.array([[m.actuator(joint_name(n, j)).id for j in JOINTS] for n in range(1, 7)])
        self._switch = np.array([m.sensor_adr[m.sensor(switch_name(k)).id] for k in range(1, len(phys.switches_m) + 1)])
        self._foot = np.array([m.sensor_adr[m.sensor(f"foot{n}").id] for n in range(1, 7)])
        self._frame = max(1, round(SERVO_FRAME_S / phys.timestep_s))
        self._angles: dict[tuple[int, Foot], np.ndarray] = {}
        self.deficient: tuple[int, ...] = ()
        self.locked: dict[int, int] = {}  # leg -> the support position its foot is locked at (planted, dragged)
        self.energy_j: float | None = None  # with a number: the servos' work is metered into it (fggrl.physics.gaits)
        self.on_steps = None  # called with the number of steps after each run of them (fggrl.physics.render)
        self._dof = np.array([[m.jnt_dofadr[m.joint(joint_name(n, j)).id] for j in JOINTS] for n in range(1, 7)]).ravel()
        self._acts = self._act.ravel()
        self.time_s = 0.0
        self.latched: set[int] = set()  # switches closed since the iteration (or the stand) began
        self._body = m.body("body").id
        self._com = m.body_ipos[self._body].copy()
        if any(variation.com_offset_m):  # the centre of mass as built (fggrl.physics.variation)
            self._com = self._com + (*variation.com_offset_m, 0.0)
            m.body_ipos[self._body] = self._com
            m.body_sameframe[self._body] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE  # else ipos is skipped
        force = np.full(len(phys.switches_m), phys.switch_force_n)
        if variation.switch_force_scale:
            force = force * np.array(variation.switch_force_scale[:len(force)])
        self._switch_force = force  # each switch closes from its own operating force
        self._latency = round(variation.latency_s / phys.timestep_s)  # steps before a commanded move starts
        self._offset = np.array(variation.servo_offset_rad)  # (leg, joint): the servo's zero is off by this
        self._play = np.zeros((6, 3))  # where each gear rests within its backlash now
        self._nominal = variation.nominal

    def reseed(self, seed: np.random.SeedSequence) -> None:
        """Draw the indefiniteness and the backlash from ``seed`` from now on."""
        self.rng = np.random.default_rng(seed)

    # ----- where the feet go

    def angles(self, leg: int, foot: Foot) -> np.ndarray:
        """Joint angles of ``leg`` with its foot at ``foot`` (the serial robot's inverse kinematics)."""
        key = (leg, foot)
        if key not in self._angles:
            self._angles[key] = np.array(inverse(self.hw.leg(leg), foot))
        return self._angles[key]

    def _held(self, leg: int, foot: Foot) -> Foot:
        """Where ``leg``'s foot goes when commanded ``foot``: a deficient leg is held in the return position, a
        locked one at its support position relative to the body (as ``benchmark faults --locked`` models it:
        planted, dragged along, still bearing weight)."""
        if leg in self.locked:
            return ground_target(self.robot, self.hw, leg, self.locked[leg])
        return air_target(self.robot, self.hw, leg, RETURN) if leg in self.deficient else foot

    # ----- life cycle

    def stand(self, legs, deficient=(), locked: Mapping[int, int] | None = None) -> None:
        """Put the robot at rest, level, in state ``legs``: supporting feet on the floor, the others lifted
        (the lowest supporting foot just touching it: a randomised robot's legs are not the spec's); ``locked``
        legs (leg -> support position) stay there whatever they are commanded."""
        self.deficient = tuple(deficient)
        if locked is not None:
            self.locked = dict(locked)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        _LAST_WARNING[0] = ""
        self._draw_play()
        d.qpos[:7] = (0.0, 0.0, hip_height_m(self.hw, self.phys), 1.0, 0.0, 0.0, 0.0)
        for leg, s in enumerate(legs, start=1):
            q = self._servo(leg, self.angles(leg, self._held(leg, foot_target(self.robot, self.hw, leg, s))))
            d.qpos[self._qadr[leg - 1]] = q
            d.ctrl[self._act[leg - 1]] = q
        mujoco.mj_forward(m, d)
        if not self._nominal:
            feet = [d.site_xpos[m.site(f"foot{n}").id][2] for n in self.supporting(legs)]
            if feet:
                d.qpos[2] -= min(feet) - self.phys.foot_radius_m
                mujoco.mj_forward(m, d)
        self.time_s = 0.0
        self.latched = set()

    def stand_up(self, legs, deficient=()) -> list[Pose]:
        """The hardware spec's stand-up sequence (``[[stand_up]]``: tuck, place, push), simulated from wherever the
        robot is, then the feet on state ``legs``; the pose after each (its switches: those closed during it).
        The tuck lets the body down onto its switches; the serial robot's stand-up (fggrl.backends.serial)."""
        from fggrl.hardware.poses import state_feet

        self.deficient = tuple(deficient)
        poses = []
        for pose in self.hw.stand_up:
            self.latched = set()
            target = tuple(legs) if pose.state is None else pose.state
            self.move(state_feet(self.robot, self.hw, target, pose.lift_cm), pose.ms / 1000, watch=False)
            poses.append(self.judge())
        self.latched = set()
        self.move(state_feet(self.robot, self.hw, tuple(legs)), self.hw.moves.touchdown_ms / 1000, watch=False)
        self.settle(self.phys.settle_s)
        poses.append(self.judge(self.supporting(legs)))
        self.latched = set()
        return poses

    def _servo(self, leg: int, q: np.ndarray) -> np.ndarray:
        """Where the servos of ``leg`` put its joints when commanded ``q``: their offsets and backlash."""
        return q if self._nominal else q + self._offset[leg - 1] + self._play[leg - 1]

    def _draw_play(self) -> None:
        """Where each servo stops now: anywhere within its backlash and within its deadband."""
        b = np.array(self.variation.backlash_rad)
        db = np.array(self.variation.deadband_rad)
        play = np.zeros((6, 3))
        if b.any():
            play = self.rng.uniform(-b / 2, b / 2)
        if db.any():  # added to this draw, never to the last one (that would be a random walk)
            play = play + self.rng.uniform(-db / 2, db / 2)
        self._play = play

    def move(self, feet: Mapping[int, Foot], seconds: float, watch: bool = True) -> bool:
        """Ramp the joint targets of the legs in ``feet`` to their foot targets over ``seconds``, then wait
        until the servos are there (each joint within the servo's proportional band of its target), at most
        the serial robot's move timeout. False if a body switch closed (the iteration stops: a fall); with
        ``watch`` False the switches are latched but the move goes on (the stand-up, which lets the body
        down onto them)."""
        d = self.data
        legs = [leg for leg in feet]
        acts = self._act[[leg - 1 for leg in legs]]
        qadr = self._qadr[[leg - 1 for leg in legs]]
        start = d.ctrl[acts].copy()
        goal = np.array([self._servo(leg, self.angles(leg, self._held(leg, feet[leg]))) for leg in legs])
        frames = max(1, round(seconds / (self._frame * self.phys.timestep_s)))
        if self._latency and not self._step(self._latency) and watch:  # the command reaches the servos late
            return False
        for k in range(1, frames + 1):
            d.ctrl[acts] = start + (goal - start) * (k / frames)
            if not self._step(self._frame) and watch:
                return False
        waited = 0.0
        while (np.abs(d.qpos[qadr] - goal) > self.phys.saturation_rad).any() and \
                waited < self.hw.serial.move_timeout_ms / 1000:
            if not self._step(self._frame) and watch:
                return False
            waited += self._frame * self.phys.timestep_s
        return True

    def settle(self, seconds: float, watch: bool = True) -> bool:
        """Hold every target for ``seconds`` (checked once per servo frame), or until the body is at rest: at two
        frames in a row turning slower than physics.rest_deg_s and not speeding up by as much within a frame (a
        rocking body at the end of its swing turns slowly but accelerates), and moving no faster than its ends
        would if it turned so (a body dropping level does not turn); the clock counts the whole settle.
        False if a body switch closed (with ``watch`` False it goes on: a clip of a fall)."""
        n = max(1, round(seconds / self.phys.timestep_s))
        rest, still = self.phys.rest_rad_s, 0
        reach = max(self.phys.body_size_m) / 2  # a point this far from the centre turns at rest * reach
        d = self.data
        for k in range(0, n, self._frame):
            if not self._step(min(self._frame, n - k)) and watch:
                return False
            turning = max(np.abs(d.qvel[3:6]).max(), np.abs(d.qacc[3:6]).max() * SERVO_FRAME_S,
                          (np.abs(d.qvel[:3]).max() + np.abs(d.qacc[:3]).max() * SERVO_FRAME_S) / reach)
            still = still + 1 if turning < rest else 0
            if still >= 2:
                self.time_s += (n - k - min(self._frame, n - k)) * self.model.opt.timestep
                return True
        return True

    def _step(self, n: int) -> bool:
        """``n`` time steps; False if a body switch is closed after them (latched until the next iteration)."""
        m, d = self.model, self.data
        if self.energy_j is None:
            mujoco.mj_step(m, d, n)
        else:  # the servos' work, |torque x joint speed| dt, their torque net of the motor's back-EMF line
            dt, acts, dof = m.opt.timestep, self._acts, self._dof
            for _ in range(n):
                mujoco.mj_step(m, d)
                torque = d.actuator_force[acts] + d.qfrc_passive[dof]
                self.energy_j += float(np.abs(torque * d.qvel[dof]).sum()) * dt
        self.time_s += n * m.opt.timestep
        if self.on_steps is not None:
            self.on_steps(n)
        bad = d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
        if bad or not np.isfinite(d.qpos).all():
            what = _LAST_WARNING[0] or ("NaN or Inf in the accelerations" if bad else "NaN in the positions")
            raise PhysicsDiverged(f"the physics diverged within t = {self.time_s:.3f} s ({what.rstrip('. ')}; "
                                  f"time step {m.opt.timestep * 1000:g} ms too large, or the spec's masses or gains?)")
        closed = d.sensordata[self._switch] >= self._switch_force
        if closed.any():
            self.latched.update(int(k) + 1 for k in np.flatnonzero(closed))
            return False
        return True

    # ----- what happened

    def judge(self, supporting=None) -> Pose:
        """The pose now, from the sensors: the switches latched since the iteration began, the feet whose touch
        sensor reads a force, the body's tilt; the fall rule with the settled rule's criteria when the robot
        has settled (``supporting`` given: the legs that should stand)."""
        d = self.data
        feet = tuple(n for n, f in enumerate(d.sensordata[self._foot], start=1) if f > 0.0)
        zz = d.xmat[self._body][8]  # the body's z axis . the floor's normal (world z)
        tilt = math.acos(max(-1.0, min(1.0, zz)))
        settled = supporting is not None
        by = fall_criterion(bool(self.latched), settled, tilt, self.phys.tilt_limit_rad, feet,
                            supporting if settled else (), self.phys.fall_rule)
        x, y, z = (float(v) / CM for v in d.qpos[:3])
        return Pose((round(x, 3), round(y, 3), round(z, 3)), round(math.degrees(tilt), 3), feet,
                    tuple(sorted(self.latched)), by, round(self.time_s, 6))

    def stands(self, legs, deficient=(), seconds: float | None = None) -> Pose:
        """The stand-and-settle probe: stand in ``legs``, leave it alone, judge."""
        self.stand(legs, deficient)
        self.settle(self.phys.settle_s if seconds is None else seconds)
        return self.judge(self.supporting(legs))

    def supporting(self, legs) -> tuple[int, ...]:
        """Legs that stand in ``legs``: a support position, and not deficient; a locked leg always."""
        return tuple(i for i, s in enumerate(legs, start=1)
                     if i in self.locked or (s != RETURN and i not in self.deficient))

    def perturb(self) -> None:
        """Move the body's centre of mass by a seeded draw of the spec's indefiniteness (none when it is 0);
        a randomised robot's gears settle anew within their backlash."""
        self._draw_play()
        if self.phys.com_sd_m > 0:
            dx, dy = self.rng.normal(0.0, self.phys.com_sd_m, 2)
            self.model.body_ipos[self._body] = self._com + (dx, dy, 0.0)
            self.model.body_sameframe[self._body] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE  # else ipos is skipped

    def play(self, it: Iteration) -> dict[str, Pose]:
        """Carry out one iteration in the phases of section 5.1, as the serial robot does; the pose after each,
        stamped with the simulated time at the end of its phase.

        Landing legs swing above their touchdown position and lower onto it; lifting legs rise; then the
        supporting legs retract v units together (in straight pieces) while the lifted legs travel to the
        return position, and the robot is left to settle. A body switch closing at any moment is a fall; a
        tilt past the limit or a lifted leg's foot on the floor is one only after the settle (quasi-static
        stability, section 5.1: a statically unstable instant in the middle of an iteration is
        compensated). The iteration stops at the first fall.
        """
        mv, r, hw = self.hw.moves, self.robot, self.hw
        touched, lifted, final = it.phase_states()
        self.perturb()
        self.latched = set()
        poses: dict[str, Pose] = {}

        def moved(*moves) -> bool:
            return all(self.move(feet, seconds) for feet, seconds in moves)

        def done(phase: str) -> bool:
            poses[phase] = self.judge()
            return poses[phase].fell

        if it.landing_legs:
            moved(({leg: air_target(r, hw, leg, touched[leg - 1]) for leg in it.landing_legs}, mv.swing_ms / 1000),
                  ({leg: ground_target(r, hw, leg, touched[leg - 1]) for leg in it.landing_legs},
                   mv.touchdown_ms / 1000))
        if done("touchdown"):
            return poses
        if it.lifting_legs:
            self.move({leg: air_target(r, hw, leg, it.before[leg - 1]) for leg in it.lifting_legs}, mv.lift_ms / 1000)
        if done("lift"):
            return poses
        start = {leg: ground_target(r, hw, leg, lifted[leg - 1]) for leg in range(1, 7) if final[leg - 1] != RETURN}
        end = {leg: ground_target(r, hw, leg, final[leg - 1]) for leg in start}
        for leg in it.lifting_legs:
            start[leg], end[leg] = air_target(r, hw, leg, it.before[leg - 1]), air_target(r, hw, leg, RETURN)
        pieces = max(1, it.v) * mv.retract_pieces_per_unit
        if moved(*[({leg: _lerp(start[leg], end[leg], k / pieces) for leg in start}, mv.retract_ms / 1000 / pieces)
                   for k in range(1, pieces + 1)]):
            self.settle(self.phys.settle_s)
        poses["retract"] = self.judge(self.supporting(final))
        return poses

    def foot_positions_cm(self) -> dict[int, tuple[float, float, float]]:
        """Each foot's centre in the body frame, cm (MuJoCo's forward kinematics)."""
        d, m = self.data, self.model
        b = m.body("body").id
        R, p = d.xmat[b].reshape(3, 3), d.xpos[b]
        return {n: tuple(float(v) / CM for v in R.T @ (d.site_xpos[m.site(f"foot{n}").id] - p)) for n in range(1, 7)}


_LAST_WARNING: list[str] = [""]


def _remember_warning(text: str) -> None:
    _LAST_WARNING[0] = " ".join(str(text).split())


def _stream(seed) -> np.random.SeedSequence:
    """The indefiniteness's own stream of a run seed, independent of the learning's draws from that seed."""
    if isinstance(seed, np.random.SeedSequence):
        return np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, INDEFINITENESS_STREAM))
    return np.random.SeedSequence(seed, spawn_key=(INDEFINITENESS_STREAM,))


def _lerp(a: Foot, b: Foot, t: float) -> Foot:
    return tuple(x + (y - x) * t for x, y in zip(a, b))


__all__ = ["PhysicsRobot", "PhysicsDiverged", "Pose", "FallCriterion", "fall_criterion"]
