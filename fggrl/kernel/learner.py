"""The compiled rules for an episode that Python drives one call at a time: the event-driven supervisor's
selection of the next state (section 4.2; section 5, Step 1), free state generation (section 3.2), the table
updates (section 4.1: Eqs. 2-3, evaporation, elimination; a fall's removal) and the rewards (Eqs. 1, 5).

They are the functions of fggrl.kernel.rules that the machine interpreter calls, on the same arrays, so
each rule of the paper has one production form. What the rules did comes back through their event buffer
(``EV``), drained after each call into the two sinks the runtime logs from: ``candidate(...)`` for
/fggrl/candidate and ``utility(kind, **fields)`` for /fggrl/utility.
"""

from __future__ import annotations

import sys
from typing import Callable

import numpy as np

from fggrl.episode import SOURCES, Setup
from fggrl.kernel import rules as k
from fggrl.kernel.rules import NotGood
from fggrl.kernel.run import KernelSetup, Workspace, table_of

__all__ = ["Learner", "NotGood"]

EVENT_ROOM = 64  # events of one call beyond one per memorized transition


_LAYOUTS: dict[tuple, tuple[Setup, KernelSetup]] = {}  # per process: the rules' arrays of each setup


def _layout(setup: Setup, every_legal: bool = False) -> KernelSetup:
    key = (id(setup), every_legal)
    kept = _LAYOUTS.get(key)
    if kept is None or kept[0] is not setup:
        if len(_LAYOUTS) >= 8:
            _LAYOUTS.pop(next(iter(_LAYOUTS)))
        kept = _LAYOUTS[key] = (setup, KernelSetup(setup, None, None, every_legal))
    return kept[1]


_WARM = False  # this process has the rules compiled (or loaded from the cache)


def warm_up(setup: Setup) -> None:
    """Compile (or load from the cache) every rule the runtime calls, on a throwaway episode, saying so in one
    line when the cache is cold: the first ``fggrl run`` on a machine, or before test workers start."""
    global _WARM
    if _WARM:
        return
    _WARM = True
    from fggrl.kernel import cache

    where = cache.cache_dir()
    cold = not cache.is_warm(where, "rules")
    if cold:
        sys.stderr.write(f"fggrl: compiling the rules for the event-driven runtime, once per machine (cached in "
                         f"{where}) ...\n")
        sys.stderr.flush()
    lay = _layout(setup)
    initial = int(lay.pi[k.I_INITIAL])
    dry = Learner(setup, 0, lambda *a: None, lambda *a, **kw: None)
    q, _ = dry.six_legged(initial, 1)
    dry.slowdown(q)
    dry.five_legged(q)
    dry.end_of_iteration((initial, q), dry.reward_six(5.0, 1, 1))
    dry.end_of_iteration(None, dry.reward_stood_five(5.0), reset=True)
    dry.remove_transition(initial, q)
    dry.fall_reward()
    dry.n_memorized_states(True)
    if cold:
        cache.mark_warm(where, "rules")


