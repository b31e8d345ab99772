"""The rules of the paper on small hand-computed examples, one test per rule, named after it.

Each figure below is worked out by hand from the paper's text (section and equation in the test's
name), so that changing a rule (Eq. 4 scaled by 0.8, a broken reading of Eq. 3) fails a test that
says which rule broke, not only a golden digest.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from reference import run_episode
from fggrl.batch.overrides import setup_with
from fggrl.learning import INITIAL, eq3_weights, reward_eq1, reward_eq5
from reference import Selector, UtilityTable, p_u
from fggrl.model.state import encode
from fggrl.rng import Uniforms
from fggrl.specs.learning import (PU, Eq3Weight, Evaporation, NegativeRewardScale, Readings, load_learning)

L0 = load_learning()


def learning(**readings):
    return dataclasses.replace(L0, readings=dataclasses.replace(Readings(), **readings))


class Scripted:
    """A uniform stream that plays ``script`` first, then a seeded stream (for free state generation)."""

    choice_index = Uniforms.choice_index

    def __init__(self, *script: float):
        self.script, self.rest = list(script), np.random.default_rng(0)

    def __call__(self) -> float:
        return self.script.pop(0) if self.script else float(self.rest.random())

    def take(self, n: int) -> list[float]:
        return [self() for _ in range(n)]


# --- Eq. (1), section 4.1 -----------------------------------------------------------------------

@pytest.mark.parametrize("margin, want", [
    (7.0, 0.0),  # at the nominal margin: 2/(1+e^0) - 1
    (9.0, math.tanh(1.0)),  # 2/(1+e^-2) - 1 = tanh(1) = 0.7616
    (5.0, 2 / (1 + math.e ** 2) - 1.5),  # below the nominal: -1.2616
    (4.5, 2 / (1 + math.e ** 2.5) - 1.5),
])
def test_eq1_reward_from_the_margin_against_the_nominal_7_cm(margin, want):
    assert reward_eq1(margin, 2, 2, 7.0, -1.5) == pytest.approx(want, abs=1e-12)


def test_eq1_third_line_a_slowdown_step_gets_minus_1_5_whatever_the_margin():
    assert reward_eq1(12.0, 1, 4, 7.0, -1.5) == -1.5
    assert reward_eq1(3.0, 1, 3, 7.0, -1.5) == -1.5


def test_eq5_stable_step_1_and_give_up_minus_1_5():
    assert reward_eq5(True, L0) == 1.0
    assert reward_eq5(False, L0) == -1.5


# --- Eq. (2) and (3): initialisation and reward distribution -------------------------------------

A, B, C, D, E, F = (encode(s) for s in ([1, 2, 3, 4, 5, 1], [2, 3, 4, 5, 1, 2], [3, 4, 5, 1, 2, 3],
                                        [4, 5, 1, 2, 3, 4], [5, 1, 2, 3, 4, 5], [1, 3, 5, 1, 3, 5]))
CHAIN = [(A, B), (B, C), (C, D), (D, E), (E, F)]  # five distinct transitions, oldest first


@pytest.mark.parametrize("mode, want", [
    (Eq3Weight.NEWEST_FULL, [0.8 ** 4, 0.8 ** 3, 0.8 ** 2, 0.8, 1.0]),
    (Eq3Weight.AS_PRINTED, [0.8 ** -4, 0.8 ** -3, 0.8 ** -2, 0.8 ** -1, 1.0]),
    (Eq3Weight.ONE, [1.0] * 5),
])
def test_eq3_weights_over_a_history_of_five(mode, want):
    assert eq3_weights(learning(eq3_weight=mode)) == pytest.approx(want)
    # four transitions rewarded 0, then the fifth 0.5: u = 0.5 + w * 0.5 * (1 - 0.5), clipped to [0, 1]
    t = UtilityTable(learning(eq3_weight=mode, evaporation=Evaporation.NONE))
    for k, taken in enumerate(CHAIN):
        t.end_of_iteration(taken, 0.5 if k == 4 else 0.0)
    assert [t.out[p][q] for p, q in CHAIN] == pytest.approx([min(1.0, 0.5 + 0.25 * w) for w in want])


def test_eq2_a_new_transition_starts_at_0_5():
    t = UtilityTable(learning(evaporation=Evaporation.NONE))
    t.end_of_iteration((A, B), 0.0)
    assert t.out == {A: {B: 0.5}}


@pytest.mark.parametrize("scale, old, new", [
    (NegativeRewardScale.ONE_MINUS_U, 0.75 - 0.8 * 0.5 * 0.25, 0.5 - 0.5 * 0.5),  # as printed: (1 - u)
    (NegativeRewardScale.U, 0.75 - 0.8 * 0.5 * 0.75, 0.5 - 0.5 * 0.5),  # by u
    (NegativeRewardScale.NONE, 0.75 - 0.8 * 0.5, None),  # unscaled: 0.5 - 0.5 = 0 < 0.02, eliminated
])
def test_eq3_negative_reward_scaled_by_1_minus_u_by_u_or_unscaled(scale, old, new):
    t = UtilityTable(learning(negative_reward_scale=scale, evaporation=Evaporation.NONE))
    t.end_of_iteration((A, B), 0.5)  # a positive reward is scaled by (1 - u) under every reading
    assert t.out[A][B] == 0.75
    t.end_of_iteration((B, C), -0.5)  # history [A->B, B->C], weights [0.8, 1]
    assert t.out[A][B] == pytest.approx(old)
    assert t.out.get(B, {}).get(C) == (None if new is None else pytest.approx(new))


def test_eq3_utilities_stay_in_0_1():
    t = UtilityTable(learning(evaporation=Evaporation.NONE, eq3_weight=Eq3Weight.ONE,
                              negative_reward_scale=NegativeRewardScale.NONE))
    t.end_of_iteration((A, B), 5.0)
    assert t.out[A][B] == 1.0


# --- section 4.1: evaporation and elimination -----------------------------------------------------

def test_evaporation_discounts_every_utility_by_0_9():
    t = UtilityTable(L0)
    t.out = {A: {B: 0.5, C: 0.2}}
    t.end_of_iteration(None, 0.0)
    assert t.out == {A: {B: pytest.approx(0.45), C: pytest.approx(0.18)}}
    # then a new transition: evaporated before it is initialised (the default order), so it is 0.5
    t.end_of_iteration((C, D), 0.0)
    assert t.out[C][D] == 0.5 and t.out[A][B] == pytest.approx(0.405)


def test_evaporation_spares_the_transition_just_taken_under_all_but_taken():
    t = UtilityTable(learning(evaporation=Evaporation.ALL_BUT_TAKEN))
    t.out = {A: {B: 0.5, C: 0.2}}
    t.end_of_iteration((A, B), 0.0)
    assert t.out == {A: {B: 0.5, C: pytest.approx(0.18)}}


def test_a_state_left_alone_is_eliminated_when_its_sum_falls_below_0_1():
    # 0.5 * 0.9^15 = 0.103 survives, 0.5 * 0.9^16 = 0.093 < 0.1 does not
    t = UtilityTable(L0)
    t.out = {A: {B: 0.5}}
    for _ in range(15):
        t.end_of_iteration(None, 0.0)
    assert A in t.out
    t.end_of_iteration(None, 0.0)
    assert A not in t.out


def test_utility_elimination_0_02_and_state_elimination_0_1_and_the_protected_initial_state():
    t = UtilityTable(learning(evaporation=Evaporation.NONE))
    t.out = {A: {B: 0.5, C: 0.019},  # C is below 0.02: the transition goes, A stays
             D: {E: 0.05, F: 0.04},  # each above 0.02 but the sum 0.09 < 0.1: the state goes
             INITIAL: {E: 0.05}}  # below 0.1, but the initialisation state is never eliminated
    t.end_of_iteration(None, 0.0)
    assert t.out == {A: {B: 0.5}, INITIAL: {E: 0.05}}
    assert t.n_memorized_states() == 2


# --- Eq. (4) and section 4.2: selection ----------------------------------------------------------

@pytest.mark.parametrize("mode, want", [(PU.MEAN, 0.5), (PU.SUM_CAPPED, 1.0), (PU.MAX, 0.9)])
def test_eq4_p_u_in_each_mode(mode, want):
    assert p_u([0.2, 0.4, 0.9], mode) == pytest.approx(want)
    assert p_u([0.1, 0.3], mode) == pytest.approx({PU.MEAN: 0.2, PU.SUM_CAPPED: 0.4, PU.MAX: 0.3}[mode])


P = INITIAL  # [1 1 1 1 1 1]: at v = 1 each leg retracts to 2 or lifts to 0
TO = encode([2, 0, 2, 2, 0, 2])  # a legal successor of P at v = 1 (rule of neighbourhood holds)
MEM_1, MEM_2 = encode([0, 2, 2, 0, 2, 2]), encode([2, 2, 2, 2, 2, 2])  # memorized states, successors of P


def selector(setup, table_out, *script, **readings):
    L = dataclasses.replace(setup.learning, readings=dataclasses.replace(setup.learning.readings, **readings))
    table = UtilityTable(L)
    table.out = {p: dict(d) for p, d in table_out.items()}
    return Selector(setup.tables, L, table, Scripted(*script), setup.successor_sets)


@pytest.fixture(scope="module")
def setup():
    return setup_with()


def test_eq4_a_memorized_transition_is_realised_with_probability_p_u(setup):
    out = {P: {TO: 0.4, MEM_2: 0.2}}  # p_u = mean = 0.3
    assert selector(setup, out, 0.29, 0.0).five_legged(P) == (TO, "memorized-transition")
    q, source = selector(setup, out, 0.31, 0.0, 0.0).five_legged(P)
    assert source != "memorized-transition"
    # drawn in proportion to the utilities: x = u * 0.6 against 0.4 then 0.6
    assert selector(setup, out, 0.0, 0.70).five_legged(P) == (MEM_2, "memorized-transition")
    assert selector(setup, out, 0.0, 0.65).five_legged(P) == (TO, "memorized-transition")


def test_section_4_2_a_memorized_state_with_probability_0_5_else_free_state_generation(setup):
    out = {MEM_1: {A: 0.3}, MEM_2: {B: 0.6}}  # P has no transitions of its own
    sel = selector(setup, out, 0.49, 0.0)
    assert sel.six_legged(P, 1) == (MEM_1, "memorized-state")  # sorted by code: MEM_1 < MEM_2, x = 0 < 0.3
    assert selector(setup, out, 0.49, 0.5).six_legged(P, 1) == (MEM_2, "memorized-state")  # 0.45 >= 0.3
    assert selector(setup, out, 0.51).six_legged(P, 1)[1] == "fsg"


def test_section_4_2_own_transitions_are_not_memorized_state_candidates_on_six_legs(setup):
    out = {P: {MEM_2: 0.05}, MEM_1: {A: 0.3}, MEM_2: {B: 0.6}}
    # p_u = 0.05: not recalled; MEM_2 is P's own target, so only MEM_1 is a candidate on six legs
    assert selector(setup, out, 0.9, 0.0, 0.99).six_legged(P, 1) == (MEM_1, "memorized-state")
    # ... and on five legs (Step 1.ii "might or might not have been memorized") both are
    assert selector(setup, out, 0.9, 0.0, 0.99).five_legged(P) == (MEM_2, "memorized-state")


def test_section_4_2_a_recalled_transition_that_does_not_fit_the_speed_falls_back_to_fsg(setup):
    out = {P: {TO: 0.9}}  # TO is a successor at v = 1, not at v = 2 (1 + 2 = 3, never 2)
    q, source = selector(setup, out, 0.0, 0.0).six_legged(P, 2)
    assert source == "fsg" and q != TO


# --- section 5: the five-legged algorithm, Steps 1-6 ---------------------------------------------

def test_step_1_i_then_1_ii_with_probability_1_then_1_iii(setup):
    out = {P: {TO: 0.3}, MEM_1: {A: 0.2}, MEM_2: {B: 0.4}}
    # Step 1.i: 0.29 < p_u = 0.3, the one transition
    assert selector(setup, out, 0.29, 0.0).five_legged(P) == (TO, "memorized-transition")
    # Step 1.ii: candidates MEM_1 (0.2), MEM_2 (0.4) (TO is not a table key); probability 1, x = 0.2 * 0.6 < 0.2
    assert selector(setup, out, 0.5, 0.999, 0.2).five_legged(P) == (MEM_1, "memorized-state")
    assert selector(setup, out, 0.5, 0.999, 0.5).five_legged(P) == (MEM_2, "memorized-state")
    # Step 1.iii: nothing memorized fits: free state generation
    assert selector(setup, {A: {B: 0.5}}, 0.5).five_legged(P)[1] == "fsg"


@pytest.fixture(scope="module")
def five_legged_records(setup):
    return run_episode(setup, 3)


def test_steps_2_to_6_on_a_table1_episode(setup, five_legged_records):
    records = five_legged_records
    five = [r for r in records if r.legs == "five"]
    assert five, "epoch E walks on five legs"
    for r, nxt in zip(records, records[1:]):
        assert nxt.state == r.next
    for r in five:
        if r.source == "reset":  # Step 6: three failed attempts, -1.5, back to the initialisation state
            assert (r.next, r.reward) == (INITIAL, -1.5)
            assert r.attempts == 3
        else:  # Step 2: a stable step, reward 1; Steps 3-5: every failed attempt before it was a fall
            assert r.reward == 1.0 and r.margin >= 2.0
            assert r.falls == r.attempts - 1 and 1 <= r.attempts <= 3
    assert any(r.source == "reset" for r in five) and any(r.falls for r in five if r.source != "reset")


def test_step_3_a_fall_removes_the_failed_transition_at_once():
    t = UtilityTable(L0)
    t.out = {P: {TO: 0.5, MEM_1: 0.3}, MEM_1: {A: 0.2}}
    t.remove_transition(P, TO)
    assert t.out == {P: {MEM_1: 0.3}, MEM_1: {A: 0.2}}
    t.remove_transition(P, MEM_1)  # its last transition: the state goes with it
    assert t.out == {MEM_1: {A: 0.2}}


def test_section_4_3_slow_down_to_v_1_until_the_state_is_good_at_the_command(setup, five_legged_records):
    records = five_legged_records
    good = setup.tables.good_lookup
    six = [r for r in records if r.legs == "six"]
    assert any(r.v_used == 1 and r.v_commanded > 1 for r in six)
    for r in six:
        slowing = not good[r.v_commanded][r.state]
        assert r.v_used == (1 if slowing else r.v_commanded)
        if slowing:
            assert r.reward == -1.5 and r.source == "fsg"


def test_attempts_1_gives_up_at_the_first_fall(setup):
    one = setup_with({"learning.five_legged.attempts": 1})
    for r in run_episode(one, 3):
        if r.legs == "five":
            assert r.attempts == 1
            assert r.source == "reset" or r.falls == 0
