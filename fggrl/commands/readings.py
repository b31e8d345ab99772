"""``fggrl readings``: every value of every reading, graded literal / reading / departure against the text."""

from __future__ import annotations


def add_parsers(sub) -> None:
    p = sub.add_parser("readings", help="the readings of the paper, each value graded against the text")
    p.add_argument("--json", action="store_true", help="print the grades as JSON")
    p.set_defaults(func=run)


def format_table(rows: list[dict]) -> str:
    width = max(len(r["key"]) for r in rows)
    vwidth = max(len(str(r["value"])) for r in rows)
    lines = []
    for r in rows:
        lines.append(f"{r['key']:<{width}}  {str(r['value']):<{vwidth}}  {r['grade']:<9}  section {r['section']}: "
                     f"\"{r['quote']}\"")
        if r["note"]:
            lines.append(f"{'':<{width + vwidth + 15}}{r['note']}")
    return "\n".join(lines)


def run(args) -> int:
    import json

    from fggrl.specs.grades import rows

    table = rows()
    print(json.dumps(table, indent=2) if args.json else format_table(table))
    return 0
