"""Setups whose spec constants are replaced by dotted key, for sweeps and golden runs.

A key names a spec and a path through its schema: ``learning.utilities.evaporation``,
``learning.readings.p_u``, ``robot.landing_rule``, ``robot.legs.6.x_cm`` (a leg by number or
name), ``experiment.epochs.E.deficient_legs`` (an epoch by name). Every value is checked by the
spec's own schema, so an override can never build a setup that the spec file could not describe.
"""

from __future__ import annotations

import copy
from pathlib import Path

from fggrl.episode import Setup
from fggrl.specs import experiment as exp_spec
from fggrl.specs import learning as learning_spec
from fggrl.specs import robot as robot_spec
from fggrl.specs.paths import spec_path, user_path
from fggrl.specs.schema import ListOf, read_toml, validate_table

SPECS = {  # kind -> (schema, cross-field check, builder)
    "experiment": (exp_spec.EXPERIMENT_SCHEMA, exp_spec.check_consistency, exp_spec.experiment_from_dict),
    "learning": (learning_spec.LEARNING_SCHEMA, learning_spec.check_consistency, learning_spec.learning_from_dict),
    "robot": (robot_spec.ROBOT_SCHEMA, robot_spec.check_consistency, robot_spec.robot_from_dict),
}


class UnknownKey(ValueError):
    """A dotted key that names nothing in its spec; ``args[0]`` says why."""


def _select(items: list, selector: str, where: str):
    """The table of a list of tables named ``selector`` (its ``name``, or its ``number``)."""
    for item in items:
        if isinstance(item, dict) and (item.get("name") == selector or str(item.get("number")) == selector):
            return item
    names = ", ".join(str(i.get("name", i.get("number"))) for i in items if isinstance(i, dict))
    raise UnknownKey(f"{where} has no entry {selector!r} (entries: {names})")


def assign(raw: dict, schema: dict, parts: list[str], value, kind: str) -> None:
    """Set ``parts`` (a path through ``schema``) to ``value`` inside the raw TOML tables ``raw``."""
    node, sch, i = raw, schema, 0
    where = kind
    while i < len(parts):
        seg, last = parts[i], i == len(parts) - 1
        where = f"{where}.{seg}"
        if sch is None:  # a free-form table (e.g. experiment.paper.success)
            if last:
                node[seg] = value
                return
            node, i = node.setdefault(seg, {}), i + 1
            continue
        f = sch.get(seg)
        if f is None:
            raise UnknownKey(f"no such key {where} (expected one of: {', '.join(sorted(sch))})")
        k = f.kind
        if isinstance(k, dict):
            if last:
                raise UnknownKey(f"{where} is a table, not a value")
            node, sch, i = node.setdefault(seg, {}), k, i + 1
        elif isinstance(k, ListOf) and isinstance(k.item, dict):
            if last:
                raise UnknownKey(f"{where} is a list of tables: name an entry, e.g. {where}.NAME.KEY")
            node = _select(node.get(seg, []), parts[i + 1], where)
            where, sch, i = f"{where}.{parts[i + 1]}", k.item, i + 2
            if i == len(parts):
                raise UnknownKey(f"{where} is a table, not a value")
        elif k is dict:
            if last:
                node[seg] = value
                return
            node, sch, i = node.setdefault(seg, {}), None, i + 1
        else:
            if not last:
                raise UnknownKey(f"{where} is a value, not a table")
            node[seg] = value
            return


def split(key: str) -> tuple[str, list[str]]:
    kind, _, rest = key.partition(".")
    if kind not in SPECS or not rest:
        raise UnknownKey(f"no such key {key} (keys start with {', '.join(k + '.' for k in SPECS)})")
    return kind, rest.split(".")


class SpecBase:
    """The raw TOML of one experiment and the robot and learning specs it names, to be overridden."""

    def __init__(self, experiment: str | Path | None = None, robot: str | Path | None = None,
                 learning: str | Path | None = None):
        self.paths = {"experiment": spec_path(experiment, "experiments/paper-table1.toml")}
        self.fixed = {"robot": robot, "learning": learning}
        self._raw: dict[Path, dict] = {}

    def raw(self, path: Path) -> dict:
        if path not in self._raw:
            self._raw[path] = read_toml(path)
        return copy.deepcopy(self._raw[path])

    def _build(self, kind: str, path: Path, overrides: dict):
        schema, check, build = SPECS[kind]
        raw = self.raw(path)
        for parts, value in overrides.get(kind, []):
            assign(raw, schema, parts, value, kind)
        data = validate_table(raw, schema, path)
        check(data, path)
        return build(data, str(path))

    def setup(self, overrides: dict[str, object] | None = None) -> Setup:
        """A Setup with every ``dotted key -> value`` applied; SpecError or UnknownKey otherwise."""
        by_kind: dict[str, list] = {}
        for key, value in (overrides or {}).items():
            kind, parts = split(key)
            by_kind.setdefault(kind, []).append((parts, value))
        experiment = self._build("experiment", self.paths["experiment"], by_kind)
        paths = {"experiment": str(self.paths["experiment"])}
        built = {}
        for kind, named in (("robot", experiment.robot_path), ("learning", experiment.learning_path)):
            path = user_path(self.fixed[kind]) if self.fixed[kind] else exp_spec.resolve(experiment, named)
            built[kind] = self._build(kind, path, by_kind)
            paths[kind] = str(path)
        exp_spec.check_against_robot(experiment, built["robot"])
        return Setup(built["robot"], built["learning"], experiment, paths)

    def check_key(self, key: str) -> None:
        """Raise UnknownKey unless ``key`` names a value in its spec (tried on a copy)."""
        kind, parts = split(key)
        schema = SPECS[kind][0]
        if kind == "experiment":
            path = self.paths["experiment"]
        else:
            experiment = self._build("experiment", self.paths["experiment"], {})
            named = experiment.robot_path if kind == "robot" else experiment.learning_path
            path = user_path(self.fixed[kind]) if self.fixed[kind] else exp_spec.resolve(experiment, named)
        assign(self.raw(path), schema, parts, None, kind)


def setup_with(overrides: dict[str, object] | None = None, experiment=None) -> Setup:
    """Shorthand: the shipped (or given) experiment with ``overrides`` applied."""
    return SpecBase(experiment).setup(overrides)


__all__ = ["SpecBase", "UnknownKey", "assign", "setup_with"]
