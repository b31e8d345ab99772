"""Benchmark of ``fggrl run``: one 500-step Table 1 episode with the full event log (issue 3: under 2 s).

Wall times are medians over several runs of the whole command in a fresh interpreter (start-up,
spec and table loading, the episode, the log, the summary), without and with the Fig. 4 figure;
in-process figures time the episode with its log alone. Usage: ``python bench/bench_run.py [--runs N]``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def command_wall(args: list[str], runs: int, tmp: Path) -> tuple[float, Path]:
    times, out = [], None
    for k in range(runs):
        out = tmp / f"cli-{len(args)}-{k}.mcap"
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "fggrl.cli", "run", "--out", str(out), *args], check=True,
                       stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def in_process(runs: int, tmp: Path) -> tuple[float, float, int]:
    from fggrl.episode import Setup
    from fggrl.runtime.recorder import Recorder, open_log
    from fggrl.runtime.runner import run_episode
    from fggrl.runtime.models import load_machines

    setup, machines = Setup.load(), load_machines()
    setup.tables, setup.successor_sets  # built once, as a long session would
    times, plain, events = [], [], 0
    for k in range(runs):
        path = tmp / f"inproc-{k}.mcap"
        t = time.perf_counter()
        with open_log(path, setup, machines, seed=1, command="bench") as w:
            rec = Recorder(w)
            run_episode(setup, 1, recorder=rec, machines=machines)
        times.append(time.perf_counter() - t)
        events = rec.count
        t = time.perf_counter()
        run_episode(setup, 1, machines=machines)
        plain.append(time.perf_counter() - t)
    return statistics.median(times), statistics.median(plain), events


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    runs = ap.parse_args().runs
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "fggrl.cli", "--version"], check=True, stdout=subprocess.DEVNULL)
        startup = time.perf_counter() - t
        no_plot, log = command_wall(["--no-plot"], runs, tmp)
        with_plot, _ = command_wall([], runs, tmp)
        episode, bare, events = in_process(runs, tmp)
        size = log.stat().st_size
    print(f"fggrl run, 500-step Table 1 episode, median of {runs} runs")
    print(f"  wall, whole command, no figure     {no_plot:6.2f} s   (budget 2 s)")
    print(f"  wall, whole command, with figure   {with_plot:6.2f} s")
    print(f"  interpreter start, fggrl --version {startup:6.2f} s")
    print(f"  episode with its log (in process)  {episode:6.2f} s   {events:,} events, {events / episode:,.0f} events/s")
    print(f"  episode without a log (in process) {bare:6.2f} s")
    print(f"  log size                           {size:,} bytes ({size / events:.1f} bytes/event)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
