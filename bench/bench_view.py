"""Benchmark of the log and its 3D scene: bytes per step with the scene on and off, where they go, and the
time of ``fggrl run`` (500 steps, scene on), with and without the plot, now and at an older revision.

    .venv/bin/python bench/bench_view.py [--runs N] [--against REV]

1. In one process, one 500-step Table 1 episode (seed 1) with its log, the scene off and on alternating
   so that they share the machine's load (medians over ``--runs``): wall time and log bytes per step, and
   the log's bytes by topic (uncompressed message bytes, and the message indexes).
2. ``fggrl run --seed 0`` in a fresh interpreter (the 500 steps of Table 1, scene on), with the plot and
   with ``--no-plot``; with ``--against REV`` the same commands with the fggrl of git revision REV
   (``git archive``), alternating with these, and the log sizes of both. No budget: the figures are
   reported (docs/viewing.md).
3. The live view with no client: what publishing costs per message, and starting and stopping its server.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from revision import ROOT, export  # noqa: E402

STEPS = 500


def one_run(scene: bool, path: Path, setup, machines) -> tuple[float, int]:
    from fggrl.runtime.recorder import Recorder, open_log, run_event
    from fggrl.runtime.runner import run_episode
    from fggrl.view import scene_builder

    t = time.perf_counter()
    recorder = Recorder(view=scene_builder(setup) if scene else None)
    with open_log(path, setup, machines, seed=1, command="bench") as writer:
        recorder.writer = writer
        run_event(recorder, "start", "bench")
        run_episode(setup, 1, recorder=recorder, machines=machines)
        run_event(recorder, "end", "bench")
    return time.perf_counter() - t, path.stat().st_size


def by_topic(path: Path) -> tuple[Counter, Counter, int]:
    """Uncompressed message bytes and message counts by topic, and the message indexes' bytes (16 per message
    plus 15 per channel and chunk), of the log at ``path``."""
    from mcap.reader import make_reader

    size, count = Counter(), Counter()
    with open(path, "rb") as f:
        reader = make_reader(f)
        for _, channel, message in reader.iter_messages():
            size[channel.topic] += len(message.data)
            count[channel.topic] += 1
        summary = reader.get_summary()
        indexes = sum(16 * n for n in count.values()) + sum(15 * len(c.message_index_offsets)
                                                            for c in summary.chunk_indexes)
    return size, count, indexes


def in_process(runs: int) -> None:
    from fggrl.episode import Setup
    from fggrl.runtime.models import load_machines

    setup, machines = Setup.load(), load_machines()
    setup.tables, setup.successor_sets  # built once, as a long session would
    times: dict[bool, list[float]] = {False: [], True: []}
    sizes: dict[bool, list[int]] = {False: [], True: []}
    with tempfile.TemporaryDirectory() as d:
        one_run(True, Path(d) / "warm-up.mcap", setup, machines)
        for k in range(runs):
            for scene in ((False, True) if k % 2 else (True, False)):
                t, size = one_run(scene, Path(d) / f"{scene}-{k}.mcap", setup, machines)
                times[scene].append(t)
                sizes[scene].append(size)  # varies by a few kB: the flush thread closes chunks every 0.5 s
        size, count, indexes = by_topic(Path(d) / f"True-{runs - 1}.mcap")
    med = {s: statistics.median(v) for s, v in times.items()}
    byte = {s: statistics.median(v) for s, v in sizes.items()}
    print(f"1. one process: Table 1, {STEPS} steps, seed 1, with its log; medians of {runs} runs")
    for s in (False, True):
        print(f"   scene {'on ' if s else 'off'}: {med[s]:.3f} s, {byte[s]:,.0f} bytes = {byte[s] / STEPS:,.0f} bytes "
              "per step")
    print(f"   the scene adds {100 * (med[True] / med[False] - 1):+.1f} % time, "
          f"{(byte[True] - byte[False]) / STEPS:,.0f} bytes per step ({100 * (byte[True] / byte[False] - 1):+.1f} %)")
    print(f"   scene on, by topic (uncompressed message bytes; the file holds them zstd-compressed):")
    for topic, n in size.most_common():
        print(f"     {topic:<18}{count[topic]:>7,} messages {n:>11,} bytes {n / STEPS:>8,.0f} per step")
    print(f"     message indexes (uncompressed, in the file as they are): {indexes:,} bytes, "
          f"{indexes / STEPS:,.0f} per step")


def command(args: list[str], src: Path | None, out: Path) -> tuple[float, float, int]:
    """Wall and CPU seconds (user + system) of ``fggrl ARGS --out OUT`` in a fresh interpreter (from the tree
    ``src``, default this one), and the log's bytes."""
    env = dict(os.environ, PYTHONPATH=str(src)) if src else None
    out.unlink(missing_ok=True)
    for png in out.parent.glob(out.stem + "*.png"):
        png.unlink()
    t = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "fggrl.cli", *args, "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=src or ROOT, env=env)
    _, status, usage = os.wait4(proc.pid, 0)  # the rusage of this run alone
    if os.waitstatus_to_exitcode(status):
        raise SystemExit(f"fggrl {' '.join(args)} failed")
    return time.perf_counter() - t, usage.ru_utime + usage.ru_stime, out.stat().st_size


