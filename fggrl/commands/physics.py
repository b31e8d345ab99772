"""``fggrl physics compare``: the model's stability margins against MuJoCo physics, state by state;
``fggrl physics mjcf``: the MJCF of the robot a run uses."""

from __future__ import annotations

from fggrl import arguments as A


def add_parsers(sub) -> None:
    p = sub.add_parser("physics", help="check the model's stability against rigid-body physics (MuJoCo)")
    psub = p.add_subparsers(dest="physics_command", metavar="SUBCOMMAND")
    psub.required = True
    c = psub.add_parser("compare", help="stand every state (or a sample) in physics and group the falls by margin")
    c.add_argument("--samples", type=A.bounded(1, A.MAX_SAMPLES), help="a seeded sample of about N states, evenly over the margin values "
                                               "(default: all 46,656)")
    c.add_argument("--seed", type=A.seed, default=1, help="seed of the samples and of the robots (default 1)")
    c.add_argument("--speed", type=int, choices=(1, 2, 3, 4), default=1,
                   help="speed of the sampled transitions P -> Q (default 1)")
    c.add_argument("--transitions", type=A.bounded(0, A.MAX_SAMPLES), default=500,
                   help="number of sampled transitions P -> Q played in their phases (default 500; 0: none)")
    c.add_argument("--deficient", type=A.leg, action=A.DistinctLegs, default=[], metavar="LEG",
                   help="a leg that never supports (held lifted; repeatable)")
    c.add_argument("--robots", type=A.bounded(1, A.MAX_ROBOTS), metavar="N",
                   help="stand every sample on N robots drawn within the spec's [physics.tolerances] "
                        f"(default: the nominal robot only; at most {A.MAX_ROBOTS:,})")
    c.add_argument("--jobs", "-j", type=A.jobs, default=None, help="processes (default and most: every CPU)")
    c.add_argument("--robot", help="robot spec (default: specs/ea308.toml)")
    c.add_argument("--hardware", help="hardware spec with its [physics] table (default: specs/ea308-hardware.toml)")
    c.add_argument("--plot", metavar="PNG", help="also write the fall-rate curve by margin, with its 95 %% band")
    c.add_argument("--json", action="store_true", help="print one JSON object instead of a report")
    c.set_defaults(func=run_compare)
    m = psub.add_parser("mjcf", help="print the MJCF of the physics robot a run uses (open it in MuJoCo's viewer)")
    m.add_argument("--robot", help="robot spec (default: specs/ea308.toml)")
    m.add_argument("--hardware", help="hardware spec with its [physics] table (default: specs/ea308-hardware.toml)")
    m.add_argument("--randomised", type=A.bounded(0, A.MAX_ROBOTS - 1), metavar="K", help="robot K of --seed drawn within the spec's tolerances, "
                                                                "as `compare --robots` builds it (default: nominal)")
    m.add_argument("--seed", type=A.seed, default=1, help="seed of the randomised robot (default 1)")
    m.set_defaults(func=run_mjcf)


def run_mjcf(args) -> int:
    from fggrl.physics.mjcf import mjcf
    from fggrl.physics.spec import load_physics
    from fggrl.physics.variation import NOMINAL, draw
    from fggrl.specs.robot import load_robot

    robot = load_robot(args.robot)
    hw, phys = load_physics(args.hardware)
    variation = NOMINAL if args.randomised is None else draw(phys.tolerances, args.seed, args.randomised)
    print(mjcf(hw, phys, robot.name, variation), end="")
    return 0


def _table(title: str, comparison) -> list[str]:
    lines = [title, f"{'margin (cm)':>22}  {'states':>7}  {'trials':>7}  {'fell':>6}  {'fell %':>6}  "
                    f"{'95 % Wilson':>14}"]
    for r in comparison.rows:
        m = "no support on one side" if r.margin is None else f"{r.margin:g}"
        lo, hi = r.ci95
        lines.append(f"{m:>22}  {r.states:>7,}  {r.trials:>7,}  {r.fell:>6,}  {100 * r.rate:>6.1f}  "
                     f"[{100 * lo:5.1f}, {100 * hi:5.1f}]")
    a, b = comparison.disagreements()
    lines.append(f"model stable (>= {comparison.min_margin_cm:g} cm) but fell in physics: {a:,}; "
                 f"model unstable but stood in physics: {b:,}")
    by = comparison.fell_by
    lines.append(f"falls decided by: switch {by['switch']:,}, tilt {by['tilt']:,}, lifted foot {by['lifted_foot']:,} "
                 f"({comparison.on_lifted_foot:,} falls rested on a lifted foot)")
    cross = comparison.crossing(0.5)
    if cross["margin_cm"] is not None:
        lo, hi = cross["band_cm"]
        band = f"{lo:g} to {hi:g} cm" if lo is not None and hi is not None else "open-ended"
        lines.append(f"the fall rate crosses 50 % at {cross['margin_cm']:g} cm (95 % band: {band})")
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
    from fggrl.errors import require

    require("mujoco", "physics", "physics compare")
    from fggrl.physics.compare import compare_states, compare_transitions
    from fggrl.physics.spec import load_physics
    from fggrl.specs.robot import load_robot

    if args.plot:
        from fggrl.specs.paths import output_file

        output_file(args.plot, "--plot")  # its folder made and checked before the work, as every output's
    jobs = job_count(args.jobs, "local")
    robot = load_robot(args.robot)
    hw, phys = load_physics(args.hardware)
    t0 = time.perf_counter()
    states = compare_states(robot, hw, phys, samples=args.samples, seed=args.seed, deficient=args.deficient, jobs=jobs,
                            robots=args.robots)
    t1 = time.perf_counter()
    moves = (compare_transitions(robot, hw, phys, v=args.speed, samples=args.transitions, seed=args.seed,
                                 deficient=args.deficient, jobs=jobs, robots=args.robots) if args.transitions else None)
    t2 = time.perf_counter()
    png = None
    if args.plot:
        from fggrl.physics.plots import fall_rate_plot

        what = f"{args.robots} robots within the spec's tolerances" if args.robots else "the nominal robot"
        curves = {"standing still": states} | ({f"transitions at v = {args.speed}": moves} if moves else {})
        png = fall_rate_plot(curves, args.plot, f"fggrl physics compare, {what}, seed {args.seed}")
    if args.json:
        out = {**states.as_dict(), "seconds": round(t1 - t0, 3), "jobs": jobs, "deficient": args.deficient}
        if moves is not None:
            out["transitions"] = {"speed": args.speed, **moves.as_dict(), "seconds": round(t2 - t1, 3)}
        print(json.dumps(out))
        return 0
    deficient = f", leg{'s' if len(args.deficient) > 1 else ''} {', '.join(map(str, args.deficient))} deficient" \
        if args.deficient else ""
    robots = f"{args.robots} robots drawn within the spec's tolerances" if args.robots else "the nominal robot"
    lines = _table(f"{states.samples:,} states stood and settled {phys.settle_s:g} s in physics on {robots}{deficient} "
                   f"({t1 - t0:.1f} s on {jobs} processes):", states)
    if moves is not None:
        lines += [""] + _table(f"{moves.samples:,} transitions P -> Q at v = {args.speed} from model-stable P, "
                               f"by the margin of Q ({t2 - t1:.1f} s):", moves)
    if png is not None:
        lines.append(f"figure: {png}")
    print("\n".join(lines))
    return 0
