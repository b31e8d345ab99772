"""The rules of the paper, compiled (numba): free state generation (section 3.2), the utility table
(section 4.1: Eqs. 2-3, evaporation, elimination), selection (section 4.2, Eq. 4; section 5 Step 1)
and the rewards (Eqs. 1 and 5), over flat arrays. The machine interpreter (fggrl.kernel.interpreter)
calls them from the guards and actions of a compiled machine; they draw the uniforms in the order
docs/kernel.md states. The event-driven supervisor calls them too (fggrl.kernel.learner), so each has one
production form; tests/reference.py states them in readable Python, the oracle of
tests/test_kernel_differential.py.

The utility table is kept as Python dicts keep it: the sources in the order their dict was created,
each source's transitions in the order they were inserted (both doubly linked lists over flat
arrays), because that order decides sums of floats and which transition a uniform draws.

Import through fggrl.kernel (it points numba's cache at the user's cache directory first).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# --- the layout of the flat arrays (fggrl.kernel.arrays fills them) ----------------------------------
# S: int32[N_STATES, 5], per source state
HEAD, TAIL, COUNT, NEXT, PREV = 0, 1, 2, 3, 4
# T: int32[capacity, 4], per transition slot
T_DST, T_NEXT, T_PREV, T_SRC = 0, 1, 2, 3
# META: int64[N_META]; EV_LEN and LOGGING belong to the event buffer below
OUT_HEAD, OUT_TAIL, N_SOURCES, N_TRANS, FREE_TOP, STAMP, H_LEN, H_START, EV_LEN, LOGGING = range(10)
N_META = 10
# PF: float64 parameters
(F_INITIAL, F_EVAPORATION, F_MIN_TRANSITION, F_MIN_STATE_SUM, F_MIN_U, F_MAX_U, F_SLOWDOWN, F_STABLE,
 F_GIVE_UP, F_MSP, F_MSP5, F_RESTORE, F_NOMINAL, F_MIN_MARGIN, F_ROBOT_MIN_MARGIN, F_BLEND_WEIGHT) = range(16)
N_PF = 16
# PI: int64 parameters; readings as the codes of fggrl.kernel.arrays
(I_HISTORY, I_ATTEMPTS, I_FIVE_SPEED, I_EVAP, I_EVAP_BEFORE, I_INIT_BEFORE, I_NEG_SCALE, I_PU, I_GREEDY,
 I_TARGETS6, I_TARGETS5, I_INCOMING6, I_INCOMING5, I_OWN6, I_OWN5, I_FROM_INITIAL, I_FALL_REWARD,
 I_CLEAR_AT_RESET, I_N_STEPS, I_INITIAL, I_BLENDED, I_EVERY_LEGAL, I_MAX_EVENTS, I_FSG_VIOLATING, I_SLOW_MARGIN,
 I_SLOW_TABLE) = range(26)
N_PI = 26
EVAP_ALL, EVAP_ALL_BUT_TAKEN, EVAP_ALL_BUT_REWARDED, EVAP_NONE = 0, 1, 2, 3
SCALE_ONE_MINUS_U, SCALE_U, SCALE_NONE = 0, 1, 2
PU_MEAN, PU_SUM_CAPPED, PU_MAX = 0, 1, 2
# the source column of a record (fggrl.episode.SOURCES, in order)
SRC_TRANSITION, SRC_STATE, SRC_FSG, SRC_RESET = 0, 1, 2, 3
# R: int32[n_steps, 11] record columns; RF: float64[n_steps, 2] (margin, reward)
(R_STEP, R_EPOCH, R_FIVE, R_STATE, R_NEXT, R_VCMD, R_V, R_SOURCE, R_ATTEMPTS, R_FALLS, R_NMEM, R_NTRANS) = range(12)
NONE, REFUSED = -1, -2  # no candidate; a recalled transition that does not fit the speed
NOT_GOOD = -3  # free state generation asked to start from a state that is -1 or -2 at its speed
# EV: float64[capacity, 8], what the rules did, for the event-driven runtime's log (written only while
# META[LOGGING]): kind, then a, b, c (states, a count or a code), then four values
(EV_EVAPORATE, EV_INITIALISE, EV_REWARD, EV_REMOVE_TRANSITION, EV_REMOVE_STATE, EV_CLEAR_HISTORY, EV_RECALLED,
 EV_STATE_DRAWN, EV_STATE_DECLINED, EV_GENERATED, EV_LEGAL_DRAWN) = range(11)
REASON_FALL, REASON_BELOW_MIN = 0, 1  # why a transition was removed
LEGS = 6


class NotGood(ValueError):
    """Free state generation was asked to start from a state that is -1 or -2 at that speed (section 3.2)."""


W = np.array([6 ** (LEGS - 1 - i) for i in range(LEGS)], dtype=np.int64)


# --- the utility table: dicts in insertion order, over flat arrays ---------------------------------

@njit(cache=True, inline="always")
def _emit(EV, META, kind, a, b, c, x0, x1, x2, x3):
    """One event for the log (the runtime drains EV after each call). Every call site asks META[LOGGING]
    first: a study never passes the arrays (numba counts the references of each array a call passes)."""
    i = META[EV_LEN]
    if i < EV.shape[0]:
        EV[i, 0], EV[i, 1], EV[i, 2], EV[i, 3] = kind, a, b, c
        EV[i, 4], EV[i, 5], EV[i, 6], EV[i, 7] = x0, x1, x2, x3
    META[EV_LEN] = i + 1


@njit(cache=True, inline="always")
def _find(S, T, p, q):
    k = S[p, HEAD] if S[p, COUNT] > 0 else -1
    while k >= 0:
        if T[k, T_DST] == q:
            return k
        k = T[k, T_NEXT]
    return -1


@njit(cache=True, inline="always")
def _unlink_source(S, META, p):
    a, b = S[p, PREV], S[p, NEXT]
    if a >= 0:
        S[a, NEXT] = b
    else:
        META[OUT_HEAD] = b
    if b >= 0:
        S[b, PREV] = a
    else:
        META[OUT_TAIL] = a
    META[N_SOURCES] -= 1


@njit(cache=True, inline="always")
def _add(S, T, TU, FREE, META, p, q, u):
    """d[q] = u for a q not in out[p] (out[p] created, at the end of out, when missing)."""
    META[FREE_TOP] -= 1
    k = FREE[META[FREE_TOP]]
    T[k, T_DST], T[k, T_SRC], T[k, T_NEXT] = q, p, -1
    TU[k] = u
    if S[p, COUNT] == 0:
        S[p, HEAD] = k
        T[k, T_PREV] = -1
        last = META[OUT_TAIL]
        S[p, PREV], S[p, NEXT] = last, -1
        if last >= 0:
            S[last, NEXT] = p
        else:
            META[OUT_HEAD] = p
        META[OUT_TAIL] = p
        META[N_SOURCES] += 1
    else:
        t = S[p, TAIL]
        T[t, T_NEXT] = k
        T[k, T_PREV] = t
    S[p, TAIL] = k
    S[p, COUNT] += 1
    META[N_TRANS] += 1


@njit(cache=True, inline="always")
def _remove_slot(S, T, FREE, META, k):
    """d.pop(q); out.pop(p) when d is left empty."""
    p, a, b = T[k, T_SRC], T[k, T_PREV], T[k, T_NEXT]
    if a >= 0:
        T[a, T_NEXT] = b
    else:
        S[p, HEAD] = b
    if b >= 0:
        T[b, T_PREV] = a
    else:
        S[p, TAIL] = a
    FREE[META[FREE_TOP]] = k
    META[FREE_TOP] += 1
    META[N_TRANS] -= 1
    S[p, COUNT] -= 1
    if S[p, COUNT] == 0:
        _unlink_source(S, META, p)


@njit(cache=True, inline="always")
def _remove_state(S, T, FREE, META, p):
    k = S[p, HEAD]
    while k >= 0:
        FREE[META[FREE_TOP]] = k
        META[FREE_TOP] += 1
        k = T[k, T_NEXT]
    META[N_TRANS] -= S[p, COUNT]
    S[p, COUNT] = 0
    _unlink_source(S, META, p)


@njit(cache=True, inline="always")
def _remove_transition(S, T, TU, FREE, META, EV, p, q):
    """A failed transition removed at once (section 5, Step 3)."""
    k = _find(S, T, p, q)
    if k >= 0:
        if META[LOGGING]:
            _emit(EV, META, EV_REMOVE_TRANSITION, p, q, REASON_FALL, TU[k], 0.0, 0.0, 0.0)
        _remove_slot(S, T, FREE, META, k)


@njit(cache=True, inline="always")
def _in_history(HIST, META, n, p, q):
    for j in range(META[H_LEN]):
        i = (META[H_START] + j) % n
        if HIST[i, 0] == p and HIST[i, 1] == q:
            return True
    return False


@njit(cache=True, inline="always")
def _evaporate(S, T, TU, META, EV, HIST, PF, PI, tp, tq):
    """Section 4.1: every utility times 0.9, but those the evaporation reading keeps."""
    mode, f, n = PI[I_EVAP], PF[F_EVAPORATION], PI[I_HISTORY]
    if mode == EVAP_NONE:
        return
    p = META[OUT_HEAD]
    while p >= 0:
        k = S[p, HEAD]
        while k >= 0:
            q = T[k, T_DST]
            if mode == EVAP_ALL_BUT_TAKEN and tp >= 0 and p == tp and q == tq:
                pass
            elif mode == EVAP_ALL_BUT_REWARDED and _in_history(HIST, META, n, p, q):
                pass
            else:
                TU[k] *= f
            k = T[k, T_NEXT]
        p = S[p, NEXT]
    if META[LOGGING]:
        _emit(EV, META, EV_EVAPORATE, -1, -1, 0, f, 0.0, 0.0, 0.0)


@njit(cache=True, inline="always")
def _distribute(S, T, TU, META, EV, HIST, WEIGHTS, PF, PI, reward):
    """Eq. (3) over the history, oldest first; a removed transition is skipped."""
    n, h = PI[I_HISTORY], META[H_LEN]
    lo, hi = PF[F_MIN_U], PF[F_MAX_U]
    scale = SCALE_ONE_MINUS_U if reward >= 0 else PI[I_NEG_SCALE]
    for j in range(h):
        i = (META[H_START] + j) % n
        k = _find(S, T, HIST[i, 0], HIST[i, 1])
        if k < 0:
            continue
        w, u = WEIGHTS[n - h + j], TU[k]
        if scale == SCALE_ONE_MINUS_U:
            new = u + w * reward * (1.0 - u)
        elif scale == SCALE_U:
            new = u + w * reward * u
        else:
            new = u + w * reward
        if new < lo:
            new = lo
        elif new > hi:
            new = hi
        TU[k] = new
        if META[LOGGING]:
            _emit(EV, META, EV_REWARD, HIST[i, 0], HIST[i, 1], 0, u, new, reward, w)


@njit(cache=True, inline="always")
def _eliminate(S, T, TU, FREE, META, EV, PF, initial, BUF_Q, BUF_W):
    """Utility elimination (< 0.02), then memorized state elimination (sum < 0.1), sparing P_i. The log
    says each transition removed as it goes, then each state removed (BUF_Q, BUF_W hold them meanwhile)."""
    lo_t, lo_s = PF[F_MIN_TRANSITION], PF[F_MIN_STATE_SUM]
    dead = 0
    p = META[OUT_HEAD]
    while p >= 0:
        nxt = S[p, NEXT]
        total = 0.0  # the utilities kept, in order
        k = S[p, HEAD]
        while k >= 0:
            kn = T[k, T_NEXT]
            if TU[k] >= lo_t:
                total += TU[k]
            else:
                if META[LOGGING]:
                    _emit(EV, META, EV_REMOVE_TRANSITION, p, T[k, T_DST], REASON_BELOW_MIN, TU[k], 0.0, 0.0, 0.0)
                if S[p, COUNT] == 1:  # its last transition: the state goes with it, unsaid
                    _remove_state(S, T, FREE, META, p)
                    break
                _remove_slot(S, T, FREE, META, k)
            k = kn
        if S[p, COUNT] > 0 and p != initial and total < lo_s:
            _remove_state(S, T, FREE, META, p)
            if META[LOGGING]:
                BUF_Q[dead], BUF_W[dead] = p, total
                dead += 1
        p = nxt
    for j in range(dead):
        if META[LOGGING]:
            _emit(EV, META, EV_REMOVE_STATE, BUF_Q[j], -1, 0, BUF_W[j], 0.0, 0.0, 0.0)


@njit(cache=True, inline="always")
def _end_of_iteration(S, T, TU, FREE, META, EV, HIST, WEIGHTS, PF, PI, BUF_Q, BUF_W, tp, tq, reward, reset):
    """One iteration's update in the order of docs/design.md section 4: evaporate, initialise the transition
    just taken (Eq. 2), distribute the reward over the last transitions (Eq. 3), eliminate; a reset then
    clears the history. ``tp < 0`` when no transition was taken."""
    n = PI[I_HISTORY]
    if tp >= 0:
        if META[H_LEN] < n:
            i = (META[H_START] + META[H_LEN]) % n
            META[H_LEN] += 1
        else:
            i = META[H_START]
            META[H_START] = (META[H_START] + 1) % n
        HIST[i, 0], HIST[i, 1] = tp, tq
    if PI[I_EVAP_BEFORE]:
        _evaporate(S, T, TU, META, EV, HIST, PF, PI, tp, tq)
    if tp >= 0 and PI[I_INIT_BEFORE] and _find(S, T, tp, tq) < 0:
        _add(S, T, TU, FREE, META, tp, tq, PF[F_INITIAL])
        if META[LOGGING]:
            _emit(EV, META, EV_INITIALISE, tp, tq, 0, 0.0, PF[F_INITIAL], 0.0, 0.0)
    _distribute(S, T, TU, META, EV, HIST, WEIGHTS, PF, PI, reward)
    if tp >= 0 and not PI[I_INIT_BEFORE] and _find(S, T, tp, tq) < 0:
        _add(S, T, TU, FREE, META, tp, tq, PF[F_INITIAL])
        if META[LOGGING]:
            _emit(EV, META, EV_INITIALISE, tp, tq, 0, 0.0, PF[F_INITIAL], 0.0, 0.0)
    if not PI[I_EVAP_BEFORE]:
        _evaporate(S, T, TU, META, EV, HIST, PF, PI, tp, tq)
    _eliminate(S, T, TU, FREE, META, EV, PF, PI[I_INITIAL], BUF_Q, BUF_W)
    if reset and PI[I_CLEAR_AT_RESET]:
        META[H_LEN] = 0
        META[H_START] = 0
        if META[LOGGING]:
            _emit(EV, META, EV_CLEAR_HISTORY, -1, -1, 0, 0.0, 0.0, 0.0, 0.0)


@njit(cache=True, inline="always")
def _n_memorized(S, T, META, MARK, PI, five):
    initial = PI[I_INITIAL]
    if PI[I_TARGETS5] if five else PI[I_TARGETS6]:
        META[STAMP] += 1
        stamp = META[STAMP]
        MARK[initial] = stamp
        count = 1
        p = META[OUT_HEAD]
        while p >= 0:
            k = S[p, HEAD]
            while k >= 0:
                q = T[k, T_DST]
                if MARK[q] != stamp:
                    MARK[q] = stamp
                    count += 1
                k = T[k, T_NEXT]
            p = S[p, NEXT]
        return count
    return META[N_SOURCES] + (1 if S[initial, COUNT] == 0 else 0)


# --- selection (section 4.2; section 5 Step 1) ------------------------------------------------------

@njit(cache=True, inline="always")
def _is_successor(DIG, LEGOPT, p, q, v):
    for i in range(LEGS):
        if not LEGOPT[v, DIG[p, i], DIG[q, i]]:
            return False
    return True


@njit(cache=True, inline="always")
def _choice(rng, weights, n, greedy):
    """fggrl.rng.Uniforms.choice_index (one uniform), or the first largest weight when greedy."""
    if greedy:
        best = 0
        for k in range(1, n):
            if weights[k] > weights[best]:
                best = k
        return best
    total = 0.0
    for k in range(n):
        total += weights[k]
    x = rng.random() * total
    acc = 0.0
    for k in range(n):
        acc += weights[k]
        if x < acc:
            return k
    return n - 1


@njit(cache=True, inline="always")
def _memorized_transition(rng, S, T, TU, META, EV, PI, GOOD, DIG, LEGOPT, BUF_W, BUF_Q, p, v, good_only):
    """Step 1.i / section 4.2: with probability p_u (Eq. 4) one of P's transitions, drawn by utility."""
    n = S[p, COUNT]
    if n == 0:
        return NONE
    k, j = S[p, HEAD], 0
    total, top = 0.0, -1.0
    while k >= 0:
        u = TU[k]
        BUF_W[j], BUF_Q[j] = u, T[k, T_DST]
        total += u
        if u > top:
            top = u
        j += 1
        k = T[k, T_NEXT]
    mode = PI[I_PU]
    if mode == PU_MEAN:
        pu = total / n
    elif mode == PU_SUM_CAPPED:
        pu = min(1.0, total)
    else:
        pu = top
    if not rng.random() < pu:
        return NONE
    j = _choice(rng, BUF_W, n, PI[I_GREEDY])
    q = BUF_Q[j]
    fits = _is_successor(DIG, LEGOPT, p, q, v) and ((not good_only) or GOOD[v, q] != 0)
    if META[LOGGING]:
        _emit(EV, META, EV_RECALLED, q, -1, 1 if fits else 0, 0.0, 0.0, 0.0, BUF_W[j])
    return q if fits else REFUSED


