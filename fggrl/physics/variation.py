"""A randomised robot: the robot as built, drawn within the spec's tolerances (``[physics.tolerances]``).

A real robot is not its spec: its links are cut to a tolerance, its masses are estimates, its feet grip
the floor more or less, each servo's zero was set by hand and its gears have play, and the floor is not
quite level. A ``Variation`` holds one such robot's departures from the spec, each drawn uniformly within
+- its tolerance (a bound, not a standard deviation), once per robot:

- every link of every leg (coxa, femur, tibia) longer or shorter by up to ``link_cm``;
- every body's mass (the body, each link) scaled by up to +- ``mass_pct``;
- the feet's friction off by up to +- ``friction``;
- each servo's zero off by up to +- ``servo_offset_deg`` (a commanded angle q puts the joint at q + offset);
- each servo's backlash, a width up to ``backlash_deg``: at each stand and each iteration the gear rests
  anywhere within it (a uniform draw within +- half the width, from the run's stream);
- the floor sloped by up to ``floor_slope_deg`` in a random direction (gravity turned, the floor kept at z = 0);
- the body's centre of mass off by up to +- ``com_offset_cm`` in x and y;
- the servos' battery anywhere in ``battery_v`` (stall torque and no-load speed linear between the
  datasheet's 4.8 V and 6 V figures), and each servo's gain off by up to +- ``gain_pct``;
- each servo's deadband, a width up to ``deadband_deg``: like the backlash, where the servo stops within it
  is redrawn at each stand and iteration;
- a command latency up to ``latency_ms`` before every move starts;
- the contacts softer or harder by up to +- ``contact_softness_pct`` (MuJoCo's solref time constant and
  solimp width scaled together);
- each switch's operating force off by up to +- ``switch_force_pct``.

The controller does not know any of this: the feet are still placed by the spec's inverse kinematics.
``NOMINAL`` is the robot as specified. Robot k of a run seeded s is drawn from its own stream
(``SeedSequence(s, spawn_key=(ROBOT_STREAM, k))``), so adding robots never changes the earlier ones.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from fggrl.hardware.spec import Hardware
from fggrl.physics.spec import Tolerances

ROBOT_STREAM = 0x70B  # spawn key of the randomised robots' stream (any fixed number)


@dataclass(frozen=True)
class Variation:
    """One robot's departures from its spec (all zero: ``NOMINAL``)."""

    index: int = 0  # the robot's number within its run
    link_cm: tuple[tuple[float, float, float], ...] = ((0.0,) * 3,) * 6  # per leg: coxa, femur, tibia, cm
    mass_scale: tuple[float, ...] = (1.0,) * 19  # the body, then per leg coxa, femur, tibia
    friction: float = 0.0
    servo_offset_rad: tuple[tuple[float, float, float], ...] = ((0.0,) * 3,) * 6
    backlash_rad: tuple[tuple[float, float, float], ...] = ((0.0,) * 3,) * 6  # widths
    floor_slope_rad: float = 0.0
    floor_direction_rad: float = 0.0  # the downhill direction, from +x counter-clockwise
    com_offset_m: tuple[float, float] = (0.0, 0.0)  # the body's centre of mass, x and y
    battery_v: float | None = None  # None: the spec's servo figures (4.8 V)
    gain_scale: tuple[tuple[float, float, float], ...] = ((1.0,) * 3,) * 6  # per leg: coxa, femur, tibia
    deadband_rad: tuple[tuple[float, float, float], ...] = ((0.0,) * 3,) * 6  # widths
    latency_s: float = 0.0
    contact_scale: float = 1.0  # the contacts' time constant and width, scaled
    switch_force_scale: tuple[float, ...] = ()  # per switch (empty: the spec's force)

    @property
    def nominal(self) -> bool:
        return self == dataclasses.replace(NOMINAL, index=self.index)

    def built(self, hw: Hardware) -> Hardware:
        """``hw`` with this robot's link lengths (what the MJCF is made of; the controller keeps ``hw``)."""
        legs = tuple(dataclasses.replace(leg, coxa_cm=leg.coxa_cm + d[0], femur_cm=leg.femur_cm + d[1],
                                         tibia_cm=leg.tibia_cm + d[2])
                     for leg, d in zip(hw.legs, self.link_cm))
        return dataclasses.replace(hw, legs=legs)

    def gravity(self, g: float = 9.81) -> tuple[float, float, float]:
        """Gravity in the floor's frame: a floor sloped by ``floor_slope_rad`` downhill along its direction."""
        s, c = math.sin(self.floor_slope_rad), math.cos(self.floor_slope_rad)
        return (g * s * math.cos(self.floor_direction_rad), g * s * math.sin(self.floor_direction_rad), -g * c)

    def message(self) -> dict:
        """The drawn figures in the spec's units, for a report."""
        return {"robot": self.index, "link_cm": [list(x) for x in self.link_cm], "mass_scale": list(self.mass_scale),
                "friction": self.friction,
                "servo_offset_deg": [[math.degrees(a) for a in x] for x in self.servo_offset_rad],
                "backlash_deg": [[math.degrees(a) for a in x] for x in self.backlash_rad],
                "floor_slope_deg": math.degrees(self.floor_slope_rad),
                "floor_direction_deg": math.degrees(self.floor_direction_rad),
                "com_offset_cm": [x * 100 for x in self.com_offset_m], "battery_v": self.battery_v,
                "gain_scale": [list(x) for x in self.gain_scale],
                "deadband_deg": [[math.degrees(a) for a in x] for x in self.deadband_rad],
                "latency_ms": self.latency_s * 1000, "contact_scale": self.contact_scale,
                "switch_force_scale": list(self.switch_force_scale)}


