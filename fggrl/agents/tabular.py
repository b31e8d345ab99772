"""Tabular Q-learning and SARSA with masked epsilon-greedy action selection.

The table is keyed by (state code, speed in use, failed attempts at the state, whether the robot
knows its deficient leg: the environments' Markov state) and holds the actions tried there; an
action not tried yet has the value ``initial``. Only actions the environment's ``action_mask`` marks
are ever chosen. Exploration falls linearly from ``epsilon`` to 0 over the first ``decay`` fraction of
the budget. The same constants serve every seed and every task. ``frozen``: the final policy, greedy,
learning nothing (fggrl.agents.evaluation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TabularParams:
    alpha: float = 0.2  # step size
    gamma: float = 0.9  # discount
    epsilon: float = 0.2  # initial exploration
    decay: float = 0.8  # fraction of the budget over which exploration falls to 0
    initial: float = 0.0  # value of an action not tried yet


class TabularAgent:
    """Q-learning (``on_policy=False``) or SARSA (``on_policy=True``)."""

    def __init__(self, on_policy: bool, budget: int, seed, params: TabularParams = TabularParams()):
        self.name = "sarsa" if on_policy else "q-learning"
        self.on_policy, self.p, self.budget = on_policy, params, budget
        self.rng = np.random.default_rng(seed)
        self.q: dict[tuple[int, int, int], dict[int, float]] = {}
        self.t = 0  # steps taken so far
        self.frozen = False  # True: learn() updates nothing, act() is greedy (the final policy)
        self._legal = LegalActions()

    @staticmethod
    def key(info) -> tuple[int, int, int, bool]:
        # the Markov state (fggrl.gym.envs): the prologue of five-leg6 pays Eq. (1) until the first fall
        return info["state"], info["speed_in_use"], info["attempt"], info["deficient_known"]

    def legal(self, info) -> np.ndarray:
        return self._legal(info)

    def epsilon(self) -> float:
        return max(0.0, self.p.epsilon * (1.0 - self.t / max(1.0, self.p.decay * self.budget)))

    def greedy(self, key, legal: np.ndarray) -> tuple[int, float]:
        """The best action and its value; an untried action wins a tie with ``initial``."""
        d = self.q.get(key)
        if d:
            a, v = max(d.items(), key=lambda kv: kv[1])
            if v >= self.p.initial or len(d) >= len(legal):
                return a, v
            while True:  # some legal action is untried and worth more
                b = int(legal[self.rng.integers(len(legal))])
                if b not in d:
                    return b, self.p.initial
        return int(legal[self.rng.integers(len(legal))]), self.p.initial

    def act(self, info) -> int:
        key = self.key(info)
        legal = self.legal(info)
        if self.frozen:
            return self.greedy(key, legal)[0]
        if self.rng.random() < self.epsilon():
            return int(legal[self.rng.integers(len(legal))])
        return self.greedy(key, legal)[0]

    def learn(self, info, action: int, reward: float, next_info, terminated: bool) -> int:
        """Update from one transition; returns the next action (SARSA's, or the behaviour's)."""
        if self.frozen:
            return self.act(next_info)
        self.t += 1
        key, nkey = self.key(info), self.key(next_info)
        nxt = self.act(next_info)
        if terminated:
            future = 0.0
        elif self.on_policy:
            future = self.q.get(nkey, {}).get(nxt, self.p.initial)
        else:
            future = self.greedy(nkey, self.legal(next_info))[1]
        d = self.q.setdefault(key, {})
        old = d.get(action, self.p.initial)
        d[action] = old + self.p.alpha * (reward + self.p.gamma * future - old)
        return nxt


class LegalActions:
    """The actions ``info["action_mask"]`` marks, as indices, kept per (state, speed in use): the mask of
    an environment is a function of those two (fggrl.gym.envs), and finding them in 15,625 entries at
    every step was half of an agent's time."""

    def __init__(self, size: int = 4096):
        self._cache: dict[tuple[int, int], np.ndarray] = {}
        self._size = size

    def __call__(self, info) -> np.ndarray:
        key = (info["state"], info["speed_in_use"])
        legal = self._cache.get(key)
        if legal is None:
            if len(self._cache) >= self._size:
                self._cache.clear()
            legal = self._cache[key] = np.flatnonzero(info["action_mask"])
        return legal
