"""``fggrl physics compare``: the model's stability margins against MuJoCo physics, state by state;
``fggrl physics sensitivity``: each tolerance alone at its bounds, and how far it moves the border;
``fggrl physics gaits``: fixed gaits walked in physics (speed, cost of transport, fall rate);
``fggrl physics render``: a clip (GIF or MP4) through MuJoCo's offscreen renderer;
``fggrl physics mjcf``: the MJCF of the robot a run uses."""

from __future__ import annotations

from fggrl import arguments as A

MAX_GAIT_ROBOTS = 1_000  # robots per gait of `physics gaits`
MAX_GAIT_STEPS = 100_000  # iterations per gait and robot
MAX_RENDER_STEPS = 500  # iterations of a rendered gait (about 12 minutes of simulated time)


def _state(text: str):
    """The argparse type of a state written the paper's way, 4-3-0-4-0-5 (or 430405)."""
    import argparse

    from fggrl.errors import FggrlError
    from fggrl.model.state import parse

    try:
        return parse(text)
    except FggrlError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _clip_file(text: str) -> str:
    import argparse

    if not text.lower().endswith((".gif", ".mp4")):
        raise argparse.ArgumentTypeError(f"expected FILE.gif or FILE.mp4, got {text!r}")
    return text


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
    g = psub.add_parser("gaits", help="walk the classic, optimum and paper's gaits in physics: speed, cost of "
                                      "transport, fall rate")
    g.add_argument("--gaits", type=A.names, metavar="LIST",
                   help="comma-separated gaits (default: every one this failure has: tripod, ripple, wave, "
                        "optimum-v1..v4, fig4, fig7, fggrl-learned)")
    g.add_argument("--robots", type=A.bounded(1, MAX_GAIT_ROBOTS), default=5, metavar="N",
                   help=f"robots drawn within the spec's [physics.tolerances] per gait (default 5; at most "
                        f"{MAX_GAIT_ROBOTS:,})")
    fail = g.add_mutually_exclusive_group()
    fail.add_argument("--deficient", type=A.leg, metavar="LEG", help="a leg held lifted: it never supports (section 5)")
    fail.add_argument("--locked", type=A.leg, metavar="LEG", help="a leg locked at --locked-at, planted and dragged")
    g.add_argument("--locked-at", type=A.bounded(1, 5, "position"), default=3, metavar="S",
                   help="the support position a --locked leg is held at (default 3)")
    g.add_argument("--steps", type=A.bounded(1, MAX_GAIT_STEPS, "steps"), default=30,
                   help=f"iterations per gait and robot (default 30; at most {MAX_GAIT_STEPS:,})")
    g.add_argument("--seed", type=A.seed, default=1, help="seed of the robots (default 1)")
    g.add_argument("--jobs", "-j", type=A.jobs, default=None, help="processes (default and most: every CPU)")
    g.add_argument("--robot", help="robot spec (default: specs/ea308.toml)")
    g.add_argument("--hardware", help="hardware spec with its [physics] table (default: specs/ea308-hardware.toml)")
    g.add_argument("--plot", metavar="PNG", help="also write speed, cost of transport and fall rate by gait")
    g.add_argument("--json", action="store_true", help="print one JSON object instead of a report")
    g.set_defaults(func=run_gaits)
    s = psub.add_parser("sensitivity", help="move each tolerance alone to its bounds: the shift of the 50 %% crossing")
    s.add_argument("--samples", type=A.bounded(1, A.MAX_SAMPLES), default=1000,
                   help="a seeded sample of about N states, evenly over the margin values (default 1000)")
    s.add_argument("--transitions", type=A.bounded(0, A.MAX_SAMPLES), default=300,
                   help="sampled transitions P -> Q played on each robot (default 300; 0: none)")
    s.add_argument("--speed", type=int, choices=(1, 2, 3, 4), default=1, help="speed of the transitions (default 1)")
    s.add_argument("--parameters", type=A.names, metavar="LIST",
                   help="comma-separated [physics.tolerances] keys (default: every one)")
    s.add_argument("--deficient", type=A.leg, action="append", default=[], metavar="LEG",
                   help="a leg that never supports (repeatable)")
    s.add_argument("--seed", type=A.seed, default=1, help="seed of the samples and the bootstrap (default 1)")
    s.add_argument("--jobs", "-j", type=A.jobs, default=None, help="processes (default and most: every CPU)")
    s.add_argument("--robot", help="robot spec (default: specs/ea308.toml)")
    s.add_argument("--hardware", help="hardware spec with its [physics] table (default: specs/ea308-hardware.toml)")
    s.add_argument("--json", action="store_true", help="print one JSON object instead of a report")
    s.set_defaults(func=run_sensitivity)
    r = psub.add_parser("render", help="a clip of the physics robot (GIF or MP4), MuJoCo's offscreen renderer on "
                                       "software GL")
    what = r.add_mutually_exclusive_group(required=True)
    what.add_argument("--state", type=_state, metavar="S", help="stand in state S and settle (a fall, if it falls), "
                                                                 "then stand up at --stand-up")
    what.add_argument("--gait", metavar="G", help="walk gait G of `physics gaits` (tripod, ripple, fig4, ...)")
    what.add_argument("--episode", nargs="?", type=A.bounded(0, A.MAX_EPISODES - 1, "episode"), const=0,
                      metavar="N", help="episode N (default 0) of `fggrl robot-study --seed S`, on its own robot: "
                                        "the five-legged cycle it learns")
    r.add_argument("--stand-up", type=_state, default=(3,) * 6, metavar="S",
                   help="with --state: the state the stand-up puts the robot in (default 3-3-3-3-3-3)")
    r.add_argument("--deficient", type=A.leg, metavar="LEG", help="with --gait or --state: a leg held lifted")
    r.add_argument("--steps", type=A.bounded(1, MAX_RENDER_STEPS, "steps"), default=8,
                   help=f"with --gait: iterations walked (default 8; at most {MAX_RENDER_STEPS:,})")
    r.add_argument("--seconds", type=A.bounded(1, 120, "seconds"), default=10,
                   help="the clip: the last this many seconds of simulated time (default 10, at most 120)")
    r.add_argument("--fps", type=A.bounded(1, 50, "fps"), default=25, help="frames per simulated second (default 25)")
    r.add_argument("--width", type=A.bounded(64, 1920, "pixels"), default=480, help="frame width (default 480)")
    r.add_argument("--height", type=A.bounded(64, 1080, "pixels"), default=320, help="frame height (default 320)")
    r.add_argument("--randomised", type=A.bounded(0, A.MAX_ROBOTS - 1), metavar="K",
                   help="with --state or --gait: robot K of --seed drawn within the spec's tolerances "
                        "(default: nominal)")
    r.add_argument("--seed", type=A.seed, default=1, help="seed of the robot and of --episode (default 1)")
    r.add_argument("--robot", help="robot spec (default: specs/ea308.toml)")
    r.add_argument("--hardware", help="hardware spec with its [physics] table (default: specs/ea308-hardware.toml)")
    r.add_argument("--out", required=True, type=_clip_file, metavar="FILE", help="the clip: FILE.gif or FILE.mp4")
    r.set_defaults(func=run_render)
    m = psub.add_parser("mjcf", help="print the MJCF of the physics robot a run uses (open it in MuJoCo's viewer)")
    m.add_argument("--robot", help="robot spec (default: specs/ea308.toml)")
    m.add_argument("--hardware", help="hardware spec with its [physics] table (default: specs/ea308-hardware.toml)")
    m.add_argument("--randomised", type=A.bounded(0, A.MAX_ROBOTS - 1), metavar="K", help="robot K of --seed drawn within the spec's tolerances, "
                                                                "as `compare --robots` builds it (default: nominal)")
    m.add_argument("--seed", type=A.seed, default=1, help="seed of the randomised robot (default 1)")
    m.set_defaults(func=run_mjcf)


