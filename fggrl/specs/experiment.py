"""Experiment specs (specs/experiments/*.toml): epochs of speed commands and leg failures, success criteria."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from fggrl.errors import SpecError
from fggrl.specs.paths import named_by, spec_path
from fggrl.specs.schema import Field, ListOf, load, show

SUCCESS_KINDS = ("margin-above", "five-legged-stable")
MAX_STEPS = 1_000_000  # an episode of the paper has 500 steps; a million take about 1.2 s on the compiled interpreter
MAX_DEFICIENT = 1  # section 5: five-legged walking with one (rear) leg out of order
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")  # a log's file name holds it; a dotted key addresses an epoch by it
_STEPS = dict(minimum=1, maximum=MAX_STEPS, why="the steps of an experiment are bounded")

SUCCESS_SCHEMA = {
    "kind": Field(str, choices=SUCCESS_KINDS),
    "margin_cm": Field(float, required=False, default=None, minimum=0.0),
    "last_steps": Field(int, **_STEPS),
}

EPOCH_SCHEMA = {
    "name": Field(str),
    "steps": Field(int, **_STEPS),
    "speed": Field(int, minimum=1, maximum=4),
    "deficient_legs": Field(ListOf(int, max_len=6), required=False, default=[]),
    "keep_speed_until_first_fall": Field(bool, required=False, default=False),
    "success": Field(SUCCESS_SCHEMA, required=False, default=None),
}

EXPERIMENT_SCHEMA = {
    "name": Field(str),
    "description": Field(str, required=False, default=""),
    "robot": Field(str, required=False, default="ea308.toml"),
    "learning": Field(str, required=False, default="learning.toml"),
    "epochs": Field(ListOf(EPOCH_SCHEMA, min_len=1)),
    "paper": Field({
        "episodes": Field(int, minimum=1, maximum=10 ** 9),
        "success": Field(dict),
    }, required=False, default=None),
}


@dataclass(frozen=True)
class Success:
    kind: str
    last_steps: int
    margin_cm: float | None = None


@dataclass(frozen=True)
class Epoch:
    name: str
    first_step: int  # 1-based, inclusive
    steps: int
    speed: int
    deficient_legs: tuple[int, ...]
    keep_speed_until_first_fall: bool
    success: Success | None

    @property
    def last_step(self) -> int:
        return self.first_step + self.steps - 1

    def speed_command(self, current: int | None, five: bool) -> int:
        """The speed commanded as this epoch begins: its own, unless it keeps the current speed until
        the first fall while the robot still walks on six legs (section 6, epoch E of Table 1: "the
        robot falls while walking with the speed of 3 units"). The compiled kernel restates this
        (fggrl.kernel.interpreter.run_episode)."""
        if self.keep_speed_until_first_fall and not five and current is not None:
            return current
        return self.speed


@dataclass(frozen=True)
class Experiment:
    name: str
    description: str
    robot_path: str
    learning_path: str
    epochs: tuple[Epoch, ...]
    paper: dict | None
    source: str = field(default="", compare=False)

    @property
    def total_steps(self) -> int:
        return sum(e.steps for e in self.epochs)

    def epoch_at(self, step: int) -> Epoch:
        for e in self.epochs:
            if step <= e.last_step:
                return e
        return self.epochs[-1]

    @property
    def criteria(self) -> tuple[Epoch, ...]:
        return tuple(e for e in self.epochs if e.success is not None)


def check_name(value: str, path: Path, key: str, names: str) -> None:
    """A name that becomes part of a file or folder name (``names`` says which): never a path."""
    if not NAME.fullmatch(value):
        raise SpecError(path, key, f"expected letters, digits, '-' and '_' (it names {names}), got {show(value)}")


def check_consistency(data: dict, path: Path) -> None:
    check_name(data["name"], path, "name", "the run's log")
    seen: set[str] = set()
    for i, e in enumerate(data["epochs"]):
        check_name(e["name"], path, f"epochs[{i}].name", "the epoch in a sweep key such as experiment.epochs.E.speed")
        if e["name"] in seen:
            raise SpecError(path, f"epochs[{i}].name", f"epoch name {e['name']!r} is used twice")
        seen.add(e["name"])
        for j, leg in enumerate(e["deficient_legs"]):
            if not 1 <= leg <= 6:
                raise SpecError(path, f"epochs[{i}].deficient_legs[{j}]", f"legs are numbered 1..6, got {leg}")
            if leg in e["deficient_legs"][:j]:
                raise SpecError(path, f"epochs[{i}].deficient_legs[{j}]", f"leg {leg} is listed twice (a set of legs)")
        if len(e["deficient_legs"]) > MAX_DEFICIENT:
            raise SpecError(path, f"epochs[{i}].deficient_legs",
                            f"at most {MAX_DEFICIENT} leg can be deficient (section 5 learns five-legged walking), "
                            f"got {len(e['deficient_legs'])}")
        s = e["success"]
        if s is not None:
            if s["kind"] == "margin-above" and s["margin_cm"] is None:
                raise SpecError(path, f"epochs[{i}].success.margin_cm", "missing (needed by kind 'margin-above')")
            if s["last_steps"] > e["steps"]:
                raise SpecError(path, f"epochs[{i}].success.last_steps", "longer than the epoch")
    total = sum(e["steps"] for e in data["epochs"])
    if total > MAX_STEPS:
        raise SpecError(path, "epochs", f"{total} steps in all; an experiment has at most {MAX_STEPS}")
    if data["paper"] is not None:
        for k, v in data["paper"]["success"].items():
            if k != "all" and k not in seen:
                raise SpecError(path, f"paper.success.{k}", "no epoch has this name")
            n = data["paper"]["episodes"]
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= n:
                raise SpecError(path, f"paper.success.{k}", f"expected a count of episodes 0..{n}, got {show(v)}")


def check_against_robot(experiment: Experiment, robot) -> None:
    """What the experiment asks of ``robot`` is within its reach: a margin-above criterion (section 6) at
    most the largest stability margin of any state with the epoch's deficient legs, or no episode could
    ever succeed. A SpecError naming the experiment's file and key otherwise."""
    import numpy as np

    from fggrl.model.geometry import margin_table

    largest: dict[tuple, float] = {}
    for i, e in enumerate(experiment.epochs):
        if e.success is None or e.success.kind != "margin-above":
            continue
        if e.deficient_legs not in largest:
            margins = margin_table(robot, e.deficient_legs)
            largest[e.deficient_legs] = float(np.nanmax(margins)) if not np.isnan(margins).all() else -np.inf
        top = largest[e.deficient_legs]
        if e.success.margin_cm > top + 1e-9:
            legs = f" with leg {', '.join(map(str, e.deficient_legs))} deficient" if e.deficient_legs else ""
            raise SpecError(experiment.source, f"epochs[{i}].success.margin_cm",
                            f"{e.success.margin_cm:g} cm is more than the robot {robot.name} reaches in any state"
                            f"{legs} ({top:g} cm, {robot.source or 'its spec'}): no episode could succeed")


def experiment_from_dict(data: dict, source: str = "") -> Experiment:
    epochs, first = [], 1
    for e in data["epochs"]:
        s = e["success"]
        epochs.append(Epoch(e["name"], first, e["steps"], e["speed"], tuple(e["deficient_legs"]),
                            e["keep_speed_until_first_fall"],
                            Success(s["kind"], s["last_steps"], s["margin_cm"]) if s else None))
        first += e["steps"]
    return Experiment(data["name"], data["description"], data["robot"], data["learning"], tuple(epochs),
                      data["paper"], source)


def load_experiment(path: Path | str | None = None) -> Experiment:
    path = spec_path(path, "experiments/paper-table1.toml")
    return experiment_from_dict(load(path, EXPERIMENT_SCHEMA, check_consistency), str(path))


def resolve(experiment: Experiment, name: str) -> Path:
    """A spec named by an experiment (fggrl.specs.paths.named_by)."""
    return named_by(experiment.source, name)
