"""Benchmark the MCAP log layer: write throughput, bytes per message, read speed, recovery after SIGKILL.

    .venv/bin/python bench/bench_log.py            # 60k messages, 5 kills per pattern
    .venv/bin/python bench/bench_log.py --quick

The messages imitate a 500-step run (steps, rewards, leg moves, phases, candidates, utility updates,
serial traffic) with random but valid contents, prepared before the clock starts.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from fggrl.log import LogWriter, read_log
from fggrl.log.topics import (CANDIDATE, LEG, PHASE, REWARD, SERIAL, STEP, SUPERVISOR, UTILITY, as_logged,
                              serial_text)
from fggrl.log.writer import CHUNK_SIZE


def run_messages(n: int, seed: int = 1) -> list[tuple[str, dict]]:
    """About ``n`` messages shaped like a run's: ~50 per step."""
    rng = random.Random(seed)
    out: list[tuple[str, dict]] = []
    step = 0
    state = [rng.randint(0, 5) for _ in range(6)]
    while len(out) < n:
        step += 1
        nxt = [rng.randint(0, 5) for _ in range(6)]
        v = rng.randint(1, 4)
        margin = round(rng.uniform(2, 10), 2)
        at = {"episode": 1, "step": step}
        machine = (("choose", "idle", "choosing"), ("move", "choosing", "moving"), ("done", "moving", "idle"))
        out += [(SUPERVISOR, {**at, "attempt": 1, "trigger": t, "source": a, "dest": b}) for t, a, b in machine]
        out += [(CANDIDATE, {**at, "attempt": 1, "candidate": nxt, "origin": "fsg", "taken": i == 0,
                             "reason": "generated", "fsg_cycles": rng.randint(1, 9), "weight": None}) for i in range(2)]
        out += [(LEG, {**at, "attempt": 1, "leg": i + 1, "move": "support", "from": state[i], "to": nxt[i], "v": v,
                       "touchdown": None}) for i in range(6)]
        out += [(PHASE, {**at, "attempt": 1, "phase": p, "legs": nxt, "margin": margin})
                for p in ("touchdown", "lift", "retract")]
        out += [(SERIAL, {"time_ns": 1_700_000_000_000_000_000 + len(out), "direction": d,
                          "data": serial_text(b"#%dP%dT200\r" % (i, rng.randint(500, 2500)))})
                for i in range(12) for d in ("tx",)]
        out += [(UTILITY, {**at, "kind": "reward", "from": state, "to": nxt, "before": rng.random(),
                           "after": rng.random(), "factor": None, "reward": -0.3, "weight": 0.8 ** k, "reason": None})
                for k in range(5)]
        out += [(UTILITY, {**at, "kind": "evaporate", "from": None, "to": None, "before": None, "after": None,
                           "factor": 0.9, "reward": None, "weight": None, "reason": None}) for _ in range(14)]
        out.append((REWARD, {**at, "reward": -0.3, "equation": "eq1", "margin": margin, "v_commanded": v, "v_used": v}))
        out.append((STEP, {**at, "epoch": "A", "legs": "six", "state": state, "next": nxt, "v_commanded": v,
                           "v_used": v, "source": "fsg", "margin": margin, "reward": -0.3, "attempts": 1, "falls": 0,
                           "memorized_states": step, "memorized_transitions": step}))
        state = nxt
    return out[:n]


def bench_write(msgs, path: Path, **writer_args) -> dict:
    t0 = time.perf_counter()
    with LogWriter(path, metadata={"seed": "1"}, overwrite=True, **writer_args) as w:
        for topic, m in msgs:
            w.write(topic, m)
    dt = time.perf_counter() - t0
    t1 = time.perf_counter()
    log = read_log(path)
    rt = time.perf_counter() - t1
    assert log.complete and len(log.messages) == len(msgs)
    size = path.stat().st_size
    return {"write_s": dt, "msg_per_s": len(msgs) / dt, "us_per_msg": dt / len(msgs) * 1e6,
            "bytes_per_msg": size / len(msgs), "bytes": size, "read_s": rt, "read_msg_per_s": len(msgs) / rt}


