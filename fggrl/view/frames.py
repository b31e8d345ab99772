"""The robot's frames and leg points for each leg-state, from the hardware spec's kinematics (metres).

Axes are those of ROS REP 103, which Foxglove and robot descriptions use: x forward, y left, z up.
Frames: ``world`` (the ground at z = 0, the robot walking along +x) -> ``body`` (the hip plane,
origin at the centre of gravity, as in the hardware spec) -> ``legN_hip`` (fixed: the mount, x
along the mount's heading; on /tf_static) -> ``legN_coxa`` (turned by the coxa angle) ->
``legN_femur`` (pitched by the femur angle) -> ``legN_tibia`` (pitched by the tibia angle) ->
``legN_foot``. A leg-state's foot target is fggrl.hardware.poses.foot_target; its joint angles are the
inverse kinematics of that target.

The paper's table coordinates (section 2, Fig. 3 and Theorem 1: y forward along the centre line),
as fggrl.model.geometry and the hardware spec use them, put x to the right and y forward;
``from_paper_table`` is the one place where those coordinates become REP 103's.

When a leg cannot reach a target (a robot spec the hardware spec was not made for), that leg is
drawn straight from hip to foot: ``legN_hip`` -> ``legN_coxa`` (unturned) -> ``legN_foot``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from fggrl.hardware.kinematics import ReachError, inverse
from fggrl.hardware.poses import foot_target
from fggrl.hardware.spec import Hardware
from fggrl.model.geometry import Robot
from fggrl.view.messages import IDENTITY, about, tail, transform, vector

CM = 0.01  # metres per cm


# --- the paper's table coordinates -> REP 103 -------------------------------------------------------
# The paper's table frame (section 2, Fig. 3; fggrl.model.geometry, the hardware spec): x to the right,
# y forward, z up. REP 103: x forward, y left, z up. The same turn of -90 degrees about z, for points
# and for headings.
PAPER_TABLE_TURN = -math.pi / 2


def from_paper_table(p) -> tuple[float, float, float]:
    """A point (or vector) in the paper's table frame, in REP 103 axes (same unit)."""
    return (p[1], -p[0], p[2])


def heading_from_paper_table(angle: float) -> float:
    """A heading about z (rad, counter-clockwise from the paper's +x), counter-clockwise from REP 103's +x."""
    return angle + PAPER_TABLE_TURN

Link = tuple[str, str, dict, dict]  # parent frame, child frame, translation, rotation


@dataclass(frozen=True)
class LegPose:
    links: tuple[Link, ...]  # from body to the foot
    points: tuple[tuple[float, float, float], ...]  # hip, joints..., foot in the body frame, metres
    foot: tuple[float, float, float]  # the foot in the body frame, metres
    tails: tuple[tuple[str, str], ...]  # (child frame, its FrameTransform's JSON tail) of each link, for /tf


def _pose(links: tuple[Link, ...], points) -> LegPose:
    """A leg's pose from its moving links and its points in the paper's table frame (cm)."""
    tails = tuple((child, tail(transform(0, parent, child, tr, rot))) for parent, child, tr, rot in links)
    points = tuple(_m(from_paper_table(p)) for p in points)
    return LegPose(links, points, points[-1], tails)


class RobotFrames:
    """Leg poses of ``robot`` (stability geometry) on ``hardware`` (links, mounts), by (leg, leg-state)."""

    def __init__(self, robot: Robot, hardware: Hardware):
        self.robot, self.hw = robot, hardware
        self.height = hardware.standing_height_cm * CM
        hips = [from_paper_table(lg.mount) for lg in hardware.legs]
        forward, side = [h[0] for h in hips], [abs(h[1]) for h in hips]
        self.body_size = ((max(forward) - min(forward)) * CM + 0.04, 2 * max(side) * CM, 0.02)  # joins the hips
        self.span = max(self.body_size[0], self.body_size[1])  # the robot's size, for the axes drawn
        self.static_links: tuple[Link, ...] = tuple(
            ("body", f"leg{lg.number}_hip", vector(*(h * CM for h in hip)), about("z", heading_from_paper_table(lg.yaw)))
            for lg, hip in zip(hardware.legs, hips))  # where each leg is mounted: fixed, on /tf_static
        self.leg_pose = lru_cache(maxsize=None)(self._leg_pose)

    def _leg_pose(self, leg: int, s: int) -> LegPose:
        lh = self.hw.leg(leg)
        foot = foot_target(self.robot, self.hw, leg, s)
        try:
            angles = inverse(lh, foot)
        except ReachError:
            name = f"leg{leg}"
            c, s = math.cos(lh.yaw), math.sin(lh.yaw)  # the hip to the foot, in the hip frame (x along the mount)
            dx, dy, dz = ((f - h) * CM for f, h in zip(foot, lh.mount))
            links = ((f"{name}_hip", f"{name}_coxa", vector(0, 0, 0), IDENTITY),
                     (f"{name}_coxa", f"{name}_foot", vector(c * dx + s * dy, c * dy - s * dx, dz), IDENTITY))
            return _pose(links, (lh.mount, foot))
        return self.from_angles(leg, angles)

    def from_angles(self, leg: int, angles) -> LegPose:
        """The pose of ``leg`` at joint ``angles`` (coxa, femur, tibia, rad): forward kinematics, joint by joint,
        in the paper's table frame, as the hardware spec gives the mounts."""
        lh = self.hw.leg(leg)
        coxa, femur, tibia = angles
        hip, name = lh.mount, f"leg{leg}"
        heading = lh.yaw + coxa
        c, s = math.cos(heading), math.sin(heading)

        def out(r: float, z: float, base):  # r outward along the heading, z up, from ``base`` (cm)
            return (base[0] + c * r, base[1] + s * r, base[2] + z)

        femur_joint = out(lh.coxa_cm, 0.0, hip)
        knee = out(lh.femur_cm * math.cos(femur), lh.femur_cm * math.sin(femur), femur_joint)
        tip = out(lh.tibia_cm * math.cos(femur + tibia), lh.tibia_cm * math.sin(femur + tibia), knee)
        # a pitch up by angle a about the leg's y axis is a rotation by -a (x outward, z up)
        links = ((f"{name}_hip", f"{name}_coxa", vector(0, 0, 0), about("z", coxa)),
                 (f"{name}_coxa", f"{name}_femur", vector(lh.coxa_cm * CM, 0, 0), about("y", -femur)),
                 (f"{name}_femur", f"{name}_tibia", vector(lh.femur_cm * CM, 0, 0), about("y", -tibia)),
                 (f"{name}_tibia", f"{name}_foot", vector(lh.tibia_cm * CM, 0, 0), IDENTITY))
        return _pose(links, (hip, femur_joint, knee, tip))


def _m(p) -> tuple[float, float, float]:
    return (p[0] * CM, p[1] * CM, p[2] * CM)