@njit(cache=True, inline="always")
def _state_weight(S, T, TU, META, q, incoming):
    total = 0.0
    if incoming:
        p = META[OUT_HEAD]
        while p >= 0:
            k = S[p, HEAD]
            while k >= 0:
                if T[k, T_DST] == q:
                    total += TU[k]
                    break
                k = T[k, T_NEXT]
            p = S[p, NEXT]
    else:
        k = S[q, HEAD] if S[q, COUNT] > 0 else -1
        while k >= 0:
            total += TU[k]
            k = T[k, T_NEXT]
    return total


@njit(cache=True, inline="always")
def _candidate(DIG, LEGOPT, GOOD, PI, p, q, v, five):
    """A memorized state q may be P's next: a legal successor at v, and on six legs good at v (section 4.2;
    any legal successor under the every-legal-successor ablation)."""
    return _is_successor(DIG, LEGOPT, p, q, v) and (five or PI[I_EVERY_LEGAL] or GOOD[v, q] != 0)


@njit(cache=True, inline="always")
def _memorized_state(rng, S, T, TU, META, EV, MARK, PI, GOOD, DIG, LEGOPT, BUF_W, BUF_Q, p, v, five, probability):
    """A memorized state that is a legal successor of P, drawn by its weight, with ``probability``."""
    initial = PI[I_INITIAL]
    targets = PI[I_TARGETS5] if five else PI[I_TARGETS6]
    own = PI[I_OWN5] if five else PI[I_OWN6]
    incoming = PI[I_INCOMING5] if five else PI[I_INCOMING6]
    META[STAMP] += 1
    stamp = META[STAMP]
    n = 0
    # the memorized states (each once), then those that are legal successors of P
    MARK[initial] = stamp
    if _candidate(DIG, LEGOPT, GOOD, PI, p, initial, v, five):
        BUF_Q[n] = initial
        n += 1
    s = META[OUT_HEAD]
    while s >= 0:
        if targets:
            k = S[s, HEAD]
            while k >= 0:
                q = T[k, T_DST]
                if MARK[q] != stamp:
                    MARK[q] = stamp
                    if _candidate(DIG, LEGOPT, GOOD, PI, p, q, v, five):
                        BUF_Q[n] = q
                        n += 1
                k = T[k, T_NEXT]
        elif MARK[s] != stamp:
            MARK[s] = stamp
            if _candidate(DIG, LEGOPT, GOOD, PI, p, s, v, five):
                BUF_Q[n] = s
                n += 1
        s = S[s, NEXT]
    if n == 0:
        return NONE
    for j in range(1, n):  # sorted by code, as Python's sorted(); in place, the candidates are few
        q, i = BUF_Q[j], j - 1
        while i >= 0 and BUF_Q[i] > q:
            BUF_Q[i + 1] = BUF_Q[i]
            i -= 1
        BUF_Q[i + 1] = q
    m = 0
    for j in range(n):
        q = BUF_Q[j]
        if not own and _find(S, T, p, q) >= 0:
            continue
        w = _state_weight(S, T, TU, META, q, incoming)
        if w > 0.0:
            BUF_Q[m], BUF_W[m] = q, w
            m += 1
    if m == 0:
        return NONE
    if not rng.random() < probability:
        if META[LOGGING]:
            _emit(EV, META, EV_STATE_DECLINED, -1, -1, m, 0.0, 0.0, 0.0, 0.0)
        return NONE
    j = _choice(rng, BUF_W, m, PI[I_GREEDY])
    if META[LOGGING]:
        _emit(EV, META, EV_STATE_DRAWN, BUF_Q[j], -1, m, 0.0, 0.0, 0.0, BUF_W[j])
    return BUF_Q[j]


