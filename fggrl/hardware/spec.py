"""The hardware spec (specs/ea308-hardware.toml): leg geometry, servo calibration, timing, safety.

Angles in the spec are degrees, lengths cm, times ms, pulses µs. Joint angle conventions:
coxa 0 along the mount yaw (pointing away from the body), positive counter-clockwise seen from
above; femur 0 horizontal, positive up; tibia relative to the femur, 0 straight, negative folded
down. A servo turns a joint angle into a pulse:
``pulse = centre_us + direction * us_per_rad * (angle - centre_deg)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from fggrl.errors import FggrlError, SpecError
from fggrl.hardware.ssc32 import INPUTS as DIGITAL_INPUTS
from fggrl.hardware.ssc32 import PULSE_RANGE_US
from fggrl.model.state import parse as parse_state
from fggrl.specs.paths import spec_path
from fggrl.specs.schema import Field, ListOf, read_toml, validate_table

JOINTS = ("coxa", "femur", "tibia")
BAUDS = (2400, 9600, 38400, 57600, 115200)  # SSC-32 (jumpers) and SSC-32U rates
FAULT_ACTIONS = ("hold", "release")
# Bounds that keep every computed pulse, angle and wait finite and short (specs are data, not trusted).
ANGLE = dict(minimum=-360.0, maximum=360.0, why="an angle in degrees")
LENGTH = dict(minimum=-1e3, maximum=1e3, why="a leg is shorter than 10 m")
WAIT_MS = dict(minimum=0, maximum=60_000, why="a wait longer than a minute is a hang, not a setting")

SERVO_SCHEMA = {
    "channel": Field(int, minimum=0, maximum=31),
    "centre_us": Field(float, minimum=PULSE_RANGE_US[0], maximum=PULSE_RANGE_US[1]),
    "us_per_rad": Field(float, minimum=1e-6, maximum=1e5, why="the SSC-32 pulse range spans under 1e5 µs/rad"),
    "direction": Field(int, choices=(1, -1)),
    "centre_deg": Field(float, required=False, default=0.0, **ANGLE),
    "min_us": Field(int, minimum=PULSE_RANGE_US[0], maximum=PULSE_RANGE_US[1]),
    "max_us": Field(int, minimum=PULSE_RANGE_US[0], maximum=PULSE_RANGE_US[1]),
}

LEG_SCHEMA = {
    "number": Field(int, minimum=1, maximum=6),
    "mount_cm": Field(ListOf(float, min_len=3, max_len=3), **LENGTH, doc="hip (coxa axis) x, y, z in the body frame"),
    "mount_yaw_deg": Field(float, **ANGLE, doc="direction the leg points at coxa 0, from +x counter-clockwise"),
    "coxa": Field(SERVO_SCHEMA),
    "femur": Field(SERVO_SCHEMA),
    "tibia": Field(SERVO_SCHEMA),
}

POSE_SCHEMA = {
    "name": Field(str),
    "state": Field(str, doc='six leg-states, or "target" for the state being stood up at'),
    "lift_cm": Field(float, required=False, default=0.0, **LENGTH, doc="supporting feet this far above the ground"),
    "ms": Field(int, minimum=0, maximum=65535),
}

HARDWARE_SCHEMA = {
    "name": Field(str),
    "body": Field({
        "standing_height_cm": Field(float, minimum=1e-6, maximum=LENGTH["maximum"], why=LENGTH["why"]),
        "step_height_cm": Field(float, minimum=1e-6, maximum=LENGTH["maximum"], why=LENGTH["why"]),
    }),
    "links": Field({
        "coxa_cm": Field(float, minimum=0.0, maximum=LENGTH["maximum"], why=LENGTH["why"]),
        "femur_cm": Field(float, minimum=1e-6, maximum=LENGTH["maximum"], why=LENGTH["why"]),
        "tibia_cm": Field(float, minimum=1e-6, maximum=LENGTH["maximum"], why=LENGTH["why"]),
    }),
    "joint_limits_deg": Field({j: Field(ListOf(float, min_len=2, max_len=2), **ANGLE) for j in JOINTS}),
    "serial": Field({
        "baud": Field(int, required=False, default=115200, choices=BAUDS),
        "reply_timeout_ms": Field(int, required=False, default=200, **{**WAIT_MS, "minimum": 1}),
        "version_timeout_ms": Field(int, required=False, default=500, **{**WAIT_MS, "minimum": 1}),
        "move_timeout_ms": Field(int, required=False, default=1000, **WAIT_MS),
        "poll_ms": Field(int, required=False, default=10, **{**WAIT_MS, "minimum": 1}),
    }),
    "moves": Field({
        "swing_ms": Field(int, minimum=0, maximum=65535),
        "touchdown_ms": Field(int, minimum=0, maximum=65535),
        "lift_ms": Field(int, minimum=0, maximum=65535),
        "retract_ms": Field(int, minimum=0, maximum=65535),
        "retract_pieces_per_unit": Field(int, required=False, default=1, minimum=1, maximum=8),
        "settle_ms": Field(int, **WAIT_MS),
    }),
    "switches": Field({
        "inputs": Field(ListOf(str, min_len=1, max_len=8)),
        "closed_level": Field(str, choices=("0", "1")),
    }),
    "safety": Field({
        "on_fault": Field(str, choices=FAULT_ACTIONS),
        "on_stop": Field(str, required=False, default="hold", choices=FAULT_ACTIONS),
    }),
    "stand_up": Field(ListOf(POSE_SCHEMA, min_len=1, max_len=16)),  # each pose may take a minute
    "virtual": Field({
        "version": Field(str, required=False, default="SSC32-V2.50USB"),
        "tip_ms": Field(int, **WAIT_MS),
        "ground_tolerance_cm": Field(float, minimum=0.0, maximum=LENGTH["maximum"], why=LENGTH["why"]),
        "margin_tolerance_cm": Field(float, minimum=0.0, maximum=LENGTH["maximum"], why=LENGTH["why"]),
    }),
    "legs": Field(ListOf(LEG_SCHEMA, min_len=6, max_len=6)),
    "physics": Field(dict, required=False, doc="the MuJoCo robot's table, validated by fggrl.physics.spec"),
}


@dataclass(frozen=True)
class Servo:
    """Calibration of one servo channel."""

    channel: int
    centre_us: float
    us_per_rad: float
    direction: int
    centre_rad: float
    min_us: int
    max_us: int

    def pulse(self, angle: float) -> float:
        """The (unrounded) pulse in µs that puts the joint at ``angle`` (rad)."""
        return self.centre_us + self.direction * self.us_per_rad * (angle - self.centre_rad)

    def angle(self, pulse: float) -> float:
        return self.centre_rad + (pulse - self.centre_us) / (self.direction * self.us_per_rad)


@dataclass(frozen=True)
class LegHardware:
    number: int
    mount: tuple[float, float, float]  # hip (coxa axis) in the body frame, cm
    yaw: float  # rad
    coxa_cm: float
    femur_cm: float
    tibia_cm: float
    limits: tuple[tuple[float, float], ...]  # (min, max) rad for coxa, femur, tibia
    servos: tuple[Servo, Servo, Servo]  # coxa, femur, tibia


@dataclass(frozen=True)
class SerialSettings:
    baud: int
    reply_timeout_ms: int
    version_timeout_ms: int
    move_timeout_ms: int
    poll_ms: int


@dataclass(frozen=True)
class Moves:
    swing_ms: int  # landing legs travel in the air to above their touchdown
    touchdown_ms: int  # ... and lower onto it
    lift_ms: int  # lifting legs rise
    retract_ms: int  # supporting legs retract v units together (lifted legs travel to the return position)
    retract_pieces_per_unit: int  # a retraction of v units is sent as v * this many straight pieces
    settle_ms: int  # wait after the retraction before reading the switches (time for the body to tip over)


@dataclass(frozen=True)
class Pose:
    name: str
    state: tuple[int, ...] | None  # None: the state being stood up at
    lift_cm: float
    ms: int


@dataclass(frozen=True)
class Switches:
    inputs: tuple[str, ...]  # SSC-32 input queries, e.g. ("A", "B", "C", "D")
    closed_level: str  # the character a closed switch reads as


@dataclass(frozen=True)
class VirtualSettings:
    version: str  # what the virtual board answers to VER
    tip_ms: int  # an unstable body at rest falls after this long
    ground_tolerance_cm: float  # a foot this close to the ground supports
    margin_tolerance_cm: float  # margins within this of the minimum count as stable (pulse rounding)


@dataclass(frozen=True)
class Hardware:
    name: str
    standing_height_cm: float
    step_height_cm: float
    legs: tuple[LegHardware, ...]
    serial: SerialSettings
    moves: Moves
    stand_up: tuple[Pose, ...]
    switches: Switches
    on_fault: str
    on_stop: str
    virtual: VirtualSettings
    source: str = ""

    def leg(self, number: int) -> LegHardware:
        return self.legs[number - 1]

    @property
    def servos(self) -> tuple[Servo, ...]:
        return tuple(s for leg in self.legs for s in leg.servos)

    @property
    def channels(self) -> tuple[int, ...]:
        return tuple(s.channel for s in self.servos)

    @property
    def limits(self) -> dict[int, tuple[int, int]]:
        """Pulse limits per channel: never send a pulse outside them."""
        return {s.channel: (s.min_us, s.max_us) for s in self.servos}


def _check(data: dict, path) -> None:
    seen: dict[int, str] = {}
    for i, leg in enumerate(data["legs"]):
        if leg["number"] != i + 1:
            raise SpecError(path, f"legs[{i}].number", f"expected leg {i + 1} here (list legs in order 1..6)")
        for joint in JOINTS:
            s, key = leg[joint], f"legs[{i}].{joint}"
            if s["min_us"] >= s["max_us"]:
                raise SpecError(path, f"{key}.min_us", f"min_us {s['min_us']} must be below max_us {s['max_us']}")
            if not s["min_us"] <= s["centre_us"] <= s["max_us"]:
                raise SpecError(path, f"{key}.centre_us",
                                f"centre {s['centre_us']} outside {s['min_us']}..{s['max_us']}")
            if s["channel"] in seen:
                raise SpecError(path, f"{key}.channel", f"channel {s['channel']} is already {seen[s['channel']]}")
            seen[s["channel"]] = f"leg {i + 1} {joint}"
    for joint in JOINTS:
        lo, hi = data["joint_limits_deg"][joint]
        if lo >= hi:
            raise SpecError(path, f"joint_limits_deg.{joint}", f"expected [min, max] with min < max, got [{lo}, {hi}]")
    for i, name in enumerate(data["switches"]["inputs"]):
        if name not in DIGITAL_INPUTS:
            raise SpecError(path, f"switches.inputs[{i}]",
                            f"expected a digital input A..F or its latch AL..FL, got {name!r}")
    for i, pose in enumerate(data["stand_up"]):
        if pose["state"] != "target":
            try:
                parse_state(pose["state"])
            except FggrlError as exc:
                raise SpecError(path, f"stand_up[{i}].state", f'{exc} or "target"') from None
    if data["virtual"]["tip_ms"] >= data["moves"]["settle_ms"]:
        raise SpecError(path, "virtual.tip_ms", f"must be below moves.settle_ms ({data['moves']['settle_ms']}), "
                                                "or the switches are read before the virtual body tips over")
    if data["body"]["step_height_cm"] >= data["body"]["standing_height_cm"]:
        raise SpecError(path, "body.step_height_cm", "must be below the standing height")


def _servo(d: dict) -> Servo:
    return Servo(channel=d["channel"], centre_us=d["centre_us"], us_per_rad=d["us_per_rad"],
                 direction=d["direction"], centre_rad=math.radians(d["centre_deg"]),
                 min_us=d["min_us"], max_us=d["max_us"])


def hardware_from_dict(data: dict, path) -> Hardware:
    """Validate a hardware table (a file's contents, or a robot spec's ``hardware`` table)."""
    data = validate_table(data, HARDWARE_SCHEMA, path)
    _check(data, path)
    links, lim = data["links"], data["joint_limits_deg"]
    limits = tuple((math.radians(lim[j][0]), math.radians(lim[j][1])) for j in JOINTS)
    legs = tuple(LegHardware(number=leg["number"], mount=tuple(leg["mount_cm"]), yaw=math.radians(leg["mount_yaw_deg"]),
                             coxa_cm=links["coxa_cm"], femur_cm=links["femur_cm"], tibia_cm=links["tibia_cm"],
                             limits=limits, servos=tuple(_servo(leg[j]) for j in JOINTS))
                 for leg in data["legs"])
    poses = tuple(Pose(name=p["name"], state=None if p["state"] == "target" else parse_state(p["state"]),
                       lift_cm=p["lift_cm"], ms=p["ms"]) for p in data["stand_up"])
    sw, sf = data["switches"], data["safety"]
    return Hardware(name=data["name"], standing_height_cm=data["body"]["standing_height_cm"],
                    step_height_cm=data["body"]["step_height_cm"], legs=legs,
                    serial=SerialSettings(**data["serial"]), moves=Moves(**data["moves"]), stand_up=poses,
                    switches=Switches(inputs=tuple(sw["inputs"]), closed_level=sw["closed_level"]),
                    on_fault=sf["on_fault"], on_stop=sf["on_stop"], virtual=VirtualSettings(**data["virtual"]),
                    source=str(path))


def load_hardware(path: Path | str | None = None) -> Hardware:
    """Load and validate a hardware spec; the shipped specs/ea308-hardware.toml by default. Its [physics]
    table, when there, is validated too, whichever robot the command drives: a file is good or refused whole."""
    path = spec_path(path, "ea308-hardware.toml")
    raw = read_toml(path)
    hw = hardware_from_dict(raw, path)
    if "physics" in raw:
        from fggrl.physics.spec import physics_from_dict

        physics_from_dict(raw["physics"], raw, path)
    return hw


def load_physics(path: Path | str | None = None):
    """The hardware spec and its physics table, (Hardware, fggrl.physics.spec.Physics); the shipped
    specs/ea308-hardware.toml by default. (Here, beside the hardware, so that the physics spec imports
    nothing of it: the physics table is validated from the raw file alone.)"""
    from fggrl.physics.spec import physics_from_dict

    path = spec_path(path, "ea308-hardware.toml")
    raw = read_toml(path)
    hw = hardware_from_dict(raw, path)
    return hw, physics_from_dict(raw.get("physics"), raw, path)


__all__ = ["Hardware", "LegHardware", "Servo", "SerialSettings", "Moves", "Pose", "Switches", "VirtualSettings",
           "HARDWARE_SCHEMA", "hardware_from_dict", "load_hardware", "load_physics", "JOINTS"]
