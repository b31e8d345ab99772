"""``fggrl state``: what the model says about one state (margin, rule of neighbourhood, -1/-2, successors)."""

from __future__ import annotations

from fggrl import arguments as A


def add_parsers(sub) -> None:
    p = sub.add_parser("state", help="explain one state: margin, rule of neighbourhood, -1/-2 at each speed")
    p.add_argument("state", help="six leg-states, e.g. 3-0-3-0-3-3 or '[3 0 3 0 3 3]'")
    p.add_argument("--speed", help="only this speed (1-4; default: every speed)")
    p.add_argument("--deficient", type=A.leg, action=A.DistinctLegs, default=[], metavar="LEG",
                   help="a leg that never supports (repeatable)")
    p.add_argument("--robot", help="robot spec (default: specs/ea308.toml)")
    p.set_defaults(func=run)


def run(args) -> int:
    from fggrl.model.state import SPEEDS, check_speed, encode, fmt, parse
    from fggrl.model.stepping import successors
    from fggrl.model.tables import build_tables
    from fggrl.specs.robot import load_robot

    legs = parse(args.state)
    speeds = (check_speed(args.speed),) if args.speed is not None else SPEEDS
    tables = build_tables(load_robot(args.robot))
    code = encode(legs)
    margin = tables.margins_with_deficient(args.deficient)[1][code]  # (printed + 0.0: never "-0 cm")
    stable = margin is not None and margin >= tables.robot.min_margin_cm - 1e-9
    print(f"state {fmt(legs, deficient=args.deficient)} (code {code})")
    print(f"  margin {'no support on one side' if margin is None else f'{margin + 0.0:g} cm'}"
          f" ({'stable' if stable else 'unstable'} at minimum {tables.robot.min_margin_cm:g} cm)")
    print(f"  rule of neighbourhood: {'satisfied' if tables.ssrn[code] else 'violated'}")
    for v in speeds:
        c = tables.speeds[v]
        kind = ("-1" if c.minus1[code] else "-2" if c.minus2[code] else "good" if c.good[code]
                else "not an SSRN")
        succ = successors(code, v, tables.rule)
        n_all, n_good = len(succ), int(c.good[succ].sum())
        print(f"  v={v}: {kind:<12} successors {n_all:>4}, good ones {n_good:>4}")
    return 0
