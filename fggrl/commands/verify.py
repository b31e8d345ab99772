"""``fggrl verify``: the exhaustive checks of docs/design.md section 3 over every state and speed."""

from __future__ import annotations

import json

from fggrl.outputs import no_negative_zero


def add_parsers(sub) -> None:
    p = sub.add_parser("verify", help="check Theorems 1-5 and the claims of section 4.3 over all 46,656 states")
    p.add_argument("--robot", help="robot spec (default: specs/ea308.toml)")
    p.add_argument("--hardware", help="hardware spec whose legs must reach every support position "
                                      "(default: specs/ea308-hardware.toml with the default robot)")
    p.add_argument("--no-hardware", action="store_true", help="skip the reachability check")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=run)


def run(args) -> int:
    from fggrl.model.tables import build_tables
    from fggrl.model.theorems import verify
    from fggrl.specs.robot import load_robot

    robot = load_robot(args.robot)
    result = verify(build_tables(robot))
    problems = []
    if robot.pitch_cm <= robot.stroke_cm:
        problems.append(f"pitch {robot.pitch_cm:g} cm is not longer than stroke {robot.stroke_cm:g} cm: "
                        "Theorem 1 does not apply to this robot")
    hardware = args.hardware or (None if args.robot else "default")
    if hardware and not args.no_hardware:
        from fggrl.hardware import check_reach, load_hardware

        unreachable = check_reach(robot, load_hardware(None if hardware == "default" else hardware))
        result.claims["every_support_position_reachable"] = not unreachable
        problems += unreachable
    if args.json:
        print(json.dumps(no_negative_zero({**result.figures, "claims": result.claims, "problems": problems}), indent=2))
    else:
        print(format_table(result, problems))
    return 0 if result.ok else 1


def format_table(result, problems) -> str:
    f = result.figures
    lines = [
        f"{f['robot']} (landing rule {f['landing_rule']}): P = {f['pitch_cm']:g} cm, R = {f['stroke_cm']:g} cm",
        f"states {f['states']:,}   stable (margin >= min) {f['stable']:,}   unstable {f['unstable']:,}",
        f"smallest margin of a state satisfying the rule of neighbourhood: {f['min_ssrn_margin']:g} cm "
        f"(Theorem 1 bound (P-R)/2 = {f['theorem1_bound_cm']:g} cm)",
        f"states the robot can visit from [1 1 1 1 1 1]: {f['visitable']:,}",
        "",
        f"{'speed':>5} {'SSRN':>7} {'-1':>7} {'-2':>6} {'-3':>4} {'good':>7} {'gait states':>12}",
    ]
    for v, s in f["speeds"].items():
        lines.append(f"{v:>5} {s['ssrn']:>7,} {s['minus1']:>7,} {s['minus2']:>6,} {s['minus3']:>4} "
                     f"{s['good']:>7,} {s['recurrent']:>12,}")
    lines.append("")
    for name, ok in result.claims.items():
        lines.append(f"  {'ok  ' if ok else 'FAIL'}  {name.replace('_', ' ')}")
    lines += [f"  note  {p}" for p in problems]
    lines.append("all claims hold" if result.ok else "SOME CLAIMS FAIL")
    return "\n".join(lines)