def run_mjcf(args) -> int:
    from fggrl.physics.mjcf import mjcf
    from fggrl.hardware.spec import load_physics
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
    lines.append(f"falls decided by: switch {by['switch']:,}, lifted foot {by['lifted_foot']:,}, tilt {by['tilt']:,} "
                 f"({comparison.on_lifted_foot:,} falls rested on a lifted foot)")
    for what, c in (("the fall rate", comparison), ("by the switches alone, the fall rate", comparison.switch_only)):
        cross = None if c is None else c.crossing(0.5)
        if cross and cross["margin_cm"] is not None:
            lo, hi = cross["band_cm"]
            band = f"{lo:g} to {hi:g} cm" if lo is not None and hi is not None else "none"
            lines.append(f"{what} crosses 50 % at {cross['margin_cm']:g} cm ({cross['method']} fit; 95 % cluster "
                         f"bootstrap band: {band})")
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

    from fggrl.outputs import no_negative_zero
    import time

    from fggrl.commands.montecarlo import job_count
    from fggrl.errors import require

    require("mujoco", "physics", "physics compare")
    from fggrl.physics.compare import compare_states, compare_transitions
    from fggrl.hardware.spec import load_physics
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
        out = {**states.as_dict(), "seconds": round(t1 - t0, 3), "jobs": jobs, "deficient": args.deficient,
               "tolerances": phys.tolerances.ranges() | {"indefiniteness_com_sd_cm": phys.com_sd_m * 100}
               if args.robots else None}
        if moves is not None:
            out["transitions"] = {"speed": args.speed, **moves.as_dict(), "seconds": round(t2 - t1, 3)}
        print(json.dumps(no_negative_zero(out)))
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


