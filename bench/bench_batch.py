"""Benchmark of the batch engine (issue 4: 1000 Table 1 episodes in under 4 s wall on 2 cores).

Prints, as medians of repeated runs:
  - a fixed pure-Python baseline timed in this same process between the measurements, so that a
    loaded machine shows up as a slower baseline rather than as a slower engine;
  - free state generation, states per second at each speed;
  - Monte Carlo episodes per second on 1 and on 2 processes (fggrl.batch.runner, as
    ``fggrl montecarlo`` runs them, on the compiled kernel: fresh per-worker caches, pool start-up
    included; bench/bench_kernel.py compares the kernel with the Python engine episode by episode);
  - the whole ``fggrl montecarlo --episodes N --jobs 2`` command in a fresh interpreter;
  - the batch engine's speed relative to the event-driven runtime (fggrl.runtime), if present.

Usage: ``python bench/bench_batch.py [--episodes 1000] [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
import sys as _sys
from pathlib import Path as _Path

_sys.path.insert(0, str(_Path(__file__).resolve().parent.parent / "tests"))  # tests/reference.py


def baseline() -> float:
    """Seconds for a fixed pure-Python workload (dict and float operations, like the engine's)."""
    t = time.perf_counter()
    d: dict[int, float] = {}
    for i in range(200_000):
        d[i & 63] = d.get(i & 63, 0.5) * 0.9 + 0.01
    return time.perf_counter() - t


class Timer:
    def __init__(self):
        self.base: list[float] = []

    def median(self, fn, repeats: int) -> float:
        times = []
        for _ in range(repeats):
            self.base.append(baseline())
            t = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t)
        self.base.append(baseline())
        return statistics.median(times)


def fsg_rates(timer: Timer, repeats: int) -> dict[int, float]:
    from fggrl.episode import Setup
    from reference import free_state_generation
    from fggrl.learning import INITIAL
    from fggrl.rng import uniforms_for

    setup = Setup.load()
    t, params = setup.tables, setup.learning.fsg
    rates = {}
    for v in (1, 2, 3, 4):
        u, p = uniforms_for(1), INITIAL
        while not t.good_lookup[v][p]:
            p, _ = free_state_generation(p, 1, t, params, u)
        starts = []
        for _ in range(5000):
            starts.append(p)
            p, _ = free_state_generation(p, v, t, params, u)

        def walk():
            w = uniforms_for(2)
            for s in starts:
                free_state_generation(s, v, t, params, w)

        rates[v] = len(starts) / timer.median(walk, repeats)
    return rates


def episodes_per_second(timer: Timer, episodes: int, jobs: int, repeats: int) -> float:
    from fggrl.batch import runner
    from fggrl.episode import Setup

    Setup.load().tables  # the tables of a robot are built once per process (lru_cache), as in a worker

    def go():
        runner.run([Setup.load()], episodes, 0, jobs)

    return episodes / timer.median(go, repeats)


def command_wall(episodes: int, jobs: int, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "fggrl.cli", "montecarlo", "--episodes", str(episodes),
                        "--jobs", str(jobs), "--json"], check=True, stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def runtime_ratio(timer: Timer, repeats: int) -> float | None:
    try:
        from fggrl.runtime.runner import run_episode as runtime_episode
        from fggrl.runtime.models import load_machines
    except ImportError:
        return None
    from reference import run_episode
    from fggrl.episode import Setup
    from fggrl.rng import episode_seeds

    setup, machines = Setup.load(), load_machines()
    seeds = episode_seeds(5, 4)
    for s in seeds:  # warm the successor sets both paths share
        run_episode(setup, s)
    batch = timer.median(lambda: [run_episode(setup, s) for s in seeds], repeats)
    runtime = timer.median(lambda: [runtime_episode(setup, s, machines=machines) for s in seeds], repeats)
    return runtime / batch


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    timer = Timer()

    rates = fsg_rates(timer, args.repeats)
    print("free state generation: " + "  ".join(f"v={v} {r:,.0f} states/s" for v, r in rates.items()))
    one = episodes_per_second(timer, args.episodes, 1, args.repeats)
    print(f"1 process  : {one:7.1f} episodes/s  ({1000 / one:.2f} ms per episode, "
          f"{args.episodes / one:.2f} s for {args.episodes} episodes)")
    two = episodes_per_second(timer, args.episodes, 2, args.repeats)
    print(f"2 processes: {two:7.1f} episodes/s  ({args.episodes / two:.2f} s for {args.episodes} episodes)")
    wall = command_wall(args.episodes, 2, args.repeats)
    print(f"fggrl montecarlo --episodes {args.episodes} --jobs 2: {wall:.2f} s wall (fresh interpreter)")
    ratio = runtime_ratio(timer, args.repeats)
    if ratio is None:
        print("batch vs runtime: skipped (fggrl.runtime not present)")
    else:
        print(f"batch vs runtime: the batch engine is {ratio:.1f}x faster than the event-driven supervisor")
    b = timer.base
    print(f"baseline (noise check): median {statistics.median(b) * 1000:.1f} ms, "
          f"min {min(b) * 1000:.1f}, max {max(b) * 1000:.1f} over {len(b)} runs"
          + ("  <- the machine was busy: compare figures with care" if max(b) > 1.3 * min(b) else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
