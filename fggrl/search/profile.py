"""A learning profile written from a point of a search's space, each value graded from the registry.

The profile is specs/learning.toml with the point's values: the sections the space does not touch are
copied as they are, [selection] and [readings] are written out in full, and every value whose grade
(``fggrl.specs.grades``) is not ``literal`` carries its grade, section, quote and note as a comment.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from fggrl.specs.grades import Grade, grade_of
from fggrl.specs.learning import DEFAULT_READINGS, READING_TYPES, load_learning
from fggrl.specs.paths import SPECS_DIR

WRITTEN = ("selection", "readings")


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return repr(v)


def _comment(dotted: str, value) -> list[str]:
    g = grade_of(dotted, value)
    if g is None or g.grade is Grade.LITERAL:
        return []
    note = f" {g.note[0].upper()}{g.note[1:]}." if g.note else ""
    text = f"{g.grade.upper()} (section {g.section}): \"{g.quote}\"{note}"
    return ["# " + line for line in textwrap.wrap(text, 100)]


def _sections(text: str) -> dict[str, str]:
    """specs/learning.toml cut at its [section] headers (the text before the first is under '')."""
    out, name = {"": []}, ""
    for line in text.splitlines():
        if line.startswith("[") and line.rstrip().endswith("]"):
            name = line.strip()[1:-1]
            out[name] = []
        out[name].append(line)
    for body in out.values():  # a section's trailing comments introduce the next one: dropped with it
        while body and (not body[-1].strip() or body[-1].startswith("#")):
            body.pop()
    return {k: "\n".join(v) + "\n" for k, v in out.items()}


def profile_text(values: dict, header: list[str], base: Path = SPECS_DIR / "learning.toml") -> str:
    """The profile of ``values`` (dotted keys ``learning.SECTION.KEY`` of a search space)."""
    sections = _sections(base.read_text())
    learning = load_learning(base)
    lines = [f"# {h}" if h else "#" for h in header]
    lines.append("")
    for name, text in sections.items():
        if name and name not in WRITTEN:
            lines.append(text)
    lines.append("[selection]")
    for key, default in (("memorized_state_probability", learning.memorized_state_probability),
                         ("five_legged_memorized_state_probability", learning.five_memorized_state_probability)):
        v = values.get(f"learning.selection.{key}", default)
        lines += _comment(f"learning.selection.{key}", v) + [f"{key} = {_toml(v)}"]
    lines += ["", "[readings]"]
    for name in READING_TYPES:
        v = values.get(f"learning.readings.{name}", getattr(DEFAULT_READINGS, name))
        v = v if isinstance(v, bool) else str(v)
        lines += _comment(f"learning.readings.{name}", v) + [f"{name} = {_toml(v)}"]
    return "\n".join(lines) + "\n"


def point_of(spec, profile: str | Path) -> dict:
    """The point of ``spec``'s space that the learning profile ``profile`` holds: for each key, the value
    that gives the profile's learning spec (StopIteration if none of the key's values does)."""
    from fggrl.batch.overrides import SpecBase

    base = SpecBase(spec.base.paths["experiment"], learning=profile)
    held = base.setup({}).learning
    return {key: next(v for v in values if base.setup({key: v}).learning == held) for key, values in spec.space.items()}
