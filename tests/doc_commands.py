"""The commands the documentation tells a reader to type, and how each runs small (tests/test_doc_commands.py).

Every line of a code block of README.md and docs/*.md that starts with ``fggrl``, ``python``, ``.venv/bin/python``
(or ``$ `` and one of them, or a ``&&`` chain of them) is a documented command; a line fggrl prints
(``fggrl run: interrupted ...``) is not. ``tests/doc_commands.toml`` says how each runs small:

- ``[small]``: per command (``run``, ``benchmark agents``, ...), arguments appended to every documented use of it.
  argparse keeps the last value of an option, so ``--episodes 4`` after a documented ``--episodes 1000`` wins.
  Every command the docs use must have an entry (an empty list when it is small already).
- ``[[line]]``: one documented line, by its text (comment and redirection removed): ``append`` adds arguments to
  that line only; ``write`` writes a patched copy of a shipped spec where the line runs; ``before`` runs fggrl
  commands first (a log to look into); ``mode = "parse"`` (with ``why``) only parses it, for a command that serves until stopped or
  needs a robot; ``exit`` the code it is expected to exit with, with ``why``.
- ``[setup]``: prefixes of install and test lines (``pip install``, ``python -m pytest``), which the install test and
  the CI run themselves.

Optional parts written ``[--flag value]`` are left out; a line that still holds a placeholder (an upper-case word
such as LEG, or ``a|b``) is refused: a code block shows commands a reader can paste.

Run ``python tests/doc_commands.py`` to rewrite docs/commands.md (every command's --help) after changing an option.
"""

from __future__ import annotations

import os
import re
import shlex
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TABLE = Path(__file__).with_name("doc_commands.toml")
REFERENCE = ROOT / "docs" / "commands.md"
FENCE = re.compile(r"^(\s*)```(\S*)")
RUNNABLE_FENCES = {"", "sh", "bash", "shell", "console"}
PLACEHOLDER = re.compile(r"(?<![\w/.=-])[A-Z][A-Z0-9_]*(?![\w.])|\S\|\S|\.\.\.")


@dataclass(frozen=True)
class DocCommand:
    doc: str  # README.md or docs/x.md
    line: int  # 1-based
    text: str  # as written, without its comment and redirection

    @property
    def where(self) -> str:
        return f"{self.doc}:{self.line}"

    @property
    def argv(self) -> list[str]:
        """The fggrl arguments (after ``fggrl``), optional ``[...]`` parts left out."""
        words = shlex.split(re.sub(r"\s\[[^\]]*\]", " ", self.text))
        return words[1:] if words[0] == "fggrl" else words[3:] if words[:3] == ["python", "-m", "fggrl"] else words


def docs() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _strip(line: str) -> str:
    """The command of a code line as written, its ``# comment`` and a trailing ``> file`` redirection removed."""
    line = re.sub(r"(^|\s)#.*$", "", line)
    return re.sub(r"\s>\s*\S+\s*$", "", line).strip()


def _code_lines(text: str):
    """(line number, text) of every line inside a runnable fenced block or an indented code block."""
    fence, previous_blank, in_indented = None, True, False
    for n, line in enumerate(text.splitlines(), 1):
        m = FENCE.match(line)
        if m:
            fence = None if fence is not None else m.group(2)
            continue
        if fence is not None:
            if fence in RUNNABLE_FENCES:
                yield n, line.strip()
            continue
        if line.startswith("    ") and (previous_blank or in_indented) and line.strip():
            in_indented = True
            yield n, line.strip()
        elif line.strip():
            in_indented = False
        previous_blank = not line.strip()


def is_command(text: str) -> bool:
    """A line a reader types, not a line fggrl prints (``fggrl run: interrupted ...``, ``fggrl: ...``)."""
    if re.match(r"fggrl(\s+[\w-]+)?:", text):
        return False
    return bool(re.match(r"(fggrl|python3?|\.venv/bin/python|\. \.venv|pip)\b", text))


