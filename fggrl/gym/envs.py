"""Gymnasium environments posing the paper's learning problem on the exact discrete model.

Both environments walk the robot state by state. The agent picks the next state among the
successors of the current one at the speed in use (``fggrl.gym.actions``); the model answers with
the stability margin of that state (section 2; section 5.1: judged at the end of the retraction).

- ``fggrl/FreeGait-v0`` (section 4): six legs, the commanded speed following the six-legged epochs
  of an experiment spec (Table 1: v = 1, 4, 2, 3 for 100 steps each) or one ``speed``. When the
  state is not good at the commanded speed the robot steps at v = 1 (section 4.3). Reward Eq. (1).
- ``fggrl/FiveLegged-v0`` (section 5): leg ``deficient_leg`` never supports (the robot does not
  know it); the speed is the five-legged speed of the learning spec (1). Reward Eq. (5). With
  ``prologue=True`` every episode starts as epoch E of Table 1 does for FGGRL (section 6): the robot
  does not know the leg failed and walks as on six legs until its first fall, paid Eq. (1) on the
  six-legged margin, its observation showing no deficient leg; the first fall is failed attempt 1
  of a five-legged step from P(n), and from then on it is paid Eq. (5) and shows the leg
  (``info["deficient_known"]``). Stability is judged on five legs throughout: the leg never supports.

A step to a state that is not stable is a fall (section 5, Step 3): the reward is Eq. (5)'s -1.5
for a statically unstable state, the robot stands up at P(n) and tries again; after the spec's
number of attempts (3) it gives up and is reinitialised to [1 1 1 1 1 1] (Step 6). Attempts are
not steps: the episode is truncated after ``max_steps`` steps (stable steps and give-ups), or
terminated at the first fall with ``terminate_on_fall=True``.

The observation is ``MultiDiscrete([6]*6 + [5, 7, attempts])``: the six leg-states, the commanded
speed (1..4), the deficient leg (0 = none) and the failed attempts so far at P(n) (0..attempts-1,
section 5 Steps 2-6: after the last one the robot is reinitialised, so the next transition depends
on it; with it, the observation is Markov at a constant commanded speed, tests/test_gym.py).

``info`` has the same keys and types at every step and reset, so that vector environments can stack
it (``gymnasium.make_vec``): ``action_mask`` (int8[15625]) marks the canonical legal actions at the
speed in use (``mask="legal"``) or only those whose next state is good at that speed
(``mask="good"``: what free state generation may output, section 3.2; the legal ones when no
successor is good, as from a start state that is not good itself). Where a value is undefined it
holds a sentinel and a flag says so: ``tried`` is ``NO_STATE`` (-1) and ``margin`` ``NO_MARGIN``
(-inf) after a reset (``stepped`` False); ``margin`` is ``NO_MARGIN`` when the state tried has no
support on a side (``supported`` False). -inf rather than NaN: it equals itself, so that
``gymnasium.utils.env_checker`` can compare two infos.

An action outside the mask (``outside_mask`` option): ``"move"`` (default) executes it as the move
it encodes (fggrl.gym.actions); ``"error"`` raises a ``ValueError`` naming the action, the state
and the speed; ``"penalty"`` refuses it: the robot stays at P(n), the reward is Eq. (5)'s -1.5 (the
learning spec's ``give_up``), ``info["refused"]`` is True, and the refusal counts towards
``max_steps`` but is not a robot step.
"""

from __future__ import annotations

import os
from dataclasses import replace

import gymnasium
import numpy as np
from gymnasium import spaces

from fggrl.episode import Setup
from fggrl.errors import UsageError
from fggrl.gym import actions as A
from fggrl.learning import INITIAL, reward_eq1, reward_eq5
from fggrl.model.state import LEG_STATES, LEGS, SPEEDS, decode, encode, fmt, parse

MASKS = ("legal", "good")
OUTSIDE_MASK = ("move", "error", "penalty")
COMMON_OPTIONS = ("experiment", "robot", "learning", "mask", "outside_mask", "terminate_on_fall", "max_steps",
                  "render_mode")
RESET_OPTIONS = ("state",)
NO_STATE = -1  # info["tried"] after a reset: no state has this code
NO_MARGIN = float("-inf")  # info["margin"] without a state tried, or of a state with no support on a side
_MASK_CACHE = 4096


def _is_int(x) -> bool:
    """An integer that is not a bool (``True`` must not pass as 1)."""
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


def _choice(env_id: str, options, name: str, default, choices):
    value = options.get(name, default)
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{env_id}: {name}={value!r} (expected one of: {', '.join(map(repr, choices))})")
    return value


