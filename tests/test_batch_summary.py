"""When a five-legged cycle counts as established (fggrl.batch.summary), on hand-made records."""

from fggrl.batch.summary import clean_run_start, cycle_start
from fggrl.episode import StepRecord


def rec(step, state, nxt, attempts=1, source="memorized-transition", legs="five"):
    return StepRecord(0, step, "E", legs, state, nxt, 1, 1, source, 3.0, 1.0, attempts, attempts - 1, 3, 3)


def walk(states, start=1, **kw):
    return [rec(start + i, a, b, **kw) for i, (a, b) in enumerate(zip(states, states[1:]))]


def test_a_repeated_cycle_to_the_end_is_found_where_it_starts():
    records = walk([9, 8, 7, 1, 2, 3, 1, 2, 3, 1, 2, 3, 1])
    assert cycle_start(records) == (3, (1, 2, 3))
    assert records[3].state == 1


def test_the_cycle_is_rotated_to_its_smallest_state():
    assert cycle_start(walk([7, 5, 2, 9, 5, 2, 9, 5, 2, 9]))[1] == (2, 9, 5)


def test_a_retried_step_inside_the_tail_moves_the_start_after_it():
    records = walk([1, 2, 3] * 5 + [1])
    records[4] = rec(records[4].step, records[4].state, records[4].next, attempts=2)
    start, cyc = cycle_start(records)
    assert start == 5 and cyc == (1, 2, 3)


def test_no_cycle_without_two_full_periods_or_with_an_unclean_last_step():
    assert cycle_start(walk([1, 2, 3, 4, 5, 6, 7, 1, 2, 3, 4])) is None
    records = walk([1, 2, 1, 2, 1, 2])
    records[-1] = rec(records[-1].step, 2, 1, source="reset")
    assert cycle_start(records) is None


def test_clean_run_is_the_first_of_ten_first_attempt_five_legged_steps():
    records = walk(list(range(30)))
    records[3] = rec(4, 3, 4, attempts=3)
    assert clean_run_start(records, 10) == 4
    assert clean_run_start(walk(list(range(30)), legs="six"), 10) is None