# The child writes messages stamped with time.time_ns() and reports every 50th stamp (and the last of
# each burst) on stdout, so the parent knows what was written. "busy": as fast as it can (chunks fill
# up and go out by size); "slow": ~200 messages/s, like a serial robot (chunks go out by time);
# "burst": 0.2 s as fast as it can, then 0.6 s idle.
_CHILD = """
import sys, time
from fggrl.log import LogWriter
pattern = sys.argv[2]
with LogWriter(sys.argv[1], metadata={"seed": "0"}) as w:
    print("ready", flush=True)
    i = 0
    while True:
        t_end = time.time() + (0.2 if pattern == "burst" else 3600)
        while time.time() < t_end:
            t = time.time_ns()
            w.write("/fggrl/run", {"event": "start", "detail": str(t)})
            i += 1
            if i % 50 == 0 or pattern == "slow":
                print(t, flush=True)
            if pattern == "slow":
                time.sleep(0.005)
        print(t, flush=True)
        time.sleep(0.6)
"""


def bench_kill(path: Path, pattern: str, after: float) -> dict:
    """Kill a writing child with SIGKILL ``after`` s after it is ready; what did the log keep?"""
    path.unlink(missing_ok=True)
    child = subprocess.Popen([sys.executable, "-c", _CHILD, str(path), pattern], stdout=subprocess.PIPE, text=True)
    reported = []
    try:
        assert child.stdout.readline().strip() == "ready"
        reader = threading.Thread(target=lambda: reported.extend(int(line) for line in child.stdout), daemon=True)
        reader.start()
        time.sleep(after)
        t_kill = time.time_ns()
        os.kill(child.pid, signal.SIGKILL)
    finally:
        if child.poll() is None:
            child.kill()
        child.wait()
    reader.join()
    log = read_log(path)
    newest = max(int(m["detail"]) for m in log.of("/fggrl/run"))
    return {"messages": len(log.messages), "lost_s": max(0, max(reported) - newest) / 1e9,
            "age_s": (t_kill - newest) / 1e9, "note": log.recovered}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--messages", type=int, default=60_000)
    ap.add_argument("--kills", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="20k messages, 2 kills per pattern")
    args = ap.parse_args()
    n, kills = (20_000, 2) if args.quick else (args.messages, args.kills)
    msgs = run_messages(n)
    enc = json.JSONEncoder(separators=(",", ":")).encode
    t0 = time.perf_counter()
    for t, m in msgs:
        enc(as_logged(t, m))
    json_us = (time.perf_counter() - t0) / n * 1e6
    print(f"{n} messages; JSON encoding alone (optional values left out) {json_us:.2f} us/message, "
          f"{sum(len(enc(as_logged(t, m))) for t, m in msgs) / n:.0f} bytes/message uncompressed; B/msg below "
          "includes the message indexes (16 bytes a message, uncompressed)")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        print(f"{'chunk':>8} {'write s':>8} {'msg/s':>9} {'us/msg':>7} {'B/msg':>6} {'read s':>7} {'read msg/s':>10}")
        for chunk in sorted({16 * 1024, CHUNK_SIZE, 256 * 1024}):
            best = min((bench_write(msgs, path, chunk_size=chunk) for _ in range(3)), key=lambda r: r["write_s"])
            mark = "  (default)" if chunk == CHUNK_SIZE else ""
            print(f"{chunk // 1024:>7}K {best['write_s']:>8.3f} {best['msg_per_s']:>9,.0f} {best['us_per_msg']:>7.2f} "
                  f"{best['bytes_per_msg']:>6.1f} {best['read_s']:>7.3f} {best['read_msg_per_s']:>10,.0f}{mark}")
        print("SIGKILL recovery: lost = newest message written - newest read back; "
              "age = kill time - newest read back")
        for pattern in ("busy", "slow", "burst"):
            rs = [bench_kill(path, pattern, 1.0 + 0.37 * k) for k in range(kills)]
            lost, age = [r["lost_s"] for r in rs], [r["age_s"] for r in rs]
            print(f"  {pattern:>5}: lost median {statistics.median(lost):.3f} s, max {max(lost):.3f} s; "
                  f"age max {max(age):.3f} s; {statistics.mean(r['messages'] for r in rs):,.0f} messages recovered")
        print(f"  e.g. {rs[-1]['note']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
