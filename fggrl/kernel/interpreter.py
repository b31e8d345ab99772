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
                                C_LEGS, C_Q, C_ROW, C_SOURCE, C_STEP, C_V, C_VCMD, E_FULL, E_LIVELOCK, E_MOVE_REFUSED,
                                E_NOT_GOOD, E_STUCK, G_ATTEMPTS_LEFT, G_GOOD_AT_COMMANDED_SPEED, G_HAS_CANDIDATE,
                                G_ON_FIVE_LEGS, G_STABLE, G_WALKING_ON_SIX_LEGS, M_LAND, M_LIFT, M_PLACE,
                                M_STAY, M_SUPPORT, MI_EPOCH, MI_FINISH, MI_INITIAL, MI_LEG_INITIAL, MI_N_TRIGGERS,
                                MI_START, MI_STEP, MODE_FIVE, MODE_SIX, X_CODE, X_FROM, X_LEAF, X_LEG, X_MOVE,
                                X_STEP, X_TO, X_TRIGGER, X_V)

LEGS = k.LEGS


# --- the episode -----------------------------------------------------------------------------------------

@njit(cache=True)
def run_episode(rng, MI, AUTO, ALT_PTR, ALT_DEST, GRD_PTR, GRD_ID, GRD_WANT, ACT_PTR, ACT_MID, ACT_ID, LEGOK,
                EPOCHS, EPM, SIXM, GOOD, DIG, LEGOPT, TARGETS, NTARGETS, LIFT, VIOLATES, WEIGHTS, PF, PI,
                S, T, TU, FREE, META, EV, MARK, HIST, BUF_W, BUF_Q, SCRATCH, R, RF, CTX):
    """One episode into the record arrays R, RF; the number of records, or -1 (CTX[X_CODE] says why)."""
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
    CTX[C_LEAF], CTX[C_P], CTX[C_VCMD], CTX[C_Q], CTX[C_EPOCH] = MI[MI_INITIAL], PI[k.I_INITIAL], -1, k.NONE, 0
    CTX[C_STEP] = 1  # the step the runtime's messages name until the first step is taken
    for i in range(LEGS):
        CTX[C_LEGS + i] = MI[MI_LEG_INITIAL]

    n_steps, max_events, n_triggers, n_epochs = PI[k.I_N_STEPS], PI[k.I_MAX_EVENTS], MI[MI_N_TRIGGERS], EPOCHS.shape[0]
    initial, five_speed, n_attempts, min_margin = PI[k.I_INITIAL], PI[k.I_FIVE_SPEED], PI[k.I_ATTEMPTS], PF[k.F_MIN_MARGIN]
    # fggrl.runtime.runner.run_episode's order: start; at each epoch its commands, then its steps, each step
    # with the automatic triggers it sets off until the machine waits again; finish
    trigger, e, step, last, events, in_step, finishing = MI[MI_START], -1, 0, 0, 0, False, False
    while True:
        # fire ``trigger``: the first alternative from the current state whose guards pass (they exclude each
        # other, fggrl.runtime.machines), its actions in the order of the transitions library: the machine's
        # before_state_change and the transition's before, the states left, the states entered, its after
        leaf = CTX[C_LEAF]
        cell = leaf * n_triggers + trigger
        fired = False
        for alt in range(ALT_PTR[cell], ALT_PTR[cell + 1]):
            passes = True
            for j in range(GRD_PTR[alt], GRD_PTR[alt + 1]):
                g = GRD_ID[j]  # the guard, fggrl.runtime.supervisor's of that name
                if g == G_ON_FIVE_LEGS:  # the robot has fallen once: the five-legged algorithm (section 5)
                    holds = CTX[C_FIVE] != 0
                elif g == G_GOOD_AT_COMMANDED_SPEED:  # P(n) is good at the commanded speed (section 4.3)
                    holds = GOOD[CTX[C_VCMD], CTX[C_P]] != 0
                elif g == G_HAS_CANDIDATE:
                    holds = CTX[C_Q] >= 0
                elif g == G_STABLE:  # the robot did not fall (section 5.1)
                    holds = CTX[C_FELL] == 0
                elif g == G_WALKING_ON_SIX_LEGS:
                    holds = CTX[C_MODE] == MODE_SIX
                elif g == G_ATTEMPTS_LEFT:  # section 5, Steps 4-5
                    holds = CTX[C_ATTEMPTS] < n_attempts
                else:
                    holds = False
                if holds != (GRD_WANT[j] == 1):
                    passes = False
                    break
            if not passes:
                continue
            for j in range(ACT_PTR[alt], ACT_PTR[alt + 1]):
                if j == ACT_MID[alt]:
                    CTX[C_LEAF] = ALT_DEST[alt]
                # the action ACT_ID[j], fggrl.runtime.supervisor's of that name (written out here, not called:
                # numba counts the references of every array a call passes, and an action runs ten times a step)
                a, ok, ce, place = ACT_ID[j], True, CTX[C_EPOCH], -1
                if a == A_START_ROBOT or a == A_STAND_UP_AT_P:  # set down at [1 1 1 1 1 1], or at P(n) (Step 3)
                    if a == A_START_ROBOT:
                        CTX[C_P] = initial
                    place = CTX[C_P]
                elif a == A_COMMAND_EPOCH:  # fggrl.specs.experiment.Epoch.speed_command
                    if not (EPOCHS[ce, 3] and not CTX[C_FIVE] and CTX[C_VCMD] >= 0):
                        CTX[C_VCMD] = EPOCHS[ce, 2]
                elif a == A_BEGIN_STEP:
                    CTX[C_ATTEMPTS], CTX[C_FALLS], CTX[C_Q] = 0, 0, k.NONE
                elif a == A_CHOOSE_AT_SPEED or a == A_CHOOSE_SLOWDOWN or a == A_CHOOSE_FIVE:
                    five, slowing = a == A_CHOOSE_FIVE, a == A_CHOOSE_SLOWDOWN
                    if five:  # section 5, Step 1 at the five-legged speed
                        CTX[C_MODE], CTX[C_V] = MODE_FIVE, five_speed
                        CTX[C_ATTEMPTS] += 1
                    else:  # section 4.2 at the commanded speed, or 4.3's slowdown at v = 1
                        CTX[C_MODE], CTX[C_V] = MODE_SIX, 1 if slowing else CTX[C_VCMD]
                    q, source = k._choose(rng, S, T, TU, META, EV, MARK, PF, PI, GOOD, DIG, LEGOPT, TARGETS, NTARGETS,
                                          LIFT, VIOLATES, BUF_W, BUF_Q, SCRATCH, CTX[C_P], CTX[C_V], five, slowing)
                    if q == k.NOT_GOOD and not five:
                        CTX[X_CODE], CTX[X_V], CTX[X_STEP] = E_NOT_GOOD, CTX[C_V], CTX[C_STEP]
                        ok = False
                    elif q == k.NOT_GOOD:  # nothing to generate from: give up at once
                        q, CTX[C_ATTEMPTS] = k.NONE, n_attempts
                    CTX[C_Q], CTX[C_SOURCE] = q, source
                elif a == A_COMMAND_TOUCHDOWN or a == A_COMMAND_LIFT or a == A_COMMAND_RETRACT:
                    p, q, v = CTX[C_P], CTX[C_Q], CTX[C_V]
                    for i in range(LEGS):  # each leg's move checked against the compiled leg machine
                        x, y = DIG[p, i], DIG[q, i]
                        move = -1
                        if a == A_COMMAND_TOUCHDOWN:  # landing legs touch down
                            if x == 0 and y != 0:
                                move = M_LAND
                        elif a == A_COMMAND_LIFT:  # lifting legs rise
                            if x != 0 and y == 0:
                                move = M_LIFT
                        elif x != 0 and y != 0:  # supporting legs retract v units together
                            move = M_SUPPORT
                        elif x == 0 and y == 0:  # lifted legs stay lifted
                            move = M_STAY
                        if move >= 0:
                            was = CTX[C_LEGS + i]
                            now = LEGOK[move, v, was, y]
                            if now < 0:
                                CTX[X_CODE], CTX[X_LEG], CTX[X_MOVE], CTX[X_FROM] = E_MOVE_REFUSED, i + 1, move, was
                                CTX[X_TO], CTX[X_V], CTX[X_STEP] = y, v, CTX[C_STEP]
                                ok = False
                                break
                            CTX[C_LEGS + i] = now
                elif a == A_EXECUTE:  # the simulated robot: stable when the margin with the failed legs >= 2 cm (5.1)
                    CTX[C_FELL] = 0 if EPM[ce, CTX[C_Q]] >= min_margin else 1  # (NaN: no support on a side, a fall)
                elif a == A_REWARD_SIX or a == A_REWARD_FIVE or a == A_GIVE_UP:  # reward, table update, record
                    p, q = CTX[C_P], CTX[C_Q]
                    if a == A_REWARD_SIX:  # Eq. (1) from the six-legged margin (the robot does not know a leg failed)
                        five, source = False, CTX[C_SOURCE]
                        r = k.reward_six(SIXM[q], CTX[C_V], CTX[C_VCMD], PF, PI)
                    elif a == A_REWARD_FIVE:  # Step 2: Eq. (5), or section 8's blend
                        five, source, r = True, CTX[C_SOURCE], k.reward_stood_five(EPM[ce, q], PF, PI)
                    else:  # Step 6: give up, reward -1.5 over the history, clear it, stand at [1 1 1 1 1 1]
                        CTX[C_V] = five_speed
                        five, source, r, p, q = True, k.SRC_RESET, PF[k.F_GIVE_UP], -1, initial
                    k._end_of_iteration(S, T, TU, FREE, META, EV, HIST, WEIGHTS, PF, PI, BUF_Q, BUF_W, p, q, r,
                                        a == A_GIVE_UP)
                    row = CTX[C_ROW]  # the step P(n) -> q recorded (Supervisor._step_to); q becomes P(n)
                    if row < R.shape[0]:
                        R[row, k.R_STEP], R[row, k.R_EPOCH], R[row, k.R_FIVE] = CTX[C_STEP], ce, 1 if five else 0
                        R[row, k.R_STATE], R[row, k.R_NEXT], R[row, k.R_VCMD] = CTX[C_P], q, CTX[C_VCMD]
                        R[row, k.R_V], R[row, k.R_SOURCE] = CTX[C_V], source
                        R[row, k.R_ATTEMPTS] = CTX[C_ATTEMPTS] if five else 1
                        R[row, k.R_FALLS] = CTX[C_FALLS] if five else 0
                        R[row, k.R_NMEM] = k._n_memorized(S, T, META, MARK, PI, five)
                        R[row, k.R_NTRANS] = META[k.N_TRANS]
                        RF[row, 0], RF[row, 1] = EPM[ce, q], r
                        CTX[C_ROW], CTX[C_P] = row + 1, q
                    else:  # a machine that records more than a step per step: the caller makes room
                        CTX[X_CODE], ok = E_FULL, False
                    if a == A_GIVE_UP:
                        place = initial
                elif a == A_NOTE_FALL:  # Step 3: the transition goes at once; the first fall: five-legged walking
                    if CTX[C_MODE] == MODE_SIX:
                        CTX[C_ATTEMPTS], CTX[C_FALLS] = 1, 1
                    else:
                        CTX[C_FALLS] += 1
                    k._remove_transition(S, T, TU, FREE, META, EV, CTX[C_P], CTX[C_Q])
                    if PI[k.I_FALL_REWARD]:
                        k._distribute(S, T, TU, META, EV, HIST, WEIGHTS, PF, PI, PF[k.F_GIVE_UP])
                    if not CTX[C_FIVE]:
                        CTX[C_FIVE], CTX[C_VCMD] = 1, EPOCHS[ce, 2]
                        if PI[k.I_FROM_INITIAL]:
                            CTX[C_ATTEMPTS] = n_attempts
                # report_transition, stay_down, stop_robot: the log's and the robot's, nothing to compute here
                if ok and place >= 0:  # the legs set down at ``place`` (the leg machine's "place")
                    for i in range(LEGS):
                        was = CTX[C_LEGS + i]
                        now = LEGOK[M_PLACE, 0, was, DIG[place, i]]
                        if now < 0:
                            CTX[X_CODE], CTX[X_LEG], CTX[X_MOVE], CTX[X_FROM] = E_MOVE_REFUSED, i + 1, M_PLACE, was
                            CTX[X_TO], CTX[X_V], CTX[X_STEP] = DIG[place, i], -1, CTX[C_STEP]
                            ok = False
                            break
                        CTX[C_LEGS + i] = now
                if not ok:
                    CTX[X_LEAF] = CTX[C_LEAF]
                    return -1
            CTX[C_LEAF] = ALT_DEST[alt]
            fired = True
            break
        if not fired:
            CTX[X_CODE], CTX[X_LEAF], CTX[X_TRIGGER], CTX[X_STEP] = E_STUCK, leaf, trigger, CTX[C_STEP]
            return -1
        # what fires next
        if finishing:
            return CTX[C_ROW]
        if in_step and AUTO[CTX[C_LEAF]] >= 0:
            trigger = AUTO[CTX[C_LEAF]]
            if events == max_events:
                CTX[X_CODE], CTX[X_LEAF], CTX[X_TRIGGER], CTX[X_STEP] = E_LIVELOCK, CTX[C_LEAF], trigger, step
                return -1
            events += 1
            continue
        in_step = False
        if step < last:  # the epoch's next step
            step += 1
            CTX[C_STEP], trigger, events, in_step = step, MI[MI_STEP], 1, True
            continue
        e += 1
        if e < n_epochs and EPOCHS[e, 0] <= n_steps:  # the next epoch's commands
            step, last = EPOCHS[e, 0] - 1, n_steps if e == n_epochs - 1 else min(EPOCHS[e, 1], n_steps)
            CTX[C_EPOCH], trigger = e, MI[MI_EPOCH]
            continue
        trigger, finishing = MI[MI_FINISH], True
