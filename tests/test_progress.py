"""Progress bars (fggrl.progress, issue 28): every command that can run past a few seconds draws one on a
terminal, with a count, a rate and the time left; none with --json, none when stderr is not a terminal."""

import io
import re
import sys
from contextlib import contextmanager

import pytest

from fggrl import progress
from fggrl.cli import main
from fggrl.specs.paths import SPECS_DIR

# tqdm's last frame of a bar: "12/12 [00:01<00:00, 9.87episodes/s]" (or "2.3s/episodes" when slower than one a second)
FINISHED = re.compile(r"(\d+)/\1 \[\d\d:\d\d<\d\d:\d\d, +[\d.]+(?:[a-z]+/s|s/[a-z]+)\]")


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@contextmanager
def terminal():
    """stderr as a terminal, within the test itself (pytest sets its own stderr again as a test starts)."""
    screen, kept = Terminal(), sys.stderr
    sys.stderr = screen
    try:
        yield screen
    finally:
        sys.stderr = kept
        progress.configure()


SWEEP = SPECS_DIR / "sweeps" / "paper-readings.toml"
COMMANDS = {  # name: (argv at a small size, has --json)
    "run": (["run", "--steps", "30", "--no-plot", "--out", "r.mcap"], False),
    "montecarlo": (["montecarlo", "--episodes", "3", "--jobs", "1"], True),
    "sweep": (["sweep", str(SWEEP), "--episodes", "1", "--jobs", "1", "--out", "sweep"], False),
    "dips": (["dips", "--episodes", "2"], True),
    "benchmark agents": (["benchmark", "agents", "--seeds", "1", "--steps", "40", "--jobs", "1",
                          "--agents", "fggrl,random"], True),
    "robot-study": (["robot-study", "--backend", "sim", "--episodes", "2", "--jobs", "1"], True),
    "physics compare": (["physics", "compare", "--samples", "3", "--transitions", "2", "--jobs", "1"], True),
    "search": (["search", "tiny.toml", "--trials", "3", "--jobs", "1", "--storage", "sqlite:///tiny.db"], True),
}
TINY_SEARCH = (f'name = "tiny"\nexperiment = "{SPECS_DIR / "experiments" / "paper-table1.toml"}"\n'
               '[screening]\nepisodes = [2, 4]\nseed = 0\n'
               '[confirmation]\ntop = 1\nreplicates = 2\nepisodes = 2\nseed = 50\n'
               '[sampler]\nstartup_trials = 2\n[space]\n"learning.readings.p_u" = ["mean", "max"]\n')


@pytest.mark.parametrize("name", COMMANDS)
def test_a_bar_on_a_terminal_and_none_with_json(name, tmp_path, monkeypatch):
    if name == "physics compare":
        pytest.importorskip("mujoco")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.toml").write_text(TINY_SEARCH)
    argv, has_json = COMMANDS[name]
    with terminal() as screen:
        assert main(argv) == 0
    assert FINISHED.search(screen.getvalue()), screen.getvalue()
    if has_json:
        for f in tmp_path.glob("tiny.db*"):  # (the search anew: a finished study would run nothing)
            f.unlink()
        with terminal() as screen:
            assert main([*argv, "--json"]) == 0
        assert "\r" not in screen.getvalue() and not FINISHED.search(screen.getvalue()), screen.getvalue()


def test_no_bar_off_a_terminal(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(COMMANDS["montecarlo"][0]) == 0
    assert "\r" not in capsys.readouterr().err


def test_run_progress_draws_the_bar_off_a_terminal(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*COMMANDS["run"][0], "--progress"]) == 0
    err = capsys.readouterr().err
    assert FINISHED.search(err) and "30/30" in err, err
    assert not progress.shown()  # the rule was that command's: the next caller in this process gets the default


def test_the_rule():
    with terminal() as screen:
        progress.configure()
        assert progress.shown()
        progress.configure(json=True)
        assert not progress.shown()
        progress.configure(json=True, forced=True)
        assert progress.shown()
        bar = progress.Bar(5, "things", show=False)
        bar.update(5)
    assert not bar.drawn and bar.done == 5 and screen.getvalue() == ""
    assert not progress.shown()  # (pytest's stderr)


def test_track_counts_what_it_hands_on():
    with terminal() as screen:
        got = list(progress.track(iter([[1, 2], [3]]), 3, "items", size=len))
    assert got == [[1, 2], [3]] and FINISHED.search(screen.getvalue()).group(1) == "3"
