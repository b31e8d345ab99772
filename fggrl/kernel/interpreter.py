"""The machine interpreter (numba): whole FGGRL episodes walked through a compiled machine's tables.

A machine is data (fggrl.runtime.compile lays a loaded supervisor and leg machine out as arrays), so
an edited machine needs no new compilation: this one interpreter fires its triggers, checks the
guards each alternative requires and refuses, and runs its actions, each guard and action by its id
(fggrl.kernel.codes), as the event-driven runtime (fggrl.runtime) does through the ``transitions``
library. The episode is driven as fggrl.runtime.runner drives it: ``start``, ``epoch`` at each new
epoch, ``step`` and the automatic triggers until the machine waits again, ``finish``.

The actions call the compiled rules of fggrl.kernel.rules in the order of
fggrl.runtime.supervisor's actions, so one seed gives the runtime's StepRecords exactly
(tests/test_machine_compiler.py, tests/test_kernel_differential.py).

Import through fggrl.kernel (it points numba's cache at the user's cache directory first).
"""

from __future__ import annotations

from numba import njit

from fggrl.kernel import rules as k
from fggrl.kernel.codes import (A_BEGIN_STEP, A_CHOOSE_AT_SPEED, A_CHOOSE_FIVE, A_CHOOSE_SLOWDOWN,
                                A_COMMAND_EPOCH, A_COMMAND_LIFT, A_COMMAND_RETRACT, A_COMMAND_TOUCHDOWN,
                                A_EXECUTE, A_GIVE_UP, A_NOTE_FALL, A_REWARD_FIVE, A_REWARD_SIX, A_STAND_UP_AT_P,
                                A_START_ROBOT, C_ATTEMPTS, C_EPOCH, C_FALLS, C_FELL, C_FIVE, C_LEAF, C_MODE, C_P,
                                C_Q, C_ROW, C_SOURCE, C_STEP, C_V, C_VCMD, E_FULL, E_LIVELOCK, E_MOVE_REFUSED,
                                E_NOT_GOOD, E_STUCK, G_ATTEMPTS_LEFT, G_GOOD_AT_COMMANDED_SPEED, G_HAS_CANDIDATE,
                                G_ON_FIVE_LEGS, G_STABLE, G_WALKING_ON_SIX_LEGS, M_LAND, M_LIFT, M_PLACE,
                                M_STAY, M_SUPPORT, MI_EPOCH, MI_FINISH, MI_INITIAL, MI_LEG_INITIAL, MI_N_TRIGGERS,
                                MI_START, MI_STEP, MODE_FIVE, MODE_SIX, OK, X_CODE, X_FROM, X_LEAF, X_LEG, X_MOVE,
                                X_STEP, X_TO, X_TRIGGER, X_V)

LEGS = k.LEGS


# --- guards (fggrl.runtime.supervisor's, by id) -------------------------------------------------------

@njit(cache=True)
def _guard(g, CTX, GOOD, PI):
    if g == G_ON_FIVE_LEGS:  # the robot has fallen once: the five-legged algorithm (section 5)
        return CTX[C_FIVE] != 0
    if g == G_GOOD_AT_COMMANDED_SPEED:  # P(n) is good at the commanded speed (section 4.3)
        return GOOD[CTX[C_VCMD], CTX[C_P]] != 0
    if g == G_HAS_CANDIDATE:
        return CTX[C_Q] >= 0
    if g == G_STABLE:  # the robot did not fall (section 5.1)
        return CTX[C_FELL] == 0
    if g == G_WALKING_ON_SIX_LEGS:
        return CTX[C_MODE] == MODE_SIX
    if g == G_ATTEMPTS_LEFT:  # section 5, Steps 4-5
        return CTX[C_ATTEMPTS] < PI[k.I_ATTEMPTS]
    return False


# --- the legs: each commanded move checked against the compiled leg machine ------------------------------

@njit(cache=True)
def _move(LEGOK, LEGSTATE, ERR, CTX, leg, move, target, v):
    """Leg ``leg`` (0-based) fires ``move`` towards ``target`` at ``v`` (0: a placement, no speed)."""
    s = LEGSTATE[leg]
    nxt = LEGOK[move, v, s, target]
    if nxt < 0:
        ERR[X_CODE], ERR[X_LEG], ERR[X_MOVE], ERR[X_FROM], ERR[X_TO] = E_MOVE_REFUSED, leg + 1, move, s, target
        ERR[X_V], ERR[X_STEP] = v if move != M_PLACE else -1, CTX[C_STEP]
        return False
    LEGSTATE[leg] = nxt
    return True


