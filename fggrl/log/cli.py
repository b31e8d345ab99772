"""The ``fggrl log`` subcommands: ``log info LOG`` and ``log export LOG --topic T --csv [-o FILE]``.

Handlers return an exit code and raise LogError (an FggrlError) for an unreadable log; the main
command line prints that one line. A log that was only partly recovered is a warning on stderr.
"""

from __future__ import annotations

import json
import os
import sys

from fggrl.log.errors import LogError


def add_parsers(subparsers) -> None:
    """Add ``log`` with its ``info`` and ``export`` subcommands to an argparse subparsers object."""
    log = subparsers.add_parser("log", help="inspect a run's MCAP log", description="Inspect a run's MCAP log.")
    sub = log.add_subparsers(dest="log_command", metavar="COMMAND", required=True)

    p = sub.add_parser("info", help="topics, message counts, duration, seed, completeness")
    p.add_argument("log", metavar="LOG", help="an .mcap file written by fggrl")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_info)

    p = sub.add_parser("export", help="one topic's messages as CSV (states as '4 3 0 4 0 5')")
    p.add_argument("log", metavar="LOG", help="an .mcap file written by fggrl")
    p.add_argument("--topic", required=True, metavar="T", help="e.g. /fggrl/step")
    fmt = p.add_mutually_exclusive_group(required=True)
    fmt.add_argument("--csv", action="store_true", help="write CSV")
    p.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of standard output")
    p.set_defaults(func=_export)


def _info(args) -> int:
    from fggrl.log.info import format_info, info

    d = info(args.log)
    print(json.dumps(d, indent=2) if args.json else format_info(d))
    return 0


def _export(args) -> int:
    from fggrl.log.info import write_csv
    from fggrl.log.reader import read_log

    log = read_log(args.log)
    if not log.complete:
        print(f"warning: {log.path}: {log.recovered}", file=sys.stderr)
    if args.output is None:
        try:
            write_csv(log, args.topic, sys.stdout)
            sys.stdout.flush()
        except BrokenPipeError:  # `... | head`: the reader has seen enough
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    try:
        with open(args.output, "w", newline="", encoding="utf-8") as out:
            n = write_csv(log, args.topic, out)
    except OSError as e:
        raise LogError(f"cannot write {args.output}: {e.strerror or e}") from None
    print(f"{n} rows of {args.topic} written to {args.output}", file=sys.stderr)
    return 0
