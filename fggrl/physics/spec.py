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

from fggrl.errors import SpecError
from fggrl.specs.schema import Field, ListOf, validate_table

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
        "stall_torque_6v_nm": Field(float, **POSITIVE, doc="the datasheet's stall torque at 6 V (4.8 V: stall_torque_nm)"),
        "no_load_speed_6v_deg_s": Field(float, **POSITIVE, doc="the datasheet's no-load speed at 6 V"),
        "source": Field(str, doc="where the torque and speed come from (a datasheet)"),
    }),
    "contact": Field({  # MuJoCo's soft contact: solref (time constant, damping ratio), solimp (d0, d_width, width)
        "timeconst_ms": Field(float, **POSITIVE, maximum=1000.0, why="a contact that takes a second to push back is "
                                                                     "no floor"),
        "dampratio": Field(float, **POSITIVE, maximum=10.0),
        "impedance": Field(ListOf(float, min_len=2, max_len=2), minimum=0.0001, maximum=0.9999,
                           why="MuJoCo's impedance lies within (0, 1)", doc="solimp d0 and d_width"),
        "width_mm": Field(float, **POSITIVE, maximum=100.0),
        "cone": Field(str, required=False, default="pyramidal", choices=("pyramidal", "elliptic"),
                      doc="MuJoCo's friction cone"),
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
        "com_offset_cm": Field(float, minimum=0.0, maximum=5.0, why="the centre of mass of a body 9 cm wide",
                               doc="the body's centre of mass off by up to this in x and y, fixed for the robot"),
        "battery_v": Field(ListOf(float, min_len=2, max_len=2), minimum=4.8, maximum=6.0,
                           why="the datasheet gives the servo at 4.8 and 6 V only",
                           doc="the servos' supply: torque and speed linear between the datasheet's figures"),
        "gain_pct": Field(float, minimum=0.0, maximum=90.0, why="a servo's gain stays above zero",
                          doc="each servo's proportional gain"),
        "deadband_deg": Field(float, minimum=0.0, maximum=10.0, doc="each servo's deadband (width); it stops anywhere "
                                                                    "in it"),
        "latency_ms": Field(float, minimum=0.0, maximum=1000.0, why="a command a second late is a fault, not a "
                                                                    "tolerance", doc="the delay before a move starts"),
        "contact_softness_pct": Field(float, minimum=0.0, maximum=90.0, why="a contact stays a contact",
                                      doc="the contacts' time constant and width, scaled together"),
        "switch_force_pct": Field(float, minimum=0.0, maximum=90.0, why="a switch that closes at no force is no "
                                                                        "switch", doc="each switch's operating force"),
    }),
}

# keys that must be strictly positive (a zero mass, time step or torque is no robot)
_STRICTLY_POSITIVE = ("timestep_ms", "settle_ms", "rest_deg_s", "tilt_limit_deg", "body.mass_kg", "links.coxa_kg",
                      "links.femur_kg", "links.tibia_kg", "servo.stall_torque_nm", "servo.no_load_speed_deg_s", "servo.saturation_deg",
                      "foot.radius_cm", "switches.radius_cm", "switches.reach_cm",
                      "switches.operating_force_n", "servo.stall_torque_6v_nm", "servo.no_load_speed_6v_deg_s",
                      "contact.timeconst_ms", "contact.dampratio", "contact.width_mm")


