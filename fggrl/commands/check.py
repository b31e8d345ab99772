"""``fggrl check LOG``: audit a recorded run against the paper's rules (exit 1 on any violation)."""

from __future__ import annotations


def add_parsers(sub) -> None:
    p = sub.add_parser("check", help="audit a log against the paper's rules, without re-running it")
    p.add_argument("log", nargs="?", help="an fggrl MCAP log")
    p.add_argument("--max", type=int, default=20, help="violations to print (default 20; all are counted)")
    p.add_argument("--rules", action="store_true", help="list the rules checked and exit")
    p.set_defaults(func=run)


def run(args) -> int:
    import time

    from fggrl.audit.check import RULES, check_contents
    from fggrl.errors import UsageError
    from fggrl.log.reader import stream_log

    if args.rules:
        for name, doc in RULES.items():
            print(f"{name:<16} {doc}")
        return 0
    if args.log is None:
        raise UsageError("check needs a LOG to audit (or --rules to list the rules)")
    if args.max < 0:
        raise UsageError(f"--max {args.max}: the violations to print are 0 or more")
    t0 = time.perf_counter()
    contents = stream_log(args.log, marks=True)  # a damaged record is judged where it stands
    report = check_contents(contents)  # reads the log as it goes: what was lost is known at the end
    dt = time.perf_counter() - t0
    if contents.recovered:
        print(f"{args.log}: {contents.recovered}; checked the recovered part")
    for v in report.violations[: args.max]:
        print(v)
    if len(report.violations) > args.max:
        print(f"... and {len(report.violations) - args.max} more")
    for n in report.notes:
        print(f"note: {n}")
    skipped = report.not_audited
    if skipped:
        print("not audited: " + ", ".join(f"{t} ({n:,} events)" for t, n in skipped.items()))
    verdict = "all rules hold" if report.ok else f"{len(report.violations)} violations"
    audited = report.events - sum(skipped.values())
    print(f"checked {report.events:,} events ({audited:,} audited) in {report.steps} steps ({dt:.2f} s): {verdict}")
    return 0 if report.ok else 1
