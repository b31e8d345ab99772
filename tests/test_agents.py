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
    assert main(["benchmark", "agents", "--seeds", "2", "--steps", "200", "--jobs", "1", "--json",
                 "--eval-episodes", "3", "--eval-steps", "20", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    agents = ("fggrl", "fggrl-section6", "q-learning", "sarsa", "random")
    assert {(r["agent"], r["action_set"], r["task"]) for r in out["results"]} == {
        (a, s, t) for a in agents for s in ("legal", "good") for t in ("six-v1", "five-leg6")}
    optimum = {t["name"]: (t["optimum_min"], t["optimum_mean"]) for t in out["tasks"]}
    assert optimum == {"six-v1": (9.5, 13.25), "five-leg6": (3.0, 6.75)}  # as fggrl optimum prints them
    row = {(r["agent"], r["action_set"], r["task"]): r for r in out["results"]}
    assert row[("fggrl", "good", "six-v1")]["falls_per_100"]["mean"] == 0  # free state generation (Theorem 1)
    assert row[("fggrl", "legal", "six-v1")]["falls_per_100"]["mean"] > 0  # the ablation of section 3.2 falls
    assert row[("fggrl", "good", "six-v1")]["evaluation"]["falls_per_100"]["mean"] == 0  # frozen, still good states
    for r in out["results"]:
        assert r["budget"]["robot_steps"] == 200 and r["budget"]["env_steps"]["mean"] >= 200
        assert r["env_steps_per_second"] > 0 and r["paid_for"]
        for k in ("falls_per_100", "tail_return", "regret_mean", "tail_share_at_least_7cm"):
            assert r[k]["method"] == "percentile bootstrap over seeds"
        assert 0 <= r["tail_share_at_least_7cm"]["ci95"][0] <= r["tail_share_at_least_7cm"]["ci95"][1] <= 1
        assert r["falls_per_100"]["ci95"][0] >= 0 and 0 <= r["cycle_step"]["rate_ci95"][0] <= r["cycle_step"][
            "rate"] <= r["cycle_step"]["rate_ci95"][1] <= 1
        ev = r["evaluation"]
        assert ev["section6"]["episodes"] == 2 * 3 and ev["section6"]["method"].startswith("Wilson")
        assert 0 <= ev["section6"]["ci95"][0] <= ev["section6"]["share"] <= ev["section6"]["ci95"][1] <= 1
        assert ev["mean_margin"]["ci95"][0] <= ev["mean_margin"]["mean"] <= ev["mean_margin"]["ci95"][1]
        assert ("vs_random" in r) == (r["agent"] != "random") and ("vs_fggrl" in r) == (r["agent"] != "fggrl")
        for d in (r.get("vs_random", {}) | r.get("vs_fggrl", {})).values():
            assert d["method"].startswith("paired percentile bootstrap") and d["ci95"][0] <= d["ci95"][1]
    # a difference is the mean of the per-seed differences: the row's mean minus the other's
    q, rnd = row[("q-learning", "good", "six-v1")], row[("random", "good", "six-v1")]
    assert q["vs_random"]["regret_mean"]["mean"] == pytest.approx(q["regret_mean"]["mean"] - rnd["regret_mean"]["mean"])
    assert q["vs_random"]["eval_mean_margin"]["mean"] == pytest.approx(
        q["evaluation"]["mean_margin"]["mean"] - rnd["evaluation"]["mean_margin"]["mean"])
    starts = out["evaluation"]["starts"]["six-v1"]
    assert starts[0] == "[1 1 1 1 1 1]" and len(starts) == 3
    curve = [c for c in out["curves"] if (c["agent"], c["action_set"], c["task"]) == ("sarsa", "good", "six-v1")]
    assert len(curve) == 1 and curve[0]["env_steps"] == 200  # a run under 1,000 steps: its final evaluation alone
    assert curve[-1]["mean_margin"]["mean"] == pytest.approx(q_eval := row[("sarsa", "good", "six-v1")][
        "evaluation"]["mean_margin"]["mean"]) and q_eval > 0  # the curve ends at the final evaluation
    assert "margins" in out["optimum_is_of"] and "prologue" in out["five_leg6"] and png.stat().st_size > 10_000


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
    good = run_one(agent, task, 300, np.random.SeedSequence(1), action_set="good").run
    assert spies[-1].unwrapped.mask_kind == "good" and len(good) == 300
    legal = run_one(agent, task, 300, np.random.SeedSequence(1), action_set="legal").run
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
        a, b, c = (run_one(agent, task, 150, np.random.SeedSequence(s)).run for s in (5, 5, 6))
        assert a == b != c


def test_ppo_without_its_extra_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "sb3_contrib", None)
    with pytest.raises(UsageError, match=r"pip install 'fggrl\[agents\]'"):
        run_benchmark(("ppo",), 1, 100, 0, 1)


@pytest.mark.parametrize("argv", [["--agents", "dqn"], ["--action-sets", "legal,best"], ["--action-sets", ""],
                                  ["--action-sets", "good,good"], ["--ppo-head", "tree"], ["--ppo-steps", "100"],
                                  ["--ppo-steps", "2e5"], ["--eval-episodes", "0"], ["--eval-steps", "5"],
                                  ["--agents", "ppo", "--ppo-head", "per-leg", "--action-sets", "good"]])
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


# -- final policies evaluated apart, paired differences, the per-leg head (fggrl.agents.evaluation, ppo)

def test_section6_criterion_judges_the_last_ten_steps():
    from fggrl.agents.metrics import section6_success

    walk = [Step(1, 3.0, 0, False)] * 5 + [Step(2, 6.5, 0, False)] * 10
    assert section6_success(walk, "margin-above", 10, 6.0) and not section6_success(walk, "margin-above", 11, 6.0)
    assert not section6_success(walk[:-1] + [Step(2, 6.0, 0, False)], "margin-above", 10, 6.0)  # above, not at
    assert not section6_success(walk[:-1] + [Step(2, 9.0, 1, False)], "margin-above", 10, 6.0)  # a fall
    five = [Step(2, 2.0, 0, False)] * 10
    assert section6_success(five, "five-legged") and not section6_success(five[:-1] + [Step(0, None, 3, True)],
                                                                          "five-legged")
    assert not section6_success(five[:9], "five-legged")


def test_share_at_least_7cm_counts_eq1s_threshold_itself():
    from fggrl.agents.metrics import share_at_least

    assert share_at_least([7.0, 7.0 - 1e-12, 6.99, 12.0], 7.0) == 0.75


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-50, 50), st.floats(-5, 5)), min_size=2, max_size=15))
def test_paired_differences_are_the_per_seed_differences_resampled(pairs):
    from fggrl.agents.metrics import paired_bootstrap

    base = [b for b, _ in pairs]
    other = [b + d for b, d in pairs]  # each seed's run shares the seed's difficulty
    m, lo, hi = paired_bootstrap(other, base)
    diffs = [y - x for x, y in zip(base, other)]
    assert m == pytest.approx(float(np.mean(diffs)), abs=1e-9)
    assert min(diffs) - 1e-9 <= lo <= hi <= max(diffs) + 1e-9  # the seeds' spread of difficulty cancels
    with pytest.raises(ValueError, match="as many runs"):
        paired_bootstrap(other, base[:-1])


