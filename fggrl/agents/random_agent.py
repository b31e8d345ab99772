"""The floor of the benchmark: a uniformly random choice among the actions the mask marks.

It has the interface of the tabular agents (``act``, ``learn``) and learns nothing, so every
learner's figures can be read against what no learning gives under the same action set.
"""

from __future__ import annotations

import numpy as np


class RandomAgent:
    name = "random"

    def __init__(self, seed):
        from fggrl.agents.tabular import LegalActions

        self.rng = np.random.default_rng(seed)
        self.frozen = False  # nothing to freeze: the policy is the uniform choice
        self._legal = LegalActions()

    def act(self, info) -> int:
        legal = self._legal(info)
        return int(legal[self.rng.integers(len(legal))])

    def learn(self, info, action: int, reward: float, next_info, terminated: bool) -> int:
        return self.act(next_info)
