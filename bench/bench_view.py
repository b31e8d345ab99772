"""Benchmark of the 3D scene and the live view: what they add to ``fggrl run``'s time and log size (issue 13).

One 500-step Table 1 episode (seed 1) with its log, in one process, the variants alternating so
that they share the machine's load; medians over ``--runs``:

- ``before``: no scene, the writer's default 64 KiB chunks (the log as fggrl wrote it before the scene);
- ``off``: no scene, the run's 1 MiB chunks (fggrl.runtime.recorder.RUN_CHUNK_SIZE);
- ``on``: the scene (/tf, /fggrl/scene, /fggrl/events), as ``fggrl run`` writes it now;
- ``live``: the scene and the live view serving it, with no client connected (``fggrl run --live``).

Budgets: the scene adds at most 30 % to the run's wall time and 50 % to the log's size; the live
view with no client at most 10 %. Usage: ``python bench/bench_view.py [--runs N]``.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

VARIANTS = ("before", "off", "on", "live")


def one_run(variant: str, path: Path, setup, machines) -> tuple[float, int]:
    from fggrl.log.writer import CHUNK_SIZE
    from fggrl.runtime.recorder import RUN_CHUNK_SIZE, Recorder, open_log, run_event
    from fggrl.runtime.runner import run_episode
    from fggrl.view import scene_builder

    t = time.perf_counter()
    live = None
    if variant == "live":
        from fggrl.view.live import LiveView

        live = LiveView("127.0.0.1", 0)
    recorder = Recorder(view=scene_builder(setup) if variant in ("on", "live") else None)
    chunk = CHUNK_SIZE if variant == "before" else RUN_CHUNK_SIZE
    with open_log(path, setup, machines, seed=1, command="bench", chunk_size=chunk) as writer:
        recorder.writer = writer if live is None else live.mirror(writer)
        run_event(recorder, "start", "bench")
        run_episode(setup, 1, recorder=recorder, machines=machines)
        run_event(recorder, "end", "bench")
    if live is not None:
        live.close()
    return time.perf_counter() - t, path.stat().st_size


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=8)
    runs = ap.parse_args().runs
    from fggrl.episode import Setup
    from fggrl.runtime.supervisor import load_machines

    setup, machines = Setup.load(), load_machines()
    setup.tables, setup.successor_sets  # built once, as a long session would
    times: dict[str, list[float]] = {v: [] for v in VARIANTS}
    bytes_: dict[str, list[int]] = {v: [] for v in VARIANTS}
    with tempfile.TemporaryDirectory() as d:
        one_run("on", Path(d) / "warm-up.mcap", setup, machines)
        for k in range(runs):
            for v in VARIANTS[k % 4:] + VARIANTS[:k % 4]:  # each variant in each place of the round
                t, size = one_run(v, Path(d) / f"{v}-{k}.mcap", setup, machines)
                times[v].append(t)
                bytes_[v].append(size)  # varies by a few kB: the flush thread closes chunks every 0.5 s
    med = {v: statistics.median(ts) for v, ts in times.items()}
    sizes = {v: statistics.median(b) for v, b in bytes_.items()}
    print(f"fggrl run, Table 1, 500 steps, seed 1, medians of {runs} runs in one process")
    print(f"{'variant':<8}{'wall s':>9}{'log bytes':>12}")
    for v in VARIANTS:
        print(f"{v:<8}{med[v]:>9.3f}{sizes[v]:>12,.0f}")

    def pct(a: float, b: float) -> str:
        return f"{100 * (a / b - 1):+.1f} %"

    print(f"scene, time: on vs off {pct(med['on'], med['off'])} (budget +30 %)")
    print(f"scene, size: {sizes['off']:,.0f} bytes without the scene, {sizes['on']:,.0f} with it: "
          f"on vs off {pct(sizes['on'], sizes['off'])} (budget +50 %); on vs before {pct(sizes['on'], sizes['before'])}")
    print(f"live view, no client: live vs on {pct(med['live'], med['on'])} (budget +10 %)")
    per_message, start_stop, messages = live_cost(setup, machines)
    print(f"live view, no client, measured alone: {per_message * 1e6:.2f} us per message x {messages:,} messages "
          f"+ {start_stop * 1e3:.0f} ms to start and stop the server = "
          f"{100 * (per_message * messages + start_stop) / med['on']:.1f} % of the run")
    return 0


def live_cost(setup, machines) -> tuple[float, float, int]:
    """Publishing to a live view no client watches, per message (median of 5 x 20,000); its start and stop."""
    from fggrl.log.topics import STEP
    from fggrl.runtime.recorder import MemoryWriter, Recorder
    from fggrl.runtime.runner import run_episode
    from fggrl.view import scene_builder
    from fggrl.view.live import LiveView

    writer = MemoryWriter()
    run_episode(setup, 1, recorder=Recorder(writer, view=scene_builder(setup)), machines=machines)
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
    return statistics.median(rounds), started + time.perf_counter() - t, len(writer.messages)


if __name__ == "__main__":
    raise SystemExit(main())
