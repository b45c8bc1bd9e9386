"""Learned runs and censored comparisons of interactions, on hand-made curves and samples."""

import math

import numpy as np
import pytest
from scipy import stats

from datlan.metrics import (
    censor,
    censored_rank_test,
    censored_superiority,
    convergence_episode,
    learned_by_steps,
    learned_by_victory,
    victory_rate,
)


def test_a_flat_failing_curve_is_not_learned_although_it_converges_on_length():
    # every episode runs to the 500-step cap: the old rule called this converged at episode 20
    flat = np.full(100, 500.0)
    assert convergence_episode(flat, window=20, tolerance=0.05, n_final=50) == 20.0
    assert not learned_by_steps(flat, optimal=10.0, factor=3.0, n_final=50)


def test_learned_by_steps_known_answers():
    optimal = 10.0
    falling = np.r_[np.full(50, 400.0), np.full(50, 25.0)]  # final 25 <= 30
    assert learned_by_steps(falling, optimal, 3.0, 50)
    assert not learned_by_steps(falling, optimal, 2.0, 50)  # 25 > 20
    edge = np.full(10, 30.0)  # exactly 3x: included
    assert learned_by_steps(edge, optimal, 3.0, 10)
    batch = np.stack([falling, np.full(100, 31.0)])  # (B, E)
    np.testing.assert_array_equal(learned_by_steps(batch, optimal, 3.0, 50), [True, False])


def test_victory_rate_and_level():
    success = np.array([[0, 0, 0, 1, 1, 1, 1], [1, 1, 1, 1, 0, 0, 1]])  # (B, E)
    np.testing.assert_allclose(victory_rate(success, 4), [1.0, 0.5])
    np.testing.assert_array_equal(learned_by_victory(success, 0.5, 4), [True, True])
    np.testing.assert_array_equal(learned_by_victory(success, 0.75, 4), [True, False])
    # an early winning streak does not count: only the final window is judged
    np.testing.assert_array_equal(learned_by_victory(success, 0.75, 3), [True, False])


def test_censor_ranks_runs_that_did_not_learn_last():
    values = np.array([5.0, np.nan, 7.0, np.nan])
    learned = np.array([1.0, 0.0, 1.0, np.nan])  # the last run's status is unknown: left out
    np.testing.assert_array_equal(censor(values, learned), [5.0, np.inf, 7.0])
    # learned, but the moving average never settled within the run: censored too
    np.testing.assert_array_equal(censor(np.array([np.nan, 3.0]), np.array([1.0, 1.0])), [np.inf, 3.0])


def test_censored_runs_rank_above_learned_ones():
    # a run that learned late (1e9 interactions) still beats one that never learned
    assert censored_superiority(np.array([1e9]), np.array([np.inf])) == 1.0
    assert censored_superiority(np.array([np.inf]), np.array([1.0])) == 0.0
    assert censored_superiority(np.array([np.inf, np.inf]), np.array([np.inf])) == 0.5  # censored runs tie
    # hand count: pairs (1,2) < , (1,inf) <, (inf,2) >, (inf,inf) tie -> (2 + 0.5) / 4
    assert censored_superiority(np.array([1.0, np.inf]), np.array([2.0, np.inf])) == 0.625
    assert math.isnan(censored_superiority(np.array([]), np.array([1.0])))


def test_rank_test_known_answer_and_symmetry():
    # no ties, 2 against 2 fully separated: exact one-sided p = 1 / C(4, 2)
    assert censored_rank_test(np.array([1.0, 2.0]), np.array([3.0, 4.0]), "less") == pytest.approx(1 / 6)
    a, b = np.array([1.0, 5.0, 9.0, np.inf]), np.array([4.0, np.inf, np.inf, np.inf])
    assert censored_rank_test(a, b, "less") == pytest.approx(censored_rank_test(b, a, "greater"))
    # the censored runs behave as one common value above every learned run, whatever value
    top = np.array([4.0, 10.0, 10.0, 10.0])
    expected = stats.mannwhitneyu(np.array([1.0, 5.0, 9.0, 10.0]), top, alternative="less").pvalue
    assert censored_rank_test(a, b, "less") == pytest.approx(expected)


def test_rank_test_edge_cases():
    everything_censored = np.full(3, np.inf)
    assert censored_rank_test(everything_censored, everything_censored, "less") == 1.0
    assert math.isnan(censored_rank_test(np.array([1.0]), np.array([2.0, 3.0]), "less"))
    with pytest.raises(ValueError, match="alternative"):
        censored_rank_test(np.array([1.0, 2.0]), np.array([3.0, 4.0]), "two-sided")


def test_all_learned_and_separated_is_significant_only_with_enough_seeds():
    # 4 against 4, all of a below all of b: exact p = 1 / C(8, 4) = 1/70
    a, b = np.array([1.0, 2.0, 3.0, 4.0]), np.array([5.0, 6.0, 7.0, 8.0])
    assert censored_rank_test(a, b, "less") == pytest.approx(1 / 70)
    # 4 learned against 4 censored: ties in b switch to the normal approximation, still small
    assert censored_rank_test(a, np.full(4, np.inf), "less") < 0.05
