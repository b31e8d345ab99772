"""The ``fggrl`` command line. Each module of fggrl.commands adds its subcommands; a user error
prints one line and exits non-zero, never a traceback.

A stop signal (Ctrl-C, SIGTERM, SIGHUP) at any moment ends the program with 128 + its number and
one line (fggrl.signals); this module imports little at its top, so that the program's handler is in
place before the heavier imports.
"""

from __future__ import annotations

import sys

from fggrl.signals import describe, exit_at_once


def build_parser():
    import importlib
    import pkgutil

    from fggrl import __version__, commands
    from fggrl.arguments import DefaultsFormatter, Parser, every_parser

    parser = Parser(prog="fggrl", description="Free Gait Generation with Reinforcement Learning")
    parser.add_argument("--version", action="version", version=f"fggrl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"fggrl.commands.{info.name}").add_parsers(sub)
    for p in every_parser(parser):
        p.formatter_class = DefaultsFormatter
    return parser


def console() -> None:
    """The ``fggrl`` program: ``main``, then the process ends."""
    import gc

    exit_at_once()  # (again, for the ``fggrl`` script, which imports this module first)
    code = main()
    gc.freeze()  # spare the collector's last passes over the objects that are about to go (about 0.1 s)
    sys.exit(code)


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` and run the command; a stop signal ends it with one line and its code (fggrl.signals).

    What a command must undo when stopped (a robot to halt, a log to close, workers to end) is done
    inside its own ``stop_on_signals()`` (``fggrl run``, ``virtual-robot``, every worker pool); anywhere
    else in the program a signal ends it at once (``exit_at_once``), and here, for a caller that
    installed nothing, Ctrl-C is one line too.
    """
    command = "fggrl"
    try:
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as exc:  # --help, --version, or a bad argument (said in one line)
            return exc.code if isinstance(exc.code, int) else 0
        command = args.prog  # the subcommand's: every line it prints names it (fggrl.errors)
        from fggrl import commands, progress, signals

        signals.name_command(command)
        progress.configure(json=getattr(args, "json", False), forced=getattr(args, "progress", False))
        commands.invocation[:] = sys.argv[1:] if argv is None else argv  # cited by every figure it writes
        try:
            return _run(args, command)
        finally:
            progress.configure()  # the rule of this command only (a caller may run more in this process)
    except KeyboardInterrupt as exc:  # a stop signal: the command's clean-up has run on the way here
        what, code = describe(exc)
        print(f"{command}: stopped by {what}", file=sys.stderr)
        return code
    finally:
        from fggrl import signals

        signals.name_command("fggrl")  # the command is over (a caller may run another in this process)


def _run(args, command: str) -> int:
    from fggrl.errors import USAGE, FggrlError, one_line

    try:
        return int(args.func(args) or 0)
    except FggrlError as exc:
        print(f"{command}: {one_line(exc)}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:  # the reader of our output went away (``fggrl ... | head``)
        return 0
    except OSError as exc:  # a file, folder or port the command could not use: a user's problem, not a bug
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{command}: {one_line(f'{where}{exc.strerror or exc}')}", file=sys.stderr)
        return USAGE


if __name__ == "__main__":
    console()