def test_evaluation_starts_are_stated_stable_and_the_same_for_every_run(tables):
    from fggrl.agents.evaluation import start_states
    from fggrl.learning import INITIAL

    six, five = start_states(tables, 1, 0, 10), start_states(tables, 1, 6, 10)
    assert six == start_states(tables, 1, 0, 10) and six[0] == five[0] == INITIAL and len(set(six)) == 10
    assert start_states(tables, 1, 0, 4) == six[:4]  # episode k's start does not depend on K
    assert all(tables.is_good(q, 1) for q in six + five)
    m5 = tables.margins_with_deficient((6,))[1]
    assert all(m5[q] is not None and m5[q] >= 2.0 for q in five)


def test_fggrl_frozen_walk_selects_from_the_learned_table_and_changes_nothing():
    import copy

    from fggrl.agents.evaluation import frozen_walk
    from fggrl.learning import INITIAL
    from fggrl.specs.paths import SPECS_DIR

    setup = task_setup(Setup.load(learning=SPECS_DIR / "learning-section6.toml"), speed=1, steps=300)
    learned = []
    records = fggrl_episode(setup, np.random.SeedSequence(4), learned=learned)
    table = learned[0]
    assert table and records[-1].memorized_transitions == len(table)  # the table the episode left
    before = copy.deepcopy(table)
    walk = frozen_walk(setup, table, np.random.SeedSequence(9), INITIAL, 120)
    assert table == before and len(walk) == 120
    assert all(setup.tables.is_good(s.state, 1) and s.falls == 0 for s in walk)  # good states: no fall
    visited = {s.state for s in walk}
    assert visited & {p for p, _, _ in table}  # it walks its memorized states
    assert walk == frozen_walk(setup, table, np.random.SeedSequence(9), INITIAL, 120)


def test_an_fggrl_run_of_n_steps_is_the_first_n_steps_of_a_longer_one():
    """What the learning curve's FGGRL points rely on: the table after n steps is a run of n steps'."""
    task = Task("five-leg6", 1, 6, 3.0, 6.75)
    long, short = (run_one("fggrl", task, n, np.random.SeedSequence(3)).run for n in (400, 150))
    assert short == long[:150]