def _refuse_unknown(env_id: str, given, known) -> None:
    unknown = sorted(set(given) - set(known))
    if unknown:
        raise ValueError(f"{env_id}: unknown option {unknown[0]!r} (known: {', '.join(sorted(known))})")


class _Walk(gymnasium.Env):
    """What both environments share: stepping, falls and attempts, masks, observation."""

    metadata = {"render_modes": ["ansi"], "render_fps": 4}
    env_id = ""
    extra_options: tuple[str, ...] = ()

    def __init__(self, **options):
        _refuse_unknown(self.env_id, options, COMMON_OPTIONS + self.extra_options)
        for name in ("experiment", "robot", "learning"):  # a spec file: a path, or None for the shipped one
            value = options.get(name)
            if value is not None and not isinstance(value, (str, os.PathLike)):
                raise ValueError(f"{self.env_id}: {name}={value!r} (expected the path of a spec file, or None)")
        self.setup = Setup.load(options.get("experiment"), options.get("robot"), options.get("learning"))
        self.tables = self.setup.tables
        self.learning = self.setup.learning
        self.robot = self.setup.robot
        self.mask_kind = _choice(self.env_id, options, "mask", "legal", MASKS)
        self.outside_mask = _choice(self.env_id, options, "outside_mask", "move", OUTSIDE_MASK)
        end = options.get("terminate_on_fall", False)
        if not isinstance(end, (bool, np.bool_)):
            raise ValueError(f"{self.env_id}: terminate_on_fall={end!r} (expected True or False)")
        self.terminate_on_fall = bool(end)
        self.render_mode = options.get("render_mode")
        if self.render_mode not in (None, "ansi"):
            raise ValueError(f"{self.env_id}: render_mode={self.render_mode!r} (expected 'ansi' or None)")
        self._configure(options)
        steps = options.get("max_steps", self.default_steps)
        if not _is_int(steps) or steps < 1:
            raise ValueError(f"{self.env_id}: max_steps={steps!r} (expected a positive integer)")
        self.max_steps = int(steps)
        self.observation_space = spaces.MultiDiscrete([LEG_STATES] * LEGS + [max(SPEEDS) + 1, LEGS + 1,
                                                                             self.learning.attempts])
        self.action_space = spaces.Discrete(A.N_ACTIONS)
        self._min_margin = self.robot.stable_floor_cm
        self._masks: dict[tuple[int, int], np.ndarray] = {}
        self._state = INITIAL
        self._steps = self._falls = self._attempts = self._refusals = 0
        self._started = False  # reset() not called yet

    # -- what each environment defines
    default_steps = 1
    deficient = 0

    def _configure(self, options) -> None:
        raise NotImplementedError

    def _commanded_speed(self) -> int:
        raise NotImplementedError

    def _speed_in_use(self) -> int:
        raise NotImplementedError

    def _reward(self, q: int, v_used: int) -> float:
        raise NotImplementedError

    def _reset_prologue(self) -> None:
        pass

    def _fell_once(self) -> None:
        pass

    # -- Gymnasium API
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if options is None:
            options = {}
        if not isinstance(options, dict):
            raise ValueError(f"{self.env_id}: reset options={options!r} (expected a dict)")
        _refuse_unknown(self.env_id, options, RESET_OPTIONS)
        self._state = self._start_state(options.get("state"))
        self._steps = self._falls = self._attempts = self._refusals = 0
        self._started = True
        self._reset_prologue()
        return self._observation(), self._info(fell=False, reset=False)

    def _start_state(self, start) -> int:
        """reset(options={"state": ...}): a state string such as "3-0-3-0-3-3" or six leg-states, stable."""
        if start is None:
            return INITIAL
        if not isinstance(start, str):
            if not (isinstance(start, (list, tuple, np.ndarray)) and len(start) == LEGS and all(map(_is_int, start))):
                raise ValueError(f"{self.env_id}: reset option state={start!r} (expected a state such as "
                                 f"'1-1-1-1-1-1' or six leg-states 0..5)")
            start = "-".join(str(int(x)) for x in start)
        try:
            code = encode(parse(start))
        except UsageError as exc:
            raise ValueError(f"{self.env_id}: reset option state: {exc}") from None
        margin = self._margins[code]
        if margin is None or margin < self._min_margin:
            why = "has no support on a side" if margin is None else f"has a margin of {margin:g} cm"
            shown = fmt(code, deficient=[self.deficient] if self.deficient else [])
            raise ValueError(f"{self.env_id}: reset option state {shown} {why}: the robot cannot stand on it "
                             f"(the minimum is {self.robot.min_margin_cm:g} cm)")
        return code

    def step(self, action):
        if not self._started:
            raise gymnasium.error.ResetNeeded(f"{self.env_id}: call reset() before step()")
        p, v = self._state, self._speed_in_use()
        if not (_is_int(action) and 0 <= action < A.N_ACTIONS
                or not isinstance(action, (bool, np.bool_)) and self.action_space.contains(action)):
            raise ValueError(f"{self.env_id}: action {action!r} is not a move from {fmt(p)} at v={v} "
                             f"(actions are integers 0..{A.N_ACTIONS - 1})")
        action = int(action)
        if self.outside_mask != "move" and not self._mask(p, v)[0][action]:
            if self.outside_mask == "error":
                raise ValueError(f"{self.env_id}: action {action} is outside the {self.mask_kind} mask from "
                                 f"{fmt(p)} at v={v} (option outside_mask='error')")
            self._refusals += 1  # "penalty": the robot stays at P(n)
            truncated = self._steps + self._refusals >= self.max_steps
            return (self._observation(), float(reward_eq5(False, self.learning)), False, truncated,
                    self._info(False, False, refused=True))
        q = A.next_state(decode(p), v, self.tables.rule, action)
        margin = self._margins[q]
        fell = not (margin is not None and margin >= self._min_margin)
        reset = False
        if not fell:
            reward = self._reward(q, v)
            self._state, self._attempts = q, 0
            self._steps += 1
        else:  # section 5, Steps 3-6: stand up at P and retry; give up after the last attempt
            reward = reward_eq5(False, self.learning)
            self._falls += 1
            self._fell_once()
            self._attempts += 1
            if self._attempts >= self.learning.attempts:
                self._state, self._attempts, reset = INITIAL, 0, True
                self._steps += 1
        terminated = fell and self.terminate_on_fall
        truncated = not terminated and self._steps + self._refusals >= self.max_steps
        return self._observation(), float(reward), terminated, truncated, self._info(fell, reset, q, margin)

    def render(self):
        if self.render_mode == "ansi":
            return f"{fmt(self._state, deficient=[self.deficient] if self.deficient else [])} " \
                   f"v={self._commanded_speed()} step {self._steps}\n"
        return None

    def action_masks(self) -> np.ndarray:
        """The current mask as booleans (the method sb3-contrib's MaskablePPO asks for)."""
        return self._mask(self._state, self._speed_in_use())[0].astype(bool)

    # -- helpers
    @property
    def state(self) -> int:
        return self._state

    def _observation(self) -> np.ndarray:
        return np.array([*decode(self._state), self._commanded_speed(),
                         self.deficient if self._knows_deficient() else 0, self._attempts], dtype=np.int64)

    def _mask(self, p: int, v: int) -> tuple[np.ndarray, np.ndarray]:
        """The action mask from P at v and the actions it marks (kept for the states visited)."""
        key = (p, v)
        m = self._masks.get(key)
        if m is None:
            legs, rule = decode(p), self.tables.rule
            mask = A.canonical_mask(legs, v, rule)
            if self.mask_kind == "good":
                good = mask & self.tables.speeds[v].good[A.successor_grid(legs, v, rule)]
                mask = good if good.any() else mask  # from a state that is not good itself, maybe no move is
            if len(self._masks) >= _MASK_CACHE:
                self._masks.clear()
            m = self._masks[key] = (mask.astype(np.int8), np.flatnonzero(mask))
        return m

    def legal_actions(self) -> np.ndarray:
        """The actions the current mask marks, as indices (what ``np.flatnonzero(info["action_mask"])`` gives)."""
        return self._mask(self._state, self._speed_in_use())[1]

    def _info(self, fell: bool, reset: bool, tried: int = NO_STATE, margin=None, refused: bool = False) -> dict:
        """The same keys and types at every call (module doc: sentinels and flags, never None)."""
        mask = self._mask(self._state, self._speed_in_use())[0]
        stepped = tried != NO_STATE
        return {"action_mask": mask.copy(), "state": int(self._state), "speed_in_use": int(self._speed_in_use()),
                "attempt": int(self._attempts), "stepped": stepped, "tried": int(tried),
                "supported": margin is not None, "margin": NO_MARGIN if margin is None else float(margin),
                "fell": bool(fell), "reset": bool(reset), "refused": bool(refused), "falls": int(self._falls),
                "steps": int(self._steps), "step_completed": stepped and ((not fell) or reset),
                "deficient_known": bool(self._knows_deficient())}

    def _knows_deficient(self) -> bool:
        return False


