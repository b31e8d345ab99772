"""fggrl search: the objective, the seeds, the study's storage and resume, bad input (tiny budgets)."""

from __future__ import annotations

import csv
import json
import math
import sqlite3
from pathlib import Path

import numpy as np
import optuna
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fggrl.cli import main
from fggrl.errors import SpecError
from fggrl.rng import episode_seeds
from fggrl.search import optimize, study
from fggrl.search.effects import effects
from fggrl.search.objective import binomial_deviance, summed_deviance
from fggrl.search.spec import load_search, scaled_rungs
from fggrl.specs.paths import SPECS_DIR

SECTION6 = SPECS_DIR / "searches" / "section6.toml"
TABLE1 = SPECS_DIR / "experiments" / "paper-table1.toml"


def tiny(tmp_path: Path, space: str | None = None, extra: str = "", name: str = "tiny") -> Path:
    space = space if space is not None else ('"learning.readings.p_u" = ["mean", "max"]\n'
                                             '"learning.readings.own_transitions_six" = [false, true]\n')
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\nexperiment = "{TABLE1}"\n[objective]\n'
                    '[screening]\nepisodes = [2, 4]\nseed = 0\n'
                    '[confirmation]\ntop = 1\nreplicates = 2\nepisodes = 2\nseed = 50\n'
                    f'[sampler]\nstartup_trials = 2\n{extra}[space]\n{space}')
    return path


def search(path, storage, trials, *more):
    return main(["search", str(path), "--trials", str(trials), "--storage", storage, "--jobs", "1", *more])


def finished_values(db: Path, name: str = "tiny") -> dict[int, float]:
    s = optuna.load_study(study_name=name, storage=f"sqlite:///{db}")
    return {t.number: t.value for t in optimize.finished(s)}


# --- the objective ----------------------------------------------------------------------------------

@given(n=st.integers(1, 3000), p=st.floats(0.01, 0.99), data=st.data())
def test_deviance_is_non_negative_and_zero_only_at_the_paper_rate(n, p, data):
    x = data.draw(st.integers(0, n))
    d = binomial_deviance(x, n, p)
    assert d >= -1e-9
    if abs(x - n * p) > 0.5:
        assert d > 0


def test_deviance_values():
    # all successes against p: D = -2 n ln p; the paper's own counts give D = 0
    assert binomial_deviance(1000, 1000, 0.891) == pytest.approx(-2000 * math.log(0.891))
    paper = {"A": 0.891, "C": 0.996, "E": 0.685, "all": 0.604}
    assert summed_deviance({"A": 891, "C": 996, "E": 685, "all": 604}, 1000, paper) == pytest.approx(0, abs=1e-9)
    # farther from the paper is worse
    assert binomial_deviance(800, 1000, 0.891) > binomial_deviance(850, 1000, 0.891)


# --- the spec and its seeds -------------------------------------------------------------------------

def test_section6_space_holds_every_reading_and_the_literal_one():
    spec = load_search(SECTION6)
    readings = {k.removeprefix("learning.readings.") for k in spec.space if k.startswith("learning.readings.")}
    from fggrl.specs.learning import READING_TYPES

    # the success criteria stay literal; five_legged_reward = "blended" is section 8's future work, not section 6
    assert readings == set(READING_TYPES) - {"success_margin", "five_legged_success", "five_legged_reward"}
    assert "learning.selection.memorized_state_probability" in spec.space
    assert set(spec.literal) == set(spec.space)  # the literal reading is one point of the space
    assert spec.literal["learning.readings.p_u"] == "mean"
    assert spec.literal["learning.selection.memorized_state_probability"] == 0.5


def test_confirmation_seeds_are_disjoint_from_screening_seeds():
    spec = load_search(SECTION6)
    assert not set(spec.screening_seeds()) & set(spec.confirmation_seeds())

    def ids(seed: int, n: int) -> set:
        return {(s.entropy, tuple(s.spawn_key)) for s in episode_seeds(seed, n)}

    screening = set().union(*(ids(s, spec.rungs[-1]) for s in spec.screening_seeds()))
    confirmation = set().union(*(ids(s, spec.confirmation_episodes) for s in spec.confirmation_seeds()))
    assert not screening & confirmation
    # and they are different streams, not only different labels
    first = np.random.Generator(np.random.PCG64(episode_seeds(spec.screening_seeds()[0], 1)[0])).random(4)
    held = np.random.Generator(np.random.PCG64(episode_seeds(spec.confirmation_seeds()[0], 1)[0])).random(4)
    assert not np.allclose(first, held)


