"""The argparse types every command shares: whole numbers within bounds, seeds, worker counts, TCP ports,
HOST:PORT addresses and comma-separated names.

A value outside them is refused while the command line is read, before any work, in one line that
names the option (``fggrl montecarlo: argument --episodes: ...``) with exit code 2. Numbers are
written in decimal digits only: Python's ``int`` would also take ``+47007``, `` 7 `` and ``47_009``.

The largest sizes a command accepts (each option's ``--help`` says it; docs/reproduction.md uses far
smaller ones) keep a mistyped size from running for days or exhausting memory before it says anything:
"""

from __future__ import annotations

import argparse
import re

MAX_SEED = 2**63 - 1  # a run seed: SeedSequence takes any non-negative integer; logs and CSVs hold an int64
MAX_EPISODES = 10_000_000  # episodes of a study (montecarlo, sweep, robot-study, benchmark, search)
MAX_STEPS = 1_000_000  # robot steps of one run (run, benchmark agents); a logged run keeps every step
MAX_SEEDS = 10_000  # runs per agent and task (benchmark agents)
MAX_SAMPLES = 10_000_000  # sampled states or transitions (physics compare)
MAX_ROBOTS = 10_000  # robots drawn within a hardware spec's tolerances (physics compare)
MAX_TRIALS = 100_000  # trials of a search study
MAX_JOBS = 4096  # worker processes asked for; a local pool is then capped at the CPUs (fggrl.batch.runner)
MAX_PORT = 65535

_DIGITS = re.compile(r"-?[0-9]+")


def whole_number(text: str, low: int, high: int) -> int:
    """``text`` as an integer in ``low .. high``, written in decimal digits; ArgumentTypeError otherwise."""
    n = int(text) if _DIGITS.fullmatch(text) and len(text) <= 40 else None
    if n is None or not low <= n <= high:
        shown = text if len(text) <= 40 else f"{text[:40]}... ({len(text)} characters)"
        raise argparse.ArgumentTypeError(f"expected a whole number from {low:,} to {high:,}, got {shown!r}")
    return n


def bounded(low: int, high: int, name: str = "number"):
    """The argparse type of a whole number in ``low .. high`` (``name`` is what --help calls its kind)."""
    def parse(text: str) -> int:
        return whole_number(text, low, high)

    parse.__name__ = name  # argparse names the type by it in its messages
    return parse


seed = bounded(0, MAX_SEED, "seed")
episodes = bounded(1, MAX_EPISODES, "episodes")
episodes_or_none = bounded(0, MAX_EPISODES, "episodes")  # where 0 runs none
steps = bounded(1, MAX_STEPS, "steps")
jobs = bounded(1, MAX_JOBS, "jobs")
port = bounded(0, MAX_PORT, "port")
leg = bounded(1, 6, "leg")  # legs are numbered 1..6 (section 2)


class DistinctLegs(argparse.Action):
    """A repeatable leg option (``--deficient 1 --deficient 3``): each leg once; one named twice is refused."""

    def __call__(self, parser, namespace, value, option_string=None):
        legs = list(getattr(namespace, self.dest, None) or [])
        if value in legs:
            raise argparse.ArgumentError(self, f"leg {value} is named twice")
        setattr(namespace, self.dest, [*legs, value])


def split_address(text: str, default_host: str = "127.0.0.1") -> tuple[str, int]:
    """``HOST:PORT``, ``[IPV6]:PORT``, ``:PORT`` or ``PORT`` -> (host, port); ArgumentTypeError otherwise."""
    if text.startswith("["):
        host, close, rest = text[1:].partition("]")
        if not close or not rest.startswith(":") or not host:
            raise argparse.ArgumentTypeError(f"expected [IPV6]:PORT, got {text!r}")
        number = rest[1:]
    else:
        host, _, number = text.rpartition(":")
        if ":" in host:
            raise argparse.ArgumentTypeError(f"an IPv6 host goes in brackets, e.g. [::1]:8765, got {text!r}")
    try:
        return host or default_host, whole_number(number, 0, MAX_PORT)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT with a port 0..{MAX_PORT}, got {text!r}") from None


def serial_port(text: str) -> str:
    """The argparse type of a serial port: a device (/dev/ttyUSB0) or a pyserial URL, whose HOST:PORT is
    checked here for socket:// and rfc2217:// as every address is (pyserial's own message is garbled)."""
    scheme, sep, rest = text.partition("://")
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a port, e.g. /dev/ttyUSB0 or socket://127.0.0.1:47007")
    if sep and scheme in ("socket", "rfc2217"):
        host_port = rest.split("?", 1)[0]
        if not host_port.rpartition(":")[0]:
            raise argparse.ArgumentTypeError(f"expected {scheme}://HOST:PORT, got {text!r}")
        try:
            split_address(host_port)
        except argparse.ArgumentTypeError as exc:
            raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None
    return text


def address(text: str) -> str:
    """The argparse type of ``HOST:PORT``: checked here, given back as written (a ``const`` is a string too)."""
    split_address(text)
    return text


def names(text: str) -> tuple[str, ...]:
    """The argparse type of a comma-separated list of names: at least one, none empty, none twice."""
    items = tuple(part.strip() for part in text.split(","))
    if not any(items):
        raise argparse.ArgumentTypeError(f"expected one or more comma-separated names, got {text!r}")
    if "" in items:
        raise argparse.ArgumentTypeError(f"an empty name in {text!r}")
    twice = sorted({n for n in items if items.count(n) > 1})
    if twice:
        raise argparse.ArgumentTypeError(f"{', '.join(twice)} named twice in {text!r}")
    return items


def url_host(host: str) -> str:
    """``host`` as it goes in a URL: an IPv6 address in brackets (``ws://[::1]:8765``)."""
    return f"[{host}]" if ":" in host else host


class DefaultsFormatter(argparse.HelpFormatter):
    """--help names every option's default: the help's own words, else ``(default: X)`` (``none`` if unset)."""

    def _get_help_string(self, action) -> str:
        text = action.help or ""
        optional = action.option_strings or action.nargs in ("?", "*")
        if not optional or "default" in text or action.default is argparse.SUPPRESS or action.nargs == 0:
            return text  # a required argument, a subcommand, or a flag (off unless given)
        shown = "none" if action.default is None or action.default == [] else "%(default)s"
        return f"{text} (default: {shown})".lstrip()


def every_parser(parser):
    """``parser`` and each of its subcommands' parsers, depth first."""
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                yield from every_parser(child)


class Parser(argparse.ArgumentParser):
    """The command line's parser (and, through ``add_subparsers``, every subcommand's): a bad argument is
    one line naming it and the subcommand it was given to (``fggrl run: unrecognized arguments: --plot x``),
    exit code 2, without the usage block. The namespace's ``prog`` is the subcommand's (``fggrl log export``)."""

    def parse_known_args(self, args=None, namespace=None):
        namespace, extras = super().parse_known_args(args, namespace)
        if not getattr(namespace, "prog", None):  # the deepest subcommand's parser returns first
            namespace.prog = self.prog
        return namespace, extras

    def parse_args(self, args=None, namespace=None):
        namespace, extras = self.parse_known_args(args, namespace)
        if extras:
            from fggrl.errors import one_line

            self.exit(2, f"{namespace.prog}: {one_line('unrecognized arguments: ' + ' '.join(extras))} "
                         f"(see {namespace.prog} --help)\n")
        return namespace

    def error(self, message: str):
        from fggrl.errors import one_line

        self.exit(2, f"{self.prog}: {one_line(message)} (see {self.prog} --help)\n")
