"""The serial robot's link budget: command bytes per iteration and the time one iteration takes.

    .venv/bin/python bench/bench_serial.py            # shipped move times (~1.3 s an iteration)
    .venv/bin/python bench/bench_serial.py --quick    # move times / 10

For each gait: bytes per iteration (counted on a dry run: one Q poll per move), the host's own
time per iteration (inverse kinematics, encoding, parsing; dry run, no waiting), the move times it
commands (T of every group move) plus the settle wait, the modelled wire time at 9600 and 115200
baud (10 bits a byte), and the iteration measured end to end against the virtual SSC-32 on a
pseudo-terminal emulating that baud rate. Overhead = measured - (moves + settle).
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import re
import statistics
import time

from fggrl.backends.base import Iteration
from fggrl.backends.serial import SerialBackend
from fggrl.hardware.spec import load_hardware
from fggrl.hardware.virtual import VirtualRobotServer, VirtualSSC32
from fggrl.specs.robot import load_robot

GAITS = {  # name: (speed, cycle of states, disabled legs)
    "five-legged v=1 (Fig. 7)": (1, [(0, 5, 0, 3, 5, 0), (4, 0, 2, 4, 0, 0), (5, 0, 3, 0, 4, 0)], (6,)),
    "tripod v=4": (4, [(0, 5, 0, 5, 0, 5), (5, 0, 5, 0, 5, 0)], ()),
}
BAUDS = (9600, 115200)


def iterations(v, cycle, rule, n):
    states = (cycle * (n // len(cycle) + 2))[: n + 1]
    return [Iteration(i, 1, a, b, v, rule) for i, (a, b) in enumerate(zip(states, states[1:]))]


def scaled(hw, f):
    if f == 1:
        return hw
    m = hw.moves
    return dataclasses.replace(
        hw, moves=dataclasses.replace(m, swing_ms=round(m.swing_ms * f), touchdown_ms=round(m.touchdown_ms * f),
                                      lift_ms=round(m.lift_ms * f), retract_ms=round(m.retract_ms * f),
                                      settle_ms=round(m.settle_ms * f)),
        stand_up=tuple(dataclasses.replace(p, ms=round(p.ms * f)) for p in hw.stand_up),
        virtual=dataclasses.replace(hw.virtual, tip_ms=round(hw.virtual.tip_ms * f)))


def dry_run(robot, hw, its):
    """Per iteration, averaged: tx bytes, rx bytes, host seconds, ms of moves commanded + settle."""
    sent = []
    be = SerialBackend(robot, hw, dry_run=True, out=io.StringIO(),
                       events=lambda topic, m: sent.append(m["data"]) if m["direction"] == "tx" else None)
    be.start(its[0].before)
    tx0, rx0, n0 = be.bytes["tx"], be.bytes["rx"], len(sent)
    t = time.perf_counter()
    for it in its:
        be.execute(it)
    host = (time.perf_counter() - t) / len(its)
    move_ms = sum(int(m.group(1)) for line in sent[n0:] for m in [re.search(r"T(\d+)\r$", line)] if m)
    moves = move_ms / len(its) + hw.moves.settle_ms
    return (be.bytes["tx"] - tx0) / len(its), (be.bytes["rx"] - rx0) / len(its), host, moves


def measured(robot, hw, its, baud, disabled):
    hw = dataclasses.replace(hw, serial=dataclasses.replace(hw.serial, baud=baud))
    board = VirtualSSC32(robot, hw, disabled_legs=disabled)
    with VirtualRobotServer(board, baud=baud) as server:
        be = SerialBackend(robot, hw, server.url)
        be.start(its[0].before)
        times, bytes_ = [], []
        for it in its:
            out = be.execute(it)
            assert not out.fell, (it, out)
            times.append(out.detail["seconds"])
            bytes_.append(out.detail["tx_bytes"] + out.detail["rx_bytes"])
        be.close()
    return statistics.mean(times), statistics.mean(bytes_)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="move times / 10")
    ap.add_argument("--n", type=int, default=4, help="iterations measured per gait and baud rate")
    args = ap.parse_args()
    robot = load_robot()
    hw = scaled(load_hardware(), 0.1 if args.quick else 1)
    print(f"hardware {hw.source}{' (move times / 10)' if args.quick else ''}: "
          f"swing {hw.moves.swing_ms} + touchdown {hw.moves.touchdown_ms} + lift {hw.moves.lift_ms} + "
          f"retract {hw.moves.retract_ms} ms, settle {hw.moves.settle_ms} ms")
    for name, (v, cycle, disabled) in GAITS.items():
        its = iterations(v, cycle, robot.landing_rule, args.n)
        tx, rx, host, moves = dry_run(robot, hw, its)
        print(f"\n{name}: {tx:.0f} bytes sent + {rx:.0f} received per iteration; host {host * 1e3:.2f} ms; "
              f"moves commanded + settle {moves:.0f} ms")
        for baud in BAUDS:
            wire = (tx + rx) * 10 / baud * 1e3
            real, nbytes = measured(robot, hw, its, baud, disabled)
            print(f"  {baud:>6} baud: wire {wire:6.1f} ms (model) -> iteration {moves + wire + host * 1e3:7.1f} ms "
                  f"(model), {real * 1e3:7.1f} ms measured ({nbytes:.0f} bytes with polls), "
                  f"overhead {real * 1e3 - moves:6.1f} ms = {100 * (real * 1e3 - moves) / moves:4.1f} %")


if __name__ == "__main__":
    main()
