"""Episodes on the compiled kernel: a setup and its machines as flat arrays, the records back as StepRecords.

``KernelSetup(setup, steps, machines)`` lays a setup out once (the model's tables from
fggrl.model.tables, the constants and readings of the learning spec as codes) beside its compiled
machines (fggrl.runtime.compile). ``records(seed, episode)`` runs an episode on the machine
interpreter (fggrl.kernel.interpreter) and gives the StepRecords the event-driven runtime gives;
``summary(seed, episode)`` judges it on the compiled judge (fggrl.kernel.judge) and gives the
EpisodeSummary a study keeps, with no records.
"""

from __future__ import annotations

import sys
import threading
from enum import Enum
from itertools import repeat

import numpy as np

from fggrl.kernel import cache

_WHERE = cache.prepare()  # (fggrl.kernel has done it; this gives the folder)

from fggrl.batch.summary import EpisodeSummary, FiveLegged  # noqa: E402
from fggrl.episode import SOURCES, Setup, StepRecord  # noqa: E402
from fggrl.learning import INITIAL, eq3_weights  # noqa: E402
from fggrl.model.state import DIGITS, LEGS, N_STATES, SPEEDS  # noqa: E402
from fggrl.model.stepping import landing_targets, leg_options  # noqa: E402
from fggrl.model.tables import neighbourhood_violations  # noqa: E402
from fggrl.specs.learning import (PU, Draw, Evaporation, FiveLeggedReward, FiveLeggedStart,  # noqa: E402
                                  FiveLeggedSuccess, FsgRestore, HistoryAtReset, JudgedSteps,
                                  MemorizedStates, NegativeRewardScale, Order, SlowdownReward, SlowdownSelection,
                                  StateWeight, SuccessBound, SuccessMargin)

from fggrl.errors import MachineLivelock, MachineStuck, MoveRefused  # noqa: E402
from fggrl.kernel import codes as c  # noqa: E402
from fggrl.kernel import interpreter  # noqa: E402
from fggrl.kernel import judge as j  # noqa: E402
from fggrl.kernel import rules as k  # noqa: E402


def _codes(kind: type[Enum], codes: dict) -> dict:
    """A reading's kernel codes, one for every member: a reading added to the spec but not here fails at import."""
    if set(codes) != set(kind):
        raise TypeError(f"the kernel has no code for {sorted(set(kind) - set(codes))} of {kind.__name__}")
    return codes


EVAPORATION = _codes(Evaporation, {Evaporation.ALL: k.EVAP_ALL, Evaporation.ALL_BUT_TAKEN: k.EVAP_ALL_BUT_TAKEN,
                                   Evaporation.ALL_BUT_REWARDED: k.EVAP_ALL_BUT_REWARDED,
                                   Evaporation.NONE: k.EVAP_NONE})
SCALE = _codes(NegativeRewardScale, {NegativeRewardScale.ONE_MINUS_U: k.SCALE_ONE_MINUS_U,
                                     NegativeRewardScale.U: k.SCALE_U, NegativeRewardScale.NONE: k.SCALE_NONE})
