"""The 95% Wilson score interval, against the published values of Newcombe (1998), Table II."""

import pytest

from fggrl.batch.stats import wilson


@pytest.mark.parametrize("k, n, lo, hi", [
    (81, 263, 0.2553, 0.3662),
    (15, 148, 0.0624, 0.1605),
    (0, 20, 0.0, 0.1611),
    (1, 29, 0.0061, 0.1718),
    (5, 10, 0.2366, 0.7634),
])
def test_wilson_matches_published_intervals(k, n, lo, hi):
    got = wilson(k, n)
    assert got == pytest.approx((lo, hi), abs=5e-5)


def test_wilson_is_symmetric_and_bounded():
    lo, hi = wilson(891, 1000)
    assert (1 - hi, 1 - lo) == pytest.approx(wilson(109, 1000))
    assert 0.0 <= wilson(0, 5)[0] <= wilson(5, 5)[1] <= 1.0
    assert wilson(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson(6, 5)
