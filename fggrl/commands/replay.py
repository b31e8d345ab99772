"""``fggrl replay LOG``: re-run a logged episode from its stored specs and seed; exit 1 if it differs."""


def add_parsers(sub) -> None:
    p = sub.add_parser("replay", help="re-run a log from the specs and seed it stores and compare event by event")
    p.add_argument("log", help="an fggrl MCAP log")
    p.add_argument("--backend", choices=("sim",), default="sim",
                   help="the robot a replay runs on: the simulated one, the only one (default: sim); a serial or "
                        "MuJoCo run is re-run with the falls its robot had, and where they differ from the "
                        "model's is reported")
    p.set_defaults(func=run)


def run(args) -> int:
    from fggrl.audit.replay import format_report, replay_log

    report = replay_log(args.log, args.backend)
    print(format_report(report))
    return 0 if report.identical else 1
