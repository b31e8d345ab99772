"""Benchmark of the live view's relay: what passing every frame through fggrl.view.relay costs (issue 18).

foxglove-sdk's server accepts only ``foxglove.sdk.v1``; the relay in front of it accepts the old name
``foxglove.websocket.v1`` too (Studio 1.48, Lichtblick before late 2025). One 500-step Table 1 episode
(seed 1, the scene on, no log) is served to one client subscribed to every channel, that reads as
fast as it can, in one process, the variants alternating so that they share the machine's load:

- ``direct``: the client on the SDK server's own port, under ``foxglove.sdk.v1`` (no relay);
- ``relay``: the client on the relay's port, under ``foxglove.websocket.v1``, as Studio 1.48 connects.

Prints, as medians over ``--runs``, the run's wall time, the messages the client received and the
time from a message's publication to its arrival (median and 95th percentile over the run's messages).
Usage: ``python bench/bench_live.py [--runs N]``.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import struct
import threading
import time

VARIANTS = ("direct", "relay")


def one_run(variant: str, setup, machines) -> tuple[float, int, float, float]:
    import websockets

    from fggrl.runtime.recorder import Recorder, run_event
    from fggrl.runtime.runner import run_episode
    from fggrl.view import scene_builder
    from fggrl.view.live import LiveView

    live = LiveView("127.0.0.1", 0)
    url, name = ((f"ws://127.0.0.1:{live._server.port}", "foxglove.sdk.v1") if variant == "direct"
                 else (live.url, "foxglove.websocket.v1"))
    sent: dict[int, float] = {}  # log time -> when it was published
    lags: list[float] = []
    received = [0]
    subscribed, finished = threading.Event(), threading.Event()

    class Timed:
        def write(self, topic, message, ns):
            sent.setdefault(ns, time.perf_counter())
            live.publish(topic, message, ns)

    async def client():
        async with websockets.connect(url, subprotocols=[name], max_size=None, compression=None) as ws:
            while True:
                m = json.loads(await ws.recv())
                if m["op"] == "advertise":
                    break
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": c["id"], "channelId": c["id"]} for c in m["channels"]]}))
            while not live.watched("/fggrl/scene"):
                await asyncio.sleep(0.01)
            subscribed.set()
            while True:
                try:
                    m = await asyncio.wait_for(ws.recv(), 1.0 if finished.is_set() else 30)
                except asyncio.TimeoutError:
                    return
                if isinstance(m, bytes) and m[0] == 1:
                    received[0] += 1
                    ns = struct.unpack_from("<Q", m, 5)[0]
                    if ns in sent:
                        lags.append(time.perf_counter() - sent[ns])

    reader = threading.Thread(target=lambda: asyncio.run(client()))
    reader.start()
    subscribed.wait(10)
    recorder = Recorder(writer=Timed(), view=scene_builder(setup))
    t = time.perf_counter()
    run_event(recorder, "start", "bench")
    run_episode(setup, 1, recorder=recorder, machines=machines)
    run_event(recorder, "end", "bench")
    wall = time.perf_counter() - t
    finished.set()
    reader.join(60)
    live.close()
    lags.sort()
    return wall, received[0], statistics.median(lags), lags[int(0.95 * (len(lags) - 1))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    from fggrl.episode import Setup
    from fggrl.runtime.models import load_machines

    setup, machines = Setup.load(), load_machines()
    figures = {v: [] for v in VARIANTS}
    for _ in range(args.runs):
        for v in VARIANTS:
            figures[v].append(one_run(v, setup, machines))
    print(f"500-step episode served live to one client reading every channel; medians of {args.runs} runs")
    print(f"{'variant':8} {'run (s)':>8} {'messages':>9} {'lag median (ms)':>16} {'lag p95 (ms)':>13}")
    for v in VARIANTS:
        wall, n, lag, p95 = (statistics.median(f[k] for f in figures[v]) for k in range(4))
        print(f"{v:8} {wall:8.2f} {n:9.0f} {lag * 1e3:16.2f} {p95 * 1e3:13.2f}")


if __name__ == "__main__":
    main()
