"""``fggrl physics compare``: the model's stability margins against MuJoCo physics, state by state."""

from __future__ import annotations

from fggrl import arguments as A


def add_parsers(sub) -> None:
    p = sub.add_parser("physics", help="check the model's stability against rigid-body physics (MuJoCo)")
    psub = p.add_subparsers(dest="physics_command", metavar="SUBCOMMAND")
    psub.required = True
    c = psub.add_parser("compare", help="stand every state (or a sample) in physics and group the falls by margin")
    c.add_argument("--samples", type=A.bounded(1, A.MAX_SAMPLES), help="a seeded sample of about N states, evenly over the margin values "
                                               "(default: all 46,656)")
    c.add_argument("--seed", type=A.seed, default=1, help="seed of the samples (default 1)")
    c.add_argument("--speed", type=int, choices=(1, 2, 3, 4), default=1,
                   help="speed of the sampled transitions P -> Q (default 1)")
    c.add_argument("--transitions", type=A.bounded(0, A.MAX_SAMPLES), default=500,
                   help="number of sampled transitions P -> Q played in their phases (default 500; 0: none)")
    c.add_argument("--deficient", type=A.leg, action="append", default=[], metavar="LEG",
                   help="a leg that never supports (held lifted; repeatable)")
    c.add_argument("--jobs", "-j", type=A.jobs, default=None, help="processes (default and most: every CPU)")
    c.add_argument("--robot", help="robot spec (default: specs/ea308.toml)")
    c.add_argument("--hardware", help="hardware spec with its [physics] table (default: specs/ea308-hardware.toml)")
    c.add_argument("--json", action="store_true", help="print one JSON object instead of a report")
    c.set_defaults(func=run_compare)


def _table(title: str, comparison) -> list[str]:
    lines = [title, f"{'margin (cm)':>22}  {'states':>7}  {'fell':>6}  {'fell %':>6}"]
    for r in comparison.rows:
        m = "no support on one side" if r.margin is None else f"{r.margin:g}"
        lines.append(f"{m:>22}  {r.states:>7,}  {r.fell:>6,}  {100 * r.fell / r.states:>6.1f}")
    a, b = comparison.disagreements()
    lines.append(f"model stable (>= {comparison.min_margin_cm:g} cm) but fell in physics: {a:,}; "
                 f"model unstable but stood in physics: {b:,}")
    stands, top = comparison.physics_falls_below, comparison.highest_fall_margin
    if stands is not None:
        lines.append(f"physics stands every state from {stands:g} cm up"
                     + (f"; the highest margin that fell is {top:g} cm" if top is not None else ""))
    for kind, states in comparison.examples.items():
        if states:
            lines.append(f"  e.g. {kind.replace('_', ' ')}: {', '.join(states)}")
    return lines


def run_compare(args) -> int:
    import json
    import time

    from fggrl.commands.montecarlo import job_count
    from fggrl.physics.compare import compare_states, compare_transitions
    from fggrl.physics.spec import load_physics
    from fggrl.specs.robot import load_robot

    jobs = job_count(args.jobs, "local")
    robot = load_robot(args.robot)
    hw, phys = load_physics(args.hardware)
    t0 = time.perf_counter()
    states = compare_states(robot, hw, phys, samples=args.samples, seed=args.seed, deficient=args.deficient, jobs=jobs)
    t1 = time.perf_counter()
    moves = (compare_transitions(robot, hw, phys, v=args.speed, samples=args.transitions, seed=args.seed,
                                 deficient=args.deficient, jobs=jobs) if args.transitions else None)
    t2 = time.perf_counter()
    if args.json:
        out = {**states.as_dict(), "seconds": round(t1 - t0, 3), "jobs": jobs, "deficient": args.deficient}
        if moves is not None:
            out["transitions"] = {"speed": args.speed, **moves.as_dict(), "seconds": round(t2 - t1, 3)}
        print(json.dumps(out))
        return 0
    deficient = f", legs {args.deficient} deficient" if args.deficient else ""
    lines = _table(f"{states.samples:,} states stood and settled {phys.settle_s:g} s in physics{deficient} "
                   f"({t1 - t0:.1f} s on {jobs} processes):", states)
    if moves is not None:
        lines += [""] + _table(f"{moves.samples:,} transitions P -> Q at v = {args.speed} from model-stable P, "
                               f"by the margin of Q ({t2 - t1:.1f} s):", moves)
    print("\n".join(lines))
    return 0
