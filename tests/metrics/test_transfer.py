"""Jumpstart, asymptotic performance, transfer ratio and time to threshold on hand-made curves."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from datlan.metrics.transfer import (
    area_under_curve,
    asymptotic_performance,
    early_performance,
    jumpstart,
    time_to_threshold,
    transfer_ratio,
)


def test_early_performance_uses_one_based_inclusive_range():
    returns = np.arange(1.0, 21.0)  # episode k has return k
    # episodes 11..20 -> mean of 11..20 = 15.5
    assert early_performance(returns, 11, 20) == 15.5


def test_jumpstart_against_baseline_seed_mean():
    tl = np.array([[0.0, 0, 5, 7], [0.0, 0, 1, 3]])  # early (episodes 3-4) means: 6, 2
    gsl = np.array([[0.0, 0, 1, 1], [9.0, 9, 3, 3]])  # early means 1, 3 -> baseline 2
    np.testing.assert_array_equal(jumpstart(tl, gsl, 3, 4), [4.0, 0.0])


def test_jumpstart_needs_the_episodes():
    with pytest.raises(ValueError, match="need 20 episodes"):
        early_performance(np.ones(15), 11, 20)


def test_asymptotic_performance_is_mean_of_last_episodes():
    returns = np.array([[-500.0, 0, 800, 900], [-100.0, 0, 600, 700]])
    np.testing.assert_array_equal(asymptotic_performance(returns, 2), [850.0, 650.0])


def test_transfer_ratio_hand_made():
    # lowest mean either reaches: -10. A_TL = 0 + 10 + 20 = 30, A_GSL = 0 + 5 + 10 = 15 -> +100%.
    tl = np.array([-10.0, 0, 10])
    gsl = np.array([-10.0, -5, 0])
    assert area_under_curve(gsl, -10.0) == 15.0
    assert transfer_ratio(tl, gsl) == 100.0
    # a worse TL curve: A_TL = 0 + 0 + 3 = 3 with floor -10 from the TL curve -> (3 - 15) / 15 = -80%
    assert transfer_ratio(np.array([-10.0, -10, -7]), gsl) == pytest.approx(-80.0)


def test_transfer_ratio_flat_baseline_at_floor_is_nan():
    assert np.isnan(transfer_ratio(np.array([0.0, 1.0]), np.array([0.0, 0.0])))


@settings(max_examples=50, deadline=None)
@given(
    arrays(np.float64, (4, 12), elements=st.floats(-1000, 1000)),
    arrays(np.float64, (3, 12), elements=st.floats(-1000, 1000)),
)
def test_per_seed_ratios_average_to_the_mean_curve_ratio(tl, gsl):
    tl_mean, gsl_mean = tl.mean(axis=0), gsl.mean(axis=0)
    floor = min(tl_mean.min(), gsl_mean.min())
    assume(area_under_curve(gsl_mean, floor) >= 1e-3)  # a redraw, not a pass: the ratio needs a baseline area
    per_seed = transfer_ratio(tl, gsl_mean, floor=floor)
    np.testing.assert_allclose(per_seed.mean(), transfer_ratio(tl_mean, gsl_mean), rtol=1e-7, atol=1e-7)


def test_time_to_threshold_reached():
    # 10-episode style, window 2: averages at episodes 2..5 = 1, 3, 5, 7 -> first >= 5 at episode 4
    result = time_to_threshold(np.array([0.0, 2, 4, 6, 8]), threshold=5.0, window=2)
    assert result.episode == 4.0 and bool(result.reached)


def test_time_to_threshold_equal_counts_as_reached():
    result = time_to_threshold(np.array([5.0, 5.0]), threshold=5.0, window=2)
    assert result.episode == 2.0 and bool(result.reached)


def test_time_to_threshold_never_reached():
    result = time_to_threshold(np.array([[0.0, 1, 2, 3, 4], [0.0, 20, 20, 0, 0]]), threshold=10.0, window=2)
    assert np.isnan(result.episode[0]) and not result.reached[0]
    assert result.episode[1] == 2.0 and result.reached[1]  # average of episodes 1-2 is 10
