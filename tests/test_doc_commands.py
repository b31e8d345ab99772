"""Stale docs are impossible: every command of a code block of README.md and docs/*.md runs, small, from the
repository and after a plain install from another folder, without a traceback or a non-zero exit; every option
of every command is named, with its default, in the docs (docs/commands.md, generated and checked current).

tests/doc_commands.py finds the commands; tests/doc_commands.toml says how each runs small.
"""

import json
import re

import pytest

import doc_commands as dc
from plain_install import ROOT, python

SPEC = dc.table()
COMMANDS = dc.all_commands()
FGGRL = [c for c in COMMANDS if dc.kind(c, SPEC["setup"]) == "fggrl"]
UNIQUE = list({c.text: c for c in FGGRL}.values())  # a line documented twice runs once


def test_every_documented_command_has_a_small_size_and_no_placeholder():
    assert len(UNIQUE) >= 25  # the extraction still finds the docs' commands
    missing = sorted({f"{c.where}: {' '.join(c.argv[:2])}" for c in FGGRL if dc.subcommand(c.argv, SPEC["small"])
                      is None})
    assert not missing, f"add the command to [small] of tests/doc_commands.toml: {missing}"
    held = [f"{c.where}: {c.text!r} holds {dc.placeholder(c)!r}" for c in FGGRL if dc.placeholder(c)]
    assert not held, f"a code block shows commands a reader can paste: {held}"
    texts = {c.text for c in COMMANDS}
    stale = [e["text"] for e in SPEC.get("line", []) if e["text"] not in texts]
    assert not stale, f"[[line]] entries of tests/doc_commands.toml that no doc shows any more: {stale}"
    for e in SPEC.get("line", []):
        assert set(e) <= {"text", "append", "write", "before", "mode", "why", "exit"}, e
        assert e.get("mode", "run") in ("run", "parse") and (("mode" not in e and "exit" not in e) or e.get("why"))
    dc.writes(SPEC)  # every write patches keys that exist, one text per path


def test_the_small_sizes_cover_every_command_of_the_command_line():
    """A new command must say how it runs small before a doc may show it."""
    from fggrl.cli import build_parser

    def leaves(p, words):
        subs = [a for a in p._actions if a.__class__.__name__ == "_SubParsersAction"]
        if not subs:
            yield " ".join(words)
        for a in subs:
            for name, child in a.choices.items():
                yield from leaves(child, [*words, name])

    commands = set(leaves(build_parser(), []))
    assert commands <= set(SPEC["small"]), sorted(commands - set(SPEC["small"]))


def test_every_documented_line_is_a_command_the_test_knows():
    kinds = {c.where + " " + c.text: dc.kind(c, SPEC["setup"]) for c in COMMANDS}
    unknown = [k for k, v in kinds.items() if v == "fggrl" and not re.match(r"(fggrl|python -m fggrl)\b", k.split(" ", 1)[1])]
    assert not unknown, f"a documented line that is neither fggrl, a bench script nor a setup line: {unknown}"


def test_every_command_in_the_prose_parses_and_names_files_that_exist(monkeypatch):
    """The prose's inline ``fggrl ...`` with options and no placeholder is a command a reader copies: it parses
    as written (documented values too: the [small] sizes never replace them here) and names shipped files."""
    monkeypatch.chdir(ROOT)
    inline = [c for c in dc.inline_commands() if not dc.placeholder(c) and any(w.startswith("-") for w in c.argv)]
    assert len(inline) >= 20  # the extraction still finds them
    fragments = SPEC["inline"]["fragments"]
    results = [dc.run_line({"where": c.where, "text": c.text, "argv": c.argv, "mode": "parse", "exit": 0})
               for c in inline if c.text not in fragments]
    assert not _failures(results), "\n".join(_failures(results))
    seen = {c.text for c in inline}
    assert not [f for f in fragments if f not in seen], "fragments of tests/doc_commands.toml no doc shows"


def test_bench_commands_name_scripts_and_options_that_exist():
    """bench/ is a clone's (the docs run it with .venv/bin/python): the script exists and takes the options."""
    bench = [c for c in COMMANDS if dc.kind(c, SPEC["setup"]) == "bench"]
    assert bench
    for c in bench:
        script = ROOT / c.argv[1]
        assert script.is_file(), f"{c.where}: {script} does not exist"
        source = script.read_text()
        for option in (w for w in c.text.replace("[", " ").replace("]", " ").split() if w.startswith("--")):
            assert f'"{option}"' in source, f"{c.where}: {script.name} has no option {option}"


# --- running them ------------------------------------------------------------------------------------------

def _folder(path, repository: bool):
    """Where the lines run: a folder holding the repository's specs/, machines/ and bench/ (links), or nothing
    (after a plain install: the shipped specs are found inside the package); the [[line]] writes on top."""
    path.mkdir(parents=True, exist_ok=True)
    if repository:
        (path / "machines").symlink_to(ROOT / "machines")
        (path / "bench").symlink_to(ROOT / "bench")
        for f in (ROOT / "specs").rglob("*.toml"):
            target = path / f.relative_to(ROOT)
            target.parent.mkdir(parents=True, exist_ok=True)
            target.symlink_to(f)
    for name, text in dc.writes(SPEC).items():
        target = path / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.unlink(missing_ok=True)
        target.write_text(text)
    return path