def run_gaits(args) -> int:
    import json
    import time

    from fggrl.commands.montecarlo import job_count
    from fggrl.errors import require

    require("mujoco", "physics", "physics gaits")
    from fggrl.model.tables import build_tables
    from fggrl.physics.gaits import catalogue, select, walk_gaits
    from fggrl.hardware.spec import load_physics
    from fggrl.specs.robot import load_robot

    if args.plot:
        from fggrl.specs.paths import output_file

        output_file(args.plot, "--plot")
    robot = load_robot(args.robot)
    hw, phys = load_physics(args.hardware)
    from fggrl.physics.gaits import learned_gaits

    every = catalogue(build_tables(robot), args.deficient or 0, args.locked or 0, args.locked_at)
    if args.robot is None and (not args.gaits or "fggrl-learned" in args.gaits):
        every += learned_gaits(args.seed)  # the robot study's episodes learn on the shipped robot
    gaits = select(every, args.gaits)
    jobs = job_count(args.jobs, "local")
    t0 = time.perf_counter()
    rows = [r.as_dict(phys.body_size_m[1]) for r in walk_gaits(robot, hw, phys, gaits, robots=args.robots,
                                                               steps=args.steps, seed=args.seed, jobs=jobs)]
    seconds = time.perf_counter() - t0
    png = None
    if args.plot:
        from fggrl.physics.plots import gaits_plot

        png = gaits_plot(rows, args.plot, f"fggrl physics gaits, {args.robots} robots x {args.steps} iterations, "
                                          f"seed {args.seed}")
    if args.json:
        print(json.dumps({"robots": args.robots, "steps": args.steps, "seed": args.seed, "jobs": jobs,
                          "fall_rule": str(phys.fall_rule), "seconds": round(seconds, 3), "gaits": rows}))
        return 0
    lines = [f"{len(rows)} gaits, each {args.steps} iterations on {args.robots} robots drawn within the spec's "
             f"tolerances ({seconds:.1f} s on {jobs} processes); a fall is the spec's rule ({phys.fall_rule}):",
             f"{'gait':<14} {'v':>2}  {'fell':>14}  {'cm/s [95 %]':>20}  {'body lengths/s':>14}  "
             f"{'cost of transport [95 %]':>26}"]

    def iv(d, k=2):
        if d["mean"] is None:
            return "-"
        return f"{d['mean']:.{k}f} [{d['ci95'][0]:.{k}f}, {d['ci95'][1]:.{k}f}]"

    for r in rows:
        f = r["fall_rate"]
        lines.append(f"{r['gait']:<14} {r['speed']:>2}  {100 * f['rate']:5.1f} % [{100 * f['ci95'][0]:3.0f}, "
                     f"{100 * f['ci95'][1]:3.0f}]  {iv(r['cm_per_s']):>20}  {iv(r['body_lengths_per_s'], 3):>14}  "
                     f"{iv(r['cost_of_transport']):>26}")
        lines.append(f"{'':<17}{' -> '.join(r['cycle'])}")
    if png is not None:
        lines.append(f"figure: {png}")
    print("\n".join(lines))
    return 0