P_U = _codes(PU, {PU.MEAN: k.PU_MEAN, PU.SUM_CAPPED: k.PU_SUM_CAPPED, PU.MAX: k.PU_MAX})
BEFORE = _codes(Order, {Order.BEFORE_REWARD: 1, Order.AFTER_REWARD: 0})
GREEDY = _codes(Draw, {Draw.GREEDY: 1, Draw.PROPORTIONAL: 0})
TARGETS = _codes(MemorizedStates, {MemorizedStates.TRANSITION_TARGETS: 1, MemorizedStates.TABLE_KEYS: 0})
INCOMING = _codes(StateWeight, {StateWeight.INCOMING: 1, StateWeight.OUTGOING: 0})
FROM_INITIAL = _codes(FiveLeggedStart, {FiveLeggedStart.FROM_INITIAL: 1, FiveLeggedStart.FROM_P: 0})
CLEAR = _codes(HistoryAtReset, {HistoryAtReset.CLEAR: 1, HistoryAtReset.KEEP: 0})
BLENDED = _codes(FiveLeggedReward, {FiveLeggedReward.BLENDED: 1, FiveLeggedReward.EQ5: 0})
VIOLATING = _codes(FsgRestore, {FsgRestore.VIOLATING: 1, FsgRestore.EVERY_LIFTED: 0})
SLOW_MARGIN = _codes(SlowdownReward, {SlowdownReward.MARGIN: 1, SlowdownReward.SLOWDOWN: 0})
SLOW_TABLE = _codes(SlowdownSelection, {SlowdownSelection.TABLE: 1, SlowdownSelection.FSG: 0})
INCLUSIVE = _codes(SuccessBound, {SuccessBound.INCLUSIVE: 1, SuccessBound.STRICT: 0})
WALKED = _codes(JudgedSteps, {JudgedSteps.LAST_TEN_WALKED: 1, JudgedSteps.LAST_TEN: 0})
SUCCESS_MARGIN = _codes(SuccessMargin, {SuccessMargin.EVERY: j.MARGIN_EVERY, SuccessMargin.MEAN: j.MARGIN_MEAN})
FIVE_SUCCESS = _codes(FiveLeggedSuccess, {FiveLeggedSuccess.FIRST_ATTEMPT: j.FIVE_FIRST_ATTEMPT,
                                          FiveLeggedSuccess.NO_FALL: j.FIVE_NO_FALL,
                                          FiveLeggedSuccess.NO_RESET: j.FIVE_NO_RESET})


def _criterion(epoch, readings) -> tuple[int, ...]:
    """An epoch's success criterion (section 6) as a row of fggrl.kernel.judge's C."""
    if epoch.success.kind == "margin-above":
        kind, mode = j.KIND_MARGIN, SUCCESS_MARGIN[readings.success_margin]
    else:
        kind, mode = j.KIND_FIVE, FIVE_SUCCESS[readings.five_legged_success]
    return (epoch.first_step, epoch.last_step, kind, epoch.success.last_steps, mode,
            INCLUSIVE[readings.success_bound], WALKED[readings.judged_steps])