@njit(cache=True)
def _place(LEGOK, LEGSTATE, ERR, CTX, DIG, code):
    for i in range(LEGS):
        if not _move(LEGOK, LEGSTATE, ERR, CTX, i, M_PLACE, DIG[code, i], 0):
            return False
    return True


# --- actions (fggrl.runtime.supervisor's, by id) ---------------------------------------------------------

@njit(cache=True)
def _record(R, RF, CTX, EPM, S, T, META, MARK, PI, five, nxt, r, source):
    """fggrl.runtime.supervisor.Supervisor._step_to: the step P(n) -> nxt; nxt becomes P(n)."""
    row = CTX[C_ROW]
    if row >= R.shape[0]:
        return False
    R[row, k.R_STEP], R[row, k.R_EPOCH], R[row, k.R_FIVE] = CTX[C_STEP], CTX[C_EPOCH], 1 if five else 0
    R[row, k.R_STATE], R[row, k.R_NEXT], R[row, k.R_VCMD], R[row, k.R_V] = CTX[C_P], nxt, CTX[C_VCMD], CTX[C_V]
    R[row, k.R_SOURCE] = source
    R[row, k.R_ATTEMPTS] = CTX[C_ATTEMPTS] if five else 1
    R[row, k.R_FALLS] = CTX[C_FALLS] if five else 0
    R[row, k.R_NMEM], R[row, k.R_NTRANS] = k._n_memorized(S, T, META, MARK, PI, five), META[k.N_TRANS]
    RF[row, 0], RF[row, 1] = EPM[CTX[C_EPOCH], nxt], r
    CTX[C_ROW] = row + 1
    CTX[C_P] = nxt
    return True


