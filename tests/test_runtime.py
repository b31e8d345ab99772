"""The event-driven runtime on the simulated robot: the paper's behaviours, read from runs and their events."""

from collections import defaultdict

import pytest

from fggrl.backends.base import BackendFault, Iteration
from fggrl.backends.sim import SimBackend
from fggrl.episode import Setup
from fggrl.learning import INITIAL
from fggrl.log import topics as T
from fggrl.log.validate import problems
from fggrl.model.state import decode, encode
from fggrl.model.stepping import leg_move_name
from fggrl.model.theorems import TRIPOD
from fggrl.runtime.recorder import STEP_NS, MemoryWriter, Recorder
from fggrl.runtime.runner import run_episode
from fggrl.runtime.summary import format_cycle, learned_cycle

SEEDS = range(1, 7)


@pytest.fixture(scope="module")
def setup():
    return Setup.load()


@pytest.fixture(scope="module")
def runs(setup):
    """seed -> (records, [(topic, log_time_ns, message)]) of a full Table 1 episode."""
    out = {}
    for seed in SEEDS:
        w = MemoryWriter()
        out[seed] = run_episode(setup, seed, recorder=Recorder(w)), w.messages
    return out


def by_step(messages, topic):
    out = defaultdict(list)
    for t, _, m in messages:
        if t == topic:
            out[m["step"]].append(m)
    return out


def test_epoch_b_walks_the_tripod_and_memorizes_nothing(runs):
    """Section 6, epoch B: at v = 4 the only gait is the tripod and no transition stays memorized."""
    for records, messages in runs.values():
        utility = by_step(messages, T.UTILITY)
        b = [r for r in records if r.epoch == "B"]
        at4 = [r for r in b if r.v_used == 4]
        assert len(at4) > 80
        assert all(r.v_used == 1 for r in b[:len(b) - len(at4)])  # slowdown first, then v = 4 only
        for r in at4:
            assert r.next in TRIPOD and r.reward < 0
            made = {(tuple(u["from"]), tuple(u["to"])) for u in utility[r.step] if u["kind"] == "initialise"}
            removed = {(tuple(u["from"]), tuple(u["to"])) for u in utility[r.step] if u["kind"] == "remove-transition"}
            assert made == {(decode(r.state), decode(r.next))} and made <= removed  # forgotten at once
        # what epoch A left evaporates; from then on the table holds no transition at all
        counts = [r.memorized_transitions for r in at4]
        assert counts == sorted(counts, reverse=True)
        assert all(r.memorized_transitions == 0 for r in b if r.step >= 130)
        assert b[-1].memorized_states == 1  # the initialisation state only


def test_speed_change_passes_through_v1_with_reward_minus_1_5(runs, setup):
    """Section 4.3: C (v = 2) -> D (v = 3) slows to v = 1 until the state is good at 3, then walks at 3."""
    slowed = 0
    for records, _ in runs.values():
        d = [r for r in records if r.epoch == "D"]
        k = next(i for i, r in enumerate(d) if r.v_used != 1)
        for r in d[:k]:
            assert r.v_commanded == 3 and r.reward == setup.learning.slowdown_reward and r.source == "fsg"
            assert not setup.tables.is_good(r.state, 3)
        assert setup.tables.is_good(d[k].state, 3)
        assert all(r.v_used == 3 for r in d[k:])
        slowed += k > 0
    assert slowed > 0


def test_five_legged_attempts_and_reinitialisation(runs, setup):
    """Section 5: at most `attempts` attempts per step; three failures reset to [1 1 1 1 1 1] with -1.5."""
    L = setup.learning
    resets = 0
    for records, messages in runs.values():
        falls = by_step(messages, T.FALL)
        e = [r for r in records if r.epoch == "E"]
        first_five = next(i for i, r in enumerate(e) if r.legs == "five")
        assert all(r.legs == "six" and r.v_commanded == 3 for r in e[:first_five])  # keeps its speed until it falls
        for i, r in enumerate(e[first_five:], first_five):
            assert r.legs == "five" and r.v_used == L.five_speed and 1 <= r.attempts <= L.attempts
            assert len(falls[r.step]) == r.falls
            if r.falls == L.attempts:
                assert r.source == "reset" and r.next == INITIAL and r.reward == L.give_up_reward
                assert [f["stood_up_at"] for f in falls[r.step]][-1] is None
                if i + 1 < len(e):
                    assert e[i + 1].state == INITIAL
                resets += 1
            else:
                assert r.source != "reset" and r.falls == r.attempts - 1 and r.reward == L.stable_reward
                assert all(tuple(f["stood_up_at"]) == decode(r.state) for f in falls[r.step])
    assert resets > 0