class KernelSetup:
    """One setup and its machines as the kernel's arrays (built once per setup and process); ``machines``
    is a leg machine and a supervisor compiled by fggrl.runtime.compile (CompiledMachines), or None for
    the rules alone (fggrl.kernel.learner, which the event-driven runtime drives).

    ``every_legal``: the ablation of section 3.2 that fggrl.agents.fggrl_agent names ``"legal"`` (free
    state generation draws among every legal successor; any legal successor may be recalled)."""

    def __init__(self, setup: Setup, steps: int | None, machines, every_legal: bool = False):
        self.setup, self.machines = setup, machines
        tables, L, robot, exp = setup.tables, setup.learning, setup.robot, setup.experiment
        r = L.readings
        rule = robot.landing_rule
        n_steps = steps or exp.total_steps
        self.n_steps = n_steps
        self.good = np.zeros((max(SPEEDS) + 1, N_STATES), dtype=np.uint8)
        for v in SPEEDS:
            self.good[v] = np.frombuffer(tables.good_lookup[v], dtype=np.uint8)
        self.leg_moves = machines.leg_moves(rule) if machines is not None else None
        self.digits = np.ascontiguousarray(DIGITS, dtype=np.int64)
        self.legopt = np.zeros((max(SPEEDS) + 1, 6, 6), dtype=np.uint8)
        self.targets = np.zeros((max(SPEEDS) + 1, 5), dtype=np.int64)
        self.ntargets = np.zeros(max(SPEEDS) + 1, dtype=np.int64)
        for v in SPEEDS:
            for s in range(6):
                self.legopt[v, s, list(leg_options(s, v, rule))] = 1
            t = landing_targets(v, rule)
            self.targets[v, :len(t)], self.ntargets[v] = t, len(t)
        self.lift = np.array((0.0,) + tuple(L.fsg.lift_probability), dtype=np.float64)
        self.violates = neighbourhood_violations().astype(np.uint8)
        self.six_margin = np.ascontiguousarray(tables.margin, dtype=np.float64)
        self.epochs = np.array([(e.first_step, e.last_step, e.speed, e.keep_speed_until_first_fall)
                                for e in exp.epochs], dtype=np.int64)
        self.epoch_margins = np.stack([tables.margins_with_deficient(e.deficient_legs)[0] for e in exp.epochs])
        self.epoch_names = [e.name for e in exp.epochs]
        self.weights = np.array(eq3_weights(L), dtype=np.float64)
        pf = np.zeros(k.N_PF)
        pf[[k.F_INITIAL, k.F_EVAPORATION, k.F_MIN_TRANSITION, k.F_MIN_STATE_SUM, k.F_MIN_U, k.F_MAX_U]] = (
            L.initial, L.evaporation, L.min_transition, L.min_state_sum, L.min_utility, L.max_utility)
        pf[[k.F_SLOWDOWN, k.F_STABLE, k.F_GIVE_UP, k.F_MSP, k.F_MSP5, k.F_RESTORE]] = (
            L.slowdown_reward, L.stable_reward, L.give_up_reward, L.memorized_state_probability,
            L.five_memorized_state_probability, L.fsg.restore_probability)
        pf[k.F_NOMINAL], pf[k.F_MIN_MARGIN] = robot.nominal_margin_cm, robot.stable_floor_cm
        pf[k.F_ROBOT_MIN_MARGIN], pf[k.F_BLEND_WEIGHT] = robot.min_margin_cm, L.blend_weight
        self.pf = pf
        pi = np.zeros(k.N_PI, dtype=np.int64)
        pi[k.I_HISTORY], pi[k.I_ATTEMPTS], pi[k.I_FIVE_SPEED] = L.history, L.attempts, L.five_speed
        pi[k.I_EVAP], pi[k.I_EVAP_BEFORE] = EVAPORATION[r.evaporation], BEFORE[r.evaporation_order]
        pi[k.I_INIT_BEFORE], pi[k.I_NEG_SCALE] = BEFORE[r.new_transition_init], SCALE[r.negative_reward_scale]
        pi[k.I_PU], pi[k.I_GREEDY] = P_U[r.p_u], GREEDY[r.draw]
        pi[k.I_TARGETS6], pi[k.I_TARGETS5] = TARGETS[r.memorized_states(False)], TARGETS[r.memorized_states(True)]
        pi[k.I_INCOMING6] = INCOMING[r.memorized_state_weight(False)]
        pi[k.I_INCOMING5] = INCOMING[r.memorized_state_weight(True)]
        pi[k.I_OWN6], pi[k.I_OWN5] = bool(r.own_transitions_six), bool(r.own_transitions_five)
        pi[k.I_FROM_INITIAL], pi[k.I_FALL_REWARD] = FROM_INITIAL[r.five_legged_start], bool(r.fall_distributes_reward)
        pi[k.I_CLEAR_AT_RESET], pi[k.I_N_STEPS], pi[k.I_INITIAL] = CLEAR[r.history_at_reset], n_steps, INITIAL
        pi[k.I_BLENDED] = BLENDED[r.five_legged_reward]
        pi[k.I_EVERY_LEGAL] = bool(every_legal)
        pi[k.I_FSG_VIOLATING] = VIOLATING[r.fsg_restore]
        pi[k.I_SLOW_MARGIN], pi[k.I_SLOW_TABLE] = SLOW_MARGIN[r.slowdown_reward], SLOW_TABLE[r.slowdown_selection]
        pi[k.I_MAX_EVENTS] = machines.supervisor.max_events if machines is not None else 0
        self.pi = pi
        self.criteria = np.array([_criterion(e, r) for e in exp.criteria], dtype=np.int64).reshape(-1, j.N_C)
        self.criteria_margin = np.array([e.success.margin_cm or 0.0 for e in exp.criteria], dtype=np.float64)
        self._criteria = [(e.name, e.success.kind == "margin-above") for e in exp.criteria]  # (name, by margin)
        self._capacity, self._history = n_steps + 2, L.history  # one record a step, as the shipped machines
        self._local = threading.local()  # one workspace per thread (a Dask worker runs chunks in threads)

    @property
    def work(self) -> "Workspace":
        w = getattr(self._local, "work", None)
        if w is None:
            w = self._local.work = Workspace(self._capacity, self._history, len(self._criteria))
        return w

    def run(self, seed) -> tuple[int, np.ndarray, np.ndarray]:
        """Episode ``seed`` into the workspace's record arrays: (number of records, ints, floats)."""
        if not isinstance(seed, np.random.SeedSequence):
            seed = np.random.SeedSequence(seed)
        global _COMPILED
        warm = _COMPILED or _announce()
        while True:
            rng = np.random.Generator(np.random.PCG64(seed))
            w = self.work
            n = interpreter.run_episode(rng, *self.machines.supervisor.arrays, self.leg_moves, self.epochs,
                                        self.epoch_margins, self.six_margin, self.good, self.digits,
                                        self.legopt, self.targets, self.ntargets, self.lift, self.violates,
                                        self.weights, self.pf, self.pi, w.S, w.T, w.TU, w.FREE, w.META, w.EV, w.MARK,
                                        w.HIST, w.BUF_W, w.BUF_Q, w.SCRATCH, w.R, w.RF, w.CTX)
            if n >= 0 or w.CTX[c.X_CODE] != c.E_FULL:
                break
            self._capacity *= 2  # a machine that records more than a step per step: again, with room
            self._local.work = None
        if not _COMPILED:
            _COMPILED = True
            if not warm:
                cache.mark_warm(_WHERE)
        if n < 0:
            raise self._error(w.CTX)
        return n, w.R, w.RF

    def _error(self, err: np.ndarray) -> Exception:
        """The exception the event-driven runtime raises where the interpreter stopped (CTX[X_*])."""
        sup = self.machines.supervisor
        code, leaf, trigger, step = (int(err[x]) for x in (c.X_CODE, c.X_LEAF, c.X_TRIGGER, c.X_STEP))
        if code == c.E_STUCK:
            return MachineStuck.at(sup.path, sup.triggers[trigger], sup.leaves[leaf], step)
        if code == c.E_LIVELOCK:
            return MachineLivelock.at(sup.path, step, sup.max_events, sup.leaves[leaf], sup.triggers[trigger])
        if code == c.E_NOT_GOOD:
            return k.NotGood(f"free state generation needs a state good at v={int(err[c.X_V])}")
        if code == c.E_MOVE_REFUSED:
            v = int(err[c.X_V])
            return MoveRefused.at(int(err[c.X_LEG]), c.LEG_MOVES[int(err[c.X_MOVE])], int(err[c.X_FROM]),
                                  int(err[c.X_TO]), None if v < 0 else v)
        raise AssertionError(f"the interpreter stopped with code {code}")

    def transitions(self) -> list[tuple[int, int, float]]:
        """The utility table the last episode of this thread left (table_of)."""
        return table_of(self.work)

    def records(self, seed, episode: int = 0) -> list[StepRecord]:
        """The StepRecords of one episode, as the event-driven runtime gives them (fggrl.runtime.runner)."""
        n, R, RF = self.run(seed)
        c, (m, r) = R[:n].T.tolist(), RF[:n].T.tolist()
        return list(map(StepRecord, repeat(episode), c[k.R_STEP], map(self.epoch_names.__getitem__, c[k.R_EPOCH]),
                        map(("six", "five").__getitem__, c[k.R_FIVE]), c[k.R_STATE], c[k.R_NEXT], c[k.R_VCMD],
                        c[k.R_V], map(SOURCES.__getitem__, c[k.R_SOURCE]), [None if x != x else x for x in m], r,
                        c[k.R_ATTEMPTS], c[k.R_FALLS], c[k.R_NMEM], c[k.R_NTRANS]))

    def summary(self, seed, episode: int = 0) -> EpisodeSummary:
        """Episode ``episode`` judged and summarised on the compiled judge (fggrl.kernel.judge): the
        EpisodeSummary that fggrl.batch.summary.summarize gives of its records, without the records."""
        n, R, RF = self.run(seed)
        return self.summary_of(n, R, RF, episode)

    def summary_of(self, n: int, R: np.ndarray, RF: np.ndarray, episode: int = 0) -> EpisodeSummary:
        """The EpisodeSummary of ``n`` records laid out as the kernel writes them (R, RF)."""
        w = self.work
        j.summarize(R, RF, n, self.criteria, self.criteria_margin, w.O, w.OF)
        success, tail_margin, five = {}, {}, {}
        for (name, by_margin), o, m in zip(self._criteria, w.O.tolist(), w.OF.tolist()):
            success[name] = bool(o[j.O_SUCCESS])
            if by_margin:
                tail_margin[name] = None if m != m else m
                continue
            cycle = None
            if o[j.O_CYCLE_ROW] >= 0:
                states = R[o[j.O_CYCLE_ROW]:o[j.O_CYCLE_ROW] + o[j.O_CYCLE_K], k.R_STATE].tolist()
                i = states.index(min(states))
                cycle = tuple(states[i:] + states[:i])
            five[name] = FiveLegged(o[j.O_FALLS], o[j.O_RESETS], o[j.O_TAIL_FALLS], o[j.O_TAIL_RESETS],
                                    o[j.O_TAIL_SIX], None if cycle is None else o[j.O_CYCLE_STEP], cycle,
                                    None if o[j.O_CLEAN_RUN_STEP] < 0 else o[j.O_CLEAN_RUN_STEP])
        success["all"] = all(success.values())
        return EpisodeSummary(episode, success, tail_margin, five)


