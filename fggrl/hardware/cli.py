"""``fggrl virtual-robot``: a virtual SSC-32 hexapod on a pseudo-terminal or a loopback TCP port."""

from __future__ import annotations

import time

from fggrl.errors import FggrlError, UsageError


class ServerStopped(FggrlError):
    """Ctrl-C, SIGTERM or SIGHUP stopped the virtual robot (exit 128 + the signal)."""

    def __init__(self, message: str, exit_code: int):
        super().__init__(message)
        self.exit_code = exit_code


def faults_of(args):
    """The Faults the command line asks for (its counts already bounded by fggrl.arguments)."""
    from fggrl.hardware.virtual import Faults

    counts = {name: getattr(args, name, None) for name in ("silent_after", "garbage_after", "disconnect_after")}
    return Faults(**counts, switches=getattr(args, "switches", None))


def run(args) -> int:
    """Serve until stopped (Ctrl-C, SIGTERM, SIGHUP) or the link drops; errors reach the command line as one line."""
    from fggrl.hardware.poses import check_reach
    from fggrl.hardware.spec import load_hardware
    from fggrl.hardware.virtual import VirtualRobotServer, VirtualSSC32
    from fggrl.signals import describe, stop_on_signals
    from fggrl.specs.robot import load_robot

    faults = faults_of(args)  # --tcp, --disable-leg and the counts are checked by their argparse types
    robot, hw = load_robot(args.robot), load_hardware(args.hardware)
    problems = check_reach(robot, hw)
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise UsageError(f"{hw.source} does not fit {robot.source}: {problems[0]}{more}")
    say = (lambda text: print(text, flush=True)) if args.verbose else None
    board = VirtualSSC32(robot, hw, disabled_legs=args.disable_leg, faults=faults,
                         on_event=lambda text: print(f"virtual robot {text}", flush=True))
    server = VirtualRobotServer(board, tcp_port=args.tcp, baud=hw.serial.baud if args.emulate_baud else None, log=say)
    view = _live_view(args, board, robot, hw)  # before serving: a port in use stops it here
    with stop_on_signals():
        try:
            url = server.start()
            injected = [f"leg {', '.join(map(str, args.disable_leg))} disabled"] if args.disable_leg else []
            injected += faults.describe()
            notes = "".join(f", {x}" for x in injected)
            print(f"virtual SSC-32 ({hw.virtual.version}{notes}) at {url}", flush=True)
            while server.alive:
                time.sleep(0.2)
            print("virtual robot: link dropped", flush=True)
        except KeyboardInterrupt as exc:
            what, code = describe(exc)
            raise ServerStopped(f"stopped by {what} after {len(board.received)} commands", code) from None
        finally:
            server.stop()
            if view is not None:
                view.stop()
                view.live.close()
    return 0


def _live_view(args, board, robot, hw):
    """``--live``: the body drawn for Foxglove (fggrl.view.board), or None."""
    if getattr(args, "live", None) is None:
        return None
    from fggrl.view.board import BoardView
    from fggrl.view.frames import RobotFrames
    from fggrl.view.live import LiveView, parse_address

    live = LiveView(*parse_address(args.live), name="fggrl virtual-robot")
    print(f"live view: {live.url}", flush=True)
    return BoardView(board, live, RobotFrames(robot, hw)).start()
