"""The compiled form of an episode's judging and summary (numba): the second form of section 6's
success criteria (fggrl.episode.epoch_succeeded, the reference) and of fggrl.batch.summary.

It reads the record arrays the interpreter wrote (fggrl.kernel.interpreter: one row per step, row = step - 1)
instead of StepRecords, so a study never builds the records it only judges.
tests/test_kernel_differential.py proves it gives the reference's EpisodeSummary under every reading.

Import through fggrl.kernel.run (it points numba's cache at the user's cache directory first).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from fggrl.kernel.rules import R_ATTEMPTS, R_FALLS, R_FIVE, R_NEXT, R_SOURCE, R_STATE, R_V, R_VCMD, SRC_RESET

EPS = 1e-9  # fggrl.model.geometry.EPS: a margin of 6 cm computed as 5.999... still counts as 6 (inclusive)
# C: int64[criteria, N_C], one row per epoch with a success criterion; C_INCLUSIVE: readings.success_bound,
# C_WALKED: readings.judged_steps
C_FIRST, C_LAST, C_KIND, C_LAST_STEPS, C_MODE, C_INCLUSIVE, C_WALKED = range(7)
N_C = 7
KIND_MARGIN, KIND_FIVE = 0, 1  # section 6: "margin-above" (A, C), five-legged (E)
MARGIN_EVERY, MARGIN_MEAN = 0, 1  # readings.success_margin
FIVE_FIRST_ATTEMPT, FIVE_NO_FALL, FIVE_NO_RESET = 0, 1, 2  # readings.five_legged_success
# O: int64[criteria, 10], what the summary keeps of each; -1 where the reference has None
(O_SUCCESS, O_FALLS, O_RESETS, O_TAIL_FALLS, O_TAIL_RESETS, O_TAIL_SIX, O_CYCLE_STEP, O_CYCLE_ROW, O_CYCLE_K,
 O_CLEAN_RUN_STEP) = range(10)
N_OUT = 10


@njit(cache=True, inline="always")
def _walked(R, i):  # fggrl.episode.walked: not a reset to the initialisation state
    return R[i, R_SOURCE] != SRC_RESET


@njit(cache=True, inline="always")
def _clean(R, i):  # fggrl.batch.summary._clean: a first-attempt five-legged step, walked
    return R[i, R_FIVE] == 1 and R[i, R_ATTEMPTS] == 1 and R[i, R_SOURCE] != SRC_RESET


@njit(cache=True, inline="always")
def _above(m, margin_cm, inclusive):  # section 6's "larger than 6 cm", or its inclusive reading
    return m >= margin_cm - EPS if inclusive else m > margin_cm


@njit(cache=True)
def _succeeded(R, RF, lo, hi, kind, mode, n, margin_cm, inclusive, walked_only, rows):
    """fggrl.episode.epoch_succeeded over the epoch's rows lo .. hi - 1; ``rows`` is room for the judged ones."""
    m = 0
    if walked_only:  # the last n steps walked at the commanded speed (no reset, no slowed step)
        i = hi - 1
        while i >= lo and m < n:
            if _walked(R, i) and R[i, R_V] == R[i, R_VCMD]:
                rows[n - 1 - m] = i
                m += 1
            i -= 1
    else:
        for i in range(max(lo, hi - n), hi):
            rows[m] = i
            m += 1
    if m < n:
        return False
    if kind == KIND_MARGIN:
        total = 0.0
        for j in range(n):
            i = rows[j]
            if not _walked(R, i) or R[i, R_FALLS] != 0 or RF[i, 0] != RF[i, 0]:
                return False
            if mode == MARGIN_EVERY and not _above(RF[i, 0], margin_cm, inclusive):
                return False
            total += RF[i, 0]  # in record order, as the reference's sum()
        return mode == MARGIN_EVERY or _above(total / n, margin_cm, inclusive)
    for j in range(n):
        i = rows[j]
        if mode == FIVE_NO_FALL:
            ok = _walked(R, i) and R[i, R_FALLS] == 0
        elif mode == FIVE_NO_RESET:
            ok = _walked(R, i)
        else:
            ok = _clean(R, i)
        if not ok:
            return False
    return True


@njit(cache=True)
def _cycle(R, lo, hi, out):
    """fggrl.batch.summary.cycle_start: the row where a repeated cycle of states starts and lasts to the
    epoch's end, and its length k (out[O_CYCLE_ROW], out[O_CYCLE_K]; -1 when there is none)."""
    c = hi
    while c > lo and _clean(R, c - 1):
        c -= 1
    out[O_CYCLE_ROW], out[O_CYCLE_K] = -1, -1
    if c == hi:
        return
    m = hi - c + 1  # the states P(c), ..., P(hi - 1) and the last record's next state
    states = np.empty(m, dtype=np.int64)
    for j in range(m - 1):
        states[j] = R[c + j, R_STATE]
    states[m - 1] = R[hi - 1, R_NEXT]
    best_s = -1
    for k in range(1, m // 2 + 1):
        t = m - k - 1
        while t >= 0 and states[t] == states[t + k]:
            t -= 1
        s = t + 1
        if m - s >= 2 * k and (best_s < 0 or s < best_s):
            best_s, out[O_CYCLE_K] = s, k
    if best_s >= 0:
        out[O_CYCLE_ROW] = c + best_s


@njit(cache=True)
def summarize(R, RF, n_rows, C, CM, O, OF):
    """fggrl.batch.summary.summarize over the record arrays: per criterion, O (success and the counts,
    -1 for None) and OF (the mean margin of a margin epoch's judged steps, NaN for None)."""
    for c in range(C.shape[0]):
        first, last, kind, n = C[c, C_FIRST], C[c, C_LAST], C[c, C_KIND], C[c, C_LAST_STEPS]
        lo, hi = min(first - 1, n_rows), min(last, n_rows)  # the epoch's rows (row = step - 1)
        out = O[c]
        out[:] = 0
        out[O_CYCLE_STEP] = out[O_CYCLE_ROW] = out[O_CYCLE_K] = out[O_CLEAN_RUN_STEP] = -1
        out[O_SUCCESS] = _succeeded(R, RF, lo, hi, kind, C[c, C_MODE], n, CM[c], C[c, C_INCLUSIVE],
                                    C[c, C_WALKED], np.empty(n, dtype=np.int64))
        a = max(lo, hi - n)  # the judged last steps (fewer when the epoch was cut short)
        if kind == KIND_MARGIN:
            total = 0.0
            for i in range(a, hi):
                total += RF[i, 0]  # NaN (a side without support) makes the mean None
            OF[c] = total / (hi - a) if hi > a else np.nan
            continue
        OF[c] = np.nan
        run = 0
        for i in range(lo, hi):
            out[O_FALLS] += R[i, R_FALLS]
            reset = R[i, R_SOURCE] == SRC_RESET
            out[O_RESETS] += reset
            if i >= a:
                out[O_TAIL_FALLS] += R[i, R_FALLS]
                out[O_TAIL_RESETS] += reset
                out[O_TAIL_SIX] += R[i, R_FIVE] == 0
            run = run + 1 if _clean(R, i) else 0
            if run == n and out[O_CLEAN_RUN_STEP] < 0:  # fggrl.batch.summary.clean_run_start
                out[O_CLEAN_RUN_STEP] = i - n + 1 - lo + 1
        _cycle(R, lo, hi, out)
        if out[O_CYCLE_ROW] >= 0:
            out[O_CYCLE_STEP] = out[O_CYCLE_ROW] - lo + 1
