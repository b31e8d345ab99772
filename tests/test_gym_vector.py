"""Vector environments: gymnasium's own SyncVectorEnv and AsyncVectorEnv over the fggrl environments.

Four copies walk apart (their own random choices under their own masks), fall at different steps
and are reset by the vector's autoreset, for thousands of steps; ``info`` keeps one shape and type
throughout, and the vector closes promptly, after an error raised in a copy too.
"""

import threading

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AsyncVectorEnv, SyncVectorEnv

import fggrl.gym  # noqa: F401 - registers the environments
from fggrl.gym import actions as A
from fggrl.gym.envs import NO_MARGIN, NO_STATE

COPIES = 4
TASKS = [("fggrl/FreeGait-v0", {"speed": 1, "max_steps": 300}), ("fggrl/FiveLegged-v0", {"max_steps": 100})]
VECTORS = {"sync": SyncVectorEnv, "async": AsyncVectorEnv}


def _vector(mode, env_id, kwargs, **more):
    return VECTORS[mode]([lambda: gymnasium.make(env_id, **kwargs, **more) for _ in range(COPIES)])


def _walk(envs, steps: int, seed: int):
    """Step every copy with its own random action under its own mask; what the vector returned."""
    rngs = [np.random.default_rng([seed, i]) for i in range(COPIES)]
    obs, info = envs.reset(seed=seed)
    out = []
    for _ in range(steps):
        actions = np.array([int(r.choice(np.flatnonzero(m))) for r, m in zip(rngs, info["action_mask"])])
        obs, reward, term, trunc, info = envs.step(actions)
        out.append((obs.copy(), reward.copy(), trunc.copy(), {k: v.copy() for k, v in info.items()}))
    return out


def _close_within(envs, seconds: float) -> bool:
    t = threading.Thread(target=envs.close, daemon=True)
    t.start()
    t.join(seconds)
    return not t.is_alive()


@pytest.mark.parametrize("env_id, kwargs", TASKS)
def test_sync_and_async_vectors_walk_four_copies_for_thousands_of_steps(env_id, kwargs):
    steps = 1000  # x 4 copies: 4,000 steps of the environment per vector
    walks = {}
    single = gymnasium.make(env_id, **kwargs).observation_space
    for mode in VECTORS:
        envs = _vector(mode, env_id, kwargs)
        assert envs.single_observation_space == single
        walks[mode] = _walk(envs, steps, seed=7)
        assert _close_within(envs, 30)
    kinds = None
    mixed_falls = differ = resets = 0
    for obs, reward, trunc, info in walks["sync"]:
        shape = {k: (v.dtype, v.shape) for k, v in info.items() if not k.startswith("_")}
        kinds = kinds or shape
        assert shape == kinds  # one shape and type at every step
        assert info["action_mask"].shape == (COPIES, A.N_ACTIONS) and info["action_mask"].any(axis=1).all()
        assert all(single.contains(o) for o in obs)
        mixed_falls += 0 < info["fell"].sum() < COPIES  # some copies fell, others stood
        differ += len(set(info["state"].tolist())) > 1
        resets += trunc.sum()
        stepped = info["stepped"]
        assert (info["tried"][~stepped] == NO_STATE).all() and (info["margin"][~stepped] == NO_MARGIN).all()
        assert (info["supported"] == (info["margin"] > NO_MARGIN)).all()
    assert mixed_falls > 100 and differ > steps // 2 and resets >= COPIES
    for (o1, r1, t1, i1), (o2, r2, t2, i2) in zip(walks["sync"], walks["async"]):  # the same walk either way
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(t1, t2)
        assert all(np.array_equal(i1[k], i2[k]) for k in i1)


@pytest.mark.parametrize("mode", VECTORS)
def test_a_vector_closes_promptly_after_a_copy_raised(mode):
    envs = _vector(mode, "fggrl/FiveLegged-v0", {}, outside_mask="error")
    _, info = envs.reset(seed=0)
    actions = np.array([int(np.flatnonzero(m)[0]) for m in info["action_mask"]])
    actions[2] = int(np.flatnonzero(info["action_mask"][2] == 0)[0])  # copy 2: outside its mask
    with pytest.raises(ValueError, match="outside the legal mask"):
        envs.step(actions)
    assert _close_within(envs, 30)


@pytest.mark.parametrize("mode", VECTORS)
def test_a_vector_closes_promptly_in_the_middle_of_a_walk(mode):
    envs = _vector(mode, "fggrl/FreeGait-v0", {"speed": 2, "mask": "good"})
    _walk(envs, 50, seed=1)
    if mode == "async":
        envs.step_async(np.zeros(COPIES, dtype=np.int64))  # a step in flight
    assert _close_within(envs, 30)
