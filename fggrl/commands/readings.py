"""``fggrl readings``: every value of every reading, graded literal / reading / departure against the text,
the shipped default marked."""

from __future__ import annotations

# Keys a sweep or --set may use that set the six- and the five-legged reading at once (fggrl.specs.learning)
SHORTHAND_NOTE = ("Shorthands (a sweep's or --set's key): readings.memorized_states sets readings.memorized_states_six "
                  "and readings.memorized_states_five at once, readings.memorized_state_weight both "
                  "readings.memorized_state_weight_six and _five.")


def add_parsers(sub) -> None:
    p = sub.add_parser("readings", help="the readings of the paper, each value graded against the text")
    p.add_argument("--json", action="store_true", help="print the grades as JSON")
    p.set_defaults(func=run)


def graded_rows() -> list[dict]:
    """The registry's rows (fggrl.specs.grades), each with ``default``: whether it is the value of the
    shipped specs/learning.toml, which every command uses unless told otherwise."""
    from fggrl.specs.grades import rows
    from fggrl.specs.learning import load_learning
    from fggrl.specs.robot import load_robot

    shipped, robot = load_learning(), load_robot()
    constants = {"selection.memorized_state_probability": shipped.memorized_state_probability,
                 "selection.five_legged_memorized_state_probability": shipped.five_memorized_state_probability}
    out = []
    for r in rows():
        section, _, name = r["key"].partition(".")
        if section == "readings":
            value = getattr(shipped.readings, name)
        elif section == "robot":
            value = getattr(robot, name)
        else:
            value = constants[r["key"]]
        default = value == r["value"] if isinstance(value, (bool, float, int)) else str(value) == str(r["value"])
        out.append({**r, "default": bool(default)})
    return out


def format_table(rows: list[dict]) -> str:
    from fggrl.specs.grades import FIXED

    width = max(len(r["key"]) for r in rows)
    vwidth = max(len(str(r["value"])) for r in rows)
    departing = [r for r in rows if r["default"] and r["grade"] == "departure"]
    literal = {r["key"]: r["value"] for r in rows if r["grade"] == "literal"}
    instead = ", ".join(f"{r['key']} = {literal[r['key']]!r}" for r in departing if r["key"] in literal)
    lines = []
    for r in rows:
        lines.append(f"{r['key']:<{width}}  {str(r['value']):<{vwidth}}  {r['grade']:<9}  "
                     f"{'default' if r['default'] else '':<7}  section {r['section']}: \"{r['quote']}\"")
        if r["note"]:
            lines.append(f"{'':<{width + vwidth + 24}}{r['note']}")
    lines += ["", "Fixed by the text, one reading each (fggrl.specs.grades.FIXED):"]
    for what, g in FIXED.items():
        lines += [f"  {what}: section {g.section}: \"{g.quote}\"", f"    {g.note}"]
    lines += ["", f"default: the value of specs/learning.toml (robot.*: specs/ea308.toml), which every command uses unless told otherwise. "
                  f"The defaults make {len(departing)} departure{'' if len(departing) == 1 else 's'} from the text"
                  + (f" ({', '.join(r['key'] for r in departing)}); the point with none is the defaults with "
                     f"{instead}." if departing else "."), SHORTHAND_NOTE]
    return "\n".join(lines)


def run(args) -> int:
    import json

    table = graded_rows()
    if args.json:
        from fggrl.specs.grades import FIXED

        fixed = [{"what": w, "grade": str(g.grade), "section": g.section, "quote": g.quote, "note": g.note}
                 for w, g in FIXED.items()]
        print(json.dumps({"readings": table, "fixed": fixed}, indent=2))
    else:
        print(format_table(table))
    return 0