def table_of(w: "Workspace") -> list[tuple[int, int, float]]:
    """A workspace's memorized transitions (P, Q, utility): sources in the order they were memorized, each
    source's transitions in the order they were (the order selection draws in, docs/kernel.md)."""
    out = []
    p = int(w.META[k.OUT_HEAD])
    while p >= 0:
        j = int(w.S[p, k.HEAD])
        while j >= 0:
            out.append((p, int(w.T[j, k.T_DST]), float(w.TU[j])))
            j = int(w.T[j, k.T_NEXT])
        p = int(w.S[p, k.NEXT])
    return out


class Workspace:
    """The table, history and record arrays of one episode, reused episode after episode."""

    def __init__(self, capacity: int, history: int, criteria: int, events: int = 1):
        self.S = np.zeros((N_STATES, 5), dtype=np.int32)
        self.T = np.zeros((capacity, 4), dtype=np.int32)
        self.TU = np.zeros(capacity)
        self.FREE = np.zeros(capacity, dtype=np.int32)
        self.META = np.zeros(k.N_META, dtype=np.int64)
        self.EV = np.zeros((events, 8))  # what the rules did, for the runtime's log (fggrl.kernel.learner)
        self.META[k.OUT_HEAD] = -1
        self.MARK = np.zeros(N_STATES, dtype=np.int64)
        self.HIST = np.zeros((history, 2), dtype=np.int64)
        self.BUF_W = np.zeros(capacity + 2)
        self.BUF_Q = np.zeros(capacity + 2, dtype=np.int64)
        self.SCRATCH = np.zeros((3, LEGS), dtype=np.int64)  # free state generation's P', P'' and landing legs
        self.R = np.zeros((capacity, 12), dtype=np.int32)
        self.RF = np.zeros((capacity, 2))
        self.O = np.zeros((criteria, j.N_OUT), dtype=np.int64)  # the compiled judge's output
        self.OF = np.zeros(criteria)
        self.CTX = np.zeros(c.N_CTX, dtype=np.int64)  # the interpreter's step context, leg states, why it stopped


_COMPILED = False


def load_compiled(setup: Setup, machines) -> None:
    """Have the compiled kernel in this process (before workers fork, so that they inherit it)."""
    if not _COMPILED:
        KernelSetup(setup, 1, machines).run(0)


def _announce() -> bool:
    """Say in one line that the kernel compiles, when its code is not in the cache yet; whether it was."""
    warm = cache.is_warm(_WHERE)
    if not warm:
        sys.stderr.write(f"fggrl: compiling the episode kernel, once per machine (cached in {_WHERE}) ...\n")
        sys.stderr.flush()
    return warm


assert LEGS == k.LEGS