def fresh_runs(runs: int, rev: str | None) -> None:
    variants = {"plot": ["run", "--seed", "0"], "no plot": ["run", "--seed", "0", "--no-plot"]}
    with tempfile.TemporaryDirectory() as d:
        trees = {"now": None}
        if rev:
            trees[rev] = export(rev, Path(tempfile.mkdtemp(dir=d)), "fggrl", "specs")
        walls = {(tree, v): [] for tree in trees for v in variants}
        cpus = {key: [] for key in walls}
        sizes = {tree: 0 for tree in trees}
        for k in range(runs + 1):  # the first round warms the caches and is not counted
            order = list(walls) if k % 2 else list(reversed(walls))
            for tree, v in order:
                wall, cpu, size = command(variants[v], trees[tree], Path(d) / "run.mcap")
                if k:
                    walls[tree, v].append(wall)
                    cpus[tree, v].append(cpu)
                sizes[tree] = size
    med = {key: statistics.median(v) for key, v in walls.items()}
    cpu = {key: statistics.median(v) for key, v in cpus.items()}
    print(f"2. fggrl run --seed 0 ({STEPS} steps, scene on), fresh interpreter, medians of {runs} runs, alternating")
    for tree in trees:
        print(f"   {tree:<8} plot {med[tree, 'plot']:.2f} s ({cpu[tree, 'plot']:.2f} s CPU), no plot "
              f"{med[tree, 'no plot']:.2f} s ({cpu[tree, 'no plot']:.2f} s CPU); "
              f"log {sizes[tree]:,} bytes ({sizes[tree] / STEPS:,.0f} per step)")
    if rev:
        for v in variants:
            print(f"   {v}: now / {rev} = {med['now', v] / med[rev, v]:.2f} (wall), "
                  f"{cpu['now', v] / cpu[rev, v]:.2f} (CPU)")
        print(f"   log size: now / {rev} = {sizes['now'] / sizes[rev]:.2f}")


def live_cost() -> None:
    """Publishing to a live view no client watches, per message (median of 5 x 20,000); its start and stop."""
    from fggrl.log.topics import STEP
    from fggrl.view.live import LiveView

    t = time.perf_counter()
    live = LiveView("127.0.0.1", 0)
    started = time.perf_counter() - t
    message, rounds = {"episode": 0, "step": 1}, []
    for _ in range(5):
        t = time.perf_counter()
        for i in range(20_000):
            live.publish(STEP, message, i)
        rounds.append((time.perf_counter() - t) / 20_000)
    t = time.perf_counter()
    live.close()
    print(f"3. live view, no client: {statistics.median(rounds) * 1e6:.2f} us per message; "
          f"{(started + time.perf_counter() - t) * 1e3:.0f} ms to start and stop the server")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--against", metavar="REV", help="also time the fggrl of this git revision")
    args = ap.parse_args()
    in_process(args.runs)
    fresh_runs(args.runs, args.against)
    live_cost()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
