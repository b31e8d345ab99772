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
from fggrl.search import optimize, propose
from fggrl.search.effects import effects
from fggrl.search.objective import binomial_deviance, summed_deviance
from fggrl.search.profile import point_of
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
    return {t.number: t.values for t in optimize.complete(s)}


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

    from fggrl.search.spec import CRITERIA
    from fggrl.specs.grades import ROBOT_GRADES

    # the success criteria stay literal; five_legged_reward = "blended" is section 8's future work, not section 6
    criteria = {k.removeprefix("learning.readings.") for k in CRITERIA}
    assert readings == set(READING_TYPES) - criteria - {"five_legged_reward"}
    assert {f"robot.{k}" for k in ROBOT_GRADES} <= set(spec.space)  # the model's readings of the robot spec too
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


@pytest.mark.parametrize("url, says", [
    ("sqlite:////no/such/dir/study.db", "cannot open the storage"),
    ("nosuchdb://nowhere", "cannot open the storage"),
    ("sqlite:///:memory:", "in memory"),
    ("sqlite://", "in memory"),
])
def test_storage_that_cannot_hold_a_study(tmp_path, capsys, url, says):
    assert search(tiny(tmp_path), url, 1) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0]


def _refused(capsys, path, url, says, trials=1) -> None:
    capsys.readouterr()
    assert search(path, url, trials) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err


def test_a_sqlite_file_of_another_program_is_refused_untouched(tmp_path, capsys):
    db = tmp_path / "other.db"
    with sqlite3.connect(db) as con:
        con.execute("create table notes (body text)")
        con.execute("insert into notes values ('keep me')")
    before = db.read_bytes()
    _refused(capsys, tiny(tmp_path), f"sqlite:///{db}", "another program")
    assert db.read_bytes() == before
    text = tmp_path / "text.db"
    text.write_text("not a database\n")
    _refused(capsys, tiny(tmp_path), f"sqlite:///{text}", "not a SQLite file")
    assert text.read_text() == "not a database\n"


@pytest.mark.parametrize("directions", [["maximize"], ["minimize"], ["minimize", "maximize"]])
def test_a_study_of_the_same_name_with_other_directions_is_refused_and_kept(tmp_path, capsys, directions):
    db = tmp_path / "s.db"
    s = optuna.create_study(storage=f"sqlite:///{db}", study_name="tiny", directions=directions)
    s.set_user_attr("fggrl_fingerprint", "x")  # even one that claims to be fggrl's
    s.optimize(lambda t: [t.suggest_float("x", 0, 1)] * len(directions), n_trials=2)
    _refused(capsys, tiny(tmp_path), f"sqlite:///{db}", "optimizes")
    assert len(optuna.load_study(study_name="tiny", storage=f"sqlite:///{db}").trials) == 2
    other = optuna.create_study(storage=f"sqlite:///{tmp_path / 'b.db'}", study_name="tiny",
                                directions=["minimize", "minimize"])
    assert other.user_attrs == {}
    _refused(capsys, tiny(tmp_path), f"sqlite:///{tmp_path / 'b.db'}", "not made by fggrl search")


def test_study_made_with_another_space_or_grading_is_refused_and_kept(tmp_path, capsys, monkeypatch):
    db = tmp_path / "s.db"
    assert search(tiny(tmp_path), f"sqlite:///{db}", 2) == 0
    before = finished_values(db)
    rows = (tmp_path / "s.db.trials.csv").read_text()
    other = tiny(tmp_path, '"learning.readings.p_u" = ["mean", "sum-capped"]\n', name="tiny")
    _refused(capsys, other, f"sqlite:///{db}", "another search space", 4)
    from fggrl.specs import grades
    from fggrl.specs.learning import PU

    changed = dict(grades.READING_GRADES["p_u"])
    changed[PU.MAX] = grades.Graded(grades.Grade.READING, "4.2", "regraded")
    monkeypatch.setitem(grades.READING_GRADES, "p_u", changed)
    _refused(capsys, tiny(tmp_path), f"sqlite:///{db}", "another grading", 4)
    assert finished_values(db) == before
    assert (tmp_path / "s.db.trials.csv").read_text() == rows