def run_render(args) -> int:
    import dataclasses

    from fggrl.physics.render import choose_gl

    gl = choose_gl()  # before mujoco is imported: software GL unless the environment chose
    from fggrl.errors import require
    from fggrl.physics.render import INSTALL, RendererUnavailable

    try:
        import mujoco  # noqa: F401  (it reads MUJOCO_GL once, here)
    except RuntimeError as exc:  # a MUJOCO_GL it does not know
        raise RendererUnavailable(f"{str(exc).splitlines()[0]}: use MUJOCO_GL=egl ({INSTALL['egl']}) or osmesa "
                                  f"({INSTALL['osmesa']})") from None
    except ImportError:
        pass  # require() names the extra
    require("mujoco", "physics", f"physics render (MUJOCO_GL={gl})")
    from fggrl.model.state import fmt
    from fggrl.physics.render import Clip, render_frames, write_clip
    from fggrl.physics.robot import PhysicsRobot
    from fggrl.hardware.spec import load_physics
    from fggrl.physics.variation import NOMINAL, draw
    from fggrl.specs.paths import output_file
    from fggrl.specs.robot import load_robot

    out = output_file(args.out, "--out")
    robot = load_robot(args.robot)
    hw, phys = load_physics(args.hardware)
    phys = dataclasses.replace(phys, rest_rad_s=0.0)  # a clip shows the whole settle, not its early end at rest
    clip = Clip(args.fps)
    deficient = (args.deficient,) if args.deficient else ()
    variation = NOMINAL if args.randomised is None else draw(phys.tolerances, args.seed, args.randomised)
    model = None
    if args.episode is not None:
        from fggrl.physics import study

        seen = {}

        def watch(backend) -> None:
            seen["sim"] = backend.sim
            clip.attach(backend.sim)
            execute = backend.execute

            def captioned(it):
                legs = "five" if backend.deficient else "six"
                clip.caption = f"step {it.step} ({legs} legs): {fmt(it.before, deficient=backend.deficient)} -> " \
                               f"{fmt(it.after, deficient=backend.deficient)}"
                outcome = execute(it)
                if outcome.fell:
                    clip.caption = f"step {it.step}: fell ({outcome.detail.get('fell_by')}), stood up again"
                    clip.still(backend.sim, 0.4)
                return outcome

            backend.execute = captioned

        from fggrl.rng import episode_seed

        study._init(None, args.robot, None, args.hardware, "mujoco", {})
        study._WORKER["physics"] = (hw, phys)
        study._WORKER["on_backend"] = watch
        try:
            study._episode((args.episode, episode_seed(args.seed, args.episode)))
        finally:
            study._WORKER["on_backend"] = None
        model = seen["sim"].model
    elif args.gait:
        from fggrl.model.tables import build_tables
        from fggrl.physics.gaits import catalogue, select, walk

        gait = select(catalogue(build_tables(robot), args.deficient or 0), (args.gait,))[0]
        pr = PhysicsRobot(robot, hw, phys, seed=args.seed, variation=variation)
        clip.attach(pr)

        def caption(step, before, after) -> None:
            shown = gait.deficient
            clip.caption = (f"{gait.name}, v = {gait.speed}, step {step}: {fmt(before, deficient=shown)} -> "
                            f"{fmt(after, deficient=shown)}" if after is not None else
                            f"{gait.name}, step {step}: fell, stood up at the next state")
            if after is None:
                clip.still(pr, 0.4)

        walk(pr, gait, args.steps, on_iteration=caption)
        model = pr.model
    else:
        pr = PhysicsRobot(robot, hw, phys, seed=args.seed, variation=variation)
        clip.attach(pr)
        clip.caption = f"stood in {fmt(args.state, deficient=deficient)}"
        pr.stand(args.state, deficient)
        pr.settle(1.5, watch=False)
        pose = pr.judge(pr.supporting(args.state))
        clip.caption = (f"{fmt(args.state, deficient=deficient)}: fell ({pose.fell_by})" if pose.fell else
                        f"{fmt(args.state, deficient=deficient)}: stands")
        pr.settle(0.5, watch=False)
        clip.caption = f"stand-up at {fmt(args.stand_up, deficient=deficient)}: tuck, place, push"
        pr.stand_up(args.stand_up, deficient)
        clip.caption = f"stood up in {fmt(args.stand_up, deficient=deficient)}"
        pr.settle(1.0, watch=False)
        model = pr.model
    poses = [p for p in clip.poses if p[0] >= clip.clock_s - args.seconds - 1e-9]
    frames = render_frames(model, poses, args.width, args.height)
    write_clip(frames, out, args.fps)
    print(f"clip: {out} ({len(frames)} frames, {len(frames) / args.fps:.1f} s at {args.fps} fps)")
    return 0


