"""IQM, stratified bootstrap, curve bands and ratio intervals against hand-computed cases."""

import numpy as np
import pytest
from scipy import stats

from datlan.metrics.aggregate import bootstrap_curve_band, iqm, ratio_interval, stratified_bootstrap_iqm
from datlan.rng import make_rng


def test_iqm_cuts_a_quarter_from_each_end():
    assert float(iqm(np.array([100.0, 1.0, 3.0, 2.0]))) == 2.5  # n = 4: drop 1 and 100
    assert float(iqm(np.array([5.0, -9.0, 1.0, 2.0, 3.0]))) == 2.0  # n = 5: drop -9 and 5
    assert float(iqm(np.array([7.0]))) == 7.0


def test_iqm_matches_scipy_trim_mean():
    x = make_rng(0, "test", "iqm").normal(size=(6, 37))
    np.testing.assert_allclose(iqm(x, axis=1), stats.trim_mean(x, 0.25, axis=1))


def test_stratified_bootstrap_keeps_every_task():
    # Task A = [0, 1] resamples to (0,0), (0,1), (1,0), (1,1); task B = [10] always stays. The pooled
    # three values (no cut at n = 3) have IQMs 10/3, 11/3, 11/3, 12/3: the interval is [10/3, 4].
    point, low, high = stratified_bootstrap_iqm({"A": np.array([0.0, 1.0]), "B": np.array([10.0])},
                                                make_rng(0, "test", "stratified"), 0.95, 2000)
    assert point == pytest.approx(11.0 / 3.0)
    assert low == pytest.approx(10.0 / 3.0) and high == pytest.approx(4.0)


def test_stratified_bootstrap_is_deterministic_and_drops_nan():
    scores = [np.array([1.0, 2.0, np.nan, 4.0]), np.array([3.0, 5.0, 8.0])]
    a = stratified_bootstrap_iqm(scores, make_rng(1, "x"), 0.9, 500)
    b = stratified_bootstrap_iqm(scores, make_rng(1, "x"), 0.9, 500)
    assert a == b and a[0] == float(iqm(np.array([1.0, 2.0, 4.0, 3.0, 5.0, 8.0])))
    assert a[1] <= a[0] <= a[2]
    assert all(np.isnan(v) for v in stratified_bootstrap_iqm([np.array([np.nan])], make_rng(1, "x"), 0.9, 10))


def test_curve_band_of_identical_seeds_is_the_curve():
    curves = np.tile(np.array([3.0, 2.0, 1.0]), (4, 1))  # (B=4, E=3)
    mean, low, high = bootstrap_curve_band(curves, make_rng(0, "band"), 0.95, 200)
    np.testing.assert_array_equal(mean, [3.0, 2.0, 1.0])
    np.testing.assert_array_equal(low, mean)
    np.testing.assert_array_equal(high, mean)


def test_curve_band_lies_within_the_seed_range():
    curves = np.array([[0.0, 10.0], [2.0, 20.0], [4.0, 30.0]])
    mean, low, high = bootstrap_curve_band(curves, make_rng(0, "band"), 0.95, 2000)
    np.testing.assert_array_equal(mean, [2.0, 20.0])
    assert np.all(low >= curves.min(axis=0)) and np.all(high <= curves.max(axis=0)) and np.all(low < high)
    one = bootstrap_curve_band(curves[:1], make_rng(0, "band"), 0.95, 10)
    assert np.isnan(one[1]).all() and np.isnan(one[2]).all()


def test_ratio_interval():
    assert ratio_interval(np.array([2.0, 2.0]), np.array([4.0, 4.0]), make_rng(0, "r"), 0.95, 100) == (0.5, 0.5, 0.5)
    ratio, low, high = ratio_interval(np.array([1.0, 3.0, np.nan]), np.array([4.0]), make_rng(0, "r"), 0.95, 100)
    assert ratio == 0.5 and np.isnan(low) and np.isnan(high)
    # numerator resamples to means 1, 2, 3 over a constant 2: the ratio lies in [0.5, 1.5]
    ratio, low, high = ratio_interval(np.array([1.0, 3.0]), np.array([2.0, 2.0]), make_rng(0, "r"), 0.95, 2000)
    assert ratio == 1.0 and low == 0.5 and high == 1.5
    assert np.isnan(ratio_interval(np.array([]), np.array([1.0]), make_rng(0, "r"), 0.95, 10)[0])