@njit(cache=True)
def _act(a, rng, CTX, LEGSTATE, ERR, LEGOK, EPOCHS, EPM, SIXM, GOOD, GOODSEL, DIG, LEGOPT, TARGETS, NTARGETS, LIFT,
         VIOLATES, WEIGHTS, PF, PI, S, T, TU, FREE, META, EV, MARK, HIST, BUF_W, BUF_Q, SCRATCH, R, RF):
    """Run action ``a``; False when the episode cannot go on (ERR says why)."""
    initial = PI[k.I_INITIAL]
    if a == A_START_ROBOT:  # the initialisation state [1 1 1 1 1 1]
        CTX[C_P] = initial
        return _place(LEGOK, LEGSTATE, ERR, CTX, DIG, initial)
    if a == A_COMMAND_EPOCH:  # fggrl.specs.experiment.Epoch.speed_command
        e = CTX[C_EPOCH]
        if not (EPOCHS[e, 3] and not CTX[C_FIVE] and CTX[C_VCMD] >= 0):
            CTX[C_VCMD] = EPOCHS[e, 2]
        return True
    if a == A_BEGIN_STEP:
        CTX[C_ATTEMPTS], CTX[C_FALLS], CTX[C_Q] = 0, 0, k.NONE
        return True
    if a == A_CHOOSE_AT_SPEED or a == A_CHOOSE_SLOWDOWN or a == A_CHOOSE_FIVE:
        five, slowing = a == A_CHOOSE_FIVE, a == A_CHOOSE_SLOWDOWN
        if five:  # section 5, Step 1 at the five-legged speed
            CTX[C_MODE], CTX[C_V] = MODE_FIVE, PI[k.I_FIVE_SPEED]
            CTX[C_ATTEMPTS] += 1
        else:  # section 4.2 at the commanded speed, or 4.3's slowdown at v = 1
            CTX[C_MODE], CTX[C_V] = MODE_SIX, 1 if slowing else CTX[C_VCMD]
        q, source = k._choose(rng, S, T, TU, META, EV, MARK, PF, PI, GOOD, GOODSEL, DIG, LEGOPT, TARGETS, NTARGETS,
                              LIFT, VIOLATES, BUF_W, BUF_Q, SCRATCH, CTX[C_P], CTX[C_V], five, slowing)
        if q == k.NOT_GOOD:
            if not five:
                ERR[X_CODE], ERR[X_V], ERR[X_STEP] = E_NOT_GOOD, CTX[C_V], CTX[C_STEP]
                return False
            q, CTX[C_ATTEMPTS] = k.NONE, PI[k.I_ATTEMPTS]  # nothing to generate from: give up at once
        CTX[C_Q], CTX[C_SOURCE] = q, source
        return True
    if a == A_COMMAND_TOUCHDOWN or a == A_COMMAND_LIFT or a == A_COMMAND_RETRACT:
        p, q, v = CTX[C_P], CTX[C_Q], CTX[C_V]
        for i in range(LEGS):
            x, y = DIG[p, i], DIG[q, i]
            if a == A_COMMAND_TOUCHDOWN:  # landing legs touch down
                ok = not (x == 0 and y != 0) or _move(LEGOK, LEGSTATE, ERR, CTX, i, M_LAND, y, v)
            elif a == A_COMMAND_LIFT:  # lifting legs rise
                ok = not (x != 0 and y == 0) or _move(LEGOK, LEGSTATE, ERR, CTX, i, M_LIFT, 0, v)
            elif x != 0 and y != 0:  # supporting legs retract v units together
                ok = _move(LEGOK, LEGSTATE, ERR, CTX, i, M_SUPPORT, y, v)
            elif x == 0 and y == 0:  # lifted legs stay lifted
                ok = _move(LEGOK, LEGSTATE, ERR, CTX, i, M_STAY, 0, v)
            else:
                ok = True
            if not ok:
                return False
        return True
    if a == A_EXECUTE:  # the simulated robot: stable when the margin with the failed legs is >= 2 cm (5.1)
        CTX[C_FELL] = 0 if EPM[CTX[C_EPOCH], CTX[C_Q]] >= PF[k.F_MIN_MARGIN] else 1  # (NaN: no support, a fall)
        return True
    if a == A_REWARD_SIX:  # Eq. (1) from the six-legged margin (the robot does not know a leg failed), 4.1
        q = CTX[C_Q]
        r = k.reward_eq1(SIXM[q], CTX[C_V], CTX[C_VCMD], PF[k.F_NOMINAL], PF[k.F_SLOWDOWN])
        k._end_of_iteration(S, T, TU, FREE, META, EV, HIST, WEIGHTS, PF, PI, BUF_Q, BUF_W, CTX[C_P], q, r, False)
        return _record(R, RF, CTX, EPM, S, T, META, MARK, PI, False, q, r, CTX[C_SOURCE])
    if a == A_REWARD_FIVE:  # Step 2: Eq. (5), or section 8's blend
        q = CTX[C_Q]
        r = k.reward_stood_five(EPM[CTX[C_EPOCH], q], PF, PI)
        k._end_of_iteration(S, T, TU, FREE, META, EV, HIST, WEIGHTS, PF, PI, BUF_Q, BUF_W, CTX[C_P], q, r, False)
        return _record(R, RF, CTX, EPM, S, T, META, MARK, PI, True, q, r, CTX[C_SOURCE])
    if a == A_NOTE_FALL:  # Step 3: the failed transition goes at once; the first fall starts five-legged walking
        if CTX[C_MODE] == MODE_SIX:
            CTX[C_ATTEMPTS], CTX[C_FALLS] = 1, 1
        else:
            CTX[C_FALLS] += 1
        k._remove_transition(S, T, TU, FREE, META, EV, CTX[C_P], CTX[C_Q])
        if PI[k.I_FALL_REWARD]:
            k._distribute(S, T, TU, META, EV, HIST, WEIGHTS, PF, PI, PF[k.F_GIVE_UP])
        if not CTX[C_FIVE]:
            CTX[C_FIVE], CTX[C_VCMD] = 1, EPOCHS[CTX[C_EPOCH], 2]
            if PI[k.I_FROM_INITIAL]:
                CTX[C_ATTEMPTS] = PI[k.I_ATTEMPTS]
        return True
    if a == A_STAND_UP_AT_P:  # Step 3: stand up at P(n) to try again
        return _place(LEGOK, LEGSTATE, ERR, CTX, DIG, CTX[C_P])
    if a == A_GIVE_UP:  # Step 6: reward -1.5 over the history, clear it, stand at [1 1 1 1 1 1]
        CTX[C_V] = PI[k.I_FIVE_SPEED]
        r = PF[k.F_GIVE_UP]
        k._end_of_iteration(S, T, TU, FREE, META, EV, HIST, WEIGHTS, PF, PI, BUF_Q, BUF_W, -1, initial, r, True)
        if not _record(R, RF, CTX, EPM, S, T, META, MARK, PI, True, initial, r, k.SRC_RESET):
            return False
        return _place(LEGOK, LEGSTATE, ERR, CTX, DIG, initial)
    return True  # report_transition, stay_down, stop_robot: the log's and the robot's, nothing to compute


