"""The success criteria of section 6 count only the steps the robot walked (fggrl.episode.epoch_succeeded)."""

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fggrl.episode import Setup, StepRecord, epoch_succeeded, walked, walked_without_falling
from fggrl.learning import INITIAL
from fggrl.model.state import encode
from fggrl.specs.learning import FiveLeggedSuccess, SuccessMargin

SETUP = Setup.load()
EPOCHS = {e.name: e for e in SETUP.experiment.epochs}
WALKED_STATE = encode((2, 0, 3, 2, 5, 4))


def learning(**readings):
    return dataclasses.replace(SETUP.learning, readings=dataclasses.replace(SETUP.learning.readings, **readings))


def record(step, epoch, *, source="memorized-transition", margin=13.0, falls=0, attempts=None, legs=None):
    five = epoch.deficient_legs != ()
    reset = source == "reset"
    return StepRecord(0, step, epoch.name, legs or ("five" if five else "six"), WALKED_STATE,
                      INITIAL if reset else WALKED_STATE, epoch.speed, epoch.speed, source, margin,
                      -1.5 if reset else 1.0, attempts or (3 if reset else falls + 1), falls, 2, 1)


def epoch_of(epoch, tail):
    """An epoch's records: clean 13 cm steps, then ``tail`` (a list of record keyword sets) at its end."""
    n = epoch.steps - len(tail)
    return ([record(epoch.first_step + i, epoch) for i in range(n)]
            + [record(epoch.first_step + n + i, epoch, **kw) for i, kw in enumerate(tail)])


READINGS_AC = [learning(success_margin=m) for m in (SuccessMargin.EVERY, SuccessMargin.MEAN)]
READINGS_E = [learning(five_legged_success=m) for m in
              (FiveLeggedSuccess.FIRST_ATTEMPT, FiveLeggedSuccess.NO_FALL, FiveLeggedSuccess.NO_RESET)]


@pytest.mark.parametrize("name", ["A", "C"])
@pytest.mark.parametrize("L", READINGS_AC, ids=["every", "mean"])
def test_a_margin_epoch_of_resets_at_13_cm_is_no_success(name, L):
    """The issue's robot that never stood up: every step a reset to [1 1 1 1 1 1], whose margin is 13 cm."""
    e = EPOCHS[name]
    assert epoch_succeeded(epoch_of(e, []), e, L)  # clean walking at 13 cm succeeds
    assert not epoch_succeeded(epoch_of(e, [{"source": "reset", "falls": 3}] * e.steps), e, L)
    assert not epoch_succeeded(epoch_of(e, [{"source": "reset", "falls": 3}]), e, L)  # one reset in the last ten


@pytest.mark.parametrize("L", READINGS_AC, ids=["every", "mean"])
def test_a_step_that_fell_breaks_the_continuous_margin(L):
    e = EPOCHS["A"]
    assert not epoch_succeeded(epoch_of(e, [{"falls": 1, "legs": "five"}, {}, {}]), e, L)
    assert epoch_succeeded(epoch_of(e, [{}] * 3), e, L)
    # a fall before the last ten steps does not count
    assert epoch_succeeded(epoch_of(e, [{"falls": 2, "legs": "five"}] + [{}] * 10), e, L)


def test_epoch_e_readings_on_resets_and_falls():
    e = EPOCHS["E"]
    first, no_fall, no_reset = READINGS_E
    retried = epoch_of(e, [{"falls": 1}])  # walked at its second attempt
    assert not epoch_succeeded(retried, e, first) and not epoch_succeeded(retried, e, no_fall)
    assert epoch_succeeded(retried, e, no_reset)  # "occasional falls and recoveries" (section 7)
    gave_up = epoch_of(e, [{"source": "reset", "falls": 0}])  # no candidate at all: reset without a fall
    assert not any(epoch_succeeded(gave_up, e, L) for L in READINGS_E)
    assert all(epoch_succeeded(epoch_of(e, []), e, L) for L in READINGS_E)


tail_step = st.fixed_dictionaries({
    "source": st.sampled_from(["memorized-transition", "memorized-state", "fsg", "reset"]),
    "margin": st.sampled_from([2.0, 4.5, 5.5, 6.0, 6.5, 8.5, 13.0]),
    "falls": st.integers(0, 3),
})


@settings(max_examples=200, deadline=None)
@given(name=st.sampled_from(["A", "C", "E"]), tail=st.lists(tail_step, min_size=10, max_size=10),
       which=st.integers(0, 2))
def test_success_never_counts_a_step_that_was_not_walked(name, tail, which):
    """Whatever the reading, a success needs its last ten steps walked; every reading but E's
    "no-reset" needs them walked without a fall."""
    e = EPOCHS[name]
    records = epoch_of(e, tail)
    last = records[-e.success.last_steps:]
    readings = READINGS_AC if e.success.kind == "margin-above" else READINGS_E
    L = readings[which % len(readings)]
    if epoch_succeeded(records, e, L):
        assert all(walked(r) for r in last)
        if e.success.kind == "margin-above" or L.readings.five_legged_success is not FiveLeggedSuccess.NO_RESET:
            assert all(walked_without_falling(r) for r in last)


def test_larger_than_6_cm_is_strict_and_the_inclusive_reading_counts_6_exactly():
    # section 6: "continuous stability margin larger than 6 cm"; margins come in steps of 0.5 cm
    from fggrl.specs.learning import SuccessBound

    e = EPOCHS["C"]
    at_six = epoch_of(e, [{"margin": 6.0}] + [{}] * 9)
    assert not epoch_succeeded(at_six, e, learning())
    assert epoch_succeeded(at_six, e, learning(success_bound=SuccessBound.INCLUSIVE))
    below = epoch_of(e, [{"margin": 5.5}] + [{}] * 9)
    assert not epoch_succeeded(below, e, learning(success_bound=SuccessBound.INCLUSIVE))


def test_the_last_ten_walked_steps_skip_resets_and_slowed_steps_the_numbered_ten_do_not():
    from fggrl.specs.learning import JudgedSteps

    walked_ten = learning(judged_steps=JudgedSteps.LAST_TEN_WALKED)
    e = EPOCHS["E"]
    reset_among = epoch_of(e, [{}] * 4 + [{"source": "reset", "falls": 3}] + [{}] * 5)
    assert not epoch_succeeded(reset_among, e, learning()) and epoch_succeeded(reset_among, e, walked_ten)
    a = EPOCHS["A"]
    slowed = epoch_of(a, [{}] * 9)
    slowed.insert(-3, dataclasses.replace(slowed[-4], v_used=1, v_commanded=2, margin=4.5))
    slowed = [dataclasses.replace(r, step=a.first_step + i) for i, r in enumerate(slowed[1:])]
    assert not epoch_succeeded(slowed, a, learning()) and epoch_succeeded(slowed, a, walked_ten)
