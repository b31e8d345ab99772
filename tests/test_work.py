"""tests/work.py tells a refusal from work by what ran: it must see the work of a command that runs."""

import pytest

from fggrl.cli import main
from work import no_work


@pytest.mark.parametrize("argv", [
    ["montecarlo", "--episodes", "1", "--jobs", "1", "--json"],
    ["run", "--steps", "1", "--no-plot"],
    ["optimum", "--speed", "1", "--json"],
], ids=["montecarlo", "run", "optimum"])
def test_a_command_that_runs_is_seen_working(argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(AssertionError, match="work ran before the refusal"):
        with no_work():
            assert main(argv) == 0


def test_a_refusal_is_not_work(capsys):
    with no_work():
        assert main(["montecarlo", "--episodes", "0"]) == 2
