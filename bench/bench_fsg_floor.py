"""How many cycles free state generation (section 3.2) takes at the probabilities the learning spec allows.

The learning spec keeps every Step 2 lift probability in [FSG_FLOOR, 1 - FSG_FLOOR] and the Step 3
restore probability in [FSG_FLOOR, 1] (fggrl.specs.learning). This prints, for the paper's values, the
floor and the values below it, the mean number of Steps 1-4 cycles from sampled good states at every
speed: the median over states and the slowest state. Below the floor the slowest states grow by orders
of magnitude; a zero lift probability at leg-state 5 never ends (not run).

Usage: ``python bench/bench_fsg_floor.py [--states 300] [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from fggrl.specs.learning import FsgParams
from reference import free_state_generation
from fggrl.model.tables import build_tables
from fggrl.rng import uniforms_for
from fggrl.specs.learning import FSG_FLOOR, load_learning
from fggrl.specs.robot import load_robot
import sys as _sys
from pathlib import Path as _Path

_sys.path.insert(0, str(_Path(__file__).resolve().parent.parent / "tests"))  # tests/reference.py


def mean_cycles(tables, params: FsgParams, states: int, repeats: int, seed: int = 0) -> list[float]:
    """Mean cycles per sampled good state (every speed), ``repeats`` generations each."""
    rng, u, out = np.random.default_rng(seed), uniforms_for(seed + 1), []
    for v in (1, 2, 3, 4):
        good = np.flatnonzero(np.frombuffer(tables.good_lookup[v], dtype=np.uint8))
        for code in rng.choice(good, min(states, len(good)), replace=False):
            out.append(statistics.fmean(free_state_generation(int(code), v, tables, params, u)[1]
                                        for _ in range(repeats)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=300, help="good states sampled per speed")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    tables = build_tables(load_robot())
    paper = load_learning().fsg
    f = FSG_FLOOR
    cases = [("paper", paper), ("floor: lift f, restore f", FsgParams((f,) * 5, f)),
             ("floor: lift 1-f, restore 1", FsgParams((1 - f,) * 5, 1.0)),
             ("below: lift f/2, restore f/2", FsgParams((f / 2,) * 5, f / 2))]
    print(f"FSG_FLOOR = {f}; {args.states} good states per speed, {args.repeats} generations each")
    print(f"{'probabilities':32} {'median':>8} {'slowest':>10} {'seconds':>8}")
    for name, params in cases:
        t0 = time.perf_counter()
        cycles = mean_cycles(tables, params, args.states, args.repeats)
        print(f"{name:32} {statistics.median(cycles):8.1f} {max(cycles):10.1f} {time.perf_counter() - t0:8.1f}")


if __name__ == "__main__":
    main()
