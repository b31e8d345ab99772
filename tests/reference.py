"""The tests' readable reference (stumpy's habit: one fast production form, a naive one in the tests).

``run_episode`` is one FGGRL episode of the shipped machines as a plain loop over the model and
learning layers: the section 4.3 slowdown, the first fall, section 5's Steps 1-6. Production runs the
machines instead, on the event-driven runtime (fggrl.runtime) or compiled (fggrl.kernel.interpreter);
for the same seed all three give the same trajectory, drawing in the order of docs/kernel.md
(tests/test_differential.py, tests/test_kernel_differential.py). ``EveryLegalSuccessor`` is the
readable form of the section 3.2 ablation the kernel runs as ``every_legal``.
"""

from __future__ import annotations

from collections import deque
from typing import Callable

from fggrl.episode import Setup, StepRecord
from fggrl.kernel.rules import NotGood
from fggrl.learning import INITIAL, eq3_weights, reward_eq1, reward_eq5, reward_stood_five
from fggrl.model.state import LEGS, decode
from fggrl.model.stepping import landing_targets, retract
from fggrl.model.tables import SuccessorSets, Tables, neighbourhood_violations
from fggrl.rng import uniforms_for
from fggrl.specs.learning import (PU, Draw, Evaporation, FiveLeggedStart, FsgParams, FsgRestore,
                                  HistoryAtReset, Learning, MemorizedStates, NegativeRewardScale, Order,
                                  SlowdownReward, SlowdownSelection, StateWeight)

Sink = Callable[..., None] | None  # sink(kind, **fields): every utility update, for the log
REFUSED = -1  # a memorized transition was drawn but does not fit the speed in use (no state has this code)


# --- free state generation (section 3.2, Steps 1-4) -------------------------------------------------

_W = tuple(6 ** (LEGS - 1 - i) for i in range(LEGS))  # base-6 digit weights, leg 1 first
_BIT = tuple(1 << i for i in range(LEGS))


_VIOLATES = tuple(bool(x) for x in neighbourhood_violations())  # indexed by the bit mask of the lifted legs
_LEGS_IN = tuple(tuple(i for i in range(LEGS) if m & _BIT[i]) for m in range(1 << LEGS))  # bit mask -> legs


_PLANS: dict[tuple[int, str], dict[int, tuple]] = {}


def _plan(state: int, v: int, rule: str) -> tuple:
    """What Step 1 fixes for ``state`` at v: P' with the landing legs left open, and who draws when."""
    legs = decode(state)
    p1 = [retract(s, v) if s else 0 for s in legs]
    landing = tuple(i for i, s in enumerate(legs) if s == 0)
    forced = sum(_BIT[i] for i, s in enumerate(legs) if s and not p1[i])
    drawing = _LEGS_IN[~forced & ((1 << LEGS) - 1)]  # Step 2: every supporting leg of P'
    code = sum(x * w for x, w in zip(p1, _W))
    return p1, landing, forced, drawing, code, len(landing) + len(drawing)


def _beside_lifted(lifted: int) -> int:
    """The legs with a lifted neighbour on the circle 1-2-3-4-5-6-1, as a bit mask."""
    return sum(_BIT[i] for i in range(LEGS) if lifted & _BIT[(i - 1) % LEGS] or lifted & _BIT[(i + 1) % LEGS])


def free_state_generation(state: int, v: int, tables: Tables, params: FsgParams, uniform,
                          restore: FsgRestore = FsgRestore.EVERY_LIFTED) -> tuple[int, int]:
    """One free state generation from ``state`` at speed ``v``: (next state code, cycles); ``restore``: the
    reading fsg_restore of Step 3."""
    good = tables.good_lookup[v]
    if not good[state]:
        raise NotGood(f"free state generation needs a state good at v={v}")
    rule = tables.rule
    plans = _PLANS.get((v, rule))
    if plans is None:
        plans = _PLANS[(v, rule)] = {}
    plan = plans.get(state)
    if plan is None:
        plan = plans[state] = _plan(state, v, rule)
    base, landing, forced, drawing, base_code, n_draws = plan
    targets = landing_targets(v, rule)
    n_targets = len(targets)
    lift_p = (0.0,) + tuple(params.lift_probability)
    restore_p = params.restore_probability
    take = getattr(uniform, "take", None)
    n_land = len(landing)
    violates, bit, w, legs_in = _VIOLATES, _BIT, _W, _LEGS_IN
    violating = restore is FsgRestore.VIOLATING
    cycles = 0
    while True:
        cycles += 1
        u = take(n_draws) if take is not None else [uniform() for _ in range(n_draws)]
        # Step 1: every leg that can support supports (forced lift when s + v > 5; landing at a random touchdown)
        if n_land:
            p1 = base[:]
            code = base_code
            for i, x in zip(landing, u):
                t = p1[i] = targets[int(x * n_targets)]
                code += t * w[i]
        else:
            p1, code = base, base_code
        # Step 2: lift supporting legs with a probability that grows towards the rear of the stroke
        lifted = forced
        for i, x in zip(drawing, u[n_land:]):
            if x < lift_p[p1[i]]:
                lifted |= bit[i]
                code -= p1[i] * w[i]
        # Step 3: restore lifted legs with probability 0.5, a pass at a time, until the rule of neighbourhood holds
        while violates[lifted]:
            restorable = legs_in[lifted & ~forced & (_beside_lifted(lifted) if violating else -1)]
            for i, x in zip(restorable, take(len(restorable)) if take is not None else
                            [uniform() for _ in restorable]):
                if x < restore_p:
                    lifted &= ~bit[i]
                    code += p1[i] * w[i]
        # Step 4: reject -1 and -2 states
        if good[code]:
            return code, cycles