@njit(cache=True, inline="always")
def _fsg(rng, META, EV, p, v, GOOD, DIG, TARGETS, NTARGETS, LIFT, VIOLATES, restore, SCRATCH, violating):
    """Free state generation (section 3.2, Steps 1-4), drawing in the order of docs/kernel.md. Reading
    ``violating`` (fsg_restore): Step 3 puts back only lifted legs with a lifted neighbour."""
    if not GOOD[v, p]:
        return NOT_GOOD
    base, p1, landing = SCRATCH[0], SCRATCH[1], SCRATCH[2]
    forced, n_land, base_code = 0, 0, 0
    for i in range(LEGS):
        s = DIG[p, i]
        if s == 0:
            base[i] = 0
            landing[n_land] = i
            n_land += 1
        elif s + v <= 5:
            base[i] = s + v
            base_code += (s + v) * W[i]
        else:
            base[i] = 0
            forced |= 1 << i
    n_targets = NTARGETS[v]
    cycles = 0
    while True:
        cycles += 1
        # Step 1: every leg that can support supports (landing legs at a random touchdown)
        code = base_code
        for i in range(LEGS):
            p1[i] = base[i]
        for j in range(n_land):
            i = landing[j]
            t = TARGETS[v, int(rng.random() * n_targets)]
            p1[i] = t
            code += t * W[i]
        # Step 2: lift every supporting leg of P' with the probability of its leg-state
        lifted = forced
        for i in range(LEGS):
            if not forced & (1 << i):
                if rng.random() < LIFT[p1[i]]:
                    lifted |= 1 << i
                    code -= p1[i] * W[i]
        # Step 3: restore lifted legs with probability 0.5, a pass at a time, until the rule of neighbourhood holds
        while VIOLATES[lifted]:
            restorable = lifted & ~forced
            if violating:  # a lifted leg beside a lifted leg on the circle 1-2-...-6-1
                restorable &= ((lifted << 1) | (lifted >> 5) | (lifted >> 1) | (lifted << 5)) & 63
            for i in range(LEGS):
                if restorable & (1 << i):
                    if rng.random() < restore:
                        lifted &= ~(1 << i)
                        code += p1[i] * W[i]
        # Step 4: reject -1 and -2 states
        if GOOD[v, code]:
            if META[LOGGING]:
                _emit(EV, META, EV_GENERATED, code, -1, cycles, 0.0, 0.0, 0.0, 0.0)
            return code