def test_overlapping_seeds_are_refused(tmp_path):
    path = tiny(tmp_path)
    path.write_text(path.read_text().replace("seed = 50", "seed = 1"))  # screening uses 0 and 1
    with pytest.raises(SpecError, match="confirmation.seed"):
        load_search(path)


def test_a_search_name_is_a_folder_name_never_a_path(tmp_path):
    path = tiny(tmp_path)
    path.write_text(path.read_text().replace('name = "tiny"', 'name = "../../elsewhere"'))
    with pytest.raises(SpecError, match="logs/searches/NAME") as exc:
        load_search(path)
    assert exc.value.key == "name"


def test_scaled_rungs_end_at_the_given_episodes():
    assert scaled_rungs([100, 300, 1000], 30) == [3, 9, 30]
    r = scaled_rungs([100, 300, 1000], 2)
    assert r[-1] >= 2 and all(b > a for a, b in zip(r, r[1:]))


# --- bad input: one line, exit 2, nothing of a study lost -------------------------------------------

@pytest.mark.parametrize("space, key", [
    ('"learning.readings.nonsense" = ["a"]\n', "space"),
    ('"learning.readings.p_u" = ["mean", "median"]\n', "median"),
    ('"learning.readings.p_u" = []\n', "non-empty"),
    ("", "empty"),
    ('"learning.readings.success_margin" = ["every", "mean"]\n', "success criterion"),
])
def test_bad_search_spec_is_one_line(tmp_path, capsys, space, key):
    assert search(tiny(tmp_path, space), f"sqlite:///{tmp_path / 's.db'}", 1) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0] and "tiny.toml" in err[0]


@pytest.mark.parametrize("url", ["sqlite:////no/such/dir/study.db", "nosuchdb://nowhere"])
def test_storage_that_cannot_be_opened(tmp_path, capsys, url):
    assert search(tiny(tmp_path), url, 1) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot open the storage" in err[0]


def test_study_made_with_another_space_is_refused_and_kept(tmp_path, capsys):
    db = tmp_path / "s.db"
    assert search(tiny(tmp_path), f"sqlite:///{db}", 2) == 0
    before = finished_values(db)
    rows = (tmp_path / "trials.csv").read_text()
    other = tiny(tmp_path, '"learning.readings.p_u" = ["mean", "sum-capped"]\n', name="tiny")
    capsys.readouterr()
    assert search(other, f"sqlite:///{db}", 4) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "another search space" in err[0]
    assert finished_values(db) == before
    assert (tmp_path / "trials.csv").read_text() == rows


# --- a search: JSON, CSV, resume --------------------------------------------------------------------

