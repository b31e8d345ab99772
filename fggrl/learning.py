"""FGGRL learning (paper sections 4 and 5) as Python callers need it: the initialisation state, the weights
of Eq. (3) under its reading, and the rewards of Eqs. (1) and (5).

The rules themselves (free state generation, the utility table, selection) have one production form,
compiled: fggrl.kernel.rules, which the machine interpreter and the event-driven supervisor (through
fggrl.kernel.learner) both call; tests/reference.py states them in readable Python as the tests' oracle.
The rewards below are those compiled functions too, so a gym environment, an agent and the audit pay
exactly what the learner is paid.
"""

from __future__ import annotations

from fggrl.kernel import rules as _rules
from fggrl.model.state import INITIAL_STATE, encode
from fggrl.specs.learning import Eq3Weight, Learning

INITIAL = encode(INITIAL_STATE)

# Eq. (1): reinforcement r_sm from the margin of the next state against the nominal 7 cm; the slowdown's
# reward when the speed in use is not the commanded one (section 4.3)
reward_eq1 = _rules.reward_eq1


def reward_eq5(stable: bool, learning: Learning) -> float:
    """Eq. (5): reinforcement r_sw of five-legged walking: 1 for a quasi-static-stable step; -1.5 when
    no stable transition is found (section 5, Step 6: three failed attempts, then reinitialise)."""
    return learning.stable_reward if stable else learning.give_up_reward


def reward_stood_five(margin: float | None, learning: Learning, min_margin: float, nominal: float) -> float:
    """The reward of a five-legged step the robot stood: Eq. (5) under reading ``five_legged_reward = "eq5"``;
    under ``"blended"`` section 8's future work, "incorporate the internal reinforcement, designating the
    stability margin depending on the simulation model, with the reinforcement taken from the actual
    robot" (fggrl.kernel.rules.blend)."""
    from fggrl.specs.learning import FiveLeggedReward

    r = reward_eq5(True, learning)
    if learning.readings.five_legged_reward is FiveLeggedReward.EQ5:
        return r
    return float(_rules.blend(r, float("nan") if margin is None else margin, min_margin, nominal,
                              learning.blend_weight))


def eq3_weights(learning: Learning) -> list[float]:
    """Eq. (3)'s weights of the last ``history`` transitions, oldest first and the newest last:
    gamma^(n-i) gives the newest the full reward (docs/design.md section 4), gamma^(i-n) is the
    exponent as printed, and "one" weighs them all alike."""
    g, n, mode = learning.learning_rate, learning.history, learning.readings.eq3_weight
    if mode is Eq3Weight.NEWEST_FULL:
        return [g ** (n - 1 - k) for k in range(n)]
    if mode is Eq3Weight.AS_PRINTED:
        return [g ** -(n - 1 - k) for k in range(n)]
    if mode is Eq3Weight.ONE:
        return [1.0] * n
    raise ValueError(f"unknown eq3_weight reading {mode!r}")
