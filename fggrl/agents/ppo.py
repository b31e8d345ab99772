"""Masked PPO (sb3-contrib's MaskablePPO) as a benchmark agent: the optional extra ``fggrl[agents]``.

It pulls torch, so it stays out of the test extra; without it the benchmark says so in one line.
The policy sees the observation of the environment and chooses among the actions
``env.unwrapped.action_masks()`` allows (through sb3-contrib's ``ActionMasker``); library defaults,
the same for every seed. Not run in fggrl's tests (torch is not a test dependency).
"""

from __future__ import annotations

import gymnasium

from fggrl.agents.metrics import Step
from fggrl.errors import UsageError


def require_sb3_contrib():
    try:
        import sb3_contrib
    except ImportError:
        raise UsageError("the PPO agent needs sb3-contrib (and torch): pip install 'fggrl[agents]'") from None
    return sb3_contrib


class _Recorder(gymnasium.Wrapper):
    """Keeps the robot steps an agent walks (attempts that fell are folded into the next step)."""

    def __init__(self, env):
        super().__init__(env)
        self.run: list[Step] = []
        self._falls = 0

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        self._falls += info["fell"]
        if info["step_completed"]:
            margin = info["margin"] if info["supported"] and not info["reset"] else None
            self.run.append(Step(info["state"], margin, self._falls, info["reset"]))
            self._falls = 0
        return obs, r, term, trunc, info


def train_ppo(env, steps: int, seed: int) -> list[Step]:
    """Train MaskablePPO on ``env`` until it has walked ``steps`` robot steps; the steps walked."""
    sb3 = require_sb3_contrib()
    import torch
    from sb3_contrib.common.wrappers import ActionMasker

    # one thread per run: the benchmark runs --jobs processes, and torch's default (a thread per core in
    # every process) trained 7 times fewer environment steps per second on 2 shared cores (docs/optimum.md)
    torch.set_num_threads(1)
    rec = _Recorder(env)
    model = sb3.MaskablePPO("MlpPolicy", ActionMasker(rec, lambda e: e.unwrapped.action_masks()), seed=seed,
                            verbose=0)
    while len(rec.run) < steps:
        model.learn(total_timesteps=max(256, steps - len(rec.run)), reset_num_timesteps=False)
    return rec.run[:steps]