def extract(path: Path) -> list[DocCommand]:
    out = []
    for n, raw in _code_lines(path.read_text()):
        raw = raw.removeprefix("$ ")
        if not is_command(raw):
            continue
        for part in raw.split(" && "):
            text = _strip(part)
            if text:
                out.append(DocCommand(str(path.relative_to(ROOT)), n, text))
    return out


def all_commands() -> list[DocCommand]:
    return [c for path in docs() for c in extract(path)]


INLINE = re.compile(r"`((?:fggrl|python -m fggrl) [^`]+)`")


def inline_commands() -> list[DocCommand]:
    """The fggrl commands written in the prose's inline code (``fggrl x --y z``), placeholders and all."""
    out = []
    for path in docs():
        for n, line in enumerate(path.read_text().splitlines(), 1):
            for m in INLINE.finditer(line):
                out.append(DocCommand(str(path.relative_to(ROOT)), n, m.group(1).replace("\\|", "|")))
    return out


def table() -> dict:
    return tomllib.loads(TABLE.read_text())


def kind(command: DocCommand, setup: list[str]) -> str:
    """``setup`` (install/test lines), ``bench`` (a script of bench/, run from a clone), or ``fggrl``."""
    if any(command.text.startswith(p) for p in setup):
        return "setup"
    words = command.text.split()
    if words[0] in ("python", "python3", ".venv/bin/python") and len(words) > 1 and words[1].startswith("bench/"):
        return "bench"
    return "fggrl"


def subcommand(argv: list[str], small: dict) -> str | None:
    """The longest run of leading words of ``argv`` that ``[small]`` names (``benchmark agents``, ``run``)."""
    for k in range(min(3, len(argv)), 0, -1):
        key = " ".join(argv[:k])
        if key in small:
            return key
    return None


def placeholder(command: DocCommand) -> str | None:
    m = PLACEHOLDER.search(shlex.join(command.argv))
    return m.group(0) if m else None


def small_argv(command: DocCommand, spec: dict) -> tuple[list[str], dict]:
    """The arguments that run ``command`` small, and its ``[[line]]`` entry (or {})."""
    entry = next((e for e in spec.get("line", []) if e["text"] == command.text), {})
    argv = command.argv
    key = subcommand(argv, spec["small"])
    extra = spec["small"][key] if key is not None else []
    return argv + list(extra) + list(entry.get("append", [])), entry


def patched_toml(text: str, values: dict) -> str:
    """``text`` (a TOML spec) with each dotted key of ``values`` set, comments and layout kept."""
    out = text
    for dotted, value in values.items():
        table, _, key = dotted.rpartition(".")
        lines, current, done = out.splitlines(keepends=True), "", False
        for i, line in enumerate(lines):
            header = re.match(r"\s*\[([^\[\]]+)\]", line)
            if header:
                current = header.group(1).strip()
            elif current == table and re.match(rf"\s*{re.escape(key)}\s*=", line):
                comment = re.search(r"\s#.*$", line)
                lines[i] = f"{key} = {_toml_value(value)}" + (comment.group(0) if comment else "") + "\n"
                done = True
                break
        if not done:
            raise KeyError(f"{dotted}: no such key in the spec")
        out = "".join(lines)
    read = tomllib.loads(out)
    for dotted, value in values.items():
        node = read
        for part in dotted.split("."):
            node = node[part]
        assert node == value, (dotted, node, value)
    return out


def _toml_value(value) -> str:
    import json

    return json.dumps(value) if not isinstance(value, bool) else str(value).lower()


def writes(spec: dict) -> dict[str, str]:
    """Every file the ``[[line]]`` entries write (path -> text); one path never gets two texts."""
    out: dict[str, str] = {}
    for entry in spec.get("line", []):
        for w in entry.get("write", []):
            text = patched_toml((ROOT / w["from"]).read_text(), w.get("set", {}))
            assert out.setdefault(w["path"], text) == text, f"{w['path']}: two [[line]] entries write it differently"
    return out