def run_sensitivity(args) -> int:
    import json
    import time

    from fggrl.commands.montecarlo import job_count
    from fggrl.errors import UsageError, require

    require("mujoco", "physics", "physics sensitivity")
    from fggrl.physics.sensitivity import PARAMETERS, sensitivity
    from fggrl.hardware.spec import load_physics
    from fggrl.specs.robot import load_robot

    names = args.parameters or PARAMETERS
    unknown = [n for n in names if n not in PARAMETERS]
    if unknown:
        raise UsageError(f"--parameters: no tolerance {', '.join(unknown)} (expected some of: {', '.join(PARAMETERS)})")
    robot = load_robot(args.robot)
    hw, phys = load_physics(args.hardware)
    jobs = job_count(args.jobs, "local")
    t0 = time.perf_counter()
    out = sensitivity(robot, hw, phys, samples=args.samples, transitions=args.transitions, v=args.speed,
                      seed=args.seed, deficient=tuple(args.deficient), jobs=jobs, parameters=names)
    out["seconds"], out["jobs"] = round(time.perf_counter() - t0, 3), jobs
    if args.json:
        print(json.dumps(out))
        return 0

    def cm(x):
        return "-" if x is None else f"{x:+.2f}"

    runs = list(out["nominal"])
    lines = [f"{out['robots']} robots (the nominal one, and each tolerance alone at a bound), {args.samples:,} states"
             + (f" and {args.transitions:,} transitions at v = {args.speed}" if args.transitions else "")
             + f" each ({out['seconds']:.1f} s on {jobs} processes); the 50 % crossing (logistic fit) and its shift"]
    for what in runs:
        n = out["nominal"][what]
        band = n["band_cm"]
        lines.append(f"  nominal, {what.replace('_', ' ')}: {'-' if n['margin_cm'] is None else n['margin_cm']:} cm "
                     f"[{band[0]}, {band[1]}]")
    lines.append(f"{'parameter':<22} {'bound':<18} " + "  ".join(f"{w.replace('_', ' ') + ' shift [95 %]':>32}"
                                                              for w in runs))
    for row in out["parameters"]:
        for b in row["bounds"]:
            cells = []
            for what in runs:
                sh = b[what]["shift"]
                cells.append(f"{cm(sh['shift_cm'])} cm [{cm(sh['band_cm'][0])}, {cm(sh['band_cm'][1])}]"
                             if not b["nominal"] else "(the nominal robot)")
            lines.append(f"{row['parameter']:<22} {b['bound'] + ' ' + format(b['value'], 'g'):<18} "
                         + "  ".join(f"{c:>32}" for c in cells))
    print("\n".join(lines))
    return 0
