"""``fggrl check`` passes every honest log and catches each kind of tampering, naming step and rule."""

import copy
from collections import Counter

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


def rewrite(src, dst, edit, reseal=True, metadata=None):
    """Copy a log with ``edit(messages)`` applied (messages: list of [topic, log_time, dict]).

    With ``reseal`` the end event is sealed again over the edited step records, as a careful forger
    would do; the rules of the model must catch the edit all the same.
    """
    contents = read_log(src)
    messages = [[t, ns, copy.deepcopy(m)] for t, ns, m in contents.messages]
    edit(messages)
    with LogWriter(dst, metadata=metadata or dict(contents.metadata)) as w:
        for t, ns, m in messages:
            if reseal and t == "/fggrl/run":
                m.pop("steps", None), m.pop("digest", None)  # the writer seals what it is given without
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
    assert "step 42: margin:" in out and "1 violations" in out and "all rules hold" not in out


def test_an_honest_log_is_sealed_and_its_seal_verified(table1_log):
    contents = read_log(table1_log)
    end = [m for t, _, m in contents.messages if t == "/fggrl/run"][-1]
    assert end["event"] == "end" and end["steps"] == 500 and end["digest"].startswith("sha256:")
    report = check_contents(contents)
    assert report.ok and report.steps == 500 and report.events == len(contents.messages)


@pytest.mark.parametrize("field,value,where", [
    ("next", [9, 9, 9, 9, 9, 9], "next[0]: 9 is above 5"),
    ("reward", "<missing>", "missing field 'reward'"),
    ("state", "0-0-0-0-0-0", "state: expected array"),
    ("step", "42", "step: expected integer"),
    ("reward", "0.5", "reward: expected number"),
    ("margin", float("nan"), "margin: expected number"),
])
def test_a_record_that_breaks_its_schema_is_a_violation_naming_step_and_field(table1_log, tmp_path, field, value,
                                                                              where):
    def edit(ms):
        rec = first(ms, "/fggrl/step", lambda m: m["step"] == 42)
        if value == "<missing>":
            del rec[field]
        else:
            rec[field] = value

    v = violations(rewrite(table1_log, tmp_path / "t.mcap", edit))
    assert v[0].step == 42 and v[0].rule == "schema" and where in v[0].detail and "/fggrl/step" in v[0].detail


def test_a_second_contradictory_record_of_a_step_is_caught(table1_log, tmp_path):
    def edit(ms):
        i = next(k for k, (t, _, m) in enumerate(ms) if t == "/fggrl/step" and m["step"] == 42)
        other = copy.deepcopy(ms[i])
        other[2]["margin"] += 1.0
        ms.insert(i + 1, other)

    v = violations(rewrite(table1_log, tmp_path / "t.mcap", edit))
    assert (42, "records") in {(x.step, x.rule) for x in v}
    assert "contradict" in next(x.detail for x in v if x.rule == "records")


def test_a_record_of_an_earlier_step_later_in_the_log_is_caught(table1_log, tmp_path):
    def edit(ms):
        rec = copy.deepcopy(first(ms, "/fggrl/step", lambda m: m["step"] == 42))
        rec["margin"] += 1.0
        ms.insert(len(ms) - 1, ["/fggrl/step", ms[-1][1], rec])  # before the end event

    v = violations(rewrite(table1_log, tmp_path / "t.mcap", edit))
    assert (42, "records") in {(x.step, x.rule) for x in v}


def test_removing_the_last_steps_with_the_end_event_kept_is_caught(table1_log, tmp_path, capsys):
    def edit(ms):
        end = ms[-1]
        keep = [m for m in ms if not (isinstance(m[2].get("step"), int) and m[2]["step"] > 450)]
        ms[:] = keep[:-1] + [end] if keep[-1] is end else keep + [end]

    bad = rewrite(table1_log, tmp_path / "t.mcap", edit, reseal=False)
    v = violations(bad)
    assert [(x.rule, x.step) for x in v] == [("end", None)]
    assert "closes 500 step records, the log holds 450" in v[0].detail
    assert main(["check", str(bad)]) == 1
    assert "end: the end event closes 500 step records" in capsys.readouterr().out


def test_an_edited_step_with_the_old_seal_is_caught_by_the_digest(table1_log, tmp_path):
    def edit(ms):
        first(ms, "/fggrl/step", lambda m: m["step"] == 43)["epoch"] = "A "  # no rule reads the spaces

    v = violations(rewrite(table1_log, tmp_path / "t.mcap", edit, reseal=False))
    assert ("end", None) in {(x.rule, x.step) for x in v} and any("digest" in x.detail for x in v)


def test_a_complete_log_without_its_end_event_is_caught(table1_log, tmp_path):
    v = violations(rewrite(table1_log, tmp_path / "t.mcap", lambda ms: ms.pop()))
    assert [(x.rule, x.detail) for x in v] == [("end", "the file is complete but the run has no end event")]