# --- firing a trigger ------------------------------------------------------------------------------------

@njit(cache=True)
def _fire(trigger, rng, MI, ALT_PTR, ALT_DEST, GRD_PTR, GRD_ID, GRD_WANT, ACT_PTR, ACT_MID, ACT_ID, CTX, LEGSTATE,
          ERR, LEGOK, EPOCHS, EPM, SIXM, GOOD, GOODSEL, DIG, LEGOPT, TARGETS, NTARGETS, LIFT, VIOLATES, WEIGHTS, PF, PI,
          S, T, TU, FREE, META, EV, MARK, HIST, BUF_W, BUF_Q, SCRATCH, R, RF):
    """The first alternative of ``trigger`` from the current state whose guards pass (they exclude each
    other, fggrl.runtime.machines), its actions in the order of the transitions library: the machine's
    before_state_change and the transition's before, the states left, the states entered, its after."""
    leaf = CTX[C_LEAF]
    cell = leaf * MI[MI_N_TRIGGERS] + trigger
    for alt in range(ALT_PTR[cell], ALT_PTR[cell + 1]):
        passes = True
        for j in range(GRD_PTR[alt], GRD_PTR[alt + 1]):
            if _guard(GRD_ID[j], CTX, GOOD, PI) != (GRD_WANT[j] == 1):
                passes = False
                break
        if not passes:
            continue
        for j in range(ACT_PTR[alt], ACT_PTR[alt + 1]):
            if j == ACT_MID[alt]:
                CTX[C_LEAF] = ALT_DEST[alt]
            if not _act(ACT_ID[j], rng, CTX, LEGSTATE, ERR, LEGOK, EPOCHS, EPM, SIXM, GOOD, GOODSEL, DIG, LEGOPT,
                        TARGETS, NTARGETS, LIFT, VIOLATES, WEIGHTS, PF, PI, S, T, TU, FREE, META, EV, MARK, HIST, BUF_W,
                        BUF_Q, SCRATCH, R, RF):
                if ERR[X_CODE] == 0:  # only a record that does not fit says nothing itself
                    ERR[X_CODE] = E_FULL
                ERR[X_LEAF] = CTX[C_LEAF]
                return False
        CTX[C_LEAF] = ALT_DEST[alt]
        return True
    ERR[X_CODE], ERR[X_LEAF], ERR[X_TRIGGER], ERR[X_STEP] = E_STUCK, leaf, trigger, CTX[C_STEP]
    return False