class FreeGaitEnv(_Walk):
    """``fggrl/FreeGait-v0``: six legs at commanded speeds (sections 4.1-4.3, Table 1)."""

    env_id = "fggrl/FreeGait-v0"
    extra_options = ("speed",)

    def _configure(self, options) -> None:
        speed = options.get("speed")
        epochs = [e for e in self.setup.experiment.epochs if not e.deficient_legs]
        if speed is not None:
            if not _is_int(speed) or speed not in SPEEDS:
                raise ValueError(f"{self.env_id}: speed={speed!r} (the model has speeds 1, 2, 3, 4)")
            epochs = [replace(epochs[0] if epochs else self.setup.experiment.epochs[0], speed=speed, steps=1)]
        if not epochs:
            raise ValueError(f"{self.env_id}: the experiment has no six-legged epoch")
        self._schedule = [(e.steps, e.speed) for e in epochs]
        self.default_steps = sum(n for n, _ in self._schedule) if speed is None else 1000
        self._margins = self.tables.margins_with_deficient(())[1]
        self._good = self.tables.good_lookup
        self._constant = speed

    def _commanded_speed(self) -> int:
        if self._constant is not None:
            return self._constant
        k = self._steps
        for n, v in self._schedule:
            if k < n:
                return v
            k -= n
        return self._schedule[-1][1]

    def _speed_in_use(self) -> int:
        v = self._commanded_speed()
        return v if self._good[v][self._state] else 1  # section 4.3: slow down to 1 unit per iteration

    def _reward(self, q: int, v_used: int) -> float:
        return reward_eq1(self._margins[q], v_used, self._commanded_speed(), self.robot.nominal_margin_cm,
                          self.learning.slowdown_reward)


