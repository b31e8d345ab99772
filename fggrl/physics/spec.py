"""The ``[physics]`` table of the hardware spec: what a MuJoCo robot needs beyond the serial robot's geometry.

Masses, the body box and the switches beneath it, the servos (stall torque and no-load speed, from a
datasheet the spec names, become each actuator's torque limit and the motor's torque-speed line), the
feet, the time step, how long a state is left to settle, the tilt that counts as a fall, and the
tolerances within which a randomised robot is drawn. The paper gives none of these; the spec says for
each where it comes from. A table physics cannot use (a zero mass, a negative friction or tolerance, a
tolerance that makes a link length negative, a body that rests on the floor before the feet reach it, a
number that is not finite) is refused in one line naming the file and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

from fggrl.errors import SpecError
from fggrl.hardware.spec import Hardware, hardware_from_dict
from fggrl.specs.paths import spec_path
from fggrl.specs.schema import Field, ListOf, read_toml, validate_table

class FallRule(StrEnum):
    """Which sensors say the robot fell (fggrl.physics.robot.fall_criterion)."""

    SWITCH = "switch"  # a body switch closed: the paper's robot's only sense (section 7)
    SENSORS = "sensors"  # a switch, or after the settle a body on a lifted foot or tilted past tilt_limit_deg


POSITIVE = dict(minimum=0.0)  # with _positive() below: strictly above zero
# simulated time per probe: settle_ms / timestep_ms physics steps per state stood, for each of 46,656 states
SETTLE_MS = dict(minimum=0.0, maximum=60_000.0, why="a body left a minute alone has settled or fallen")

PHYSICS_SCHEMA = {
    "timestep_ms": Field(float, minimum=0.01, maximum=100.0, why="a rigid-body step longer than 0.1 s is no "
                                                                  "simulation of a servo"),
    "settle_ms": Field(float, **SETTLE_MS),
    "rest_deg_s": Field(float, **POSITIVE, doc="the settle ends early once the body turns slower than this"),
    "tilt_limit_deg": Field(float, **POSITIVE, maximum=90.0),
    "fall_rule": Field(str, required=False, default=str(FallRule.SWITCH), choices=tuple(str(r) for r in FallRule),
                       doc="what says a run's robot fell: its switches (the paper's), or any of its sensors"),
    "body": Field({
        "mass_kg": Field(float, **POSITIVE),
        "size_cm": Field(ListOf(float, min_len=3, max_len=3), doc="width (x), length (y), height (z) of the box"),
    }),
    "switches": Field({
        "position_cm": Field(ListOf(ListOf(float, min_len=2, max_len=2), min_len=1, max_len=8),
                             doc="x, y of each switch beneath the body, one per switches.inputs"),
        "radius_cm": Field(float, **POSITIVE, doc="the lever's roller: a sphere this size"),
        "reach_cm": Field(float, **POSITIVE, doc="how far the roller's lowest point hangs below the body's underside"),
        "operating_force_n": Field(float, **POSITIVE, doc="the force on the roller that closes the switch"),
    }),
    "links": Field({
        "coxa_kg": Field(float, **POSITIVE),
        "femur_kg": Field(float, **POSITIVE),
        "tibia_kg": Field(float, **POSITIVE),
    }),
    "servo": Field({
        "stall_torque_nm": Field(float, **POSITIVE),
        "no_load_speed_deg_s": Field(float, **POSITIVE),
        "saturation_deg": Field(float, **POSITIVE),
        "armature_kgm2": Field(float, minimum=0.0),
        "source": Field(str, doc="where the torque and speed come from (a datasheet)"),
    }),
    "foot": Field({
        "radius_cm": Field(float, **POSITIVE),
        "friction": Field(float, minimum=0.0),
    }),
    "indefiniteness": Field({
        "com_sd_cm": Field(float, required=False, default=0.0, minimum=0.0),
    }),
    "tolerances": Field({  # a randomised robot: each figure drawn uniformly within +- its tolerance
        "link_cm": Field(float, minimum=0.0, doc="each link of each leg (coxa, femur, tibia)"),
        "mass_pct": Field(float, minimum=0.0, maximum=99.0, why="a mass stays above zero", doc="each body's mass"),
        "friction": Field(float, minimum=0.0, doc="the feet's friction"),
        "servo_offset_deg": Field(float, minimum=0.0, doc="each servo's zero, fixed for the robot"),
        "backlash_deg": Field(float, minimum=0.0, doc="each servo's play (width); the gear rests anywhere in it"),
        "floor_slope_deg": Field(float, minimum=0.0, maximum=10.0, why="a floor, not a ramp",
                                 doc="the floor's slope, in a random direction"),
    }),
}

# keys that must be strictly positive (a zero mass, time step or torque is no robot)
_STRICTLY_POSITIVE = ("timestep_ms", "settle_ms", "rest_deg_s", "tilt_limit_deg", "body.mass_kg", "links.coxa_kg",
                      "links.femur_kg", "links.tibia_kg", "servo.stall_torque_nm", "servo.no_load_speed_deg_s", "servo.saturation_deg",
                      "foot.radius_cm", "switches.radius_cm", "switches.reach_cm",
                      "switches.operating_force_n")


@dataclass(frozen=True)
class Tolerances:
    """How far a real robot may be from the spec: each figure drawn uniformly within +- its tolerance
    (fggrl.physics.variation). SI units."""

    link_m: float
    mass_fraction: float
    friction: float
    servo_offset_rad: float
    backlash_rad: float
    floor_slope_rad: float


@dataclass(frozen=True)
class Physics:
    """The physics table in SI units (lengths m, times s, angles rad)."""

    timestep_s: float
    settle_s: float
    tilt_limit_rad: float
    body_mass_kg: float
    body_size_m: tuple[float, float, float]
    link_masses_kg: tuple[float, float, float]  # coxa, femur, tibia
    stall_torque_nm: float
    no_load_speed_rad_s: float
    saturation_rad: float
    armature_kgm2: float
    foot_radius_m: float
    foot_friction: float
    fall_rule: FallRule = FallRule.SWITCH  # what says a run's robot fell
    rest_rad_s: float = 0.0  # the settle ends once the body turns slower than this (0: never early)
    switches_m: tuple[tuple[float, float], ...] = ()  # x, y of each body switch (its plunger's centre underneath)
    switch_radius_m: float = 0.005
    switch_reach_m: float = 0.005  # the roller's lowest point this far below the body's underside
    switch_force_n: float = 0.5  # a switch is closed from this force on
    servo_source: str = ""
    com_sd_m: float = 0.0  # each iteration the body's centre of mass moves by N(0, this) in x and y
    tolerances: Tolerances | None = None
    source: str = ""

    @property
    def kp(self) -> float:
        """Servo stiffness: the stall torque is reached at ``saturation`` from the target."""
        return self.stall_torque_nm / self.saturation_rad

    @property
    def kv(self) -> float:
        """The motor's back-EMF line: torque falls from the stall torque at rest to 0 at the no-load speed
        (a joint damping of stall torque / no-load speed, beside an actuator clamped at the stall torque)."""
        return self.stall_torque_nm / self.no_load_speed_rad_s


def _get(data: dict, dotted: str):
    for part in dotted.split("."):
        data = data[part]
    return data


def _check(data: dict, hw_raw: dict, path, prefix: str) -> None:
    def bad(key, problem):
        raise SpecError(path, f"{prefix}.{key}", problem)

    def walk(d, where):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, f"{where}{k}.")
            for i, x in enumerate(v if isinstance(v, list) else [v]):
                if isinstance(x, float) and not math.isfinite(x):
                    bad(f"{where}{k}" + (f"[{i}]" if isinstance(v, list) else ""), f"expected a finite number, got {x}")

    walk(data, "")
    for key in _STRICTLY_POSITIVE:
        if _get(data, key) <= 0:
            bad(key, f"must be above zero, got {_get(data, key)}")
    for i, x in enumerate(data["body"]["size_cm"]):
        if x <= 0:
            bad(f"body.size_cm[{i}]", f"must be above zero, got {x}")
    height = hw_raw["body"]["standing_height_cm"]
    half = data["body"]["size_cm"][2] / 2
    if half >= height:
        bad("body.size_cm[2]", f"the body reaches {half:g} cm below the hips, at or below the floor "
                               f"(body.standing_height_cm = {height:g}): the feet cannot reach the floor")
    mounts = [abs(leg["mount_cm"][0]) for leg in hw_raw["legs"]]
    if data["body"]["size_cm"][0] / 2 > min(mounts):
        bad("body.size_cm[0]", f"the body is wider than the hips (x = +-{min(mounts):g} cm)")
    inputs = hw_raw["switches"]["inputs"]
    if len(data["switches"]["position_cm"]) != len(inputs):
        bad("switches.position_cm", f"{len(data['switches']['position_cm'])} switches, but switches.inputs "
                                    f"names {len(inputs)}: one position per input")
    reach, radius = data["switches"]["reach_cm"], data["switches"]["radius_cm"]
    clearance = height + data["foot"]["radius_cm"] - half - reach  # the roller above the floor, standing
    if clearance <= 0:
        bad("switches.reach_cm", f"{reach:g} cm puts the rollers {-clearance:g} cm into the floor of a standing "
                                 f"robot (its underside is {height + data['foot']['radius_cm'] - half:g} cm up)")
    if reach < radius:
        bad("switches.reach_cm", f"{reach:g} cm is less than the roller's radius (switches.radius_cm = {radius:g})")
    w, length = data["body"]["size_cm"][:2]
    for i, (x, y) in enumerate(data["switches"]["position_cm"]):
        if abs(x) > w / 2 or abs(y) > length / 2:
            bad(f"switches.position_cm[{i}]", f"({x:g}, {y:g}) is not beneath the body ({w:g} x {length:g} cm)")
    tol = data["tolerances"]["link_cm"]
    for link in ("coxa_cm", "femur_cm", "tibia_cm"):
        length_cm = hw_raw["links"][link]
        if length_cm - tol < (0 if link == "coxa_cm" else 1e-6) and tol > 0:
            bad("tolerances.link_cm", f"{tol:g} cm makes links.{link} ({length_cm:g} cm) negative or zero")
    if data["tolerances"]["friction"] >= data["foot"]["friction"] and data["tolerances"]["friction"] > 0:
        bad("tolerances.friction", f"{data['tolerances']['friction']:g} makes the foot's friction "
                                   f"({data['foot']['friction']:g}) negative or zero")


def physics_from_dict(data: dict, hw_raw: dict, path, prefix: str = "physics") -> Physics:
    """Validate the physics table ``data`` of the hardware spec ``hw_raw`` (read from ``path``)."""
    if data is None:
        raise SpecError(path, prefix, "missing (the physics robot needs masses, servos and feet: see docs/physics.md)")
    data = validate_table(data, PHYSICS_SCHEMA, path, prefix)
    _check(data, hw_raw, path, prefix)
    b, ln, sv, ft, sw, tl = (data[k] for k in ("body", "links", "servo", "foot", "switches", "tolerances"))
    return Physics(timestep_s=data["timestep_ms"] / 1000, settle_s=data["settle_ms"] / 1000,
                   rest_rad_s=math.radians(data["rest_deg_s"]),
                   tilt_limit_rad=math.radians(data["tilt_limit_deg"]), fall_rule=FallRule(data["fall_rule"]),
                   body_mass_kg=b["mass_kg"],
                   body_size_m=tuple(x / 100 for x in b["size_cm"]),
                   link_masses_kg=(ln["coxa_kg"], ln["femur_kg"], ln["tibia_kg"]),
                   stall_torque_nm=sv["stall_torque_nm"], no_load_speed_rad_s=math.radians(sv["no_load_speed_deg_s"]),
                   saturation_rad=math.radians(sv["saturation_deg"]), armature_kgm2=sv["armature_kgm2"],
                   foot_radius_m=ft["radius_cm"] / 100, foot_friction=ft["friction"],
                   switches_m=tuple((x / 100, y / 100) for x, y in sw["position_cm"]),
                   switch_radius_m=sw["radius_cm"] / 100,
                   switch_reach_m=sw["reach_cm"] / 100, switch_force_n=sw["operating_force_n"],
                   servo_source=sv["source"], com_sd_m=data["indefiniteness"]["com_sd_cm"] / 100,
                   tolerances=Tolerances(link_m=tl["link_cm"] / 100, mass_fraction=tl["mass_pct"] / 100,
                                         friction=tl["friction"], servo_offset_rad=math.radians(tl["servo_offset_deg"]),
                                         backlash_rad=math.radians(tl["backlash_deg"]),
                                         floor_slope_rad=math.radians(tl["floor_slope_deg"])),
                   source=str(path))


def load_physics(path: Path | str | None = None) -> tuple[Hardware, Physics]:
    """The hardware spec and its physics table (the shipped specs/ea308-hardware.toml by default)."""
    path = spec_path(path, "ea308-hardware.toml")
    raw = read_toml(path)
    hw = hardware_from_dict(raw, path)
    return hw, physics_from_dict(raw.get("physics"), raw, path)


__all__ = ["Physics", "Tolerances", "FallRule", "PHYSICS_SCHEMA", "physics_from_dict", "load_physics"]
