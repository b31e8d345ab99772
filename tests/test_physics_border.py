"""The fitted border of ``physics compare``: a logistic fit of falls against the margin, a cluster bootstrap band."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fggrl.physics.border import crossing_of, fit, fitted_border


@settings(max_examples=30, deadline=None)
@given(m50=st.floats(-2, 4), slope=st.floats(-6, -0.8), seed=st.integers(0, 2**32 - 1))
def test_the_fit_finds_the_crossing_of_a_logistic_it_is_drawn_from(m50, slope, seed):
    margins = np.arange(-6.0, 9.0, 0.5)
    n = np.full(margins.size, 400)
    p = 1 / (1 + np.exp(-slope * (margins - m50)))
    fell = np.random.default_rng(seed).binomial(n, p)
    found = crossing_of(fit(margins, fell, n))
    assert found == pytest.approx(m50, abs=0.25)


def test_separated_trials_cross_between_the_margins_that_separate_them():
    margins = np.arange(-3.0, 5.0)
    n = np.full(margins.size, 10)
    fell = np.where(margins <= 0, 10, 0)  # every state of 0 cm or less fell, none above
    assert 0 < crossing_of(fit(margins, fell, n)) < 1


def test_no_crossing_when_every_trial_fell_or_none_did():
    margins = np.arange(0.0, 5.0)
    assert fit(margins, np.zeros(5), np.full(5, 3)) is None
    assert fit(margins, np.full(5, 3), np.full(5, 3)) is None
    out = fitted_border(margins, np.zeros((2, 5), bool))
    assert out["margin_cm"] is None and out["band_cm"] == [None, None] and out["method"] == "logistic"


@settings(max_examples=15, deadline=None)
@given(robots=st.integers(1, 4), per=st.integers(1, 6), seed=st.integers(0, 2**32 - 1))
def test_the_band_holds_the_fit_and_lies_within_the_margins_sampled(robots, per, seed):
    """Small compares (a few robots, a few states per margin): the band is ordered, holds the estimate, and stays
    within the sampled margins (the interpolated band of the pointwise bounds once ran to 13 cm)."""
    rng = np.random.default_rng(seed)
    margins = np.repeat(np.arange(-4.0, 7.0), per)
    robot_shift = rng.normal(0, 0.4, (robots, 1))
    fell = rng.random((robots, margins.size)) < 1 / (1 + np.exp(3 * (margins - 1 + robot_shift)))
    out = fitted_border(margins, fell, replicates=100)
    if out["margin_cm"] is None:
        return
    lo, hi = out["band_cm"]
    assert lo is not None and lo <= out["margin_cm"] <= hi
    assert margins.min() <= lo and hi <= margins.max()


def test_the_band_is_seeded_and_unsupported_samples_are_left_out():
    margins = np.array([np.nan, -1, 0, 0, 1, 1, 2, 3])
    fell = np.array([[1, 1, 1, 0, 1, 0, 0, 0], [1, 1, 1, 1, 0, 0, 0, 0]], bool)
    a, b = fitted_border(margins, fell, seed=3), fitted_border(margins, fell, seed=3)
    assert a == b and fitted_border(margins[1:], fell[:, 1:], seed=3) == a