TIMING = re.compile(r"(?<![\w.])\d[\d,.]*\s?(s|ms|min|minutes|seconds)\b(?!_)")
DATE = re.compile(r"\b20\d\d-\d\d-\d\d\b")


def undated_timings(path: Path, exempt: list[str] = ()) -> list[str]:
    """Timings of the prose of ``path`` (code left out) with no date in their paragraph or the two before;
    a timing inside one of the ``exempt`` phrases on its line (a limit, not a measurement) is left out."""
    code = {n for n, _ in _code_lines(path.read_text())}
    blocks, current = [], []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            if current:
                blocks.append(current)
            current = []
        elif n not in code and not FENCE.match(line):
            current.append((n, line))
    blocks.append(current)
    out = []
    for i, block in enumerate(blocks):
        near = " ".join(line for b in blocks[max(0, i - 2):i + 1] for _, line in b)
        for n, line in block:
            for m in TIMING.finditer(re.sub(r"`[^`]*`", "", line)):
                if any(m.group(0) in p and p in line for p in exempt):
                    continue
                if not DATE.search(near):
                    out.append(f"{path.relative_to(ROOT)}:{n}: {m.group(0)!r}")
    return out


def reference_text() -> str:
    """docs/commands.md: every command's --help, as the parser prints it 100 columns wide."""
    from fggrl.cli import build_parser

    columns = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "100"
    try:
        return _reference(build_parser())
    finally:
        if columns is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = columns


def _reference(parser) -> str:
    lines = ["# Every command and option", "",
             "Each command's `--help`, generated from the command line itself (`python tests/doc_commands.py`",
             "rewrites this page; `tests/test_doc_commands.py` checks it is current). The other pages say what the",
             "commands are for; this one names every option and its default.", ""]

    def walk(p, words):
        lines.extend([f"## {' '.join(words)}", "", "```text", p.format_help().rstrip(), "```", ""])
        for action in p._actions:
            if action.__class__.__name__ == "_SubParsersAction":
                for name, child in action.choices.items():
                    walk(child, [*words, name])

    walk(parser, ["fggrl"])
    return "\n".join(lines).rstrip() + "\n"


def named_files(argv: list[str]) -> list[str]:
    """The spec and machine files a line names (its arguments that end in .toml, and --machines)."""
    return [b for a, b in zip(["", *argv], argv) if b.endswith(".toml") or a == "--machines"]


def run_line(plan: dict) -> dict:
    """Parse or run one planned line (tests/test_doc_commands.py) through fggrl.cli.main, in this process and
    the current folder: its exit code, and any traceback. The plain-install test runs this in the installed
    package's process, so it imports nothing but fggrl."""
    import contextlib
    import io
    import traceback

    from fggrl.cli import build_parser, main
    from fggrl.specs.paths import user_path

    out, err = io.StringIO(), io.StringIO()
    code, problem = None, ""
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            if plan["mode"] == "parse":
                build_parser().parse_args(plan["argv"])
                code = 0
                absent = [f for f in named_files(plan["argv"]) if not user_path(f).exists()]
                if absent:
                    code, problem = 2, f"names files that do not exist: {absent}"
            else:
                for before in plan["before"]:  # what the line needs first, e.g. a log to look into
                    if main(before) != 0:
                        raise RuntimeError(f"the line's `before` failed: fggrl {' '.join(before)}")
                code = main(plan["argv"])
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 2
        except BaseException as exc:
            if type(exc) is KeyboardInterrupt:  # the person running the tests pressed Ctrl-C
                raise
            code, problem = "traceback", traceback.format_exc()
    err = err.getvalue()
    if "Traceback (most recent call last)" in err:
        problem += err
    return {"where": plan["where"], "text": plan["text"], "code": code, "expected": plan["exit"],
            "problem": problem, "stderr": err[-2000:]}


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    REFERENCE.write_text(reference_text())
    print(f"wrote {REFERENCE}")