@pytest.mark.parametrize("agent", ["q-learning", "random"])
def test_checkpoint_evaluations_change_no_training_draw_and_freeze_the_table(agent):
    from fggrl.agents.evaluation import Protocol

    task = Task("six-v1", 1, 0, 9.5, 13.25)
    plain = run_one(agent, task, 1000, np.random.SeedSequence(2), action_set="legal")
    traced = run_one(agent, task, 1000, np.random.SeedSequence(2), action_set="legal", protocol=Protocol(2, 30),
                     curve=True)
    assert plain.run == traced.run and len(traced.curve) == 4 and len(traced.evaluation) == 2
    assert traced.curve[-1][1] == traced.evaluation and traced.curve[0][0] < traced.curve[-1][0]


def test_a_frozen_tabular_agent_acts_greedily_and_learns_nothing():
    env = gymnasium.make("fggrl/FiveLegged-v0", max_steps=300, prologue=True)
    agent = TabularAgent(False, 3000, seed=0)  # a budget of 3000: exploration still on at step 300
    run_masked(agent, env, 300, seed=0)
    agent.frozen = True
    q, t = {k: dict(v) for k, v in agent.q.items()}, agent.t
    run_masked(agent, env, 100, seed=1)
    assert agent.q == q and agent.t == t and agent.epsilon() > 0  # exploration was still on; frozen ignores it


def test_the_per_leg_masks_are_exact_under_legal_and_their_product_is_the_mask():
    """The per-leg head's masks (no torch needed): every choice they allow is a canonical legal action,
    and every canonical legal action is such a choice, from every state at every speed."""
    from fggrl.gym import actions as A
    from fggrl.model.state import N_STATES

    rng = np.random.default_rng(0)
    for code in rng.choice(N_STATES, 300, replace=False):
        legs = decode(int(code))
        for v in (1, 2, 3, 4):
            m = A.leg_masks(legs, v, "touchdown-then-retract")
            product = np.ones((A.RADIX,) * 6, dtype=bool)
            for i in range(6):
                shape = [1] * 6
                shape[i] = A.RADIX
                product = product & m[i].reshape(shape)
            assert np.array_equal(product.ravel(), A.canonical_mask(legs, v, "touchdown-then-retract"))
            k = [int(rng.choice(np.flatnonzero(row))) for row in m]
            assert A.option_indices(A.pack(k)) == tuple(k)


def test_the_per_leg_head_steps_the_environment_and_is_refused_under_good():
    from fggrl.gym.envs import PerLegActions

    env = PerLegActions(gymnasium.make("fggrl/FreeGait-v0", speed=1, max_steps=50))
    _, info = env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(50):
        m = env.action_masks().reshape(6, 5)
        k = [int(rng.choice(np.flatnonzero(row))) for row in m]
        assert info["action_mask"][env.action(k)]  # a per-leg choice is a canonical legal move
        _, _, _, _, info = env.step(np.array(k))
    with pytest.raises(ValueError, match="per-leg head needs mask='legal'"):
        PerLegActions(gymnasium.make("fggrl/FreeGait-v0", speed=1, mask="good"))


def test_ppo_trains_on_a_tiny_budget_and_is_evaluated_deterministically():
    pytest.importorskip("sb3_contrib", reason="PPO needs the agents extra (torch)")
    from fggrl.agents.evaluation import Protocol

    from fggrl.agents.ppo import PPOParams

    task, tiny = Task("five-leg6", 1, 6, 3.0, 6.75), PPOParams(copies=4, n_steps=32, batch_size=64, n_epochs=2)
    r = run_one("ppo", task, 100, np.random.SeedSequence(0), action_set="legal", protocol=Protocol(2, 20),
                ppo_steps=256, ppo_params=tiny)
    assert r.run and len(r.evaluation) == 2 and r.curve[-1][0] >= 256
    again = run_one("ppo", task, 100, np.random.SeedSequence(0), action_set="legal", protocol=Protocol(2, 20),
                    ppo_steps=256, ppo_params=tiny)
    assert again.evaluation == r.evaluation  # the deterministic policy, the same seeds


def test_the_literal_learner_keeps_a_dozen_states_and_mostly_generates_the_profile_recalls():
    """Why the literal learner's curve is flat (docs/optimum.md): evaporation by 0.9 per iteration and
    the removal of small utilities leave it a handful of states, so most of its steps are fresh draws
    of free state generation; the section-6 profile's are mostly recalled."""
    from fggrl.agents.fggrl_agent import memory_profile
    from fggrl.specs.paths import SPECS_DIR

    seeds = np.random.SeedSequence(0).spawn(2)
    literal = memory_profile(task_setup(Setup.load(), 1, 3000), seeds)
    profile = memory_profile(task_setup(Setup.load(learning=SPECS_DIR / "learning-section6.toml"), 1, 3000), seeds)
    assert literal["steps"] == 2000 and literal["memorized_states"] < 30
    assert literal["sources"]["fsg"] > 0.5 > profile["sources"]["fsg"]
    assert profile["sources"]["memorized-transition"] > 0.5
    assert sum(literal["sources"].values()) == pytest.approx(1.0)