def _plan(c: dc.DocCommand) -> dict:
    argv, entry = dc.small_argv(c, SPEC)
    return {"where": c.where, "text": c.text, "argv": argv, "mode": entry.get("mode", "run"),
            "exit": entry.get("exit", 0), "before": entry.get("before", [])}


def _failures(results) -> list[str]:
    return [f"{r['where']}: {r['text']}\n  exit {r['code']} (expected {r['expected']})\n  {r['problem'] or r['stderr']}"
            for r in results if r["code"] != r["expected"] or r["problem"]]


@pytest.fixture(scope="module")
def repository_folder(tmp_path_factory):
    return _folder(tmp_path_factory.mktemp("repository"), repository=True)


@pytest.mark.parametrize("command", UNIQUE, ids=[f"{c.where} {' '.join(c.argv[:2])}" for c in UNIQUE])
def test_documented_command_runs_small_from_the_repository(command, repository_folder, monkeypatch):
    monkeypatch.chdir(repository_folder)
    result = dc.run_line(_plan(command))
    assert not _failures([result]), _failures([result])[0]


def test_documented_commands_run_small_after_a_plain_install_from_another_folder(installed, tmp_path):
    folder = _folder(tmp_path / "elsewhere", repository=False)
    plans = [_plan(c) for c in UNIQUE]
    code = (f"sys.path.append({str(ROOT / 'tests')!r}); import json, doc_commands; "
            "print(json.dumps([doc_commands.run_line(p) for p in json.loads(sys.argv[1])]))")
    done = python(installed, folder, code, json.dumps(plans), timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    results = json.loads(done.stdout.strip().splitlines()[-1])
    assert len(results) == len(plans)
    assert not _failures(results), "\n".join(_failures(results))
    said = [r for r in results if "using the shipped" in r["stderr"]]
    assert said, "no line said it used a shipped spec: the folder held copies?"


# --- every option, with its default, in the docs ---------------------------------------------------------

def _options():
    from fggrl.cli import build_parser

    def walk(p, words):
        for a in p._actions:
            if a.__class__.__name__ == "_SubParsersAction":
                for name, child in a.choices.items():
                    yield from walk(child, [*words, name])
            elif a.option_strings and a.dest != "help":
                yield " ".join(words), a

    return list(walk(build_parser(), []))


def test_every_option_names_its_default_in_its_help():
    """As --help prints it: the option's own entry says its default (flags are off unless given)."""
    from fggrl.arguments import every_parser
    from fggrl.cli import build_parser

    silent = []
    for p in every_parser(build_parser()):
        formatter = p._get_formatter()
        for a in p._actions:
            if a.option_strings and a.nargs != 0 and "default" not in formatter._format_action(a):
                silent.append(f"{p.prog} {a.option_strings[-1]}")
    assert not silent, f"--help of these options does not say their default: {silent}"


def test_the_command_reference_is_current_and_every_option_is_in_the_docs():
    assert dc.REFERENCE.read_text() == dc.reference_text(), "run: python tests/doc_commands.py"
    text = "\n".join(p.read_text() for p in dc.docs())
    missing = sorted({f"{cmd} {a.option_strings[-1]}" for cmd, a in _options()
                      if not any(o in text for o in a.option_strings)})
    assert not missing, missing


@pytest.mark.parametrize("page", SPEC["dated_timings"])
def test_each_timing_a_page_quotes_says_when_it_was_taken(page):
    assert (ROOT / page).exists(), page
    undated = dc.undated_timings(ROOT / page, SPEC.get("not_timings", []))
    assert not undated, f"give these timings their command, machine and date: {undated}"


def test_an_undated_timing_is_found_and_a_dated_one_is_not(tmp_path, monkeypatch):
    monkeypatch.setattr(dc, "ROOT", tmp_path)
    page = tmp_path / "p.md"
    page.write_text("Intro.\n\nIt takes 3.2 s on two cores.\n\nAt most 60 s, a limit.\n\n"
                    "    fggrl run   # 9 s in a code line\n\nMeasured on 2026-12-20 with `bench/x.py`:\n\n"
                    "| a | 12 ms |\n")
    assert dc.undated_timings(page) == ["p.md:3: '3.2 s'", "p.md:5: '60 s'"]
    assert dc.undated_timings(page, ["At most 60 s"]) == ["p.md:3: '3.2 s'"]


def test_the_extraction_and_the_runner_catch_a_stale_line(tmp_path, monkeypatch):
    monkeypatch.setattr(dc, "ROOT", tmp_path)
    page = tmp_path / "p.md"
    page.write_text("Text fggrl run here is prose.\n\n    fggrl state 3-0-3-0-3-3 --speedy 2   # a renamed option\n"
                    "    fggrl verify > v.txt\n\n```\n$ fggrl optimum --speed 2\nfggrl optimum: printed, not typed\n```\n\n"
                    "```toml\nfggrl = 1\n```\n")
    found = dc.extract(page)
    assert [(c.line, c.argv) for c in found] == [(3, ["state", "3-0-3-0-3-3", "--speedy", "2"]), (4, ["verify"]),
                                                 (7, ["optimum", "--speed", "2"])]
    monkeypatch.chdir(tmp_path)
    plans = [{"where": c.where, "text": c.text, "argv": c.argv, "mode": "run", "exit": 0, "before": []}
             for c in found]
    assert [dc.run_line(p)["code"] for p in plans] == [2, 0, 0]
    assert _failures([dc.run_line(plans[0])])
