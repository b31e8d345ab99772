"""Speed of the model layer: `fggrl verify` wall time (start-up included) and free state generation.

    .venv/bin/python bench/bench_model.py

Figures are medians; the Python start-up alone is measured in the same run as a baseline.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from pathlib import Path
import sys as _sys
from pathlib import Path as _Path

_sys.path.insert(0, str(_Path(__file__).resolve().parent.parent / "tests"))  # tests/reference.py

ROOT = Path(__file__).resolve().parents[1]


def wall(cmd: list[str], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def fsg_rate(v: int, n: int = 30000) -> float:
    from reference import free_state_generation
    from fggrl.model.state import INITIAL_STATE, encode
    from fggrl.model.tables import build_tables
    from fggrl.rng import uniforms_for
    from fggrl.specs.learning import load_learning
    from fggrl.specs.robot import load_robot

    tables, params, u = build_tables(load_robot()), load_learning().fsg, uniforms_for(0)
    p = encode(INITIAL_STATE)
    for _ in range(1000):  # warm up, and walk into the states the robot visits
        p, _ = free_state_generation(p, v, tables, params, u)
    t = time.perf_counter()
    for _ in range(n):
        p, _ = free_state_generation(p, v, tables, params, u)
    return n / (time.perf_counter() - t)


def main() -> None:
    py = sys.executable
    base = wall([py, "-c", "pass"], 5)
    numpy = wall([py, "-c", "import numpy"], 5)
    verify = wall([py, "-m", "fggrl.cli", "verify", "--json"], 7)
    print(f"python start-up            {base * 1000:7.0f} ms (baseline)")
    print(f"python + import numpy      {numpy * 1000:7.0f} ms")
    print(f"fggrl verify (full, wall)  {verify * 1000:7.0f} ms   = {verify / base:.1f}x start-up; target < 2000 ms")
    for v in (1, 2, 3, 4):
        rates = [fsg_rate(v) for _ in range(3)]
        print(f"free state generation v={v}: {statistics.median(rates):9,.0f} states/s (median of 3, one core)")


if __name__ == "__main__":
    main()
