"""Three-joint leg kinematics: coxa yaw, femur pitch, tibia pitch (body frame, cm, radians).

Body frame: x lateral (left < 0 < right), y forward, z up; the hips lie in the plane z = mount z.
Inverse kinematics takes the knee-up solution (tibia folded down, tibia angle < 0).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from fggrl.errors import FggrlError
from fggrl.hardware.spec import JOINTS, LegHardware

EPS = 1e-9


class ReachError(FggrlError):
    """A foot target a leg cannot reach (too far, too close, or beyond a joint or pulse limit)."""

    def __init__(self, leg: int, target, problem: str):
        self.leg, self.target, self.problem = leg, tuple(target), problem
        x, y, z = self.target
        super().__init__(f"leg {leg}: foot target ({x:.2f}, {y:.2f}, {z:.2f}) cm is out of reach: {problem}")


class JointAngles(NamedTuple):
    coxa: float
    femur: float
    tibia: float


def inverse(leg: LegHardware, foot) -> JointAngles:
    """Joint angles that put the foot of ``leg`` at ``foot`` (x, y, z); ReachError if none within limits."""
    mx, my, mz = leg.mount
    dx, dy, dz = foot[0] - mx, foot[1] - my, foot[2] - mz
    c, s = math.cos(leg.yaw), math.sin(leg.yaw)
    u, w = c * dx + s * dy, -s * dx + c * dy  # outward and sideways in the leg's frame
    rho = math.hypot(u, w)
    if rho < EPS:
        raise ReachError(leg.number, foot, "the target is on the coxa axis")
    coxa = math.atan2(w, u)
    r = rho - leg.coxa_cm  # horizontal distance from the femur joint
    l2, l3 = leg.femur_cm, leg.tibia_cm
    d = math.hypot(r, dz)
    if d > l2 + l3 + EPS:
        raise ReachError(leg.number, foot, f"{d:.2f} cm from the femur joint, the leg reaches {l2 + l3:.2f} cm")
    if d < abs(l2 - l3) - EPS or d < EPS:
        raise ReachError(leg.number, foot, f"{d:.2f} cm from the femur joint, the leg folds to {abs(l2 - l3):.2f} cm")
    femur = math.atan2(dz, r) + math.acos(_clamp((l2 * l2 + d * d - l3 * l3) / (2 * l2 * d)))
    tibia = math.acos(_clamp((l2 * l2 + l3 * l3 - d * d) / (2 * l2 * l3))) - math.pi
    angles = JointAngles(coxa, femur, tibia)
    problem = limit_problem(leg, angles)
    if problem:
        raise ReachError(leg.number, foot, problem)
    return angles


def forward(leg: LegHardware, angles) -> tuple[float, float, float]:
    """Foot position (x, y, z) of ``leg`` at joint ``angles`` (coxa, femur, tibia)."""
    coxa, femur, tibia = angles
    r = leg.coxa_cm + leg.femur_cm * math.cos(femur) + leg.tibia_cm * math.cos(femur + tibia)
    z = leg.femur_cm * math.sin(femur) + leg.tibia_cm * math.sin(femur + tibia)
    u, w = r * math.cos(coxa), r * math.sin(coxa)
    c, s = math.cos(leg.yaw), math.sin(leg.yaw)
    mx, my, mz = leg.mount
    return (mx + c * u - s * w, my + s * u + c * w, mz + z)


def limit_problem(leg: LegHardware, angles) -> str | None:
    """Which joint is beyond its limits, or None."""
    for name, a, (lo, hi) in zip(JOINTS, angles, leg.limits):
        if not lo - EPS <= a <= hi + EPS:
            return (f"{name} {math.degrees(a):.1f} deg beyond its limits "
                    f"{math.degrees(lo):.0f}..{math.degrees(hi):.0f} deg")
    return None


def _clamp(v: float) -> float:
    return max(-1.0, min(1.0, v))


__all__ = ["ReachError", "JointAngles", "inverse", "forward", "limit_problem"]
