"""Foot targets of the leg-states and the servo pulses that reach them.

A support position s (1..5) is on the ground (z = -standing height) at the leg's stroke line
x = x_cm and y = y_mid + (3 - s) * unit (the stability geometry of the robot spec). The return
position 0 is lifted by the step height above the stroke middle. Swing points are lifted by the
step height above a support position.
"""

from __future__ import annotations

from typing import Mapping

from fggrl.hardware.kinematics import ReachError, forward, inverse
from fggrl.hardware.spec import JOINTS, Hardware
from fggrl.model.geometry import STROKE_MIDDLE_POSITION, Robot
from fggrl.model.state import RETURN, SUPPORT_POSITIONS

Foot = tuple[float, float, float]


def ground_target(robot: Robot, hw: Hardware, leg: int, s: int, lift_cm: float = 0.0) -> Foot:
    """The foot at support position ``s`` (1..5), ``lift_cm`` above the ground."""
    lg = robot.leg(leg)
    return (lg.x_cm, robot.foot_y(lg, s), -hw.standing_height_cm + lift_cm)


def air_target(robot: Robot, hw: Hardware, leg: int, s: int) -> Foot:
    """The foot a step height above support position ``s``; above the stroke middle for s = 0."""
    return ground_target(robot, hw, leg, s if s != RETURN else STROKE_MIDDLE_POSITION, hw.step_height_cm)


def foot_target(robot: Robot, hw: Hardware, leg: int, s: int, lift_cm: float = 0.0) -> Foot:
    """Where the foot of a leg in leg-state ``s`` stands: the return position or a support position."""
    return air_target(robot, hw, leg, RETURN) if s == RETURN else ground_target(robot, hw, leg, s, lift_cm)


def leg_pulses(hw: Hardware, leg: int, foot: Foot) -> dict[int, int]:
    """Pulses (channel -> µs) that put the foot of ``leg`` at ``foot``; ReachError beyond any limit."""
    lh = hw.leg(leg)
    out = {}
    for name, servo, angle in zip(JOINTS, lh.servos, inverse(lh, foot)):
        p = round(servo.pulse(angle))
        if not servo.min_us <= p <= servo.max_us:
            raise ReachError(leg, foot, f"{name} needs {p} us, beyond channel {servo.channel}'s limits "
                                        f"{servo.min_us}..{servo.max_us} us")
        out[servo.channel] = p
    return out


def pose_pulses(hw: Hardware, feet: Mapping[int, Foot]) -> dict[int, int]:
    """Pulses of every leg in ``feet`` (leg number -> foot target)."""
    out: dict[int, int] = {}
    for leg, foot in feet.items():
        out.update(leg_pulses(hw, leg, foot))
    return out


def state_feet(robot: Robot, hw: Hardware, legs, lift_cm: float = 0.0) -> dict[int, Foot]:
    """Foot targets of a whole state (six leg-states)."""
    return {i + 1: foot_target(robot, hw, i + 1, s, lift_cm) for i, s in enumerate(legs)}


def foot_from_pulses(hw: Hardware, leg: int, pulses: Mapping[int, float]) -> Foot | None:
    """Forward kinematics from the servos' pulses; None if a servo of the leg has no pulse (off)."""
    lh = hw.leg(leg)
    angles = []
    for servo in lh.servos:
        p = pulses.get(servo.channel)
        if not p:
            return None
        angles.append(servo.angle(p))
    return forward(lh, angles)


def check_reach(robot: Robot, hw: Hardware) -> list[str]:
    """Every foot target of the stepping model a leg cannot reach within its joint and pulse limits.

    Covers each support position on the ground, the swing point above it, the return position
    and the stand-up poses' lifted support positions. Empty when the specs agree.
    """
    problems = []
    lifts = sorted({p.lift_cm for p in hw.stand_up if p.lift_cm})
    for lg in robot.legs:
        targets = [(f"support position {s}", ground_target(robot, hw, lg.number, s)) for s in SUPPORT_POSITIONS]
        targets += [(f"swing point above position {s}", air_target(robot, hw, lg.number, s)) for s in SUPPORT_POSITIONS]
        targets.append(("return position 0", air_target(robot, hw, lg.number, RETURN)))
        targets += [(f"stand-up position {s} lifted {h:g} cm", ground_target(robot, hw, lg.number, s, h))
                    for h in lifts for s in SUPPORT_POSITIONS]
        for what, foot in targets:
            try:
                leg_pulses(hw, lg.number, foot)
            except ReachError as exc:
                x, y, z = foot
                problems.append(f"leg {lg.number} ({lg.name}) {what} at ({x:.2f}, {y:.2f}, {z:.2f}) cm: {exc.problem}")
    return problems


__all__ = ["ground_target", "air_target", "foot_target", "leg_pulses", "pose_pulses", "state_feet",
           "foot_from_pulses", "check_reach"]
