"""``fggrl virtual-robot``: a virtual SSC-32 hexapod on a pseudo-terminal or a loopback TCP port."""

from __future__ import annotations

import argparse
import sys
import time

from fggrl.errors import FggrlError, UsageError
from fggrl.hardware.poses import check_reach
from fggrl.hardware.spec import load_hardware
from fggrl.hardware.virtual import VirtualRobotServer, VirtualSSC32
from fggrl.specs.robot import load_robot


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("virtual-robot", help="serve a virtual SSC-32 hexapod for the serial backend",
                              description="Serve a virtual SSC-32 hexapod on a pseudo-terminal (default) or on "
                                          "socket://127.0.0.1:PORT; point the serial backend at the printed URL.")
    p.add_argument("--tcp", type=int, metavar="PORT", help="listen on 127.0.0.1:PORT instead of a pseudo-terminal")
    p.add_argument("--disable-leg", type=int, action="append", default=[], metavar="N",
                   help="leg N (1..6) never reaches the ground (repeatable)")
    p.add_argument("--robot", metavar="SPEC", help="robot spec (default specs/ea308.toml)")
    p.add_argument("--hardware", metavar="SPEC", help="hardware spec (default specs/ea308-hardware.toml)")
    p.add_argument("--emulate-baud", action="store_true", help="delay bytes as the spec's baud rate would")
    p.add_argument("--verbose", "-v", action="store_true", help="print every command received")
    p.set_defaults(func=main_virtual_robot)
    return p


def main_virtual_robot(args) -> int:
    """Run until interrupted; one-line errors, exit code of the error."""
    try:
        return _run(args)
    except FggrlError as exc:
        print(f"fggrl virtual-robot: error: {exc}", file=sys.stderr)
        return exc.exit_code


def _run(args) -> int:
    if args.tcp is not None and not 0 <= args.tcp <= 65535:
        raise UsageError(f"--tcp {args.tcp}: not a TCP port (0..65535)")
    for n in args.disable_leg:
        if not 1 <= n <= 6:
            raise UsageError(f"--disable-leg {n}: legs are numbered 1..6")
    robot, hw = load_robot(args.robot), load_hardware(args.hardware)
    problems = check_reach(robot, hw)
    if problems:
        raise UsageError(f"{hw.source} does not fit {robot.source}: {problems[0]} (and {len(problems) - 1} more)")
    say = (lambda text: print(text, flush=True)) if args.verbose else None
    board = VirtualSSC32(robot, hw, disabled_legs=args.disable_leg,
                         on_event=lambda text: print(f"virtual robot {text}", flush=True))
    server = VirtualRobotServer(board, tcp_port=args.tcp, baud=hw.serial.baud if args.emulate_baud else None, log=say)
    url = server.start()
    dead = f", leg {', '.join(map(str, args.disable_leg))} disabled" if args.disable_leg else ""
    print(f"virtual SSC-32 ({hw.virtual.version}{dead}) at {url}", flush=True)
    try:
        while server.alive:
            time.sleep(0.2)
        print("virtual robot: link dropped", flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0


def main(argv=None) -> int:
    """``python -m fggrl.hardware.cli virtual-robot ...`` until the main command line wires it in."""
    parser = argparse.ArgumentParser(prog="fggrl")
    add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
