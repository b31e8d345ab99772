"""Sweeps: Monte Carlo runs over a grid of spec values, each named by dotted key (docs/design.md section 4).

A sweep file (specs/sweeps/*.toml) lists its points three ways, all optional:

    [[vary]]                       # one key at a time, every other value at its default
    key = "learning.readings.p_u"
    values = ["sum-capped", "max"]

    [[grid]]                       # the Cartesian product of several keys
    keys = { "learning.readings.p_u" = ["mean", "max"], "learning.readings.draw" = ["proportional", "greedy"] }

    [[points]]                     # explicit combinations
    name = "greedy max"
    set = { "learning.readings.p_u" = "max", "learning.readings.draw" = "greedy" }

plus the defaults themselves (``baseline = true``). Every point runs the same episode seeds, so
points differ only by their values (common random numbers).
"""

from __future__ import annotations

import csv
import itertools
import json
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from fggrl.batch import runner
from fggrl.batch.montecarlo import MonteCarlo
from fggrl.batch.overrides import SpecBase, UnknownKey
from fggrl.episode import Setup
from fggrl.errors import SpecError
from fggrl.specs.paths import named_by, user_path
from fggrl.outputs import replacing
from fggrl.specs.experiment import check_name
from fggrl.specs.schema import Field, ListOf, load

SWEEP_SCHEMA = {
    "name": Field(str),
    "description": Field(str, required=False, default=""),
    "experiment": Field(str, required=False, default=None),
    "episodes": Field(int, required=False, default=200, minimum=1),
    "seed": Field(int, required=False, default=0, minimum=0),
    "baseline": Field(bool, required=False, default=True),
    "vary": Field(ListOf({"key": Field(str), "values": Field(list)}), required=False, default=[]),
    "grid": Field(ListOf({"name": Field(str, required=False, default=""), "keys": Field(dict)}),
                  required=False, default=[]),
    "points": Field(ListOf({"name": Field(str), "set": Field(dict)}), required=False, default=[]),
}


@dataclass
class Point:
    name: str
    overrides: dict
    setup: Setup


@dataclass
class Sweep:
    name: str
    description: str
    episodes: int
    seed: int
    points: list[Point]
    source: str


def _label(key: str, value) -> str:
    name = key.partition(".")[2] or key  # an undotted key is refused by check_key, after the label is made
    return f"{name}={json.dumps(value) if not isinstance(value, str) else value}"