def test_every_leg_transition_passes_its_guards(runs, setup):
    """Each logged leg move is legal at its speed, and the last attempt's moves compose P(n) -> P(n+1)."""
    rule = setup.robot.landing_rule
    for records, messages in runs.values():
        legs = by_step(messages, T.LEG)
        for r in records:
            moves = legs[r.step]
            assert all(leg_move_name(m["from"], m["to"], m["v"], rule) == m["move"] for m in moves)
            if r.source == "reset":
                continue
            last = {m["leg"]: m for m in moves if m["attempt"] == r.attempts}
            assert sorted(last) == [1, 2, 3, 4, 5, 6]
            assert tuple(last[n]["from"] for n in range(1, 7)) == decode(r.state)
            assert tuple(last[n]["to"] for n in range(1, 7)) == decode(r.next)


def test_six_legged_states_are_good_at_the_speed_used(runs, setup):
    for records, _ in runs.values():
        for r in records:
            if r.legs == "six":
                assert setup.tables.is_good(r.state, r.v_used) and setup.tables.is_good(r.next, r.v_used)


def test_events_follow_the_topic_schemas(runs):
    for records, messages in runs.values():
        seen = {t for t, _, _ in messages}
        assert {T.STEP, T.LEG, T.SUPERVISOR, T.CANDIDATE, T.UTILITY, T.REWARD, T.FALL, T.SPEED, T.PHASE} <= seen
        for topic, _, m in messages:
            assert problems(T.SCHEMAS[topic], T.as_logged(topic, m)) == [], (topic, m)  # as the writer logs it
        steps = [m for t, _, m in messages if t == T.STEP]
        assert steps == [r.message() for r in records]
        times = [t for _, t, _ in messages]
        assert times == sorted(set(times))  # a strictly increasing logical clock
        assert all(t // STEP_NS == m["step"] for topic, t, m in messages if topic == T.STEP)


def test_speed_commands_follow_the_epochs(runs, setup):
    for records, messages in runs.values():
        speeds = [(m["v_previous"], m["v_commanded"]) for t, _, m in messages if t == T.SPEED]
        assert speeds == [(None, 1), (1, 4), (4, 2), (2, 3), (3, 1)]  # E: v = 1 only after the first fall


def test_supervisor_cycle_of_a_six_legged_step(runs):
    records, messages = runs[1]
    sup = by_step(messages, T.SUPERVISOR)
    r = records[0]
    assert [(m["source"], m["dest"]) for m in sup[1]] == [
        ("idle", "ready"),  # start
        ("ready", "ready"),  # epoch A's command
        ("ready", "six.at_speed" if r.v_used == r.v_commanded else "six.slowing"),
        ("six.at_speed", "iteration.touchdown"), ("iteration.touchdown", "iteration.lift"),
        ("iteration.lift", "iteration.retract"), ("iteration.retract", "iteration.judge"),
        ("iteration.judge", "ready")]


def test_sim_backend_phases_and_deficient_legs(tables):
    sim = SimBackend(tables)
    before, after = (0, 5, 0, 5, 0, 5), (5, 0, 5, 0, 5, 0)
    sim.start(before)
    out = sim.execute(Iteration(1, 1, before, after, 4, tables.rule))
    m = tables.margins_with_deficient(())[1]
    assert not out.fell and out.phase_margins["retract"] == m[encode(after)]
    assert out.phase_margins["touchdown"] == m[encode((1, 5, 1, 5, 1, 5))]  # landing legs touched down at t = 1
    sim.set_deficient((2,))
    out = sim.execute(Iteration(2, 1, after, before, 4, tables.rule))
    assert out.fell and out.phase_margins["retract"] is None  # leg 2 cannot support: no left foot is left
    with pytest.raises(BackendFault):  # a fallen robot takes no command before it stands up
        sim.execute(Iteration(3, 1, before, after, 4, tables.rule))
    sim.stand_up(before)
    assert not sim.execute(Iteration(3, 2, before, after, 4, tables.rule)).fell


def test_learned_cycle_prints_like_the_paper(tables):
    """The five-legged gait of section 6 with its margins 2, 5.5, 2, 8.5, 10.5 cm."""
    from fggrl.episode import StepRecord

    margins = tables.margins_with_deficient((6,))[1]
    gait = [(4, 3, 0, 4, 0, 0), (5, 4, 0, 5, 2, 0), (0, 5, 3, 0, 3, 0), (2, 0, 4, 2, 4, 0), (3, 2, 5, 3, 5, 0)]
    codes = [encode(s) for s in gait] * 3
    recs = [StepRecord(0, i + 1, "E", "five", codes[i - 1] if i else INITIAL, c, 1, 1, "memorized-transition",
                       margins[c], 1.0, 1, 0, 6, 5) for i, c in enumerate(codes)]
    cycle = learned_cycle(recs, margins)
    assert format_cycle(cycle, (6,)) == ("[0 5 3 0 3 X] 2 cm -> [2 0 4 2 4 X] 8.5 cm -> [3 2 5 3 5 X] 10.5 cm -> "
                                         "[4 3 0 4 0 X] 2 cm -> [5 4 0 5 2 X] 5.5 cm -> [0 5 3 0 3 X] 2 cm")
    assert learned_cycle(recs[:6], margins) is None  # seen once only
