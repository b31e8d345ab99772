"""``fggrl virtual-robot``: a virtual SSC-32 hexapod on a pseudo-terminal or a TCP port."""

from fggrl import arguments as A
from fggrl.view import LIVE_ADDRESS

SWITCHES = ("closed", "open")  # fggrl.hardware.virtual.Stuck (not imported here: start-up stays light)


def add_parsers(subparsers) -> None:
    p = subparsers.add_parser("virtual-robot", help="serve a virtual SSC-32 hexapod for the serial backend",
                              description="Serve a virtual SSC-32 hexapod on a pseudo-terminal (default) or on "
                                          "socket://127.0.0.1:PORT; point the serial backend at the printed URL.")
    p.add_argument("--tcp", type=A.port, metavar="PORT", help="listen on 127.0.0.1:PORT (default: a pseudo-terminal)")
    p.add_argument("--robot", metavar="SPEC", help="robot spec (default specs/ea308.toml)")
    p.add_argument("--hardware", metavar="SPEC", help="hardware spec (default specs/ea308-hardware.toml)")
    p.add_argument("--emulate-baud", action="store_true", help="delay bytes as the spec's baud rate would")
    p.add_argument("--verbose", "-v", action="store_true", help="print every command received")
    p.add_argument("--live", nargs="?", type=A.address, const=LIVE_ADDRESS, metavar="HOST:PORT",
                   help=f"draw the virtual body for Foxglove over WebSocket (default {LIVE_ADDRESS}; docs/viewing.md)")
    faults = p.add_argument_group("fault injection", "make the board misbehave, to try the serial backend's "
                                                     "safe stop (commands are counted from the first, VER)")
    faults.add_argument("--disable-leg", type=A.leg, action="append", default=[], metavar="N",
                        help="leg N (1..6) never reaches the ground, like the paper's deficient leg (repeatable)")
    faults.add_argument("--switches", choices=SWITCHES,
                        help="the body switches read stuck: 'closed' (the body never rises) or 'open' "
                             "(a fall goes unseen); default: they work")
    faults.add_argument("--silent-after", type=A.bounded(0, A.MAX_STEPS), metavar="N", help="stop answering and acting after N commands (default: never)")
    faults.add_argument("--garbage-after", type=A.bounded(0, A.MAX_STEPS), metavar="N", help="answer garbage after N commands (default: never)")
    faults.add_argument("--disconnect-after", type=A.bounded(0, A.MAX_STEPS), metavar="N", help="drop the link after N commands (default: never)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from fggrl.hardware.cli import run

    return run(args)
