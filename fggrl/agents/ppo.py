"""Masked PPO (sb3-contrib's MaskablePPO) as a benchmark agent: the optional extra ``fggrl[agents]``.

It pulls torch, so it stays out of the test extra; without it the benchmark says so in one line.

Heads (``HEADS``):
- ``per-leg``: ``MultiDiscrete([5] * 6)``, one option index per leg (fggrl.gym.envs.PerLegActions),
  with the six legs' masks. Under ``legal`` they are exact, since the legal moves are the Cartesian
  product of the legs' options (fggrl.gym.actions.leg_masks); under ``good`` they are not, and the
  head is refused there.
- ``flat``: ``Discrete(5 ** 6)`` with the environment's 15,625-entry mask: exact under both sets.
- ``auto`` (the default): per-leg under ``legal``, flat under ``good``.

Training: ``PPOParams.copies`` copies of the task's environment in one process (SB3's DummyVecEnv;
on 2 cores an async vector only pays the pipes, docs/optimum.md), for ``budget`` environment steps
in all, each copy's episode truncated after ``episode_steps`` robot steps. The tuning (``PPO``
below, docs/optimum.md) was a small one, stated there. The run judged for the training tail is copy
0's. Evaluation (fggrl.agents.evaluation) uses the deterministic policy: the most probable action
within the mask.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium
import numpy as np

from fggrl.errors import UsageError

HEADS = ("auto", "per-leg", "flat")
PPO_BUDGET = 200_000  # environment steps per run (docs/optimum.md)


@dataclass(frozen=True)
class PPOParams:
    copies: int = 32  # vectorised copies: 32 made a training step 1.7x cheaper than 8 (fewer policy calls per step)
    n_steps: int = 64  # steps per copy between updates: 2,048 environment steps per update
    batch_size: int = 256
    n_epochs: int = 10
    learning_rate: float = 3e-4
    ent_coef: float = 0.0  # the small tuning: bench/bench_agents.py --ppo-tuning, docs/optimum.md
    gamma: float = 0.99
    episode_steps: int = 1000  # robot steps of one training episode (truncated after)
    net: tuple[int, ...] = (64, 64)


PPO = PPOParams()


def require_sb3_contrib():
    try:
        import sb3_contrib
    except ImportError:
        raise UsageError("the PPO agent needs sb3-contrib (and torch): pip install 'fggrl[agents]' "
                         "(README: CPU-only torch first)") from None
    return sb3_contrib


def resolve_head(head: str, action_set: str) -> str:
    """The head PPO uses under ``action_set``; a head that is unknown or not exact there is a UsageError."""
    if head not in HEADS:
        raise UsageError(f"unknown PPO head {head!r} (expected one of: {', '.join(HEADS)})")
    if head == "auto":
        return "per-leg" if action_set == "legal" else "flat"
    if head == "per-leg" and action_set != "legal":
        raise UsageError(f"the per-leg PPO head is exact only under the legal action set, not {action_set!r} "
                         "(use --ppo-head flat or auto)")
    return head


class _Recorder(gymnasium.Wrapper):
    """Keeps the robot steps a copy walks (attempts that fell are folded into the next step)."""

    def __init__(self, env):
        super().__init__(env)
        self.run: list = []
        self._falls = 0

    def step(self, action):
        from fggrl.agents.metrics import recorded_step

        obs, r, term, trunc, info = self.env.step(action)
        self._falls += info["fell"]
        if info["step_completed"]:
            self.run.append(recorded_step(info, self._falls))
            self._falls = 0
        return obs, r, term, trunc, info


class _Lean(gymnasium.Wrapper):
    """Drops the 15,625-entry mask from ``info`` (the policy asks ``action_masks()``): SB3's DummyVecEnv
    deep-copies every info at every step."""

    def __init__(self, env, masks):
        super().__init__(env)
        self._masks = masks

    def _strip(self, info):
        info = dict(info)
        info.pop("action_mask", None)
        return info

    def reset(self, **kw):
        obs, info = self.env.reset(**kw)
        return obs, self._strip(info)

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        return obs, r, term, trunc, self._strip(info)

    def action_masks(self):
        return self._masks()


def _masks_of(env, head: str):
    from fggrl.gym.envs import PerLegActions

    if head == "per-leg":
        wrapped = PerLegActions(env)
        return wrapped, wrapped.action_masks
    return env, lambda: env.unwrapped.action_masks()


class PPOPolicy:
    """The trained policy, deterministic, with the interface evaluation asks (``policy(obs, info)``)."""

    def __init__(self, model, head: str, rule: str):
        self.model, self.head, self.rule = model, head, rule
        self.frozen = True

    def policy(self, obs, info) -> int:
        from fggrl.gym import actions as A
        from fggrl.model.state import decode

        if self.head == "per-leg":
            mask = A.leg_masks(decode(info["state"]), info["speed_in_use"], self.rule).ravel()
        else:
            mask = info["action_mask"].astype(bool)
        action, _ = self.model.predict(obs, action_masks=mask, deterministic=True)
        return A.pack(action) if self.head == "per-leg" else int(action)


def train_ppo(make_env, budget: int, seed: int, head: str, params: PPOParams = PPO, checkpoints=(),
              at_checkpoint=None):
    """Train MaskablePPO for ``budget`` environment steps on copies of ``make_env()``; returns (copy 0's
    robot steps, the policy). ``at_checkpoint(env_steps, policy)`` runs at each of ``checkpoints``
    (environment steps, rounded up to a whole update)."""
    sb3 = require_sb3_contrib()
    import torch
    from sb3_contrib.common.wrappers import ActionMasker
    from stable_baselines3.common.vec_env import DummyVecEnv

    # one thread per run: the benchmark runs --jobs processes, and torch's default (a thread per core in
    # every process) trained 7 times fewer environment steps per second on 2 shared cores (docs/optimum.md)
    torch.set_num_threads(1)
    torch.distributions.Distribution.set_default_validate_args(False)  # checks of every sample: a third of the time
    recorders: list[_Recorder] = []
    rule = None

    def copy():
        nonlocal rule
        env = make_env()
        rule = env.unwrapped.tables.rule
        rec = _Recorder(env)
        recorders.append(rec)
        inner, masks = _masks_of(rec, head)
        lean = _Lean(inner, masks)
        return ActionMasker(lean, lambda e: lean.action_masks())

    venv = DummyVecEnv([copy for _ in range(params.copies)])
    model = sb3.MaskablePPO("MlpPolicy", venv, n_steps=params.n_steps, batch_size=params.batch_size,
                            n_epochs=params.n_epochs, learning_rate=params.learning_rate, ent_coef=params.ent_coef,
                            gamma=params.gamma, policy_kwargs={"net_arch": list(params.net)}, seed=seed, verbose=0,
                            device="cpu")
    policy = PPOPolicy(model, head, rule)
    done = 0
    for c in sorted(set(int(c) for c in checkpoints if 0 < c < budget)) + [budget]:
        if c > done:
            model.learn(total_timesteps=c - done, reset_num_timesteps=False)
            done = model.num_timesteps
        if at_checkpoint is not None and c < budget:
            at_checkpoint(done, policy)
    venv.close()
    return recorders[0].run, policy, done
