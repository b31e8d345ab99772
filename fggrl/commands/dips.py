"""``fggrl dips``: how epochs A, C and E fail, episode by episode on the reference engine (fggrl.batch.dips)."""

from __future__ import annotations

from fggrl import arguments as A

SEED = 1000  # docs/reproduction.md: the first 1000 confirmation episodes, run seed 1000


def add_parsers(sub) -> None:
    p = sub.add_parser("dips", help="how A, C and E fail: where the last ten steps come from, which dip to 6 cm, "
                                    "the five-legged cycles E settles into")
    p.add_argument("--episodes", type=A.episodes, default=1000,
                   help=f"number of episodes (default 1000; at most {A.MAX_EPISODES:,})")
    p.add_argument("--seed", type=A.seed, default=SEED, help=f"run seed (default {SEED}, the held-out seeds)")
    p.add_argument("--experiment", help="experiment spec (default: specs/experiments/paper-table1.toml)")
    p.add_argument("--robot", help="robot spec (default: the experiment's)")
    p.add_argument("--learning", help="learning spec (default: the experiment's), e.g. specs/learning-section6.toml")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a spec value by dotted key, as in fggrl montecarlo (repeatable)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a report")
    p.set_defaults(func=run)


def run(args) -> int:
    import json

    from fggrl.batch.dips import count_dips, format_report
    from fggrl.commands.montecarlo import load_setup
    from fggrl.outputs import no_negative_zero

    d = count_dips(load_setup(args), args.episodes, args.seed)
    print(json.dumps(no_negative_zero(d.to_json()), indent=2) if args.json else format_report(d))
    return 0