@njit(cache=True)
def run_episode(rng, MI, AUTO, ALT_PTR, ALT_DEST, GRD_PTR, GRD_ID, GRD_WANT, ACT_PTR, ACT_MID, ACT_ID, LEGOK,
                EPOCHS, EPM, SIXM, GOOD, GOODSEL, DIG, LEGOPT, TARGETS, NTARGETS, LIFT, VIOLATES, WEIGHTS, PF, PI,
                S, T, TU, FREE, META, EV, MARK, HIST, BUF_W, BUF_Q, SCRATCH, R, RF, CTX, LEGSTATE, ERR):
    """One episode into the record arrays R, RF; the number of records, or -1 (ERR says why)."""
    # a fresh table: forget the previous episode's sources, free every slot
    p = META[k.OUT_HEAD]
    while p >= 0:
        S[p, k.COUNT] = 0
        p = S[p, k.NEXT]
    cap = FREE.shape[0]
    for j in range(cap):
        FREE[j] = cap - 1 - j
    META[k.OUT_HEAD], META[k.OUT_TAIL], META[k.N_SOURCES], META[k.N_TRANS] = -1, -1, 0, 0
    META[k.FREE_TOP], META[k.H_LEN], META[k.H_START] = cap, 0, 0
    for j in range(CTX.shape[0]):
        CTX[j] = 0
    for j in range(ERR.shape[0]):
        ERR[j] = 0
    CTX[C_LEAF], CTX[C_P], CTX[C_VCMD], CTX[C_Q], CTX[C_EPOCH] = MI[MI_INITIAL], PI[k.I_INITIAL], -1, k.NONE, 0
    CTX[C_STEP] = 1  # the step the runtime's messages name until the first step is taken
    for i in range(LEGS):
        LEGSTATE[i] = MI[MI_LEG_INITIAL]

    n_steps, max_events = PI[k.I_N_STEPS], PI[k.I_MAX_EVENTS]
    if not _fire(MI[MI_START], rng, MI, ALT_PTR, ALT_DEST, GRD_PTR, GRD_ID, GRD_WANT, ACT_PTR, ACT_MID, ACT_ID, CTX,
                 LEGSTATE, ERR, LEGOK, EPOCHS, EPM, SIXM, GOOD, GOODSEL, DIG, LEGOPT, TARGETS, NTARGETS, LIFT,
                 VIOLATES, WEIGHTS, PF, PI, S, T, TU, FREE, META, EV, MARK, HIST, BUF_W, BUF_Q, SCRATCH, R, RF):
        return -1
    n_epochs = EPOCHS.shape[0]
    for e in range(n_epochs):  # fggrl.runtime.runner.run_episode: an epoch's commands, then its steps
        first, last_step = EPOCHS[e, 0], EPOCHS[e, 1]
        if first > n_steps:
            break
        last = n_steps if e == n_epochs - 1 else min(last_step, n_steps)
        CTX[C_EPOCH] = e
        if not _fire(MI[MI_EPOCH], rng, MI, ALT_PTR, ALT_DEST, GRD_PTR, GRD_ID, GRD_WANT, ACT_PTR, ACT_MID, ACT_ID,
                     CTX, LEGSTATE, ERR, LEGOK, EPOCHS, EPM, SIXM, GOOD, GOODSEL, DIG, LEGOPT, TARGETS, NTARGETS, LIFT,
                     VIOLATES, WEIGHTS, PF, PI, S, T, TU, FREE, META, EV, MARK, HIST, BUF_W, BUF_Q, SCRATCH, R, RF):
            return -1
        for step in range(first, last + 1):
            CTX[C_STEP] = step
            trigger = MI[MI_STEP]
            events = 0
            while trigger >= 0:  # the step, then each automatic trigger until the machine waits again
                if events == max_events:
                    ERR[X_CODE], ERR[X_LEAF], ERR[X_TRIGGER], ERR[X_STEP] = E_LIVELOCK, CTX[C_LEAF], trigger, step
                    return -1
                events += 1
                if not _fire(trigger, rng, MI, ALT_PTR, ALT_DEST, GRD_PTR, GRD_ID, GRD_WANT, ACT_PTR, ACT_MID, ACT_ID,
                             CTX, LEGSTATE, ERR, LEGOK, EPOCHS, EPM, SIXM, GOOD, GOODSEL, DIG, LEGOPT, TARGETS,
                             NTARGETS, LIFT, VIOLATES, WEIGHTS, PF, PI, S, T, TU, FREE, META, EV, MARK, HIST, BUF_W, BUF_Q,
                             SCRATCH, R, RF):
                    return -1
                trigger = AUTO[CTX[C_LEAF]]
    if not _fire(MI[MI_FINISH], rng, MI, ALT_PTR, ALT_DEST, GRD_PTR, GRD_ID, GRD_WANT, ACT_PTR, ACT_MID, ACT_ID, CTX,
                 LEGSTATE, ERR, LEGOK, EPOCHS, EPM, SIXM, GOOD, GOODSEL, DIG, LEGOPT, TARGETS, NTARGETS, LIFT,
                 VIOLATES, WEIGHTS, PF, PI, S, T, TU, FREE, META, EV, MARK, HIST, BUF_W, BUF_Q, SCRATCH, R, RF):
        return -1
    return CTX[C_ROW]
