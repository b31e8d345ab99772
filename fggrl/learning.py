"""FGGRL learning (paper sections 4 and 5): rewards, the utility table, and the selection of the
next state. Pure and seeded: the supervisor's actions use it. This is the readable
reference; fggrl.kernel.rules is its compiled second form, and docs/kernel.md states the order in
which both draw their uniforms.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Callable

from fggrl.fsg import free_state_generation
from fggrl.model.state import INITIAL_STATE, encode
from fggrl.model.tables import SuccessorSets, Tables
from fggrl.specs.learning import (PU, Draw, Eq3Weight, Evaporation, FiveLeggedReward, HistoryAtReset, Learning,
                                  MemorizedStates,
                                  NegativeRewardScale, Order, StateWeight)

INITIAL = encode(INITIAL_STATE)
REFUSED = -1  # a memorized transition was drawn but does not fit the speed in use (no state has this code)
Sink = Callable[..., None] | None  # sink(kind, **fields): every utility update, for the log


def left_to_right_sum(values) -> float:
    """Floats added one after another in the order given (the compiled kernel adds them the same way;
    the built-in ``sum`` compensates rounding since Python 3.12, which would change the last bits)."""
    total = 0.0
    for x in values:
        total += x
    return total


# --- rewards -------------------------------------------------------------------------------------

def reward_eq1(margin: float, v_used: int, v_commanded: int, nominal: float, slowdown: float) -> float:
    """Eq. (1): reinforcement r_sm from the margin of the next state against the nominal 7 cm."""
    if v_used != v_commanded:
        return slowdown
    x = 2.0 / (1.0 + math.exp(nominal - margin))
    return x - 1.0 if margin >= nominal else x - 1.5


def reward_eq5(stable: bool, learning: Learning) -> float:
    """Eq. (5): reinforcement r_sw of five-legged walking: 1 for a quasi-static-stable step; -1.5 when
    no stable transition is found (section 5, Step 6: three failed attempts, then reinitialise)."""
    return learning.stable_reward if stable else learning.give_up_reward


def reward_stood_five(margin: float | None, learning: Learning, min_margin: float, nominal: float) -> float:
    """The reward of a five-legged step the robot stood (the attempt did not fall).

    Reading ``five_legged_reward = "eq5"``: Eq. (5), 1 whatever the margin. Reading ``"blended"``: the
    future work of section 8, "incorporate the internal reinforcement, designating the stability margin
    depending on the simulation model, with the reinforcement taken from the actual robot": the robot's
    binary signal (it stood: Eq. (5)'s reward) scaled by ``(1 - w) + w * s``, where ``w`` is the spec's
    ``reward.blend_weight`` and ``s`` the model's margin of P(n+1) from the minimum margin (s = 0, the
    border) to the nominal margin of Eq. (1) (s = 1), clipped to [-1, 1] (-1 without support on a side).
    A stood step on the border then earns less than one well inside the polygon, so its transitions fade
    sooner and the memorized-state draws prefer the margin: the on-the-border states of section 7. Falls
    are unchanged (the transition is removed at once, Step 3; the give-up reward of Step 6).
    """
    r = reward_eq5(True, learning)
    if learning.readings.five_legged_reward is FiveLeggedReward.EQ5:
        return r
    s = -1.0 if margin is None else max(-1.0, min(1.0, (margin - min_margin) / (nominal - min_margin)))
    w = learning.blend_weight
    return r * ((1.0 - w) + w * s)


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


# --- the utility table ---------------------------------------------------------------------------

class UtilityTable:
    """Memorized transitions P -> Q with utilities in [0, 1] (section 4.1)."""

    def __init__(self, learning: Learning, sink: Sink = None):
        self.L = learning
        self.out: dict[int, dict[int, float]] = {}
        self.history: deque[tuple[int, int]] = deque(maxlen=learning.history)
        self.sink = sink
        r = learning.readings
        self._evap_mode = r.evaporation
        self._evap_before = r.evaporation_order is Order.BEFORE_REWARD
        self._init_before = r.new_transition_init is Order.BEFORE_REWARD
        self._neg_scale = r.negative_reward_scale
        self._weights = eq3_weights(learning)
        self._targets_mode = {five: r.memorized_states(five) is MemorizedStates.TRANSITION_TARGETS
                              for five in (False, True)}
        self._incoming = {five: r.memorized_state_weight(five) is StateWeight.INCOMING for five in (False, True)}
        self._clear_at_reset = r.history_at_reset is HistoryAtReset.CLEAR

    # -- queries
    @property
    def n_transitions(self) -> int:
        return sum(map(len, self.out.values()))

    def memorized_states(self, five: bool = False) -> set[int]:
        """Sections 4.2 and 5 (Step 1.ii): the states with outgoing transitions (or, by the reading of
        the mode, the states some transition leads to), plus the initialisation state (never removed)."""
        if self._targets_mode[five]:
            s = {q for d in self.out.values() for q in d}
        else:
            s = set(self.out)
        s.add(INITIAL)
        return s

    def n_memorized_states(self, five: bool = False) -> int:
        if self._targets_mode[five]:
            return len(self.memorized_states(five))
        return len(self.out) + (INITIAL not in self.out)

    def state_weight(self, q: int, five: bool = False) -> float:
        """Weight of a memorized state as a candidate: the sum of its outgoing (or incoming) utilities."""
        if self._incoming[five]:
            return left_to_right_sum(d[q] for d in self.out.values() if q in d)
        d = self.out.get(q)
        return left_to_right_sum(d.values()) if d else 0.0

    # -- updates
    def remove_transition(self, p: int, q: int, why: str = "fall") -> None:
        d = self.out.get(p)
        if d is None or q not in d:
            return
        u = d.pop(q)
        if not d:
            del self.out[p]
        if self.sink:
            self.sink("remove-transition", src=p, dst=q, before=u, reason=why)

    def fall_reward(self) -> None:
        """Reading ``fall_distributes_reward``: a fall also distributes the give-up reward over the history."""
        self._distribute(self.L.give_up_reward)

    def _evaporate(self, keep) -> None:
        """Evaporation (section 4.1): every utility times 0.9, but those in ``keep``."""
        f = self.L.evaporation
        if self._evap_mode is Evaporation.NONE:
            return
        if keep:
            for p, d in self.out.items():
                for q in d:
                    if (p, q) not in keep:
                        d[q] *= f
        else:
            for d in self.out.values():
                for q in d:
                    d[q] *= f
        if self.sink:
            self.sink("evaporate", factor=f, kept=sorted(keep))

    def _initialise(self, taken) -> None:
        """Eq. (2): a transition experienced the first time gets 0.5."""
        p, q = taken
        d = self.out.get(p)
        if d is None:
            d = self.out[p] = {}
        if q not in d:
            d[q] = self.L.initial
            if self.sink:
                self.sink("initialise", src=p, dst=q, after=self.L.initial)

    def _distribute(self, reward: float) -> None:
        """Eq. (3) over the last transitions, oldest first; a removed one is skipped, not re-created."""
        hist, out, sink = self.history, self.out, self.sink
        weights = self._weights
        if len(hist) < len(weights):
            weights = weights[len(weights) - len(hist):]
        lo, hi = self.L.min_utility, self.L.max_utility
        scale = NegativeRewardScale.ONE_MINUS_U if reward >= 0 else self._neg_scale
        one_minus, by_u = scale is NegativeRewardScale.ONE_MINUS_U, scale is NegativeRewardScale.U
        for (p, q), w in zip(hist, weights):
            d = out.get(p)
            if d is None:
                continue
            u = d.get(q)
            if u is None:
                continue
            if one_minus:
                new = u + w * reward * (1.0 - u)
            elif by_u:
                new = u + w * reward * u
            else:
                new = u + w * reward
            if new < lo:
                new = lo
            elif new > hi:
                new = hi
            d[q] = new
            if sink:
                sink("reward", src=p, dst=q, before=u, after=new, reward=reward, weight=w)

    def _eliminate(self) -> None:
        """Utility elimination (< 0.02), then memorized state elimination (sum < 0.1)."""
        lo_t, lo_s, sink = self.L.min_transition, self.L.min_state_sum, self.sink
        out = self.out
        dead_states = None
        for p, d in out.items():
            if len(d) == 1:  # the common case: min and sum are the one utility
                (u,) = d.values()
                if u >= lo_t and (p == INITIAL or u >= lo_s):
                    continue
                if u < lo_t:
                    (q,) = d
                    del d[q]
                    if sink:
                        sink("remove-transition", src=p, dst=q, before=u, reason="below-min-transition")
            elif d:
                if min(d.values()) < lo_t:
                    for q in [q for q, u in d.items() if u < lo_t]:
                        u = d.pop(q)
                        if sink:
                            sink("remove-transition", src=p, dst=q, before=u, reason="below-min-transition")
                    if d and (p == INITIAL or left_to_right_sum(d.values()) >= lo_s):
                        continue
                elif p == INITIAL or left_to_right_sum(d.values()) >= lo_s:
                    continue
            if dead_states is None:
                dead_states = [p]
            else:
                dead_states.append(p)
        if dead_states is not None:
            for p in dead_states:
                d = out.pop(p)
                if sink and d:
                    sink("remove-state", src=p, before=left_to_right_sum(d.values()), dst=None)

    def end_of_iteration(self, taken: tuple[int, int] | None, reward: float, reset: bool = False) -> None:
        """One iteration's update in the order of docs/design.md section 4.

        Evaporate, initialise the transition just taken, distribute the reward over the last
        transitions (the new one included), eliminate; a reset then clears the history.
        """
        if taken is not None:
            self.history.append(taken)
        mode = self._evap_mode
        if mode is Evaporation.ALL_BUT_TAKEN and taken is not None:
            keep = {taken}
        elif mode is Evaporation.ALL_BUT_REWARDED:
            keep = set(self.history)
        else:
            keep = ()
        if self._evap_before:
            self._evaporate(keep)
        if taken is not None and self._init_before:
            self._initialise(taken)
        self._distribute(reward)
        if taken is not None and not self._init_before:
            self._initialise(taken)
        if not self._evap_before:
            self._evaporate(keep)
        self._eliminate()
        if reset and self._clear_at_reset:
            self.history.clear()
            if self.sink:
                self.sink("clear-history")


# --- selection of the next state (section 4.2; section 5 Step 1) ---------------------------------

def p_u(utilities, mode: PU) -> float:
    """Eq. (4): the probability of realising one of P's memorized transitions."""
    if mode is PU.MEAN:
        return left_to_right_sum(utilities) / len(utilities)
    if mode is PU.SUM_CAPPED:
        return min(1.0, left_to_right_sum(utilities))
    if mode is PU.MAX:
        return max(utilities)
    raise ValueError(f"unknown p_u reading {mode!r}")


