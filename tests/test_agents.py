"""Agents against the optimum: the tabular agents' interface, metrics, classic gaits, the benchmark."""

import json
import sys
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import fggrl.gym  # noqa: F401
from fggrl.agents.benchmark import Task, run_benchmark, run_masked, run_one
from fggrl.agents.classic import RIPPLE, classic_gaits, periodic_gait
from fggrl.agents.faults import classic, exact
from fggrl.agents.fggrl_agent import as_steps, fggrl_episode, task_setup
from fggrl.agents.metrics import Step, bootstrap_mean, cycle_step, score
from fggrl.agents.tabular import TabularAgent
from fggrl.cli import main
from fggrl.episode import Setup
from fggrl.errors import UsageError
from fggrl.model.state import decode
from fggrl.model.stepping import is_successor
from fggrl.model.tables import rule_of_neighbourhood
from fggrl.model.theorems import TRIPOD


class MaskSpy(gymnasium.Wrapper):
    """Fails the test if an action outside the last mask is ever taken."""

    def reset(self, **kw):
        obs, info = self.env.reset(**kw)
        self.mask = info["action_mask"]
        return obs, info

    def step(self, action):
        assert self.mask[action], f"action {action} outside the mask"
        obs, r, term, trunc, info = self.env.step(action)
        self.mask = info["action_mask"]
        return obs, r, term, trunc, info


@pytest.mark.parametrize("sarsa", [False, True])
@pytest.mark.parametrize("env_id", ["fggrl/FreeGait-v0", "fggrl/FiveLegged-v0"])
def test_tabular_agents_choose_only_masked_actions_and_learn_to_fall_less(env_id, sarsa):
    env = MaskSpy(gymnasium.make(env_id, max_steps=4000, **({"speed": 1} if "Free" in env_id else {})))
    run = run_masked(TabularAgent(sarsa, 4000, seed=1), env, 4000, seed=1)
    assert len(run) == 4000
    early, late = sum(s.falls for s in run[:1000]), sum(s.falls for s in run[-1000:])
    assert late < early


def test_cycle_step_finds_where_the_walk_settles():
    walk = [Step(s, 5.0, 0, False) for s in [7, 8, 9, 1, 2, 3, 1, 2, 3, 1, 2, 3]]
    assert cycle_step(walk) == 4
    walk[7] = Step(2, 5.0, 1, False)  # a fall inside: the cycle only counts after it
    assert cycle_step(walk) is None
    assert cycle_step([Step(s, 5.0, 0, False) for s in [1, 2, 3, 4, 5, 6]]) is None


def test_score_regrets_against_the_optimum_and_counts_the_return():
    walk = [Step(s, m, 0, False) for s, m in [(1, 4.0), (2, 6.0)] * 10]
    s = score(walk, optimum_min=5.0, optimum_mean=7.0, tail=10)
    assert s.regret_mean == pytest.approx(2.0) and s.regret_min == pytest.approx(1.0) and s.cycle_step == 1
    walk[-1] = Step(2, 6.0, 2, False)  # two falls before the last step
    walk[-2] = Step(0, None, 3, True)  # a give-up: three falls, reinitialised
    s = score(walk, 5.0, 7.0, tail=4, stood=lambda m: m / 10, fall=-1.5)
    assert s.tail_return == pytest.approx((0.4 + 0.6 - 4.5 + 0.6 - 3.0) / 4)
    assert s.env_steps == 20 + 5 - 1  # robot steps and falls; a give-up is its last fall


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0, 1000, allow_nan=False), min_size=1, max_size=12))
@example([341.74407408794025] * 3)  # found by CI: their mean rounds 1 ulp above them
def test_bootstrap_intervals_keep_the_bounds_of_the_values(values):
    """A count (falls, steps) never gets an interval below 0: the interval lies within the values."""
    m, lo, hi = bootstrap_mean(values)
    assert min(values) <= lo <= hi <= max(values) and lo - 1e-9 <= m <= hi + 1e-9
    assert bootstrap_mean(values) == (m, lo, hi)  # reproducible


def test_bootstrap_interval_narrows_with_more_seeds():
    rng = np.random.default_rng(0)
    few, many = rng.poisson(3, 5).tolist(), rng.poisson(3, 80).tolist()
    assert np.diff(bootstrap_mean(many)[1:]) < np.diff(bootstrap_mean(few)[1:])


