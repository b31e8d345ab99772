"""Speed of the evidence tools on a 500-step Table 1 log: `fggrl check` and `fggrl replay`.

    .venv/bin/python bench/bench_check.py

Wall times include start-up (medians of 5); the in-process figures separate reading from checking.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def wall(cmd, repeat=5) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(cmd, check=False, stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    from fggrl.audit.check import check_contents
    from fggrl.log.reader import read_log

    py = sys.executable
    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "table1.mcap"
        subprocess.run([py, "-m", "fggrl.cli", "run", "--seed", "3", "--out", str(log), "--no-plot"],
                       check=True, stdout=subprocess.DEVNULL)
        base = wall([py, "-m", "fggrl.cli", "--version"])
        check = wall([py, "-m", "fggrl.cli", "check", str(log)])
        replay = wall([py, "-m", "fggrl.cli", "replay", str(log)])
        reads, checks = [], []
        for _ in range(5):
            t = time.perf_counter()
            contents = read_log(log)
            reads.append(time.perf_counter() - t)
            t = time.perf_counter()
            report = check_contents(contents)
            checks.append(time.perf_counter() - t)
        assert report.ok
        r, c = statistics.median(reads), statistics.median(checks)
        print(f"log: {log.stat().st_size:,} bytes, {report.events:,} events in {report.steps} steps")
        print(f"fggrl --version (start-up)  {base * 1000:6.0f} ms  (baseline)")
        print(f"fggrl check (wall)          {check * 1000:6.0f} ms  target < 2000 ms")
        print(f"fggrl replay (wall)         {replay * 1000:6.0f} ms")
        print(f"read {r * 1000:.0f} ms ({report.events / r:,.0f} events/s), "
              f"check {c * 1000:.0f} ms ({report.events / c:,.0f} events checked/s)")


if __name__ == "__main__":
    main()