class Learner:
    """One episode's utility table and uniform stream, and the compiled rules over them."""

    def __init__(self, setup: Setup, seed, candidate: Callable | None = None, utility: Callable | None = None,
                 every_legal: bool = False):
        """``every_legal``: the ablation of section 3.2 the agents name "legal" (fggrl.agents.fggrl_agent)."""
        warm_up(setup)
        if not isinstance(seed, np.random.SeedSequence):
            seed = np.random.SeedSequence(seed)
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self.lay = lay = _layout(setup, every_legal)
        self.candidate, self.utility = candidate, utility
        self._capacity = setup.experiment.total_steps + 2
        self.w = w = Workspace(self._capacity, setup.learning.history, 0, self._capacity + EVENT_ROOM)
        w.META[k.OUT_HEAD], w.META[k.OUT_TAIL], w.META[k.FREE_TOP] = -1, -1, self._capacity
        w.FREE[:] = np.arange(self._capacity - 1, -1, -1, dtype=w.FREE.dtype)
        w.META[k.LOGGING] = candidate is not None or utility is not None
        self._initial, self._five_speed = int(lay.pi[k.I_INITIAL]), int(lay.pi[k.I_FIVE_SPEED])

    # --- selection ------------------------------------------------------------------------------------

    def _choose(self, p: int, v: int, five: bool, slowing: bool) -> tuple[int, str]:
        lay, w = self.lay, self.w
        q, source = k._choose(self.rng, w.S, w.T, w.TU, w.META, w.EV, w.MARK, lay.pf, lay.pi, lay.good,
                              lay.digits, lay.legopt, lay.targets, lay.ntargets, lay.lift, lay.violates, w.BUF_W,
                              w.BUF_Q, w.SCRATCH, p, v, five, slowing)
        self._drain()
        if q == k.NOT_GOOD:
            raise k.NotGood(f"free state generation needs a state good at v={v}")
        return int(q), SOURCES[source]

    def six_legged(self, p: int, v: int) -> tuple[int, str]:
        """Section 4.2 at the commanded speed v: a memorized transition, a memorized state, or free state
        generation."""
        return self._choose(p, v, False, False)

    def slowdown(self, p: int) -> tuple[int, str]:
        """Section 4.3: free state generation at v = 1, never the table."""
        return self._choose(p, 1, False, True)

    def five_legged(self, p: int) -> tuple[int, str]:
        """Section 5, Step 1 (i-iii) at the five-legged speed."""
        return self._choose(p, self._five_speed, True, False)

    # --- the table ------------------------------------------------------------------------------------

    def end_of_iteration(self, taken: tuple[int, int] | None, reward: float, reset: bool = False) -> None:
        """Section 4.1's update after an iteration (``taken`` None: a reset, Step 6)."""
        self._room()
        lay, w = self.lay, self.w
        tp, tq = taken if taken is not None else (-1, self._initial)
        k._end_of_iteration(w.S, w.T, w.TU, w.FREE, w.META, w.EV, w.HIST, lay.weights, lay.pf, lay.pi, w.BUF_Q,
                            w.BUF_W, tp, tq, reward, reset)
        self._drain()

    def remove_transition(self, p: int, q: int) -> None:
        """Section 5, Step 3: the failed transition goes at once."""
        w = self.w
        k._remove_transition(w.S, w.T, w.TU, w.FREE, w.META, w.EV, p, q)
        self._drain()

    def fall_reward(self) -> None:
        """Reading ``fall_distributes_reward``: a fall distributes the give-up reward over the history too."""
        lay, w = self.lay, self.w
        k._distribute(w.S, w.T, w.TU, w.META, w.EV, w.HIST, lay.weights, lay.pf, lay.pi, lay.pf[k.F_GIVE_UP])
        self._drain()

    def n_memorized_states(self, five: bool = False) -> int:
        w = self.w
        return int(k._n_memorized(w.S, w.T, w.META, w.MARK, self.lay.pi, five))

    @property
    def n_transitions(self) -> int:
        return int(self.w.META[k.N_TRANS])

    def transitions(self) -> list[tuple[int, int, float]]:
        """The memorized transitions (P, Q, utility), sources in the order they were memorized."""
        return table_of(self.w)

    def load(self, transitions) -> None:
        """Memorize ``transitions`` (P, Q, utility), in their order: a table another episode left (table_of)."""
        w = self.w
        for p, q, u in transitions:
            self._room()
            k._add(w.S, w.T, w.TU, w.FREE, w.META, p, q, u)

    # --- rewards --------------------------------------------------------------------------------------

    def reward_six(self, margin: float, v_used: int, v_commanded: int) -> float:
        """Eq. (1) from the six-legged margin of P(n+1), or the slowdown's reward (section 4.3)."""
        return float(k.reward_six(margin, v_used, v_commanded, self.lay.pf, self.lay.pi))

    def reward_stood_five(self, margin: float | None) -> float:
        """Eq. (5) for a five-legged step the robot stood, or section 8's blend (a reading)."""
        return float(k.reward_stood_five(np.nan if margin is None else margin, self.lay.pf, self.lay.pi))

    # --- the event buffer -----------------------------------------------------------------------------

    def _room(self) -> None:
        """A free slot for the transition an update may add (the table grows past the experiment's steps)."""
        w = self.w
        if w.META[k.FREE_TOP] > 0:
            return
        old, new = self._capacity, 2 * self._capacity
        w.T = np.concatenate([w.T, np.zeros((new - old, w.T.shape[1]), dtype=w.T.dtype)])
        w.TU = np.concatenate([w.TU, np.zeros(new - old)])
        w.FREE = np.zeros(new, dtype=w.FREE.dtype)
        w.FREE[:new - old] = np.arange(new - 1, old - 1, -1)
        w.META[k.FREE_TOP] = new - old
        w.BUF_W, w.BUF_Q = np.zeros(new + 2), np.zeros(new + 2, dtype=np.int64)
        w.EV = np.zeros((new + EVENT_ROOM, 8))
        self._capacity = new

    def _drain(self) -> None:
        w = self.w
        n = int(w.META[k.EV_LEN])
        if not n:
            return
        w.META[k.EV_LEN] = 0
        if n > w.EV.shape[0]:
            raise AssertionError(f"{n} events in one call, room for {w.EV.shape[0]}")
        for kind, a, b, c, x0, x1, x2, x3 in w.EV[:n].tolist():
            _EVENTS[int(kind)](self, int(a), int(b), int(c), x0, x1, x2, x3)