@dataclass(frozen=True)
class Tolerances:
    """How far a real robot may be from the spec: each figure drawn uniformly within its range, once per robot
    (the backlash and deadband: where the gear stops, redrawn at each stand and iteration; fggrl.physics.variation).
    SI units."""

    link_m: float
    mass_fraction: float
    friction: float
    servo_offset_rad: float
    backlash_rad: float
    floor_slope_rad: float
    com_offset_m: float = 0.0
    battery_v: tuple[float, float] = (4.8, 4.8)
    gain_fraction: float = 0.0
    deadband_rad: float = 0.0
    latency_s: float = 0.0
    contact_softness: float = 0.0
    switch_force_fraction: float = 0.0

    def ranges(self) -> dict[str, list[float]]:
        """Every drawn parameter with its range, in the spec's units (``compare --json``'s ``tolerances``)."""
        def pm(x: float, k: int = 6) -> list[float]:
            return [round(-x, k), round(x, k)]

        return {"link_cm": pm(self.link_m * 100), "mass_pct": pm(self.mass_fraction * 100),
                "friction": pm(self.friction), "servo_offset_deg": pm(math.degrees(self.servo_offset_rad)),
                "backlash_deg": [0.0, round(math.degrees(self.backlash_rad), 6)],
                "floor_slope_deg": [0.0, round(math.degrees(self.floor_slope_rad), 6)],
                "com_offset_cm": pm(self.com_offset_m * 100), "battery_v": list(self.battery_v),
                "gain_pct": pm(self.gain_fraction * 100), "deadband_deg": [0.0, round(math.degrees(self.deadband_rad), 6)],
                "latency_ms": [0.0, round(self.latency_s * 1000, 6)],
                "contact_softness_pct": pm(self.contact_softness * 100),
                "switch_force_pct": pm(self.switch_force_fraction * 100)}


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
    stall_torque_6v_nm: float = 0.0  # the datasheet's figures at 6 V (0: as at 4.8 V)
    no_load_speed_6v_rad_s: float = 0.0
    contact_timeconst_s: float = 0.02  # MuJoCo's solref and solimp (its defaults)
    contact_dampratio: float = 1.0
    contact_impedance: tuple[float, float] = (0.9, 0.95)
    contact_width_m: float = 0.001
    contact_cone: str = "pyramidal"  # MuJoCo's friction cone (its default)
    com_sd_m: float = 0.0  # each iteration the body's centre of mass moves by N(0, this) in x and y
    tolerances: Tolerances | None = None
    source: str = ""

    def servo_at(self, volts: float | None = None) -> tuple[float, float]:
        """(stall torque N m, no-load speed rad/s) at a supply of ``volts``: linear between the datasheet's 4.8 V
        and 6 V figures (None: 4.8 V, the spec's nominal)."""
        if volts is None or not self.stall_torque_6v_nm:
            return self.stall_torque_nm, self.no_load_speed_rad_s
        t = (volts - 4.8) / 1.2
        return (self.stall_torque_nm + t * (self.stall_torque_6v_nm - self.stall_torque_nm),
                self.no_load_speed_rad_s + t * (self.no_load_speed_6v_rad_s - self.no_load_speed_rad_s))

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
    lo, hi = data["tolerances"]["battery_v"]
    if lo > hi:
        bad("tolerances.battery_v", f"expected [low, high] with low <= high, got [{lo:g}, {hi:g}]")
    soft = data["tolerances"]["contact_softness_pct"] / 100
    hardest = data["contact"]["timeconst_ms"] * (1 - soft)
    if hardest < 2 * data["timestep_ms"]:
        bad("tolerances.contact_softness_pct" if soft else "contact.timeconst_ms",
            f"a contact time constant of {hardest:g} ms is below two time steps ({2 * data['timestep_ms']:g} ms): "
            "MuJoCo's contact would be stiffer than the integrator can follow")
    d0, dw = data["contact"]["impedance"]
    if d0 > dw:
        bad("contact.impedance", f"expected [d0, d_width] with d0 <= d_width, got [{d0:g}, {dw:g}]")
    if data["tolerances"]["friction"] >= data["foot"]["friction"] and data["tolerances"]["friction"] > 0:
        bad("tolerances.friction", f"{data['tolerances']['friction']:g} makes the foot's friction "
                                   f"({data['foot']['friction']:g}) negative or zero")


def physics_from_dict(data: dict, hw_raw: dict, path, prefix: str = "physics") -> Physics:
    """Validate the physics table ``data`` of the hardware spec ``hw_raw`` (read from ``path``)."""
    if data is None:
        raise SpecError(path, prefix, "missing (the physics robot needs masses, servos and feet: see docs/physics.md)")
    data = validate_table(data, PHYSICS_SCHEMA, path, prefix)
    _check(data, hw_raw, path, prefix)
    b, ln, sv, ft, sw, tl, ct = (data[k] for k in ("body", "links", "servo", "foot", "switches", "tolerances",
                                                    "contact"))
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
                   servo_source=sv["source"], stall_torque_6v_nm=sv["stall_torque_6v_nm"],
                   no_load_speed_6v_rad_s=math.radians(sv["no_load_speed_6v_deg_s"]),
                   contact_timeconst_s=ct["timeconst_ms"] / 1000, contact_dampratio=ct["dampratio"],
                   contact_impedance=tuple(ct["impedance"]), contact_width_m=ct["width_mm"] / 1000,
                   contact_cone=ct["cone"],
                   com_sd_m=data["indefiniteness"]["com_sd_cm"] / 100,
                   tolerances=Tolerances(link_m=tl["link_cm"] / 100, mass_fraction=tl["mass_pct"] / 100,
                                         friction=tl["friction"], servo_offset_rad=math.radians(tl["servo_offset_deg"]),
                                         backlash_rad=math.radians(tl["backlash_deg"]),
                                         floor_slope_rad=math.radians(tl["floor_slope_deg"]),
                                         com_offset_m=tl["com_offset_cm"] / 100, battery_v=tuple(tl["battery_v"]),
                                         gain_fraction=tl["gain_pct"] / 100,
                                         deadband_rad=math.radians(tl["deadband_deg"]), latency_s=tl["latency_ms"] / 1000,
                                         contact_softness=tl["contact_softness_pct"] / 100,
                                         switch_force_fraction=tl["switch_force_pct"] / 100),
                   source=str(path))


__all__ = ["Physics", "Tolerances", "FallRule", "PHYSICS_SCHEMA", "physics_from_dict"]