NOMINAL = Variation()


def robot_stream(seed, index: int) -> np.random.SeedSequence:
    """The stream robot ``index`` of a run seeded ``seed`` is drawn from."""
    if isinstance(seed, np.random.SeedSequence):
        return np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, ROBOT_STREAM, index))
    return np.random.SeedSequence(seed, spawn_key=(ROBOT_STREAM, index))


def draw(tolerances: Tolerances, seed, index: int = 0, switches: int = 4) -> Variation:
    """Robot ``index`` of a run seeded ``seed``: each figure uniform within +- its tolerance (the figures added
    later are drawn after the earlier ones, so a robot's links, masses, ... stay what they were)."""
    rng = np.random.default_rng(robot_stream(seed, index))

    def within(bound: float, shape) -> np.ndarray:
        return rng.uniform(-bound, bound, shape) if bound > 0 else np.zeros(shape)

    def rows(a: np.ndarray) -> tuple:
        return tuple(tuple(float(x) for x in row) for row in a)

    t = tolerances
    link = within(t.link_m * 100, (6, 3))
    mass = 1.0 + within(t.mass_fraction, 19)
    friction = float(within(t.friction, 1)[0])
    offset = within(t.servo_offset_rad, (6, 3))
    backlash = rng.uniform(0.0, t.backlash_rad, (6, 3)) if t.backlash_rad > 0 else np.zeros((6, 3))
    slope = float(rng.uniform(0.0, t.floor_slope_rad)) if t.floor_slope_rad > 0 else 0.0
    direction = float(rng.uniform(-math.pi, math.pi))
    com = within(t.com_offset_m, 2)
    lo, hi = t.battery_v
    battery = float(rng.uniform(lo, hi)) if hi > lo else lo
    gain = 1.0 + within(t.gain_fraction, (6, 3))
    deadband = rng.uniform(0.0, t.deadband_rad, (6, 3)) if t.deadband_rad > 0 else np.zeros((6, 3))
    latency = float(rng.uniform(0.0, t.latency_s)) if t.latency_s > 0 else 0.0
    contact = 1.0 + float(within(t.contact_softness, 1)[0])
    force = 1.0 + within(t.switch_force_fraction, switches)
    return Variation(index, rows(link), tuple(float(m) for m in mass), friction, rows(offset), rows(backlash),
                     slope, direction, (float(com[0]), float(com[1])), None if battery == 4.8 and hi == 4.8 else battery,
                     rows(gain), rows(deadband), latency, contact, tuple(float(f) for f in force))


__all__ = ["Variation", "NOMINAL", "draw", "robot_stream", "ROBOT_STREAM"]
