"""Agents against the optimum: the tabular agents' interface, metrics, classic gaits, the benchmark."""

import json
import sys
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import fggrl.gym  # noqa: F401
from fggrl.agents.benchmark import Task, run_benchmark, run_one, run_tabular
from fggrl.agents.classic import RIPPLE, classic_gaits, periodic_gait
from fggrl.agents.faults import classic, exact
from fggrl.agents.fggrl_agent import as_steps, fggrl_episode, task_setup
from fggrl.agents.metrics import Step, cycle_step, mean_interval, score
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
    run = run_tabular(TabularAgent(sarsa, 4000, seed=1), env, 4000, seed=1)
    assert len(run) == 4000
    early, late = sum(s.falls for s in run[:1000]), sum(s.falls for s in run[-1000:])
    assert late < early


def test_cycle_step_finds_where_the_walk_settles():
    walk = [Step(s, 5.0, 0, False) for s in [7, 8, 9, 1, 2, 3, 1, 2, 3, 1, 2, 3]]
    assert cycle_step(walk) == 4
    walk[7] = Step(2, 5.0, 1, False)  # a fall inside: the cycle only counts after it
    assert cycle_step(walk) is None
    assert cycle_step([Step(s, 5.0, 0, False) for s in [1, 2, 3, 4, 5, 6]]) is None


def test_score_regrets_against_the_optimum():
    walk = [Step(s, m, 0, False) for s, m in [(1, 4.0), (2, 6.0)] * 10]
    s = score(walk, optimum_min=5.0, optimum_mean=7.0, tail=10)
    assert s.regret_mean == pytest.approx(2.0) and s.regret_min == pytest.approx(1.0) and s.cycle_step == 1
    m, lo, hi = mean_interval([1.0, 2.0, 3.0])
    assert m == 2.0 and lo < 2.0 < hi and hi - m == pytest.approx(4.303 * 1.0 / 3**0.5, rel=1e-3)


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


def test_benchmark_scores_every_agent_and_task_and_plots(tmp_path, capsys):
    png = tmp_path / "agents.png"
    assert main(["benchmark", "agents", "--seeds", "2", "--steps", "200", "--jobs", "1", "--json",
                 "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {(r["agent"], r["task"]) for r in out["results"]} == {
        (a, t) for a in ("fggrl", "q-learning", "sarsa") for t in ("six-v1", "five-leg6")}
    optimum = {t["name"]: (t["optimum_min"], t["optimum_mean"]) for t in out["tasks"]}
    assert optimum == {"six-v1": (9.5, 13.25), "five-leg6": (3.0, 6.75)}  # as fggrl optimum prints them
    fg = next(r for r in out["results"] if r["agent"] == "fggrl" and r["task"] == "six-v1")
    assert fg["falls_per_100"]["mean"] == 0  # free state generation never falls on six legs (Theorem 1)
    assert png.stat().st_size > 10_000


def test_benchmark_runs_are_reproducible():
    task = Task("five-leg6", 1, 6, 3.0, 6.75)
    for agent in ("q-learning", "fggrl"):
        a, b, c = (run_one(agent, task, 150, np.random.SeedSequence(s)) for s in (5, 5, 6))
        assert a == b != c


def test_ppo_without_its_extra_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "sb3_contrib", None)
    with pytest.raises(UsageError, match=r"pip install 'fggrl\[agents\]'"):
        run_benchmark(("ppo",), 1, 100, 0, 1)


def test_unknown_agent_is_one_line(capsys):
    assert main(["benchmark", "agents", "--agents", "dqn", "--seeds", "1", "--steps", "50"]) == 2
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