def test_a_log_with_no_steps_fails_with_a_clear_message(table1_log, tmp_path, capsys):
    """A serial run that never opened its port: a start, a fault, no step."""
    def edit(ms):
        ms[:] = [ms[0], ["/fggrl/run", ms[0][1] + 1, {"event": "fault",
                                                        "detail": "step 0: cannot open /dev/ttyUSB9"}]]

    bad = rewrite(table1_log, tmp_path / "t.mcap", edit)
    assert main(["check", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "the log holds no step (the run's fault: step 0: cannot open /dev/ttyUSB9)" in out
    assert "all rules hold" not in out


@pytest.mark.parametrize("old,new", [("evaporation = 0.9 ", "evaporation = nan "),
                                     ("min_margin_cm = 2.0", "min_margin_cm = nan")])
def test_a_stored_spec_holding_nan_is_a_violation_not_a_switched_off_rule(table1_log, tmp_path, capsys, old, new):
    md = dict(read_log(table1_log).metadata)
    key = next(k for k in ("spec.learning", "spec.robot") if old in md[k])
    md[key] = md[key].replace(old, new, 1)
    bad = rewrite(table1_log, tmp_path / "t.mcap", lambda ms: None, metadata=md)
    assert main(["check", str(bad)]) == 1
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    line = next(x for x in out.splitlines() if x.startswith("log: specs: "))
    assert "nan" in line.lower() and "all rules hold" not in out


def test_topics_no_rule_reads_are_listed_as_not_audited(table1_log, tmp_path, capsys):
    """Derived from the topics present, so a topic added later (a Foxglove scene...) is listed too."""
    contents = read_log(table1_log)
    out = tmp_path / "t.mcap"
    with LogWriter(out, metadata=dict(contents.metadata)) as w:
        w.register("/foxglove/scene", {"title": "foxglove.SceneUpdate", "type": "object"})
        for t, ns, m in contents.messages:
            w.write(t, m, ns)
            if t == "/fggrl/run" and m["event"] == "start":
                w.write("/foxglove/scene", {"entities": []}, ns)
    assert main(["check", str(out)]) == 0
    text = capsys.readouterr().out
    listed = next(x for x in text.splitlines() if x.startswith("not audited: ")).removeprefix("not audited: ")
    counts = Counter(t for t, _, _ in contents.messages)
    unread = sorted(t for t in counts if t not in ("/fggrl/step", "/fggrl/leg", "/fggrl/fall", "/fggrl/utility",
                                                    "/fggrl/reward", "/fggrl/speed", "/fggrl/candidate",
                                                    "/fggrl/supervisor", "/fggrl/run"))
    assert "/fggrl/phase" in unread
    assert listed == ", ".join(f"{t} ({counts[t] + (t == '/foxglove/scene'):,} events)"
                               for t in sorted([*unread, "/foxglove/scene"]))
    n = len(contents.messages) + 1
    audited = n - sum(counts[t] for t in unread) - 1
    assert f"checked {n:,} events ({audited:,} audited) in 500 steps" in text


@pytest.mark.parametrize("topic,pred,field,value,rule", [
    ("/fggrl/reward", lambda m: m["step"] == 42, "reward", 0.123, "reward"),
    ("/fggrl/reward", lambda m: m["step"] == 42, "equation", "eq5", "reward"),
    ("/fggrl/speed", lambda m: m["step"] == 100, "v_previous", 2, "speed-command"),
    ("/fggrl/candidate", lambda m: m["step"] == 42 and m["taken"], "candidate", [1, 1, 1, 1, 1, 1], "candidate"),
    ("/fggrl/supervisor", lambda m: m["step"] == 42 and m["trigger"] == "lift", "source", "ready", "supervisor"),
])
def test_an_event_that_contradicts_its_step_is_caught(table1_log, tmp_path, topic, pred, field, value, rule):
    def edit(ms):
        first(ms, topic, pred)[field] = value

    v = violations(rewrite(table1_log, tmp_path / "t.mcap", edit))
    assert v and {x.rule for x in v} == {rule}


@pytest.mark.parametrize("text", ["[utilities\n", "x = " + "[" * 100_000 + "]" * 100_000, "evaporation = 'a'\n"])
def test_a_stored_spec_the_loaders_refuse_is_one_violation_line(table1_log, tmp_path, capsys, text):
    md = dict(read_log(table1_log).metadata)
    md["spec.learning"] = text
    bad = rewrite(table1_log, tmp_path / "t.mcap", lambda ms: None, metadata=md)
    assert main(["check", str(bad)]) == 1
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and err == ""
    assert [x for x in out.splitlines() if x.startswith("log: specs: ")] and "all rules hold" not in out


def test_the_log_of_a_serial_run_that_never_opened_its_port_fails(tmp_path, capsys):
    log = tmp_path / "no-port.mcap"
    assert main(["run", "--backend", "serial", "--port", str(tmp_path / "no-such-port"), "--out", str(log),
                 "--no-plot"]) == 1
    capsys.readouterr()
    assert main(["check", str(log)]) == 1
    out = capsys.readouterr().out
    assert "log: records: the log holds no step (the run's fault: " in out and "cannot open the port" in out


def test_check_lists_its_rules_without_a_log(capsys):
    assert main(["check", "--rules"]) == 0
    rules = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert {"schema", "records", "end", "specs", "margin", "utility-table"} <= set(rules)
    assert main(["check"]) == 2 and "needs a LOG" in capsys.readouterr().err
