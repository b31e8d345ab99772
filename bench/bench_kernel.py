"""Benchmark of the compiled episode kernel against the Python reference engine, side by side.

Prints, as medians of repeated runs in this one process (so a busy machine slows both alike):
  - per episode on one core: the Python engine (tests/reference.py), the kernel alone, and the
    kernel with what a study adds (the compiled judge and summary, fggrl.kernel.judge), with ratios;
    CPU time (process_time) next to wall time, since other processes share the cores;
  - the compile cost: one episode in a fresh interpreter with an empty numba cache, then with the
    warm cache (what every later run pays);
  - ``fggrl montecarlo --episodes N --jobs 2`` in a fresh interpreter, start-up included (wall and CPU);
  - with --big: 100,000 episodes on 2 processes, wall time and peak memory (to show it flat);
  - with --sweep: ``fggrl sweep specs/sweeps/paper-readings.toml`` (its 1000 episodes per point, or
    --sweep-episodes);
  - with --against REV: the same commands with the fggrl of git revision REV (``git archive``), run
    in the same bench run, and the ratios; e.g. ``--against b69f088``, the last revision before the kernel.

Usage: ``python bench/bench_kernel.py [--episodes 1000] [--repeats 5] [--big] [--sweep [--sweep-episodes N]]
[--against REV]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from revision import ROOT, export
import sys as _sys
from pathlib import Path as _Path

_sys.path.insert(0, str(_Path(__file__).resolve().parent.parent / "tests"))  # tests/reference.py

ONE_EPISODE = ("from fggrl.episode import Setup; from fggrl.kernel.run import KernelSetup; "
               "from fggrl.runtime.models import compiled; import time; t = time.perf_counter(); KernelSetup(Setup.load(), None, compiled()).run(1); "
               "print(time.perf_counter() - t)")


def per_episode(repeats: int, n_kernel: int = 200, n_engine: int = 20) -> dict[str, tuple[float, float]]:
    """(median CPU ms, median wall ms) per episode of each form, interleaved repeat by repeat."""
    from reference import run_episode
    from fggrl.batch.summary import summarize
    from fggrl.episode import Setup
    from fggrl.kernel.run import KernelSetup
    from fggrl.runtime.models import compiled

    setup = Setup.load()
    ks = KernelSetup(setup, None, compiled())
    forms = {
        "engine (Python reference)": (lambda i: run_episode(setup, i, i), n_engine),
        "engine + summary": (lambda i: summarize(run_episode(setup, i, i), setup, i), n_engine),
        "kernel": (lambda i: ks.run(i), n_kernel),
        "kernel + compiled summary (a study)": (lambda i: ks.summary(i, i), n_kernel),
    }
    for f, _ in forms.values():  # warm caches (successor sets, the compiled kernel)
        f(0)
    cpu: dict[str, list[float]] = {k: [] for k in forms}
    wall: dict[str, list[float]] = {k: [] for k in forms}
    for _ in range(repeats):
        for name, (f, n) in forms.items():
            c, w = time.process_time(), time.perf_counter()
            for i in range(n):
                f(i)
            cpu[name].append((time.process_time() - c) / n * 1000)
            wall[name].append((time.perf_counter() - w) / n * 1000)
    return {k: (statistics.median(cpu[k]), statistics.median(wall[k])) for k in forms}


def compile_cost() -> tuple[float, float]:
    """Wall seconds of one episode in a fresh interpreter: empty cache (compiling), then warm cache."""
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d)
        cold = float(subprocess.run([sys.executable, "-c", ONE_EPISODE], env=env, check=True, capture_output=True,
                                    text=True).stdout)
        warm = float(subprocess.run([sys.executable, "-c", ONE_EPISODE], env=env, check=True, capture_output=True,
                                    text=True).stdout)
    return cold, warm


def command(args: list[str], repeats: int, src: Path | None = None) -> tuple[float, float, float]:
    """``fggrl ARGS`` in a fresh interpreter, ``repeats`` times (from the source tree ``src``, default this
    one): median wall seconds, median CPU seconds (user + system, its workers included), and the largest
    peak RSS (MB) of one of its processes over the runs."""
    walls, cpus, peak = [], [], 0.0
    env = dict(os.environ, PYTHONPATH=str(src)) if src else None
    for _ in range(repeats):
        t = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "fggrl.cli", *args], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, cwd=src or ROOT, env=env)
        _, status, usage = os.wait4(proc.pid, 0)  # the rusage of this run alone (and its workers)
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode:
            raise SystemExit(f"fggrl {' '.join(args)} exited with {proc.returncode}")
        walls.append(time.perf_counter() - t)
        cpus.append(usage.ru_utime + usage.ru_stime)
        peak = max(peak, usage.ru_maxrss / 1024)
    return statistics.median(walls), statistics.median(cpus), peak


def compare(label: str, args: list[str], repeats: int, old: Path | None, rev: str | None) -> None:
    """Print ``fggrl ARGS`` now, and against revision ``rev`` (exported at ``old``) when given."""
    wall, cpu, _ = command(args, repeats)
    line = f"{label}: {wall:.2f} s wall, {cpu:.2f} s CPU (median of {repeats}, fresh interpreter, warm cache)"
    if old is not None:
        w0, c0, _ = command(args, repeats, old)
        line += f"; {rev}: {w0:.2f} s wall, {c0:.2f} s CPU: now {w0 / wall:.1f}x (wall), {c0 / cpu:.1f}x (CPU)"
    print(line)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--big", action="store_true", help="also 100,000 episodes on 2 processes")
    ap.add_argument("--sweep", action="store_true", help="also the paper-readings sweep")
    ap.add_argument("--sweep-episodes", type=int, default=None, help="episodes per sweep point (default: the sweep's)")
    ap.add_argument("--against", metavar="REV", help="also run the commands with the fggrl of git revision REV")
    args = ap.parse_args()
    scratch = tempfile.TemporaryDirectory()
    old = export(args.against, Path(scratch.name)) if args.against else None

    subprocess.run([sys.executable, "-c", ONE_EPISODE], check=True, capture_output=True)  # warm the user cache
    times = per_episode(args.repeats)
    engine_cpu = times["engine (Python reference)"][0]
    print("per episode of Table 1 on one core (median of", args.repeats, "interleaved repeats):")
    for name, (c, w) in times.items():
        print(f"  {name:<38} {c:7.3f} ms CPU  {w:7.3f} ms wall  engine/this {engine_cpu / c:5.1f}x")
    study = times["engine + summary"][0] / times["kernel + compiled summary (a study)"][0]
    print(f"  a study's episode, engine+summary / kernel+compiled summary: {study:.1f}x")

    cold, warm = compile_cost()
    print(f"compile cost: first episode {cold:.1f} s with an empty numba cache, {warm:.2f} s with the warm cache")

    compare(f"fggrl montecarlo --episodes {args.episodes} --jobs 2",
            ["montecarlo", "--episodes", str(args.episodes), "--jobs", "2", "--json"], args.repeats, old, args.against)
    if args.big:
        small, _, small_peak = command(["montecarlo", "--episodes", "10000", "--jobs", "2", "--json"], 1)
        big, _, big_peak = command(["montecarlo", "--episodes", "100000", "--jobs", "2", "--json"], 1)
        print(f"fggrl montecarlo --jobs 2: 10,000 episodes {small:.1f} s, 100,000 episodes {big:.1f} s wall; "
              f"largest process {small_peak:.0f} MB for 10,000, {big_peak:.0f} MB for 100,000")
    if args.sweep:
        with tempfile.TemporaryDirectory() as d:
            sweep = ["sweep", "specs/sweeps/paper-readings.toml", "--jobs", "2", "--out", d]
            if args.sweep_episodes:
                sweep += ["--episodes", str(args.sweep_episodes)]
            compare(f"fggrl {' '.join(sweep[:-2])}", sweep, 1, old, args.against)
    scratch.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