def test_classic_gaits_are_gaits_of_the_model(tables):
    gaits = classic_gaits(removed=6)
    assert set(periodic_gait(((1, 3, 5), (2, 4, 6)), 4)) == set(TRIPOD)
    for cycle in gaits.values():
        assert all(is_successor(p, q, 1, tables.rule) for p, q in zip(cycle, cycle[1:] + cycle[:1]))
    assert all(rule_of_neighbourhood()[list(periodic_gait(RIPPLE, 2))])
    assert [decode(q)[5] for q in gaits["wave"]] == [0] * 5 and len(gaits["wave"]) == 5
    with pytest.raises(ValueError):
        periodic_gait(tuple((leg,) for leg in range(1, 7)))  # the six-legged wave needs five support steps
    assert "wave" not in classic_gaits()


def test_fault_table_rear_legs_have_stable_cycles_front_legs_none(tables):
    rear = exact(tables, 6, 0)
    assert rear["model"]["exists"] and not exact(tables, 3, 0)["model"]["exists"]
    gaits = classic(tables, 6, 0)
    assert gaits["ripple"]["stable"] and not gaits["tripod"]["stable"]
    assert gaits["ripple"]["min_margin"] == rear["model"]["best_min_margin"]  # the ripple keeps the optimum's 3 cm


def test_fggrl_adapter_walks_the_task_it_is_given():
    setup = task_setup(Setup.load(), speed=1, steps=120, deficient=6)
    records = fggrl_episode(setup, np.random.SeedSequence(0))
    assert len(records) == 120 and {r.v_commanded for r in records} == {1}
    assert any(r.legs == "five" for r in records)
    assert [s.state for s in as_steps(records)] == [r.next for r in records]


