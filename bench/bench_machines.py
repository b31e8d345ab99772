"""Benchmark: a study of edited machines against the shipped ones, at compiled speed (issue 25).

Prints, as medians of interleaved repeats in this one bench run (a busy machine slows all alike):
  - ``fggrl montecarlo --episodes N --jobs 2 --json`` as a whole process (start-up included), wall and CPU
    seconds, for the shipped machines and for each edited machine of tests/edited_machines.py given with
    ``--machines DIR``, and each edited machine's ratio to the shipped ones;
  - the time to load, prove and compile the two machines (``fggrl.runtime.models.load_machines``), and to
    compile them alone (``fggrl.runtime.compile.compile_machines``), in milliseconds;
  - with --runtime N: N episodes of the renamed-state machine with ``--engine runtime``, per episode, against
    the compiled engine's per episode.

Usage: ``python bench/bench_machines.py [--episodes 1000] [--repeats 5] [--runtime 20]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))


def study(args: list[str]) -> tuple[float, float, dict]:
    """``fggrl montecarlo ARGS --json`` in a fresh interpreter: wall seconds, CPU seconds (children too), JSON."""
    before = os.times()
    t = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "fggrl", "montecarlo", "--json", *args], capture_output=True,
                         text=True, check=True)
    wall = time.perf_counter() - t
    after = os.times()
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    return wall, cpu, json.loads(run.stdout)


def compile_ms(repeats: int) -> tuple[float, float]:
    from fggrl.runtime.compile import compile_machines
    from fggrl.runtime.machines import default_machines
    from fggrl.runtime.models import load_machines

    load, comp = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        machines = load_machines(*default_machines())
        load.append(time.perf_counter() - t)
        t = time.perf_counter()
        compile_machines(*machines).leg_moves("touchdown-then-retract")
        comp.append(time.perf_counter() - t)
    return statistics.median(load) * 1000, statistics.median(comp) * 1000


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--runtime", type=int, default=0, metavar="N", help="also N episodes with --engine runtime")
    a = ap.parse_args()
    import edited_machines as em

    print(f"load: {os.getloadavg()[0]:.2f} (1-minute average), {os.cpu_count()} CPUs")
    with tempfile.TemporaryDirectory() as d:
        folders = {name: em.write(Path(d) / name, name) for name in em.EDITS if name != "shipped"}
        forms = {"shipped": [], **{name: ["--machines", str(f)] for name, f in folders.items()}}
        common = ["--episodes", str(a.episodes), "--jobs", "2", "--seed", "0"]
        study(common)  # the kernel compiled and cached, the page cache warm
        wall: dict[str, list[float]] = {k: [] for k in forms}
        cpu: dict[str, list[float]] = {k: [] for k in forms}
        counts: dict[str, dict] = {}
        for _ in range(a.repeats):
            for name, extra in forms.items():
                w, c, out = study(common + extra)
                wall[name].append(w)
                cpu[name].append(c)
                counts[name] = out["success"]
        base = statistics.median(wall["shipped"])
        print(f"fggrl montecarlo --episodes {a.episodes} --jobs 2 --json, a whole process, median of {a.repeats}:")
        for name in forms:
            w, c = statistics.median(wall[name]), statistics.median(cpu[name])
            print(f"  {name:<16} {w:6.2f} s wall  {c:6.2f} s CPU  x{w / base:.2f} of shipped   success {counts[name]}")
        if a.runtime:
            n = a.runtime
            w_rt, _, _ = study(["--episodes", str(n), "--jobs", "2", "--engine", "runtime", *forms["renamed-state"]])
            w_k, _, _ = study(["--episodes", str(n), "--jobs", "2", *forms["renamed-state"]])
            print(f"  --engine runtime, {n} episodes of renamed-state: {w_rt:.1f} s wall; compiled {w_k:.2f} s "
                  f"(start-up included in both)")
    load, comp = compile_ms(max(5, a.repeats))
    print(f"machines: load, prove and compile {load:.1f} ms; compile alone {comp:.1f} ms (medians)")


if __name__ == "__main__":
    main()