@njit(cache=True, inline="always")
def _fsg_every_legal(rng, META, EV, p, v, DIG, LEGOPT):
    """The ablation of section 3.2 (fggrl.agents.fggrl_agent.EveryLegalSuccessor): one uniform draws
    among every legal successor of P at v, in the order of their codes (leg 1 is the leading digit, so
    the product of each leg's options in increasing order is that order)."""
    n = 1
    for i in range(LEGS):
        c = 0
        for t in range(6):
            c += LEGOPT[v, DIG[p, i], t]
        n *= c
    k = min(int(rng.random() * n), n - 1)
    code, rest = 0, n
    for i in range(LEGS):
        c = 0
        for t in range(6):
            c += LEGOPT[v, DIG[p, i], t]
        rest //= c
        j = k // rest
        k -= j * rest
        for t in range(6):
            if LEGOPT[v, DIG[p, i], t]:
                if j == 0:
                    code += t * W[i]
                    break
                j -= 1
    if META[LOGGING]:
        _emit(EV, META, EV_LEGAL_DRAWN, code, -1, n, 0.0, 0.0, 0.0, 0.0)
    return code


@njit(cache=True, inline="always")
def _choose(rng, S, T, TU, META, EV, MARK, PF, PI, GOOD, DIG, LEGOPT, TARGETS, NTARGETS, LIFT, VIOLATES,
            BUF_W, BUF_Q, SCRATCH, p, v, five, slowing):
    """P* and where it came from (section 4.2 on six legs, 4.3 slowing down, section 5 Step 1 on five).
    Under the every-legal-successor ablation (I_EVERY_LEGAL) any legal successor is a candidate on six legs;
    under the reading slowdown_selection = "table" (I_SLOW_TABLE) a slowed step selects as section 4.2 does."""
    q, source = NONE, SRC_FSG
    slowing = slowing and not PI[I_SLOW_TABLE]
    if not slowing:  # section 4.3: a slowdown step never uses the table
        q = _memorized_transition(rng, S, T, TU, META, EV, PI, GOOD, DIG, LEGOPT, BUF_W, BUF_Q, p, v,
                                  not five and not PI[I_EVERY_LEGAL])
        if q >= 0:
            source = SRC_TRANSITION
        elif q == NONE or five:  # six legs: a recalled transition that does not fit v goes to FSG
            q = _memorized_state(rng, S, T, TU, META, EV, MARK, PI, GOOD, DIG, LEGOPT, BUF_W, BUF_Q, p, v, five,
                                 PF[F_MSP5] if five else PF[F_MSP])
            if q >= 0:
                source = SRC_STATE
    if q < 0:
        if PI[I_EVERY_LEGAL]:
            q = _fsg_every_legal(rng, META, EV, p, v, DIG, LEGOPT)
        else:
            q = _fsg(rng, META, EV, p, v, GOOD, DIG, TARGETS, NTARGETS, LIFT, VIOLATES, PF[F_RESTORE], SCRATCH,
                     PI[I_FSG_VIOLATING])
        source = SRC_FSG
    return q, source