def left_to_right_sum(values) -> float:
    """Floats added one after another in the order given (the compiled kernel adds them the same way;
    the built-in ``sum`` compensates rounding since Python 3.12, which would change the last bits)."""
    total = 0.0
    for x in values:
        total += x
    return total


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
        r = self.L.readings
        q, cycles = free_state_generation(p, v, self.tables, self.L.fsg, self.uniform, r.fsg_restore)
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
        """Section 4.3: a step at v = 1 while P is not good at the commanded speed: free state generation,
        or (reading slowdown_selection = "table") section 4.2's selection at v = 1."""
        if self.L.readings.slowdown_selection is SlowdownSelection.TABLE:
            return self.six_legged(p, 1)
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




class _LegalSets:
    """Successor sets that ignore ``good_only``: every legal successor at v."""

    def __init__(self, succ):
        self._succ = succ

    def get(self, state: int, v: int, good_only: bool) -> frozenset[int]:
        return self._succ.get(state, v, False)


class EveryLegalSuccessor(Selector):
    """Section 3.2 ablated: free state generation is a uniform draw among every legal successor at v
    (one uniform of the episode's stream), not Steps 1-4's good states (module doc)."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.succ = _LegalSets(self.succ)
        self._ordered: dict[tuple[int, int], tuple[int, ...]] = {}

    def _fsg(self, p: int, v: int) -> int:
        cands = self._ordered.get((p, v))
        if cands is None:
            cands = self._ordered[(p, v)] = tuple(sorted(self.succ.get(p, v, False)))
        q = cands[min(int(self.uniform() * len(cands)), len(cands) - 1)]
        if self.trace is not None:
            self._note(q, "fsg", True, f"drawn among {len(cands)} legal successors")
        return q


def run_episode(setup: Setup, seed, episode: int = 0, steps: int | None = None, sink=None,
                trace: list | None = None, selector: type[Selector] = Selector) -> list[StepRecord]:
    """One episode of ``setup``'s experiment; ``sink`` gets every utility update, ``trace`` every candidate;
    ``selector``: a subclass of Selector for an ablation (EveryLegalSuccessor)."""
    tables, L, exp, robot = setup.tables, setup.learning, setup.experiment, setup.robot
    uniform = uniforms_for(seed)
    table = UtilityTable(L, sink)
    select = selector(tables, L, table, uniform, setup.successor_sets)
    select.trace = trace
    six_margin = tables.margins_with_deficient(())[1]
    good = tables.good_lookup
    min_margin = robot.stable_floor_cm
    nominal, slowdown_r = robot.nominal_margin_cm, L.slowdown_reward
    from_initial = L.readings.five_legged_start is FiveLeggedStart.FROM_INITIAL
    fall_reward = L.readings.fall_distributes_reward
    slowed_by_margin = L.readings.slowdown_reward is SlowdownReward.MARGIN  # a slowed step paid by Eq. (1)'s margin
    n_attempts, five_speed, give_up_r = L.attempts, L.five_speed, reward_eq5(False, L)
    update, out = table.end_of_iteration, table.out
    n_memorized = table.n_memorized_states

    records: list[StepRecord] = []
    append = records.append
    p, five, v_cmd = INITIAL, False, None
    n_steps = steps or exp.total_steps
    for epoch in exp.epochs:
        if epoch.first_step > n_steps:
            break
        name = epoch.name
        margins = tables.margins_with_deficient(epoch.deficient_legs)[1]
        v_cmd = epoch.speed_command(v_cmd, five)
        last = n_steps if epoch is exp.epochs[-1] else min(epoch.last_step, n_steps)
        for step in range(epoch.first_step, last + 1):
            attempts = falls = 0
            if not five:
                if good[v_cmd][p]:
                    v = v_cmd
                    q, source = select.six_legged(p, v)
                else:  # section 4.3: slow down to v = 1 until the state is good at the commanded speed
                    v = 1
                    q, source = select.slowdown(p)
                m = margins[q]
                if m is not None and m >= min_margin:
                    r = reward_eq1(six_margin[q], v_cmd if slowed_by_margin else v, v_cmd, nominal, slowdown_r)
                    update((p, q), r)
                    append(StepRecord(episode, step, name, "six", p, q, v_cmd, v, source, m, r, 1, 0,
                                      n_memorized(False), sum(map(len, out.values()))))
                    p = q
                    continue
                # the first fall: the robot learns there is a stability problem (section 6, epoch E)
                attempts = falls = 1
                table.remove_transition(p, q)
                if fall_reward:
                    table.fall_reward()
                five, v_cmd = True, epoch.speed
                if from_initial:
                    attempts = n_attempts
            v = five_speed
            while attempts < n_attempts:  # section 5, Steps 1-5
                attempts += 1
                try:
                    q, source = select.five_legged(p)
                except NotGood:  # no successor can be generated: give up at once
                    attempts = n_attempts
                    continue
                m = margins[q]
                if m is not None and m >= min_margin:
                    r = reward_stood_five(m, L, robot.min_margin_cm, nominal)  # Eq. (5), or section 8's blend
                    update((p, q), r)
                    append(StepRecord(episode, step, name, "five", p, q, v_cmd, v, source, m, r,
                                      attempts, falls, n_memorized(True), sum(map(len, out.values()))))
                    p = q
                    break
                falls += 1
                table.remove_transition(p, q)
                if fall_reward:
                    table.fall_reward()
            else:  # Step 6: give up, reinitialise
                update(None, give_up_r, reset=True)
                append(StepRecord(episode, step, name, "five", p, INITIAL, v_cmd, v, "reset",
                                  margins[INITIAL], give_up_r, attempts, falls, n_memorized(True),
                                  sum(map(len, out.values()))))
                p = INITIAL
    return records