def _resolve_experiment(name: str | None, sweep_path: Path) -> Path | None:
    if name is None:
        return None
    return named_by(sweep_path, name)


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file: every key must name a spec value and every value must be valid."""
    path = user_path(path)
    data = load(path, SWEEP_SCHEMA)
    check_name(data["name"], path, "name", "the folder logs/sweeps/NAME")
    base = SpecBase(_resolve_experiment(data["experiment"], path))
    raw_points: list[tuple[str, dict, str, dict]] = []  # (name, overrides, where, where each key is)
    if data["baseline"]:
        raw_points.append(("defaults", {}, "baseline", {}))
    for i, v in enumerate(data["vary"]):
        if not v["values"]:
            raise SpecError(path, f"vary[{i}].values", "expected at least one value")
        for j, value in enumerate(v["values"]):
            raw_points.append((_label(v["key"], value), {v["key"]: value}, f"vary[{i}].values[{j}]",
                               {v["key"]: f"vary[{i}].key"}))
    for i, g in enumerate(data["grid"]):
        keys = list(g["keys"])
        for k in keys:
            if not isinstance(g["keys"][k], list) or not g["keys"][k]:
                raise SpecError(path, f"grid[{i}].keys.{k}", "expected a non-empty list of values")
        for combo in itertools.product(*(g["keys"][k] for k in keys)):
            label = ", ".join(_label(k, c) for k, c in zip(keys, combo))
            raw_points.append((f"{g['name']}: {label}" if g["name"] else label, dict(zip(keys, combo)),
                               f"grid[{i}].keys", {k: f"grid[{i}].keys.{k}" for k in keys}))
    for i, pt in enumerate(data["points"]):
        raw_points.append((pt["name"], dict(pt["set"]), f"points[{i}].set",
                           {k: f"points[{i}].set.{k}" for k in pt["set"]}))
    if not raw_points:
        raise SpecError(path, "", "no points: add [[vary]], [[grid]] or [[points]], or baseline = true")

    points, seen = [], {}
    for name, overrides, where, key_where in raw_points:
        if name in seen:
            raise SpecError(path, where, f"point {name!r} is already defined by {seen[name]}")
        seen[name] = where
        for key in overrides:
            try:
                base.check_key(key)
            except UnknownKey as exc:
                raise SpecError(path, key_where[key], str(exc)) from None
        try:
            setup = base.setup(overrides)
        except SpecError as exc:
            raise SpecError(path, where, f"{', '.join(overrides)}: {exc.problem}") from None
        points.append(Point(name, overrides, setup))
    return Sweep(data["name"], data["description"], data["episodes"], data["seed"], points, str(path))


def run_sweep(sweep: Sweep, episodes: int | None = None, jobs: int = 1, executor: str = "local",
              scheduler: str | None = None, seed: int | None = None,
              progress: bool | None = None, machines: tuple | None = None,
              row_done: Callable[[dict], None] | None = None, engine: str = "compiled") -> list[MonteCarlo]:
    """Every point's Monte Carlo run; ``row_done(row)`` gets each point's row as soon as it is done."""
    n = episodes or sweep.episodes
    s = sweep.seed if seed is None else seed
    t0 = time.perf_counter()
    bar = runner.Progress(n * len(sweep.points), enabled=progress) if progress is not False else None

    def point_done(i: int, tally) -> None:
        if row_done is not None:
            row_done(row(sweep.points[i], MonteCarlo(sweep.points[i].setup, n, s, tally,
                                                      time.perf_counter() - t0, jobs, executor)))

    results = runner.run([p.setup for p in sweep.points], n, s, jobs, executor, scheduler, bar, machines,
                         point_done, engine)
    seconds = time.perf_counter() - t0
    return [MonteCarlo(p.setup, n, s, r, seconds, jobs, executor) for p, r in zip(sweep.points, results)]


def distance_to_paper(mc: MonteCarlo) -> float | None:
    """Mean absolute difference between the measured and the paper's rates, over the paper's figures."""
    paper = mc.paper_rates()
    counts = mc.counts()
    diffs = [abs(counts[k] / mc.episodes - r) for k, r in paper.items() if k in counts]
    return statistics.fmean(diffs) if diffs else None


def row(point: Point, mc: MonteCarlo) -> dict:
    """One point's line of the sweep table."""
    counts, ci, paper = mc.counts(), mc.intervals(), mc.paper_rates()
    out = {"point": point.name, "overrides": json.dumps(point.overrides, sort_keys=True),
           "episodes": mc.episodes, "seed": mc.seed}
    for k in mc.names:
        out.update({f"{k}_n": counts[k], f"{k}_rate": counts[k] / mc.episodes,
                    f"{k}_lo": ci[k][0], f"{k}_hi": ci[k][1], f"{k}_paper": paper.get(k)})
    for name, f in mc.failures().items():
        if "falls_per_episode" in f:
            out[f"{name}_falls_per_episode"] = f["falls_per_episode"]
            out[f"{name}_resets_per_episode"] = f["resets_per_episode"]
    for name, c in mc.cycles().items():
        out[f"{name}_cycles"] = c["established"]
    out["distance_to_paper"] = distance_to_paper(mc)
    return out


def rows(sweep: Sweep, results: list[MonteCarlo]) -> list[dict]:
    return [row(point, mc) for point, mc in zip(sweep.points, results)]


def write_csv(table: list[dict], path: Path) -> Path:
    with replacing(path, "w", newline="") as fh:  # never a half-written table
        w = csv.DictWriter(fh, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    return path


class RowFile:
    """Rows appended to a JSON-lines file as the points finish: an interrupted sweep keeps its finished rows."""

    def __init__(self, path: Path):
        self.path = path
        path.write_text("")

    def __call__(self, r: dict) -> None:
        with open(self.path, "a") as fh:
            fh.write(json.dumps(r) + "\n")


def format_table(sweep: Sweep, table: list[dict], names: list[str]) -> str:
    width = max(len(r["point"]) for r in table)
    head = f"{'point':<{width}} " + " ".join(f"{k:>17}" for k in names) + "  |Δ paper|"
    lines = [f"sweep {sweep.name}: {table[0]['episodes']} episodes per point, seed {table[0]['seed']}", "", head]
    paper = {k: table[0][f"{k}_paper"] for k in names}
    if any(v is not None for v in paper.values()):
        lines.append(f"{'paper (section 6)':<{width}} " + " ".join(
            f"{'':>9}{v:>8.3f}" if v is not None else f"{'-':>17}" for v in paper.values()))
    for r in table:
        cells = " ".join(f"{r[f'{k}_n']:>5} {r[f'{k}_rate']:.3f}±{(r[f'{k}_hi'] - r[f'{k}_lo']) / 2:.3f}"
                         for k in names)
        d = r["distance_to_paper"]
        lines.append(f"{r['point']:<{width}} {cells}  {'-' if d is None else f'{d:.3f}'}")
    ranked = sorted((r for r in table if r["distance_to_paper"] is not None), key=lambda r: r["distance_to_paper"])
    if ranked:
        lines += ["", "closest to the paper (mean |rate - paper| over its figures): "
                  + "; ".join(f"{r['point']} ({r['distance_to_paper']:.3f})" for r in ranked[:3])]
    return "\n".join(lines)
