"""``fggrl optimum``: the best cyclic gait on the exact transition graph (fggrl.optimum)."""

from __future__ import annotations


def add_parsers(sub) -> None:
    p = sub.add_parser("optimum", help="the exact best cyclic gait at a speed (largest minimum or mean margin)")
    p.add_argument("--speed", help="speed 1-4 (default: every speed on six legs; 1 with --deficient)")
    p.add_argument("--deficient", type=int, action="append", default=[], metavar="LEG",
                   help="a failed leg (1..6); it never supports (default: none, six legs)")
    p.add_argument("--locked", type=int, metavar="POS",
                   help="with --deficient: the failed leg is locked with its foot at support position 1..5 "
                        "(default: lifted)")
    p.add_argument("--space", choices=("fggrl", "model"), default="fggrl",
                   help="states free state generation can output (fggrl: good at v on six legs), or every stable "
                        "state and legal move (model)")
    p.add_argument("--objective", choices=("min-margin", "mean-margin"), default="min-margin",
                   help="the largest minimum or the largest mean margin over the cycle (default: min-margin)")
    p.add_argument("--robot", help="robot spec (default: specs/ea308.toml)")
    p.add_argument("--json", action="store_true", help="print one JSON object (a list without --speed)")
    p.set_defaults(func=run)


def result_json(opt, speed: int, objective: str, deficient: int, locked: int, space: str, seconds: float) -> dict:
    from fggrl.model.state import decode

    out = {"speed": speed, "objective": objective, "deficient": deficient, "locked": locked or None,
           "space": space, "seconds": round(seconds, 3)}
    if opt is None:
        return {**out, "value": None, "cycle": [], "margins": [], "exists": False}
    return {**out, "value": opt.value, "cycle": [list(decode(c)) for c in opt.cycle], "margins": list(opt.margins),
            "min_margin": opt.min_margin, "mean_margin": opt.mean_margin, "cyclic_states": opt.cyclic_states,
            "exists": True, "graph": opt.description}


def _failed_leg(legs: list[int], locked: int | None) -> tuple[int, int]:
    """The failed leg (0: none) and where it is locked (0: lifted), from --deficient and --locked."""
    from fggrl.errors import UsageError

    for leg in legs:
        if not 1 <= leg <= 6:
            raise UsageError(f"--deficient {leg}: legs are numbered 1..6")
    if len(set(legs)) < len(legs):
        twice = next(leg for leg in legs if legs.count(leg) > 1)
        raise UsageError(f"--deficient: leg {twice} is named twice")
    if len(legs) > 1:
        raise UsageError(f"--deficient {' '.join(map(str, legs))}: the optimum is posed for one failed leg")
    if locked is not None and not legs:
        raise UsageError("--locked needs --deficient LEG (the leg that is locked)")
    if locked is not None and not 1 <= locked <= 5:
        raise UsageError(f"--locked {locked}: support positions are 1..5")
    return (legs[0] if legs else 0), (locked or 0)


def run(args) -> int:
    import json

    from fggrl.outputs import no_negative_zero
    import time

    from fggrl.errors import UsageError
    from fggrl.model.state import SPEEDS, check_speed, fmt
    from fggrl.model.tables import build_tables
    from fggrl.optimum import best_cycle, gait_graph
    from fggrl.specs.robot import load_robot

    args.deficient, args.locked = _failed_leg(args.deficient, args.locked)
    speeds = (check_speed(args.speed),) if args.speed is not None else ((1,) if args.deficient else SPEEDS)
    tables = build_tables(load_robot(args.robot))
    results = []
    for v in speeds:
        t = time.perf_counter()
        opt = best_cycle(gait_graph(tables, v, args.deficient, args.locked, args.space), args.objective)
        results.append((v, opt, result_json(opt, v, args.objective, args.deficient, args.locked, args.space,
                                            time.perf_counter() - t)))
    if args.json:
        items = [r for _, _, r in results]
        print(json.dumps(no_negative_zero(items[0] if args.speed is not None else items), indent=2))
        return 0
    shown = [args.deficient] if args.deficient else []
    for v, opt, r in results:
        if opt is None:
            print(f"v={v} {args.objective}: no stable cycle exists ({r['seconds']:.2f} s)")
            continue
        print(f"v={v} {args.objective} = {opt.value:g} cm  (min {opt.min_margin:g}, "
              f"mean {round(opt.mean_margin, 2):g} cm, {len(opt.cycle)} states; {opt.cyclic_states} states lie on "
              f"stable cycles; {r['seconds']:.2f} s)")
        print("    " + " -> ".join(f"{fmt(c, deficient=shown)} {m:g}" for c, m in zip(opt.cycle, opt.margins))
              + f" -> {fmt(opt.cycle[0], deficient=shown)}")
    return 0
