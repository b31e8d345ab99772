"""The ``fggrl log`` subcommands: ``log info LOG``, ``log export LOG --format F (--topic T [-o F] | --all --out D)``,
``log upgrade IN OUT``.

Handlers return an exit code and raise LogError (an FggrlError) for an unreadable log; the main
command line prints that one line. A log that was only partly recovered is a warning on stderr.
"""

from __future__ import annotations

import json
import os
import sys

from fggrl.errors import UsageError
from fggrl.log.export import FORMATS
from fggrl.outputs import no_negative_zero


def add_parsers(subparsers) -> None:
    """Add ``log`` with its ``info`` and ``export`` subcommands to an argparse subparsers object."""
    log = subparsers.add_parser("log", help="inspect a run's MCAP log", description="Inspect a run's MCAP log.")
    sub = log.add_subparsers(dest="log_command", metavar="COMMAND", required=True)

    p = sub.add_parser("info", help="topics, message counts, duration, seed, completeness")
    p.add_argument("log", metavar="LOG", help="an .mcap file written by fggrl")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_info)

    p = sub.add_parser("export", help="topics as CSV, JSON Lines or Parquet, for pandas (states as '4 3 0 4 0 5')",
                       description="Export one topic to a file or standard output, or every topic into a folder.")
    p.add_argument("log", metavar="LOG", help="an .mcap file written by fggrl")
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--topic", metavar="T", help="e.g. /fggrl/step")
    which.add_argument("--all", action="store_true", help="every topic, one file each, into --out DIR")
    fmt = p.add_mutually_exclusive_group(required=True)
    fmt.add_argument("--format", choices=FORMATS, help="csv, jsonl or parquet (pip install 'fggrl[parquet]')")
    fmt.add_argument("--csv", dest="format", action="store_const", const="csv", help="the same as --format csv")
    p.add_argument("-o", "--output", metavar="FILE", help="--topic: write to FILE instead of standard output "
                                                           "(- is standard output)")
    p.add_argument("--out", metavar="DIR", help="--all: the folder to write into (created if need be)")
    p.set_defaults(func=_export)

    p = sub.add_parser("upgrade", help="rewrite a log of an older format into the current one",
                       description="Rewrite a log of an older format (fggrl.log.upgrade) into the current one.")
    p.add_argument("log", metavar="IN", help="an fggrl log of an older format")
    p.add_argument("out", metavar="OUT", help="the log to write (not IN; replaced if it exists)")
    p.set_defaults(func=_upgrade)


def _info(args) -> int:
    from fggrl.log.info import format_info, info

    d = info(args.log)
    print(json.dumps(no_negative_zero(d), indent=2) if args.json else format_info(d))
    return 0


def _export(args) -> int:
    from fggrl.log.export import export, export_all, write_csv, write_jsonl
    from fggrl.log.reader import stream_log

    if args.all and not args.out:
        raise UsageError("--all writes one file per topic: give the folder with --out DIR")
    if args.topic and args.out:
        raise UsageError("--out DIR goes with --all; for one topic use -o FILE")
    to_stdout = args.output in (None, "-")
    if args.format == "parquet" and args.topic and to_stdout:
        raise UsageError("parquet is binary: give the file with -o FILE")
    if args.output is not None:
        from fggrl.specs.paths import output_file

        output_file(args.output, "-o")  # its folder made and checked before the log is read
    if args.all:
        written, log = export_all(args.log, args.format, args.out)
        for topic, path, n in written:
            print(f"{n} rows of {topic} written to {path}", file=sys.stderr)
        _warn_if_partial(log)
        return 0
    log = stream_log(args.log, topics={args.topic})  # only this topic is decoded, and only it is held
    if to_stdout:
        try:
            (write_csv if args.format == "csv" else write_jsonl)(log, args.topic, sys.stdout)
            sys.stdout.flush()
        except BrokenPipeError:  # `... | head`: the reader has seen enough
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 0
        _warn_if_partial(log)
        return 0
    n = export(log, args.topic, args.format, args.output)
    print(f"{n} rows of {args.topic} written to {args.output}", file=sys.stderr)
    _warn_if_partial(log)
    return 0


def _upgrade(args) -> int:
    from fggrl.log.upgrade import upgrade

    u = upgrade(args.log, args.out)
    scene = f", the 3D scene drawn again ({u.scene:,} messages)" if u.scene else ""
    seal = "" if u.resealed else "; its end event was not sealed again (there is none, or its seal did not hold)"
    print(f"{args.out}: format-{u.from_format} log {args.log} rewritten: {u.messages:,} events{scene}{seal}",
          file=sys.stderr)
    if u.recovered:
        print(f"{args.log}: {u.recovered}; {args.out} holds what it held", file=sys.stderr)
        return 2
    return 0


def _warn_if_partial(log) -> None:
    """A warning on stderr when the log (a stream, read here to its end if need be) was only partly recovered."""
    for _ in log.messages:
        pass
    if not log.complete:
        print(f"warning: {log.path}: {log.recovered}", file=sys.stderr)