def test_two_searches_in_one_storage_and_a_csv_folder_are_refused_before_a_trial(tmp_path, capsys):
    db = tmp_path / "s.db"
    assert search(tiny(tmp_path), f"sqlite:///{db}", 1) == 0
    rows = (tmp_path / "s.db.trials.csv").read_text()
    second = tiny(tmp_path, '"learning.readings.draw" = ["proportional", "greedy"]\n', name="second")
    _refused(capsys, second, f"sqlite:///{db}", "already holds the search 'tiny'")
    assert (tmp_path / "s.db.trials.csv").read_text() == rows
    folder = tmp_path / "f"
    (folder / "s.db.trials.csv").mkdir(parents=True)
    _refused(capsys, tiny(folder), f"sqlite:///{folder / 's.db'}", "is a folder")
    assert not (folder / "s.db").exists() or not optuna.get_all_study_names(f"sqlite:///{folder / 's.db'}")


def test_a_space_value_without_a_grade_is_refused(tmp_path, capsys, monkeypatch):
    from fggrl.specs import grades

    monkeypatch.setitem(grades.CONSTANT_GRADES, "selection.memorized_state_probability",
                        {0.5: grades.CONSTANT_GRADES["selection.memorized_state_probability"][0.5]})
    path = tiny(tmp_path, '"learning.selection.memorized_state_probability" = [0.5, 0.75]\n')
    _refused(capsys, path, f"sqlite:///{tmp_path / 's.db'}", "no grade")
    _refused(capsys, tiny(tmp_path, '"learning.utilities.evaporation" = [0.9, 0.8]\n'),
             f"sqlite:///{tmp_path / 's.db'}", "no grade")
    assert not (tmp_path / "s.db").exists()

# --- the pruner and the effects ---------------------------------------------------------------------

def test_first_trial_is_the_literal_reading(tmp_path):
    db = tmp_path / "s.db"
    assert search(tiny(tmp_path), f"sqlite:///{db}", 1) == 0
    s = optuna.load_study(study_name="tiny", storage=f"sqlite:///{db}")
    assert s.trials[0].params == {"learning.readings.p_u": "mean", "learning.readings.own_transitions_six": False}
    assert s.trials[0].user_attrs["literal"] is True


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

