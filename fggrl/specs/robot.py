"""The robot spec (specs/ea308.toml): stability geometry as data, validated."""

from __future__ import annotations

from pathlib import Path

from fggrl.errors import SpecError
from fggrl.model.geometry import STABLE_BOUNDS, Leg, Robot
from fggrl.model.stepping import LANDING_RULES
from fggrl.specs.paths import spec_path
from fggrl.specs.schema import Field, ListOf, check_name, load

# Lengths in cm; the bound keeps every margin and crossing of the geometry a finite number.
LENGTH = dict(minimum=-1e4, maximum=1e4, why="a walking robot is smaller than 100 m")

LEG_SCHEMA = {
    "number": Field(int, minimum=1, maximum=6),
    "name": Field(str),
    "side": Field(str, choices=("left", "right")),
    "row": Field(str, choices=("rear", "middle", "front")),
    "x_cm": Field(float, **LENGTH),
    "y_cm": Field(float, **LENGTH),
}

ROBOT_SCHEMA = {
    "name": Field(str),
    "unit_cm": Field(float, minimum=1e-6, maximum=LENGTH["maximum"], why=LENGTH["why"]),
    "min_margin_cm": Field(float, minimum=0.0, maximum=LENGTH["maximum"], why=LENGTH["why"]),
    "nominal_margin_cm": Field(float, minimum=1e-6, maximum=LENGTH["maximum"], why=LENGTH["why"]),
    "landing_rule": Field(str, required=False, default="touchdown-then-retract", choices=LANDING_RULES),
    "stable_bound": Field(str, required=False, default="inclusive", choices=STABLE_BOUNDS),
    "legs": Field(ListOf(LEG_SCHEMA, min_len=6, max_len=6)),
}


def check_consistency(data: dict, path: Path) -> None:
    check_name(data["name"], path, "name")
    for i, leg in enumerate(data["legs"]):
        check_name(leg["name"], path, f"legs[{i}].name")
        if any(other["name"] == leg["name"] for other in data["legs"][:i]):
            raise SpecError(path, f"legs[{i}].name", f"the name {leg['name']!r} is another leg's too")
    numbers = [leg["number"] for leg in data["legs"]]
    for want in range(1, 7):
        if want not in numbers:
            raise SpecError(path, "legs", f"missing leg {want} (legs are numbered 1..6 clockwise)")
    for i, leg in enumerate(data["legs"]):
        if leg["number"] != i + 1:
            raise SpecError(path, f"legs[{i}].number", f"expected leg {i + 1} here (list legs in order 1..6)")
        x = leg["x_cm"]
        if (leg["side"] == "left" and x >= 0) or (leg["side"] == "right" and x <= 0):
            raise SpecError(path, f"legs[{i}].x_cm",
                            f"a {leg['side']} leg needs x_cm {'< 0' if leg['side'] == 'left' else '> 0'}, got {x}")
    for side in ("left", "right"):
        if not any(leg["side"] == side for leg in data["legs"]):
            raise SpecError(path, "legs", f"no leg on the {side} side")


def robot_from_dict(data: dict, source: str = "") -> Robot:
    legs = tuple(Leg(**leg) for leg in data["legs"])
    return Robot(name=data["name"], unit_cm=data["unit_cm"], min_margin_cm=data["min_margin_cm"],
                 nominal_margin_cm=data["nominal_margin_cm"], landing_rule=data["landing_rule"],
                 stable_bound=data["stable_bound"],
                 legs=legs, source=source, raw=data)


def load_robot(path: Path | str | None = None) -> Robot:
    path = spec_path(path, "ea308.toml")
    return robot_from_dict(load(path, ROBOT_SCHEMA, check_consistency), str(path))