class Selector:
    """Chooses P(n+1): a memorized transition, a memorized state, or free state generation."""

    def __init__(self, tables: Tables, learning: Learning, table: UtilityTable, uniform,
                 successor_sets: SuccessorSets | None = None):
        self.tables, self.L, self.table, self.uniform = tables, learning, table, uniform
        self.succ = successor_sets or SuccessorSets(tables)
        r = learning.readings
        self._p_u_mode = r.p_u
        self._greedy = r.draw is Draw.GREEDY
        self._own_six, self._own_five = r.own_transitions_six, r.own_transitions_five
        self.trace: list | None = None  # when a list, every candidate considered is appended

    def _note(self, state, origin, taken, reason, cycles=None, weight=None):
        if self.trace is not None:
            self.trace.append((state, origin, taken, reason, cycles, weight))

    def _draw(self, items: list[int], weights: list[float]) -> int:
        if self._greedy:
            return items[max(range(len(items)), key=weights.__getitem__)]
        return items[self.uniform.choice_index(weights)]

    def _fsg(self, p: int, v: int) -> int:
        q, cycles = free_state_generation(p, v, self.tables, self.L.fsg, self.uniform)
        if self.trace is not None:
            self._note(q, "fsg", True, "generated", cycles=cycles)
        return q

    def _memorized_transition(self, p: int, allowed: frozenset) -> int | None:
        """Step 1.i: with probability p_u one of P's transitions, drawn by utility; None if none was
        drawn, REFUSED if the one drawn is not a legal successor at this speed."""
        d = self.table.out.get(p)
        if not d:
            return None
        weights = list(d.values())
        if not self.uniform() < p_u(weights, self._p_u_mode):
            return None
        q = self._draw(list(d), weights)
        fits = q in allowed
        if self.trace is not None:
            self._note(q, "memorized-transition", fits, "recalled" if fits else "does not fit the speed",
                       weight=d[q])
        return q if fits else REFUSED

    def _memorized_state(self, p: int, allowed: frozenset, five: bool, probability: float) -> int | None:
        """A memorized state that is a legal successor of P, drawn by its weight, with ``probability``
        (section 4.2 on six legs, section 5 Step 1.ii on five, each with its own readings)."""
        table = self.table
        own = self._own_five if five else self._own_six
        cands = sorted(allowed & table.memorized_states(five))
        if not cands:
            return None
        if not own:
            mine = table.out.get(p)
            if mine:
                cands = [q for q in cands if q not in mine]
        weight = table.state_weight
        pairs = [(q, w) for q in cands for w in (weight(q, five),) if w > 0.0]
        if not pairs:
            return None
        if not self.uniform() < probability:
            if self.trace is not None:
                self._note(None, "memorized-state", False, f"{len(pairs)} candidates, free state generation chosen")
            return None
        q = self._draw([q for q, _ in pairs], [w for _, w in pairs])
        if self.trace is not None:
            self._note(q, "memorized-state", True, f"drawn among {len(pairs)} candidates", weight=dict(pairs)[q])
        return q

    def six_legged(self, p: int, v: int) -> tuple[int, str]:
        """Section 4.2 at the commanded speed v (P is good at v)."""
        allowed = self.succ.get(p, v, True)
        q = self._memorized_transition(p, allowed)
        if q == REFUSED:  # drawn but does not fit the commanded speed: free state generation (docs/design.md section 4)
            return self._fsg(p, v), "fsg"
        if q is not None:
            return q, "memorized-transition"
        q = self._memorized_state(p, allowed, False, self.L.memorized_state_probability)
        if q is not None:
            return q, "memorized-state"
        return self._fsg(p, v), "fsg"

    def slowdown(self, p: int) -> tuple[int, str]:
        """Section 4.3: a step at v = 1 while P is not good at the commanded speed (never the table)."""
        return self._fsg(p, 1), "fsg"

    def five_legged(self, p: int) -> tuple[int, str]:
        """Section 5, Step 1 (i-iii), at the five-legged speed; a recalled transition that does not fit
        the speed goes on to Step 1.ii, like one not recalled."""
        v = self.L.five_speed
        allowed = self.succ.get(p, v, False)
        q = self._memorized_transition(p, allowed)
        if q is not None and q != REFUSED:
            return q, "memorized-transition"
        q = self._memorized_state(p, allowed, True, self.L.five_memorized_state_probability)
        if q is not None:
            return q, "memorized-state"
        return self._fsg(p, v), "fsg"

