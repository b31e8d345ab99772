"""The Gymnasium environments: API conformance, the model's moves, the paper's rewards and falls."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

import fggrl.gym
from fggrl.gym import actions as A
from fggrl.learning import INITIAL, reward_eq1, reward_eq5
from fggrl.model.state import SPEEDS, decode, encode
from fggrl.model.stepping import LANDING_RULES, successors

IDS = tuple(fggrl.gym.ENVIRONMENTS)


@pytest.mark.parametrize("outside_mask", ["move", "penalty"])
@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id, outside_mask):
    env = gymnasium.make(env_id, outside_mask=outside_mask)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # not even a warning
        check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_the_mask_marks_one_action_per_successor(env_id):
    env = gymnasium.make(env_id)
    obs, info = env.reset(seed=0)
    assert obs.tolist()[:6] == [1] * 6 and env.observation_space.contains(obs)
    v = info["speed_in_use"]
    legal = np.flatnonzero(info["action_mask"])
    assert np.array_equal(env.unwrapped.legal_actions(), legal)
    rule = env.unwrapped.tables.rule
    reached = [A.next_state(decode(INITIAL), v, rule, a) for a in legal]
    assert sorted(reached) == sorted(successors(INITIAL, v, rule))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 6**6 - 1), st.sampled_from(SPEEDS), st.sampled_from(LANDING_RULES), st.integers(0, A.N_ACTIONS - 1))
def test_every_action_is_a_move_and_canonical_actions_round_trip(code, v, rule, action):
    legs = decode(code)
    q = A.next_state(legs, v, rule, action)
    assert q in successors(code, v, rule)
    a = A.canonical_action(legs, v, rule, decode(q))
    assert A.canonical_mask(legs, v, rule)[a] and A.next_state(legs, v, rule, a) == q
    assert A.successor_grid(legs, v, rule)[action] == q


def test_a_good_step_gets_eq1_and_moves_the_robot():
    env = gymnasium.make("fggrl/FreeGait-v0", mask="good")
    u = env.unwrapped
    _, info = env.reset(seed=1)
    a = int(np.flatnonzero(info["action_mask"])[0])
    q = A.next_state(decode(INITIAL), 1, u.tables.rule, a)
    assert u.tables.is_good(q, 1)
    obs, r, term, trunc, info = env.step(a)
    m = u.tables.margin[q]
    assert info["state"] == q and obs.tolist()[:6] == list(decode(q)) and info["margin"] == pytest.approx(m)
    assert r == pytest.approx(reward_eq1(m, 1, 1, u.robot.nominal_margin_cm, u.learning.slowdown_reward))
    assert not (term or trunc) and info["steps"] == 1


def _falling_action(env, info):
    u = env.unwrapped
    legs, v = decode(u.state), info["speed_in_use"]
    for a in np.flatnonzero(info["action_mask"]):
        q = A.next_state(legs, v, u.tables.rule, int(a))
        if u._margins[q] is None or u._margins[q] < u.robot.min_margin_cm:
            return int(a)
    raise AssertionError("no falling move")


def test_a_fall_stands_up_at_p_and_three_falls_reinitialise():
    env = gymnasium.make("fggrl/FiveLegged-v0")
    u = env.unwrapped
    _, info = env.reset(seed=0)
    info = env.step(int(np.flatnonzero(info["action_mask"])[0]))[4]  # leave [1 1 1 1 1 1]
    p = u.state
    for attempt in (1, 2, 3):
        obs, r, term, trunc, info = env.step(_falling_action(env, info))
        assert info["fell"] and r == u.learning.give_up_reward and not term
        assert info["state"] == (p if attempt < 3 else INITIAL)
        assert obs[8] == info["attempt"] == attempt % 3  # the attempt number is observed (section 5, Steps 2-6)
    assert info["reset"] and info["falls"] == 3 and info["steps"] == 2  # attempts are not steps
    assert obs.tolist()[6:] == [1, 6, 0]


def test_terminate_on_fall_ends_the_episode():
    env = gymnasium.make("fggrl/FiveLegged-v0", deficient_leg=1, terminate_on_fall=True)
    _, info = env.reset(seed=0)
    _, _, term, trunc, info = env.step(_falling_action(env, info))
    assert term and not trunc and info["fell"]


def test_speeds_follow_table1_and_the_episode_is_truncated_after_400_steps():
    env = gymnasium.make("fggrl/FreeGait-v0", mask="good")
    obs, info = env.reset(seed=0)
    for step in range(400):
        assert obs[6] == (1 if step < 100 else 4 if step < 200 else 2 if step < 300 else 3)
        obs, r, term, trunc, info = env.step(int(np.flatnonzero(info["action_mask"])[0]))
        assert not term and trunc == (step == 399)
    assert info["steps"] == 400


def test_a_state_not_good_at_the_commanded_speed_slows_to_v1_with_eq1s_third_line():
    env = gymnasium.make("fggrl/FreeGait-v0", speed=4, mask="good")
    u = env.unwrapped
    _, info = env.reset(seed=0, options={"state": "3-0-3-0-3-3"})
    assert not u.tables.is_good(u.state, 4) and info["speed_in_use"] == 1
    _, r, _, _, info = env.step(int(np.flatnonzero(info["action_mask"])[0]))
    assert not info["fell"] and r == u.learning.slowdown_reward


def test_good_mask_marks_only_good_next_states():
    env = gymnasium.make("fggrl/FreeGait-v0", mask="good", speed=2)
    u = env.unwrapped
    _, info = env.reset(seed=0, options={"state": "3-0-3-0-3-3"})
    legs = decode(u.state)
    nxt = {A.next_state(legs, 2, u.tables.rule, int(a)) for a in np.flatnonzero(info["action_mask"])}
    assert nxt == {q for q in successors(u.state, 2, u.tables.rule) if u.tables.is_good(q, 2)}


@pytest.mark.parametrize("action", [-1, A.N_ACTIONS, 2.5, "3"])
def test_an_action_that_is_not_a_move_is_refused_naming_state_and_action(action):
    env = gymnasium.make("fggrl/FreeGait-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action .* is not a move from \[1 1 1 1 1 1\] at v=1"):
        env.step(action)


@pytest.mark.parametrize("env_id, kwargs, reset", [
    ("fggrl/FreeGait-v0", {"spead": 2}, None), ("fggrl/FiveLegged-v0", {"deficient_leg": 7}, None),
    ("fggrl/FreeGait-v0", {"mask": "best"}, None), ("fggrl/FreeGait-v0", {}, {"start": "1-1-1-1-1-1"}),
    ("fggrl/FreeGait-v0", {}, {"state": (3, 0, 3, 0, 3, 9)})])
def test_unknown_options_get_one_line(env_id, kwargs, reset):
    with pytest.raises(ValueError) as exc:
        env = gymnasium.make(env_id, **kwargs)
        env.reset(options=reset)
    assert "\n" not in str(exc.value) and env_id in str(exc.value)


def test_reset_seeds_and_replays_the_same_walk():
    def walk(seed):
        env = gymnasium.make("fggrl/FiveLegged-v0")
        env.action_space.seed(seed)
        _, info = env.reset(seed=seed)
        out = []
        for _ in range(50):
            a = env.action_space.sample(mask=info["action_mask"])
            _, r, _, _, info = env.step(a)
            out.append((info["state"], r))
        return out
    assert walk(3) == walk(3) and walk(3) != walk(4)


def test_render_ansi_prints_the_state():
    env = gymnasium.make("fggrl/FiveLegged-v0", render_mode="ansi")
    env.reset(seed=0)
    assert env.render().startswith("[1 1 1 1 1 X]")


def test_the_encoding_is_compact():
    assert A.RADIX == 5 and A.N_ACTIONS == 5**6
    assert encode(decode(INITIAL)) == INITIAL


def test_good_mask_falls_back_to_the_legal_moves_when_no_successor_is_good():
    env = gymnasium.make("fggrl/FreeGait-v0", mask="good", speed=1)
    _, info = env.reset(seed=0, options={"state": "5-5-5-5-5-5"})  # section 2: a dead end
    assert np.flatnonzero(info["action_mask"]).tolist() == [A.canonical_action((5,) * 6, 1, env.unwrapped.tables.rule,
                                                                              (0,) * 6)]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(IDS))
def test_any_walk_keeps_the_robot_on_stable_states(seed, env_id):
    """Whatever the agent does, the robot only ever stands on stable states, and a fall leaves it at
    P(n) or, at the last attempt, at [1 1 1 1 1 1] (section 5, Steps 3-6)."""
    env = gymnasium.make(env_id).unwrapped
    rng = np.random.default_rng(seed)
    _, info = env.reset(seed=seed)
    for _ in range(60):
        p, v = env.state, info["speed_in_use"]
        a = int(rng.integers(A.N_ACTIONS))
        _, r, _, _, info = env.step(a)
        if info["fell"]:
            assert info["tried"] == A.next_state(decode(p), v, env.tables.rule, a)
            assert env.state == (INITIAL if info["reset"] else p) and r == env.learning.give_up_reward
        else:
            assert env.state == A.next_state(decode(p), v, env.tables.rule, a)
            assert env._margins[env.state] >= env.robot.min_margin_cm


@pytest.mark.parametrize("env_id, kwargs, says", [
    ("fggrl/FiveLegged-v0", {"terminate_on_fall": "no"}, "terminate_on_fall='no' (expected True or False)"),
    ("fggrl/FreeGait-v0", {"speed": True}, "speed=True"),
    ("fggrl/FreeGait-v0", {"max_steps": True}, "max_steps=True"),
    ("fggrl/FreeGait-v0", {"speed": 2.0}, "speed=2.0"),
    ("fggrl/FiveLegged-v0", {"deficient_leg": True}, "deficient_leg"),
    ("fggrl/FreeGait-v0", {"mask": ["good"]}, "mask=['good']"),
    ("fggrl/FreeGait-v0", {"outside_mask": "ignore"}, "outside_mask='ignore'")])
def test_options_of_the_wrong_type_are_refused_not_coerced(env_id, kwargs, says):
    with pytest.raises(ValueError) as exc:
        gymnasium.make(env_id, **kwargs)
    assert says in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize("env_id, options, says", [
    ("fggrl/FreeGait-v0", {"state": 123}, "expected a state such as '1-1-1-1-1-1'"),
    ("fggrl/FreeGait-v0", {"state": (1, 1, 1, 1, 1, True)}, "expected a state"),
    ("fggrl/FreeGait-v0", {"state": "0-0-0-0-0-0"}, "[0 0 0 0 0 0] has no support on a side"),
    ("fggrl/FiveLegged-v0", {"state": "0-1-0-1-0-1"}, "[0 1 0 1 0 X]"),
    ("fggrl/FreeGait-v0", "state", "reset options='state' (expected a dict)")])
def test_reset_refuses_a_start_the_robot_cannot_stand_on(env_id, options, says):
    env = gymnasium.make(env_id).unwrapped
    with pytest.raises(ValueError) as exc:
        env.reset(options=options)
    assert says in str(exc.value) and "\n" not in str(exc.value)


def test_a_stable_start_given_as_six_leg_states_is_taken():
    env = gymnasium.make("fggrl/FreeGait-v0").unwrapped
    obs, info = env.reset(options={"state": np.array([3, 0, 3, 0, 3, 3])})
    assert obs.tolist()[:6] == [3, 0, 3, 0, 3, 3] and not info["stepped"]


@pytest.mark.parametrize("env_id", IDS)
def test_stepping_before_reset_is_a_clear_error(env_id):
    env = gymnasium.make(env_id).unwrapped
    with pytest.raises(gymnasium.error.ResetNeeded, match="call reset"):
        env.step(0)


def _outside(info) -> int:
    return int(np.flatnonzero(info["action_mask"] == 0)[0])


def test_an_action_outside_the_mask_is_an_error_under_outside_mask_error():
    env = gymnasium.make("fggrl/FreeGait-v0", mask="good", outside_mask="error").unwrapped
    _, info = env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action \d+ is outside the good mask from \[1 1 1 1 1 1\] at v=1"):
        env.step(_outside(info))
    assert env.state == INITIAL  # nothing happened
    env.step(int(np.flatnonzero(info["action_mask"])[0]))  # a masked action still moves


def test_an_action_outside_the_mask_is_refused_with_the_give_up_reward_under_outside_mask_penalty():
    env = gymnasium.make("fggrl/FiveLegged-v0", outside_mask="penalty", max_steps=3).unwrapped
    _, info = env.reset(seed=0)
    for k in (1, 2):
        obs, r, term, trunc, info = env.step(_outside(info))
        assert info["refused"] and not info["stepped"] and not info["step_completed"]
        assert r == env.learning.give_up_reward and env.state == INITIAL and info["steps"] == 0
        assert not term and not trunc
    _, _, _, trunc, info = env.step(int(np.flatnonzero(info["action_mask"])[0]))
    assert trunc and info["steps"] == 1 and not info["refused"]  # refusals count towards max_steps


def test_by_default_an_action_outside_the_mask_is_the_move_it_encodes():
    env = gymnasium.make("fggrl/FreeGait-v0", mask="good").unwrapped
    _, info = env.reset(seed=0)
    a = _outside(info)
    _, _, _, _, info = env.step(a)
    assert info["tried"] == A.next_state(decode(INITIAL), 1, env.tables.rule, a) and not info["refused"]


def _transitions(env_id, kwargs, seed, walks=6, steps=300, drop_attempt=False):
    """(observation, action) -> (next observation, reward) over random masked walks; conflicts found.
    Actions are drawn among a few per observation so that the walks revisit observations."""
    env = gymnasium.make(env_id, **kwargs).unwrapped
    seen, conflicts, rng = {}, 0, np.random.default_rng(seed)
    for w in range(walks):
        obs, info = env.reset(seed=w)
        for _ in range(steps):
            legal = np.flatnonzero(info["action_mask"])
            a = int(legal[rng.integers(min(3, len(legal)))])
            nxt, r, term, trunc, info = env.step(a)
            key = (tuple(obs[:-1] if drop_attempt else obs), a)
            got = (tuple(nxt), r, term)
            conflicts += seen.setdefault(key, got) != got
            obs = nxt
            if term or trunc:
                break
    return conflicts


@pytest.mark.parametrize("env_id, kwargs", [("fggrl/FiveLegged-v0", {"max_steps": 300}),
                                            ("fggrl/FreeGait-v0", {"speed": 1, "max_steps": 300})])
def test_the_observation_is_markov_and_would_not_be_without_the_attempt_number(env_id, kwargs):
    """The next observation and reward are a function of (observation, action): one answer each time an
    (observation, action) pair comes back. Without the attempt number the same pair at P(n) leads either
    back to P(n) (attempts left) or to [1 1 1 1 1 1] (the last attempt, section 5 Step 6)."""
    assert _transitions(env_id, kwargs, seed=0) == 0
    assert _transitions(env_id, kwargs, seed=0, drop_attempt=True) > 0


def test_the_prologue_pays_eq1_until_the_first_fall_then_eq5_and_shows_the_leg():
    """FiveLegged-v0 with prologue=True: epoch E as FGGRL walks it (section 6); the leg never supports."""
    env = gymnasium.make("fggrl/FiveLegged-v0", prologue=True, mask="good")
    u = env.unwrapped
    six = u.tables.margins_with_deficient(())[1]
    obs, info = env.reset(seed=0)
    assert obs[7] == 0 and not info["deficient_known"]
    for _ in range(2):
        a = next(int(a) for a in np.flatnonzero(info["action_mask"])
                 if u._margins[A.next_state(decode(u.state), 1, u.tables.rule, int(a))] is not None
                 and u._margins[A.next_state(decode(u.state), 1, u.tables.rule, int(a))] >= 2)
        obs, r, _, _, info = env.step(a)
        assert not info["fell"] and info["margin"] == pytest.approx(u._margins[info["state"]])  # judged on five legs
        assert r == pytest.approx(reward_eq1(six[info["state"]], 1, 1, u.robot.nominal_margin_cm,
                                             u.learning.slowdown_reward)) and obs[7] == 0
    p = u.state
    obs, r, _, _, info = env.step(_falling_action(env, info))
    assert info["fell"] and info["deficient_known"] and obs[7] == 6 and u.state == p and obs[8] == 1
    a = next(int(a) for a in np.flatnonzero(info["action_mask"])
             if (m := u._margins[A.next_state(decode(p), 1, u.tables.rule, int(a))]) is not None and m >= 2)
    obs, r, _, _, info = env.step(a)
    assert r == reward_eq5(True, u.learning) == 1.0
    assert info["deficient_known"]
    obs, info = env.reset()
    assert obs[7] == 0 and not info["deficient_known"]  # every episode starts with the prologue
    plain = gymnasium.make("fggrl/FiveLegged-v0")
    assert plain.reset(seed=0)[1]["deficient_known"] and plain.unwrapped.prologue is False
    with pytest.raises(ValueError, match="prologue='yes'"):
        gymnasium.make("fggrl/FiveLegged-v0", prologue="yes")
