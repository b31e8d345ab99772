"""``fggrl check`` passes every honest log and catches each kind of tampering, naming step and rule."""

import copy

import pytest

from fggrl.audit.check import check_contents
from fggrl.cli import main
from fggrl.log import LogWriter
from fggrl.log.reader import read_log
from fggrl.specs.paths import SPECS_DIR


@pytest.fixture(scope="module")
def table1_log(tmp_path_factory):
    out = tmp_path_factory.mktemp("logs") / "table1.mcap"
    assert main(["run", "--seed", "3", "--out", str(out), "--no-plot"]) == 0
    return out


def rewrite(src, dst, edit):
    """Copy a log with ``edit(messages)`` applied (messages: list of [topic, log_time, dict])."""
    contents = read_log(src)
    messages = [[t, ns, copy.deepcopy(m)] for t, ns, m in contents.messages]
    edit(messages)
    with LogWriter(dst, metadata=dict(contents.metadata)) as w:
        for t, ns, m in messages:
            w.write(t, m, ns)
    return dst


def violations(path):
    return check_contents(read_log(path)).violations


@pytest.mark.parametrize("args", [
    ["--seed", "3"],
    ["--seed", "11", "--steps", "137"],
    ["--seed", "5", "--experiment", str(SPECS_DIR / "experiments" / "other-speeds-left-rear.toml")],
])
def test_honest_logs_pass(tmp_path, capsys, args):
    out = tmp_path / "run.mcap"
    assert main(["run", "--out", str(out), "--no-plot", *args]) == 0
    capsys.readouterr()
    assert main(["check", str(out)]) == 0
    assert "all rules hold" in capsys.readouterr().out


def first(messages, topic, pred=lambda m: True):
    return next(m for t, _, m in messages if t == topic and pred(m))


def test_a_changed_margin_is_caught(table1_log, tmp_path):
    def edit(ms):
        first(ms, "/fggrl/step", lambda m: m["step"] == 42)["margin"] += 1.0

    v = violations(rewrite(table1_log, tmp_path / "t.mcap", edit))
    assert [(x.step, x.rule) for x in v] == [(42, "margin")]


def test_an_illegal_leg_transition_is_caught(table1_log, tmp_path):
    def edit(ms):
        leg = first(ms, "/fggrl/leg", lambda m: m["step"] == 77 and m["move"] == "support")
        leg["to"] = leg["from"]  # a supporting leg that does not retract

    v = violations(rewrite(table1_log, tmp_path / "t.mcap", edit))
    assert {(x.step, x.rule) for x in v} >= {(77, "leg-move")}
    assert all(x.step == 77 for x in v)


def test_a_reward_off_by_a_tenth_is_caught(table1_log, tmp_path):
    def edit(ms):
        first(ms, "/fggrl/step", lambda m: m["step"] == 250)["reward"] += 0.1

    v = violations(rewrite(table1_log, tmp_path / "t.mcap", edit))
    assert (250, "reward") in {(x.step, x.rule) for x in v}


def test_a_skipped_utility_update_is_caught(table1_log, tmp_path):
    def edit(ms):
        i = next(k for k, (t, _, m) in enumerate(ms)
                 if t == "/fggrl/utility" and m["kind"] == "reward" and m["step"] == 30 and m["weight"] < 1)
        del ms[i]

    v = violations(rewrite(table1_log, tmp_path / "t.mcap", edit))
    assert v and v[0].step == 30 and v[0].rule == "utility-table"


def test_a_skipped_evaporation_is_caught(table1_log, tmp_path):
    def edit(ms):
        i = next(k for k, (t, _, m) in enumerate(ms) if t == "/fggrl/utility" and m["kind"] == "evaporate"
                 and m["step"] == 60)
        del ms[i]

    v = violations(rewrite(table1_log, tmp_path / "t.mcap", edit))
    assert v and v[0].step == 60 and v[0].rule == "utility-table"


def test_check_cli_names_step_and_rule_and_exits_1(table1_log, tmp_path, capsys):
    def edit(ms):
        first(ms, "/fggrl/step", lambda m: m["step"] == 42)["margin"] = None

    bad = rewrite(table1_log, tmp_path / "t.mcap", edit)
    assert main(["check", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "step 42: margin:" in out and "1 violations" in out
