"""``fggrl robot-study``: section 7's 30 five-legged episodes on a robot that reports falls, categorised."""

from __future__ import annotations

from fggrl import arguments as A
from fggrl.view import LIVE_ADDRESS


def add_parsers(sub) -> None:
    p = sub.add_parser("robot-study", help="section 7's robot study: five-legged episodes, perfect / acceptable / "
                                           "late / not learned, beside the paper's 9/10/5/6")
    p.add_argument("--backend", choices=("mujoco", "sim"), default="mujoco",
                   help="the robot: MuJoCo physics, or the model's geometry (default: mujoco)")
    p.add_argument("--episodes", type=A.episodes,
                   help=f"number of episodes (default: the study spec's, 30; at most {A.MAX_EPISODES:,})")
    p.add_argument("--seed", type=A.seed, default=1, help="run seed; episode i uses SeedSequence(seed).spawn(N)[i]")
    p.add_argument("--study", help="study spec (default: specs/robot-study.toml)")
    p.add_argument("--learning", help="learning spec (default: the experiment's)")
    p.add_argument("--robot", help="robot spec (default: the experiment's)")
    p.add_argument("--hardware", help="hardware spec with its [physics] table (default: specs/ea308-hardware.toml)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a spec value by dotted key, e.g. learning.readings.five_legged_reward=blended")
    p.add_argument("--jobs", "-j", type=A.jobs, default=None, help="processes (default and most: every CPU)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a report")
    p.add_argument("--live", nargs="?", type=A.address, const=LIVE_ADDRESS, metavar="HOST:PORT",
                   help="serve each episode's topics and 3D scene to Foxglove over WebSocket as it runs "
                        f"(default {LIVE_ADDRESS}); the episodes then run one at a time, in this process "
                        "(docs/viewing.md)")
    p.set_defaults(func=run)


RULES = {"switch": "a body switch closed (the paper's robot's sense, section 7)",
         "sensors": "a body switch closed, or after the settle a body on a lifted foot or tilted past the limit",
         "model": "a margin below the minimum (the model's geometry, section 2)"}


def _interval(k: int, n: int) -> str:
    from fggrl.batch.stats import wilson

    lo, hi = wilson(k, n)
    return f"{k:>3}/{n}  {100 * k / n:5.1f} % [{100 * lo:4.1f}, {100 * hi:5.1f}]"


def run(args) -> int:
    import json

    from fggrl.errors import UsageError, require
    from fggrl.model.state import fmt
    from fggrl.outputs import no_negative_zero

    if args.backend == "mujoco":
        require("mujoco", "physics", "--backend mujoco (the default; --backend sim needs nothing)")
    from fggrl.physics.study import CATEGORIES, load_study, run_study

    from fggrl.batch.overrides import UnknownKey
    from fggrl.commands.montecarlo import job_count, parse_sets
    from fggrl.view.live import open_live

    overrides = parse_sets(args.set)
    load_study(args.study)  # a malformed study spec is refused before any episode
    if args.hardware and args.backend == "sim":  # the sim robot has no servos, but a wrong file is still refused
        from fggrl.hardware.spec import load_physics

        load_physics(args.hardware)
    live = open_live(args.live, name="fggrl robot-study")  # a port in use: the study does not start
    jobs = 1 if live is not None else job_count(args.jobs, "local")  # one robot drawn at a time
    try:
        study = run_study(args.study, backend=args.backend, seed=args.seed, episodes=args.episodes, jobs=jobs,
                          robot=args.robot, learning=args.learning, hardware=args.hardware,
                          overrides=overrides, live=live)
    except UnknownKey as exc:
        raise UsageError(f"--set: {exc}") from None
    finally:
        if live is not None:
            live.close()
    cats, n, paper = study.categories, len(study.episodes), study.spec.paper
    rule = study.fall_rule
    n_paper = sum(paper.values())
    success = cats["perfect"] + cats["acceptable"]
    if args.json:
        print(json.dumps(no_negative_zero({
            "episodes": n, "backend": study.backend, "seed": study.seed, "seconds": round(study.seconds, 3),
            "categories": cats, "successful": success, "paper": paper,
            "robots": n if study.backend == "mujoco" and study.spec.randomised_robots else 1,
            "randomised": study.backend == "mujoco" and study.spec.randomised_robots, "fell_by": study.fell_by,
            "fall_rule": rule,
            "per_episode": [{"episode": e.index, "deficient_leg": e.deficient_leg, "category": e.category,
                             "learned_at": e.learned_at, "falls": e.falls, "resets": e.resets, "fell_by": e.fell_by}
                            for e in study.episodes],
            "on_the_border": study.border})))
        return 0
    robots = (", each on its own robot drawn within the spec's tolerances"
              if study.backend == "mujoco" and study.spec.randomised_robots else "")
    lines = [f"{n} episodes of {study.spec.experiment.stem} on the {study.backend} robot{robots}, seed {study.seed}: "
             f"{study.seconds:.1f} s on {jobs} processes; a fall is {RULES[rule]}",
             f"{'category':<12}  {'this run (95 % Wilson)':<32}  paper (section 7)"]
    for c in CATEGORIES:
        lines.append(f"{c.replace('_', ' '):<12}  {_interval(cats[c], n):<32}  {_interval(paper[c], n_paper)}")
    lines.append(f"{'successful':<12}  {_interval(success, n):<32}  "
                 f"{_interval(paper['perfect'] + paper['acceptable'], n_paper)}")
    if study.fell_by:
        lines.append("falls decided by: " + ", ".join(f"{k.replace('_', ' ')} {v:,}" for k, v in study.fell_by.items()))
    if study.border:
        lines.append("on-the-border states met (stood at some attempts, fell at others):")
        for b in study.border:
            m = "no support" if b["margin"] is None else f"{b['margin']:g} cm"
            lines.append(f"  {fmt(b['state'], deficient=(b['deficient_leg'],))}  margin {m:>10}  "
                         f"fell {b['fell']} of {b['attempts']} attempts")
    else:
        lines.append("no on-the-border state met (every attempted state always stood or always fell)")
    print("\n".join(lines))
    return 0