# --- rewards (section 4.1, Eq. 1; section 5, Eq. 5) ---------------------------------------------------

@njit(cache=True)
def reward_eq1(margin, v_used, v_commanded, nominal, slowdown):
    """Eq. (1), fggrl.learning.reward_eq1: r_sm from the six-legged margin against the nominal 7 cm."""
    if v_used != v_commanded:
        return slowdown
    x = 2.0 / (1.0 + np.exp(nominal - margin))
    return x - 1.0 if margin >= nominal else x - 1.5


@njit(cache=True, inline="always")
def reward_six(margin, v_used, v_commanded, PF, PI):
    """Eq. (1) for a six-legged step; a slowed step (section 4.3) earns the third line, -1.5, or under the
    reading slowdown_reward = "margin" the first two, as a step at the commanded speed."""
    v = v_commanded if PI[I_SLOW_MARGIN] else v_used
    return reward_eq1(margin, v, v_commanded, PF[F_NOMINAL], PF[F_SLOWDOWN])


@njit(cache=True)
def blend(reward, margin, min_margin, nominal, weight):
    """Section 8's blend of a stood five-legged step's reward with the model's margin of P(n+1): the reward
    times (1 - w) + w * s, s the margin from the minimum (0) to the nominal margin (1), clipped to [-1, 1]
    (-1 without support on a side: a NaN margin)."""
    s = max(-1.0, min(1.0, (margin - min_margin) / (nominal - min_margin))) if margin == margin else -1.0
    return reward * ((1.0 - weight) + weight * s)


@njit(cache=True, inline="always")
def reward_stood_five(margin, PF, PI):
    """Eq. (5) for a stood five-legged step (1), or section 8's blend (the reading five_legged_reward)."""
    if PI[I_BLENDED]:
        return blend(PF[F_STABLE], margin, PF[F_ROBOT_MIN_MARGIN], PF[F_NOMINAL], PF[F_BLEND_WEIGHT])
    return PF[F_STABLE]
