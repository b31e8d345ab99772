"""The ``[physics]`` table of the hardware spec: what a MuJoCo robot needs beyond the serial robot's geometry.

Masses, the body box, the servos (stall torque and no-load speed become each position actuator's force
range and gains), the feet, the time step, how long a state is left to settle and the tilt that counts as
a fall. The paper gives none of these; the spec says for each where it comes from. A table physics cannot
use (a zero mass, a negative friction, a body that rests on the floor before the feet reach it, a number
that is not finite) is refused in one line naming the file and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from fggrl.errors import SpecError
from fggrl.hardware.spec import Hardware, hardware_from_dict
from fggrl.specs.paths import spec_path
from fggrl.specs.schema import Field, ListOf, read_toml, validate_table

POSITIVE = dict(minimum=0.0)  # with _positive() below: strictly above zero
# simulated time per probe: settle_ms / timestep_ms physics steps per state stood, for each of 46,656 states
SETTLE_MS = dict(minimum=0.0, maximum=60_000.0, why="a body left a minute alone has settled or fallen")

PHYSICS_SCHEMA = {
    "timestep_ms": Field(float, minimum=0.01, maximum=100.0, why="a rigid-body step longer than 0.1 s is no "
                                                                  "simulation of a servo"),
    "settle_ms": Field(float, **SETTLE_MS),
    "tilt_limit_deg": Field(float, **POSITIVE, maximum=90.0),
    "body": Field({
        "mass_kg": Field(float, **POSITIVE),
        "size_cm": Field(ListOf(float, min_len=3, max_len=3), doc="width (x), length (y), height (z) of the box"),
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
    }),
    "foot": Field({
        "radius_cm": Field(float, **POSITIVE),
        "friction": Field(float, minimum=0.0),
    }),
    "indefiniteness": Field({
        "com_sd_cm": Field(float, required=False, default=0.0, minimum=0.0),
    }),
}

# keys that must be strictly positive (a zero mass, time step or torque is no robot)
_STRICTLY_POSITIVE = ("timestep_ms", "settle_ms", "tilt_limit_deg", "body.mass_kg", "links.coxa_kg", "links.femur_kg",
                      "links.tibia_kg", "servo.stall_torque_nm", "servo.no_load_speed_deg_s", "servo.saturation_deg",
                      "foot.radius_cm")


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
    com_sd_m: float = 0.0  # each iteration the body's centre of mass moves by N(0, this) in x and y
    source: str = ""

    @property
    def kp(self) -> float:
        """Servo stiffness: the stall torque is reached at ``saturation`` from the target."""
        return self.stall_torque_nm / self.saturation_rad

    @property
    def kv(self) -> float:
        """Servo damping: at the stall torque the joint turns no faster than the no-load speed."""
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


def physics_from_dict(data: dict, hw_raw: dict, path, prefix: str = "physics") -> Physics:
    """Validate the physics table ``data`` of the hardware spec ``hw_raw`` (read from ``path``)."""
    if data is None:
        raise SpecError(path, prefix, "missing (the physics robot needs masses, servos and feet: see docs/physics.md)")
    data = validate_table(data, PHYSICS_SCHEMA, path, prefix)
    _check(data, hw_raw, path, prefix)
    b, ln, sv, ft = data["body"], data["links"], data["servo"], data["foot"]
    return Physics(timestep_s=data["timestep_ms"] / 1000, settle_s=data["settle_ms"] / 1000,
                   tilt_limit_rad=math.radians(data["tilt_limit_deg"]), body_mass_kg=b["mass_kg"],
                   body_size_m=tuple(x / 100 for x in b["size_cm"]),
                   link_masses_kg=(ln["coxa_kg"], ln["femur_kg"], ln["tibia_kg"]),
                   stall_torque_nm=sv["stall_torque_nm"], no_load_speed_rad_s=math.radians(sv["no_load_speed_deg_s"]),
                   saturation_rad=math.radians(sv["saturation_deg"]), armature_kgm2=sv["armature_kgm2"],
                   foot_radius_m=ft["radius_cm"] / 100, foot_friction=ft["friction"],
                   com_sd_m=data["indefiniteness"]["com_sd_cm"] / 100, source=str(path))


def load_physics(path: Path | str | None = None) -> tuple[Hardware, Physics]:
    """The hardware spec and its physics table (the shipped specs/ea308-hardware.toml by default)."""
    path = spec_path(path, "ea308-hardware.toml")
    raw = read_toml(path)
    hw = hardware_from_dict(raw, path)
    return hw, physics_from_dict(raw.get("physics"), raw, path)


__all__ = ["Physics", "PHYSICS_SCHEMA", "physics_from_dict", "load_physics"]