def test_benchmark_scores_every_agent_under_both_action_sets_and_plots(tmp_path, capsys):
    png = tmp_path / "agents.png"
    assert main(["benchmark", "agents", "--seeds", "3", "--steps", "200", "--jobs", "1", "--json",
                 "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    agents = ("fggrl", "q-learning", "sarsa", "random")
    assert {(r["agent"], r["action_set"], r["task"]) for r in out["results"]} == {
        (a, s, t) for a in agents for s in ("legal", "good") for t in ("six-v1", "five-leg6")}
    optimum = {t["name"]: (t["optimum_min"], t["optimum_mean"]) for t in out["tasks"]}
    assert optimum == {"six-v1": (9.5, 13.25), "five-leg6": (3.0, 6.75)}  # as fggrl optimum prints them
    row = {(r["agent"], r["action_set"], r["task"]): r for r in out["results"]}
    assert row[("fggrl", "good", "six-v1")]["falls_per_100"]["mean"] == 0  # free state generation (Theorem 1)
    assert row[("fggrl", "legal", "six-v1")]["falls_per_100"]["mean"] > 0  # the ablation of section 3.2 falls
    for r in out["results"]:
        assert r["budget"]["robot_steps"] == 200 and r["budget"]["env_steps"]["mean"] >= 200
        for k in ("falls_per_100", "tail_return", "regret_mean"):
            assert r[k]["method"] == "percentile bootstrap over seeds"
        assert r["falls_per_100"]["ci95"][0] >= 0 and 0 <= r["cycle_step"]["rate_ci95"][0] <= r["cycle_step"][
            "rate"] <= r["cycle_step"]["rate_ci95"][1] <= 1
    assert "margins" in out["optimum_is_of"] and png.stat().st_size > 10_000


def test_the_optimum_is_of_the_margins_and_the_return_optimum_is_reported_beside_it():
    from fggrl.agents.benchmark import tasks
    from fggrl.optimum import best_cycle, gait_graph

    setup = Setup.load()
    six, five = tasks(setup)
    assert six.optimum_return == pytest.approx(max(six.margin_optima_return))  # Eq. (1) rises with the margin
    assert six.optimum_return_margins == (9.5, 13.25)
    assert five.optimum_return == 1.0 == min(five.margin_optima_return)  # Eq. (5): every stable cycle ties
    assert five.optimum_return_margins[0] < five.optimum_min  # so a cycle on the 2 cm edge is return-optimal
    for t in (six, five):  # the same optimum under both action sets: the good states hold the best cycles
        g = gait_graph(setup.tables, t.speed, t.deficient, space="fggrl")
        assert (best_cycle(g, "min-margin").value, best_cycle(g, "mean-margin").value) == (t.optimum_min,
                                                                                           t.optimum_mean)


@pytest.mark.parametrize("task", [Task("six-v1", 1, 0, 9.5, 13.25), Task("five-leg6", 1, 6, 3.0, 6.75)])
@pytest.mark.parametrize("agent", ["q-learning", "random"])
def test_agents_of_the_environments_choose_within_their_action_set(agent, task, monkeypatch):
    import fggrl.agents.benchmark as B

    spies = []
    make = B.make_env

    def spied(*a, **kw):
        spies.append(MaskSpy(make(*a, **kw)))
        return spies[-1]
    monkeypatch.setattr(B, "make_env", spied)
    good = run_one(agent, task, 300, np.random.SeedSequence(1), action_set="good")
    assert spies[-1].unwrapped.mask_kind == "good" and len(good) == 300
    legal = run_one(agent, task, 300, np.random.SeedSequence(1), action_set="legal")
    assert spies[-1].unwrapped.mask_kind == "legal" and good != legal


def test_fggrl_under_legal_draws_among_every_legal_successor(tables):
    """The ablation of section 3.2: free state generation's draws leave the good states (and fall), the
    paper's never do on six legs."""
    from fggrl.model.stepping import successors

    setup = task_setup(Setup.load(), speed=1, steps=400, deficient=0)
    paper = fggrl_episode(setup, np.random.SeedSequence(3), action_set="good")
    ablated = fggrl_episode(setup, np.random.SeedSequence(3), action_set="legal")
    assert all(tables.is_good(r.next, 1) for r in paper) and sum(r.falls for r in paper) == 0
    assert sum(r.falls for r in ablated) > 0 and not all(tables.is_good(r.next, 1) for r in ablated)
    assert all(r.next in successors(r.state, 1, tables.rule) for r in ablated if r.source != "reset")
    with pytest.raises(ValueError, match="action set 'best'"):
        fggrl_episode(setup, np.random.SeedSequence(3), action_set="best")


def test_benchmark_runs_are_reproducible():
    task = Task("five-leg6", 1, 6, 3.0, 6.75)
    for agent in ("q-learning", "fggrl"):
        a, b, c = (run_one(agent, task, 150, np.random.SeedSequence(s)) for s in (5, 5, 6))
        assert a == b != c


def test_ppo_without_its_extra_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "sb3_contrib", None)
    with pytest.raises(UsageError, match=r"pip install 'fggrl\[agents\]'"):
        run_benchmark(("ppo",), 1, 100, 0, 1)


@pytest.mark.parametrize("argv", [["--agents", "dqn"], ["--action-sets", "legal,best"], ["--action-sets", ""],
                                  ["--action-sets", "good,good"]])
def test_unknown_agent_or_action_set_is_one_line(capsys, argv):
    assert main(["benchmark", "agents", *argv, "--seeds", "1", "--steps", "50"]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_a_locked_leg_changes_only_the_geometry_fggrl_walks_on(tables):
    from fggrl.agents.fggrl_agent import failing_leg_setup
    from fggrl.agents.faults import fggrl_learns
    from fggrl.optimum import failed_leg_margins

    setup = failing_leg_setup(Setup.load(), 6)
    locked = failed_leg_margins(tables, 6, 3)
    seed = np.random.SeedSequence(2)
    records = fggrl_episode(setup, seed, 0, held=3)
    e = [r for r in records if r.epoch == "E"]
    assert e and all(r.margin == pytest.approx(locked[r.next]) for r in e if r.source != "reset")
    assert [r.next for r in records if r.epoch == "A"] == [r.next for r in fggrl_episode(setup, seed, 0)
                                                          if r.epoch == "A"]
    out = fggrl_learns(setup, [(6, 3)], 2, 0, 1)[(6, 3)]
    assert out["episodes"] == 2 and 0 <= out["stable_tail"] <= 2


@pytest.mark.parametrize("argv", [["--episodes", "-1"], ["--jobs", "0"], ["--set", "learning.nothing=1"]])
def test_fault_table_bad_arguments_get_one_line(capsys, argv):
    assert main(["benchmark", "faults", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("fggrl benchmark")  # "fggrl benchmark faults: argument ..."


def test_benchmark_takes_a_learning_spec(tmp_path, capsys):
    spec = tmp_path / "learning.toml"
    spec.write_text(Path(Setup.load().paths["learning"]).read_text().replace("attempts = 3", "attempts = 1"))
    assert main(["benchmark", "agents", "--agents", "q-learning", "--seeds", "1", "--steps", "60", "--jobs", "1",
                 "--learning", str(spec), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["learning"] == str(spec)
    env = gymnasium.make("fggrl/FiveLegged-v0", learning=str(spec)).unwrapped
    assert env.learning.attempts == 1