def test_section6_profile_is_a_point_of_the_space_with_literal_criteria(capsys):
    from fggrl.specs.learning import FiveLeggedSuccess, SuccessMargin, load_learning

    profile = SPECS_DIR / "learning-section6.toml"
    learning = load_learning(profile)
    assert learning.readings.success_margin is SuccessMargin.EVERY
    assert learning.readings.five_legged_success is FiveLeggedSuccess.FIRST_ATTEMPT
    spec = load_search(SECTION6)
    values = point_of(spec, profile)
    assert spec.base.setup(values).learning == learning  # exactly that point, nothing else changed
    assert values != spec.literal
    assert main(["montecarlo", "--learning", str(profile), "--episodes", "2", "--jobs", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["specs"]["learning"] == str(profile)


# --- the search: determinism, the front, resume ---------------------------------------------------

SPACE3 = ('"learning.readings.p_u" = ["mean", "sum-capped", "max"]\n'
          '"learning.readings.draw" = ["proportional", "greedy"]\n'
          '"learning.readings.history_at_reset" = ["clear", "keep"]\n'
          '"learning.readings.own_transitions_six" = [false, true]\n')


def trials_of(db: Path, name: str = "tiny") -> list:
    s = optuna.load_study(study_name=name, storage=f"sqlite:///{db}")
    return [(t.number, t.state.name, t.params, t.values, optimize.info(t).get("counts")) for t in s.trials]


def test_the_same_trials_front_and_best_for_any_jobs(tmp_path, capsys):
    outs = []
    for jobs in ("1", "2"):
        folder = tmp_path / jobs
        folder.mkdir()
        path = tiny(folder, SPACE3, extra="batch = 3\n")
        assert main(["search", str(path), "--trials", "7", "--storage", f"sqlite:///{folder / 's.db'}",
                     "--jobs", jobs, "--json"]) == 0
        outs.append((json.loads(capsys.readouterr().out), trials_of(folder / "s.db")))
    (a, ta), (b, tb) = outs
    assert ta == tb and len(ta) == 7
    assert a["front"] == b["front"] and a["best"] == b["best"] and a["profile"] == b["profile"]


def test_a_small_study_reports_the_front_of_what_it_holds(tmp_path, capsys):
    path = tiny(tmp_path, SPACE3)
    assert search(path, f"sqlite:///{tmp_path / 's.db'}", 6, "--json") == 0
    out = json.loads(capsys.readouterr().out)
    spec = load_search(path)
    assert [e["count"] for e in out["front"]] == list(range(spec.max_departures() + 1)) == [0, 1, 2, 3]
    held = [e for e in out["front"] if e["trial"] is not None]
    assert held and out["best"] in held and out["profile"] in held
    for e in held:
        assert len(e["departures"]) == e["count"] and e["departures"] == spec.departures(e["readings"])
        assert set(e["confirmed"]) == {"A", "C", "E", "all"}
        assert all(lo <= c["per_1000"] <= hi for c in e["confirmed"].values() for lo, hi in [c["ci95"]])
        assert e["episodes"] == spec.replicates * spec.confirmation_episodes
    assert out["best"]["deviance"] == min(e["deviance"] for e in held)
    assert out["profile"]["count"] <= out["best"]["count"]


def test_the_profile_rule_takes_the_fewest_departures_within_noise():
    from fggrl.search import front

    def e(count, dev, se):
        return {"count": count, "trial": count, "deviance": dev, "deviance_se": se}

    entries = [e(0, 900.0, 5.0), e(1, 80.0, 4.0), e(2, 75.0, 3.0), {"count": 3, "trial": None}, e(4, 70.0, 2.0)]
    assert front.best_entry(entries)["count"] == 4
    # within noise of 70: at most 70 + 2 sqrt(se^2 + 2^2), i.e. 78.94 for se 4 and 77.21 for se 3
    assert front.profile_entry(entries)["count"] == 2
    entries[1]["deviance"] = 78.9
    assert front.profile_entry(entries)["count"] == 1
    entries[2]["deviance"] = 77.3
    entries[1]["deviance"] = 79.0
    assert front.profile_entry(entries)["count"] == 4


def test_trials_n_is_exact_across_an_interruption_and_resume(tmp_path, capsys, monkeypatch):
    from fggrl.search.pool import EpisodePool

    db = tmp_path / "s.db"
    path = tiny(tmp_path, SPACE3, extra="batch = 2\n")
    assert search(path, f"sqlite:///{db}", 2) == 0
    first = trials_of(db)
    real, calls = EpisodePool.tallies, {"n": 0}

    def interrupted(self, *a, **kw):  # the next batch is interrupted in its first rung
        calls["n"] += 1
        raise KeyboardInterrupt

    monkeypatch.setattr(EpisodePool, "tallies", interrupted)
    capsys.readouterr()
    assert search(path, f"sqlite:///{db}", 5) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["fggrl search: stopped by Ctrl-C; the study keeps every complete trial (2 of 5): "
                   "run the same command to resume"]
    states = [t[1] for t in trials_of(db)]
    assert calls["n"] == 1 and states.count("COMPLETE") == 2 and states.count("FAIL") == 2
    assert "RUNNING" not in states and trials_of(db)[:2] == first

    monkeypatch.setattr(EpisodePool, "tallies", real)
    assert search(path, f"sqlite:///{db}", 5, "--json") == 0
    out = json.loads(capsys.readouterr().out)
    after = trials_of(db)
    assert out["trials"] == 5 and [t[1] for t in after].count("COMPLETE") == 5
    assert after[:2] == first
    failed = [t[2] for t in after if t[1] == "FAIL"]
    assert [t[2] for t in after if t[1] == "COMPLETE"][2:4] == failed  # the interrupted batch, run again
    assert search(path, f"sqlite:///{db}", 5) == 0  # held: nothing more runs
    assert [t[1] for t in trials_of(db)].count("COMPLETE") == 5
    with open(tmp_path / "s.db.trials.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["trial"]) for r in rows] == [t[0] for t in after if t[1] == "COMPLETE"]


def test_a_trial_left_running_by_a_kill_is_failed_and_run_again(tmp_path, capsys):
    db = tmp_path / "s.db"
    path = tiny(tmp_path, SPACE3, extra="batch = 2\n")
    assert search(path, f"sqlite:///{db}", 2) == 0
    s = optuna.load_study(study_name="tiny", storage=f"sqlite:///{db}")
    dead = s.ask({k: optuna.distributions.CategoricalDistribution(v) for k, v in load_search(path).space.items()})
    capsys.readouterr()
    assert search(path, f"sqlite:///{db}", 4, "--json") == 0
    out = json.loads(capsys.readouterr().out)
    after = trials_of(db)
    assert out["stale_failed"] == 1 and out["trials"] == 4
    assert after[dead.number][1] == "FAIL" and "RUNNING" not in [t[1] for t in after]
    assert [t[1] for t in after].count("COMPLETE") == 4
    assert dead.params in [t[2] for t in after if t[1] == "COMPLETE"][2:]


def test_first_trials_cover_every_level_of_departures():
    spec = load_search(SECTION6)
    levels = [len(spec.departures(propose.stratified_point(spec, i))) for i in range(1, spec.startup_trials)]
    assert set(levels) == set(range(spec.max_departures() + 1))
    assert propose.stratified_point(spec, 7) == propose.stratified_point(spec, 7)


def test_proposals_are_seeded_and_never_repeat_a_point_while_others_remain():
    spec = load_search(SECTION6)
    held = [(dict(spec.literal), 14000.0, True)]
    a, b = set(), set()
    pa = [propose.propose(spec, i, held, a) for i in range(60)]
    pb = [propose.propose(spec, i, held, b) for i in range(60)]
    assert pa == pb
    assert len({propose.point_key(p) for p in pa}) == 60
    levels = spec.max_departures() + 1
    assert all(len(spec.departures(p)) == i % levels for i, p in enumerate(pa[:spec.startup_trials]))
    at_one = [p for i, p in enumerate(pa) if i >= spec.startup_trials and i % levels == 1]
    assert at_one and all(sum(v != spec.literal[k] for k, v in p.items()) <= 2 for p in at_one)  # neighbours


def test_a_level_tries_the_whole_neighbourhood_of_its_best_before_anything_farther():
    """Section 6's search as a local search per level: every point one key from the level's best first."""
    spec = load_search(SECTION6)
    best = dict(spec.literal)  # the shipped defaults: one departure (Eq. (3)'s exponent)
    second = {**best, "learning.readings.evaporation_order": "after-reward"}  # a reading: as many departures
    held = [(best, 14000.0, True), (second, 15000.0, True)]
    near = {propose.point_key(p) for p in propose.neighbourhood(spec, best)}
    assert len(near) == sum(len(v) - 1 for v in spec.space.values()) and propose.point_key(second) in near
    levels = spec.max_departures() + 1
    level = len(spec.departures(best))
    first = next(i for i in range(spec.startup_trials, spec.startup_trials + levels) if i % levels == level)
    slots = [first + levels * j for j in range(len(near))]  # the next slots of its level
    taken = {propose.point_key(p) for p, _, _ in held}
    points = [propose.point_key(propose.propose(spec, i, held, taken)) for i in slots]
    assert set(points[:-1]) | {propose.point_key(second)} == near  # the best's neighbours, each once
    assert points[-1] not in near and points[-1] != propose.point_key(best)  # then the next best's neighbourhood
    # its knock-outs first: each departure of the best put back to the text's value, before any other change
    knockouts = {propose.point_key(p) for p in propose.neighbourhood(spec, best)
                 if len(spec.departures(p)) < len(spec.departures(best))}
    assert knockouts and set(points[:len(knockouts)]) == knockouts


def test_the_shipped_profile_grades_each_value_from_the_registry():
    from fggrl.search.profile import profile_text

    path = SPECS_DIR / "learning-section6.toml"
    spec = load_search(SECTION6)
    values = point_of(spec, path)
    text = path.read_text()
    header = [line[2:] if line.startswith("# ") else line[1:] for line in text.split("\n\n", 1)[0].splitlines()]
    assert profile_text(values, header) == text  # the body, comments and all, is what the registry writes
    for key, v in values.items():
        g = spec.grades[key][v]
        if g.grade != "literal":
            assert g.quote[:40] in text.replace("\n# ", " "), key
    assert "fewest departures" in text and "standard errors" in text  # the rule and its noise band
