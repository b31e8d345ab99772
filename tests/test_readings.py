"""Readings are closed sets checked once at load; the candidates of sections 4.2 and 5 read apart."""

import pytest

from fggrl.batch.overrides import setup_with
from fggrl.errors import SpecError
from fggrl.specs.learning import DEFAULT_READINGS, MemorizedStates, StateWeight, load_learning


def test_the_shipped_learning_spec_holds_the_default_readings():
    assert load_learning().readings == DEFAULT_READINGS


def test_a_shorthand_sets_both_modes_and_a_per_mode_key_wins():
    r = setup_with({"learning.readings.memorized_states": "transition-targets",
                    "learning.readings.memorized_state_weight_five": "incoming"}).learning.readings
    assert r.memorized_states(False) is r.memorized_states(True) is MemorizedStates.TRANSITION_TARGETS
    assert r.memorized_state_weight(True) is StateWeight.INCOMING
    assert r.memorized_state_weight(False) is StateWeight.OUTGOING


def test_an_unknown_reading_value_names_the_key():
    with pytest.raises(SpecError, match="readings.memorized_states_six"):
        setup_with({"learning.readings.memorized_states_six": "all-of-them"})


def test_a_five_legged_reading_leaves_the_six_legged_epochs_alone():
    from reference import run_episode

    base = run_episode(setup_with(), 7, steps=400)
    five_only = run_episode(setup_with({"learning.readings.memorized_states_five": "transition-targets",
                                        "learning.readings.memorized_state_weight_five": "incoming"}), 7,
                            steps=400)
    assert [(r.state, r.next) for r in base] == [(r.state, r.next) for r in five_only]
    full = setup_with({"learning.readings.memorized_states_five": "transition-targets",
                       "learning.readings.memorized_state_weight_five": "incoming"})
    a, b = run_episode(setup_with(), 7), run_episode(full, 7)
    assert [(r.state, r.next) for r in a] != [(r.state, r.next) for r in b]


# --- the grades of every reading's values -----------------------------------------------------------

def test_every_value_of_every_reading_is_graded_with_a_quote_and_a_section():
    from fggrl.specs import grades
    from fggrl.specs.learning import READING_TYPES

    for name, kind in READING_TYPES.items():
        values = [False, True] if kind is bool else list(kind)
        assert set(grades.READING_GRADES[name]) == set(values), name
    for r in grades.rows():
        assert r["grade"] in ("literal", "reading", "departure")
        assert r["quote"] and r["section"]
        assert r["grade"] == "literal" or r["note"], f"{r['key']} = {r['value']}: a non-literal grade says why"


def test_a_reading_added_without_a_grade_fails_at_load_naming_it(monkeypatch):
    from fggrl.specs import grades

    table = dict(grades.READING_GRADES["draw"])
    table.pop(next(iter(table)))
    monkeypatch.setitem(grades.READING_GRADES, "draw", table)
    with pytest.raises(LookupError, match="reading 'draw' has no grade for"):
        grades.check_registry()
    monkeypatch.delitem(grades.READING_GRADES, "draw")
    with pytest.raises(LookupError, match="reading 'draw' has no grades"):
        grades.check_registry()


def test_a_grade_is_found_for_the_spec_key_and_value_a_search_names():
    from fggrl.specs.grades import grade_of

    assert grade_of("learning.readings.p_u", "mean").grade == "literal"
    assert grade_of("learning.readings.p_u", "sum-capped").grade == "departure"
    assert grade_of("learning.readings.own_transitions_five", False).grade == "departure"
    assert grade_of("learning.readings.own_transitions_five", "false") is None  # a string is not a bool
    assert grade_of("learning.selection.memorized_state_probability", 0.5).grade == "literal"
    assert grade_of("learning.selection.memorized_state_probability", 0.6) is None
    assert grade_of("learning.utilities.evaporation", 0.9) is None  # not a listed constant


def test_fggrl_readings_prints_the_registry(capsys):
    import json

    from fggrl.cli import main
    from fggrl.specs.grades import rows

    from fggrl.commands.readings import graded_rows
    from fggrl.specs.learning import DEFAULT_READINGS

    assert main(["readings", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    printed = out["readings"]
    assert [{k: v for k, v in r.items() if k != "default"} for r in printed] == json.loads(json.dumps(rows()))
    assert printed == json.loads(json.dumps(graded_rows()))
    assert {f["what"] for f in out["fixed"]} >= {"the rule of neighbourhood", "the stability margin"}
    assert main(["readings"]) == 0
    text = capsys.readouterr().out
    assert all(f"readings.{name}" in text for name in ("evaporation", "p_u", "draw", "history_at_reset"))
    lines = [line.split() for line in text.splitlines() if line.startswith(("readings.", "selection.", "robot."))]
    assert [line[2] for line in lines] == [r["grade"] for r in rows()]
    # one default per key, the shipped spec's; the departures among them named, and the point without any
    defaults = {line[0]: line[1] for line in lines if line[3] == "default"}
    assert len(defaults) == len({r["key"] for r in rows()})
    assert defaults["readings.eq3_weight"] == str(DEFAULT_READINGS.eq3_weight)
    departing = sorted(k for k, v in defaults.items() if next(r["grade"] for r in rows() if r["key"] == k
                                                               and str(r["value"]) == v) == "departure")
    assert f"The defaults make {len(departing)} departure" in text and f"({', '.join(departing)})" in text
    assert "readings.memorized_states sets" in text  # the sweep's shorthand keys