def _candidate(origin: str, reason: Callable):
    def emit(self, a, b, c, x0, x1, x2, x3):
        if self.candidate is not None:
            self.candidate(*reason(a, c, x3, origin))
    return emit


def _utility(kind: str, fields: Callable):
    def emit(self, a, b, c, x0, x1, x2, x3):
        if self.utility is not None:
            self.utility(kind, **fields(a, b, c, x0, x1, x2, x3))
    return emit


REASONS = {k.REASON_FALL: "fall", k.REASON_BELOW_MIN: "below-min-transition"}
# each event kind of fggrl.kernel.rules as the runtime logs it: a candidate (state, origin, taken, reason,
# fsg cycles, weight) or a utility update (docs/log-topics.md)
_EVENTS = {
    k.EV_RECALLED: _candidate("memorized-transition", lambda q, fits, wt, o: (
        q, o, bool(fits), "recalled" if fits else "does not fit the speed", None, wt)),
    k.EV_STATE_DRAWN: _candidate("memorized-state", lambda q, n, wt, o: (
        q, o, True, f"drawn among {n} candidates", None, wt)),
    k.EV_STATE_DECLINED: _candidate("memorized-state", lambda q, n, wt, o: (
        None, o, False, f"{n} candidates, free state generation chosen", None, None)),
    k.EV_GENERATED: _candidate("fsg", lambda q, cycles, wt, o: (q, o, True, "generated", cycles, None)),
    k.EV_LEGAL_DRAWN: _candidate("fsg", lambda q, n, wt, o: (q, o, True, f"drawn among {n} legal successors",
                                                             None, None)),
    k.EV_EVAPORATE: _utility("evaporate", lambda a, b, c, x0, x1, x2, x3: {"factor": x0}),
    k.EV_INITIALISE: _utility("initialise", lambda a, b, c, x0, x1, x2, x3: {"src": a, "dst": b, "after": x1}),
    k.EV_REWARD: _utility("reward", lambda a, b, c, x0, x1, x2, x3: {
        "src": a, "dst": b, "before": x0, "after": x1, "reward": x2, "weight": x3}),
    k.EV_REMOVE_TRANSITION: _utility("remove-transition", lambda a, b, c, x0, x1, x2, x3: {
        "src": a, "dst": b, "before": x0, "reason": REASONS[c]}),
    k.EV_REMOVE_STATE: _utility("remove-state", lambda a, b, c, x0, x1, x2, x3: {"src": a, "before": x0, "dst": None}),
    k.EV_CLEAR_HISTORY: _utility("clear-history", lambda a, b, c, x0, x1, x2, x3: {}),
}