class FiveLeggedEnv(_Walk):
    """``fggrl/FiveLegged-v0``: a deficient leg, falls and stand-ups (section 5)."""

    env_id = "fggrl/FiveLegged-v0"
    extra_options = ("deficient_leg", "prologue")

    def _configure(self, options) -> None:
        failing = [e for e in self.setup.experiment.epochs if e.deficient_legs]
        leg = options.get("deficient_leg", failing[0].deficient_legs[0] if failing else 6)
        if not _is_int(leg) or leg not in range(1, LEGS + 1):
            raise ValueError(f"{self.env_id}: deficient_leg={leg!r} (legs are numbered 1..6)")
        self.deficient = int(leg)
        self.default_steps = failing[0].steps if failing else 100
        self._margins = self.tables.margins_with_deficient((self.deficient,))[1]
        prologue = options.get("prologue", False)
        if not isinstance(prologue, (bool, np.bool_)):
            raise ValueError(f"{self.env_id}: prologue={prologue!r} (expected True or False)")
        self.prologue = bool(prologue)
        self._six_margins = self.tables.margins_with_deficient(())[1]
        self._known = not self.prologue

    def _reset_prologue(self) -> None:
        self._known = not self.prologue

    def _fell_once(self) -> None:
        self._known = True  # section 6, epoch E: the first fall tells the robot there is a stability problem

    def _knows_deficient(self) -> bool:
        return self._known

    def _commanded_speed(self) -> int:
        return self.learning.five_speed

    def _speed_in_use(self) -> int:
        return self.learning.five_speed

    def _reward(self, q: int, v_used: int) -> float:
        if not self._known:  # the prologue: paid as on six legs, Eq. (1) on the six-legged margin
            v = self.learning.five_speed
            return reward_eq1(self._six_margins[q], v, v, self.robot.nominal_margin_cm, self.learning.slowdown_reward)
        return reward_eq5(True, self.learning)


class PerLegActions(gymnasium.ActionWrapper):
    """The per-leg head: actions ``MultiDiscrete([RADIX] * 6)``, one option index per leg, with exact
    per-leg masks (``action_masks()``: the six legs' masks concatenated, as sb3-contrib's MaskablePPO
    takes them for a MultiDiscrete space). Exact only under ``mask="legal"``, where the successors are
    the Cartesian product of the legs' options (fggrl.gym.actions.leg_masks); an environment with
    ``mask="good"`` is refused."""

    def __init__(self, env):
        super().__init__(env)
        inner = env.unwrapped
        if inner.mask_kind != "legal":
            raise ValueError(f"{inner.env_id}: the per-leg head needs mask='legal' (under {inner.mask_kind!r} the "
                             f"allowed moves are no product of per-leg choices)")
        self.action_space = spaces.MultiDiscrete([A.RADIX] * LEGS)

    def action(self, action) -> int:
        return A.pack(action)

    def action_masks(self) -> np.ndarray:
        inner = self.env.unwrapped
        return A.leg_masks(decode(inner.state), inner._speed_in_use(), inner.tables.rule).ravel()
