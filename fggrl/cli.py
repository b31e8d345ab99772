"""The ``fggrl`` command line. Each module of fggrl.commands adds its subcommands; a user error
prints one line and exits non-zero, never a traceback."""

from __future__ import annotations

import argparse
import gc
import importlib
import pkgutil
import sys

from fggrl import __version__, commands
from fggrl.errors import FggrlError, one_line


class DefaultsFormatter(argparse.HelpFormatter):
    """--help names every option's default: the help's own words, else ``(default: X)`` (``none`` if unset)."""

    def _get_help_string(self, action) -> str:
        text = action.help or ""
        optional = action.option_strings or action.nargs in ("?", "*")
        if not optional or "default" in text or action.default is argparse.SUPPRESS or action.nargs == 0:
            return text  # a required argument, a subcommand, or a flag (off unless given)
        shown = "none" if action.default is None or action.default == [] else "%(default)s"
        return f"{text} (default: {shown})".lstrip()


def _every_parser(parser):
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                yield from _every_parser(child)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fggrl", description="Free Gait Generation with Reinforcement Learning")
    parser.add_argument("--version", action="version", version=f"fggrl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"fggrl.commands.{info.name}").add_parsers(sub)
    for p in _every_parser(parser):
        p.formatter_class = DefaultsFormatter
    return parser


def console() -> None:
    """The ``fggrl`` program: ``main``, then the process ends."""
    code = main()
    gc.freeze()  # spare the collector's last passes over the objects that are about to go (about 0.1 s)
    sys.exit(code)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    commands.invocation[:] = sys.argv[1:] if argv is None else argv  # cited by every figure it writes
    try:
        return int(args.func(args) or 0)
    except FggrlError as exc:
        print(f"fggrl {args.command}: {one_line(exc)}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:  # the reader of our output went away (``fggrl ... | head``)
        return 0
    except OSError as exc:  # a file, folder or port the command could not use: a user's problem, not a bug
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"fggrl {args.command}: {one_line(f'{where}{exc.strerror or exc}')}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"fggrl {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    console()