def test_search_json_csv_and_resume_after_an_interruption(tmp_path, capsys, monkeypatch):
    db = tmp_path / "s.db"
    path = tiny(tmp_path)
    assert search(path, f"sqlite:///{db}", 2, "--json") == 0
    out = json.loads(capsys.readouterr().out)
    assert out["trials"] == 2
    best = out["best"]
    assert set(best["values"]) == set(load_search(path).space)
    assert best["episodes"] == 4 and set(best["success"]) == {"A", "C", "E", "all"}
    assert all(0 <= lo <= best["rate"][k] <= hi <= 1 for k, (lo, hi) in best["ci95"].items())
    first = finished_values(db)
    assert len(first) == 2

    calls = {"n": 0}
    real = study.success_counts

    def interrupted(*a, **kw):  # the next trial is interrupted in its first rung
        calls["n"] += 1
        raise KeyboardInterrupt

    monkeypatch.setattr(optimize, "success_counts", interrupted)
    assert search(path, f"sqlite:///{db}", 4) == 130
    interrupted_at = finished_values(db)
    assert {k: interrupted_at[k] for k in first} == first  # the interruption lost nothing
    assert len(interrupted_at) < 4 and calls["n"] == 1  # and stopped the search at its first new run
    states = [t.state.name for t in optuna.load_study(study_name="tiny", storage=f"sqlite:///{db}").trials]
    assert states.count("FAIL") == 1

    monkeypatch.setattr(optimize, "success_counts", real)
    capsys.readouterr()
    assert search(path, f"sqlite:///{db}", 4, "--json") == 0
    out = json.loads(capsys.readouterr().out)
    after = finished_values(db)
    assert out["trials"] == 4 and len(after) == 4
    assert {k: after[k] for k in interrupted_at} == interrupted_at  # it continued where it stopped
    with open(tmp_path / "trials.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert sorted(int(r["trial"]) for r in rows if r["state"] in ("COMPLETE", "PRUNED")) == sorted(after)
    assert {r["state"] for r in rows} <= {"COMPLETE", "PRUNED", "FAIL"}
    # confirmation results are stored, not re-run, when the study is asked again
    with sqlite3.connect(db) as con:
        keys = [k for (k,) in con.execute("select key from study_user_attributes")]
    assert any(k.startswith("fggrl_confirmation:") for k in keys)


def test_first_trial_is_the_literal_reading(tmp_path):
    db = tmp_path / "s.db"
    assert search(tiny(tmp_path), f"sqlite:///{db}", 1) == 0
    s = optuna.load_study(study_name="tiny", storage=f"sqlite:///{db}")
    assert s.trials[0].params == {"learning.readings.p_u": "mean", "learning.readings.own_transitions_six": False}


# --- the pruner and the effects ---------------------------------------------------------------------

def test_rung_pruner_keeps_only_the_best_share():
    s = optuna.create_study(pruner=optimize.RungPruner(keep=0.34))
    verdicts = []

    def objective(trial):
        value = [5.0, 1.0, 9.0, 0.5, 8.0, 7.0][trial.number]
        trial.report(value, 10)
        verdicts.append(trial.should_prune())
        return value

    s.optimize(objective, n_trials=6)
    # 5 is first (kept); 1 best of 2; 9 not in the best 1 of 3; 0.5 best; 8 and 7 not in the best 2
    assert verdicts == [False, False, True, False, True, True]


def test_effects_find_the_key_that_drives_the_response():
    rows = [({"a": a, "b": b}, 10.0 * a + 0.01 * b) for a in (0, 1) for b in (0, 1, 2) for _ in range(3)]
    e = effects(rows, ["a", "b"])
    assert list(e["main"]) == ["a", "b"]
    assert e["main"]["a"]["eta2"] > 0.99 and e["main"]["b"]["eta2"] < 0.01
    assert e["interactions"][0]["eta2"] < 1e-6
    rows = [({"a": a, "b": b}, float(a ^ b)) for a in (0, 1) for b in (0, 1) for _ in range(3)]  # pure interaction
    e = effects(rows, ["a", "b"])
    assert e["main"]["a"]["eta2"] < 1e-9 and e["interactions"][0]["eta2"] == pytest.approx(1.0)


# --- the shipped profile ------------------------------------------------------------------------------

def _point(spec, profile) -> dict:
    """The value of each key of the space that the profile holds (StopIteration if none of them)."""
    from fggrl.batch.overrides import SpecBase

    base = SpecBase(TABLE1, learning=profile)
    held = base.setup({}).learning
    return {key: next(v for v in values if base.setup({key: v}).learning == held)
            for key, values in spec.space.items()}


def test_section6_profile_is_a_point_of_the_space_with_literal_criteria(capsys):
    from fggrl.specs.learning import FiveLeggedSuccess, SuccessMargin, load_learning

    profile = SPECS_DIR / "learning-section6.toml"
    learning = load_learning(profile)
    assert learning.readings.success_margin is SuccessMargin.EVERY
    assert learning.readings.five_legged_success is FiveLeggedSuccess.FIRST_ATTEMPT
    spec = load_search(SECTION6)
    values = _point(spec, profile)
    assert spec.base.setup(values).learning == learning  # exactly that point, nothing else changed
    assert values != spec.literal
    assert main(["montecarlo", "--learning", str(profile), "--episodes", "2", "--jobs", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["specs"]["learning"] == str(profile)


def test_two_processes_share_one_study(tmp_path):
    db = tmp_path / "s.db"
    path = tiny(tmp_path, '"learning.readings.p_u" = ["mean", "sum-capped", "max"]\n'
                          '"learning.readings.draw" = ["proportional", "greedy"]\n'
                          '"learning.readings.own_transitions_six" = [false, true]\n')
    assert main(["search", str(path), "--trials", "4", "--storage", f"sqlite:///{db}", "--jobs", "2"]) == 0
    done = finished_values(db)
    assert 4 <= len(done) <= 5  # two processes may each start the last trial
    with open(tmp_path / "trials.csv") as fh:
        assert sorted(int(r["trial"]) for r in csv.DictReader(fh)) == sorted(done)
