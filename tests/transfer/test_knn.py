"""KNN filter: hand-made sets, exact agreement with a plain sort for any candidate count, ties; the rules
(majority, unanimity, and none: the ablation that keeps every sample)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from datlan.transfer.knn import (KnnConfig, keep_mask, knn_filter, nearest_neighbours, nearest_neighbours_plain,
                                 neighbour_agreement, squared_distances)


def two_lines():
    """Points on a line: a cluster near 0 and one near 10, each with one wrong label."""
    x = np.array([0, 1, 2, 3, 4, 10, 11, 12, 13, 14], float)[:, None]
    labels = np.array([0, 0, 1, 0, 0, 1, 1, 1, 0, 1])
    return x, labels


def test_majority_drops_exactly_the_disagreeing_points():
    x, labels = two_lines()
    keep = knn_filter(x, labels, KnnConfig(k=3, rule="majority"))
    # Point 2 (label 1) has neighbours 1, 3, 0 or 4: all label 0. Point 8 (label 0) has 7, 9, 6.
    # Every other point has at most one wrong neighbour among its three.
    assert keep.tolist() == [True, True, False, True, True, True, True, True, False, True]


def test_unanimity_also_drops_the_neighbours_of_disagreeing_points():
    x, labels = two_lines()
    keep = knn_filter(x, labels, KnnConfig(k=2, rule="unanimity"))
    # k = 2 nearest (ties to the smaller index): 0 -> (1, 2); 1 -> (0, 2); 2 -> (1, 3);
    # 3 -> (2, 4); 4 -> (3, 2); 5 -> (6, 7); 6 -> (5, 7); 7 -> (6, 8); 8 -> (7, 9); 9 -> (8, 7).
    # Only 5 and 6 see no wrong label: the others have point 2 or point 8 among their two.
    assert keep.tolist() == [False, False, False, False, False, True, True, False, False, False]


def test_ties_go_to_the_smaller_index():
    x = np.array([[0.0], [1.0], [-1.0], [2.0]])
    index, dist = nearest_neighbours(x, x, 2, exclude_self=True)
    assert index[0].tolist() == [1, 2] and dist[0].tolist() == [1.0, 1.0]
    assert index[1].tolist() == [0, 3]


@settings(max_examples=30, deadline=None)
@given(data=arrays(np.int8, st.tuples(st.integers(2, 40), st.integers(1, 4)), elements=st.integers(-3, 3)),
       k=st.integers(1, 6), extra=st.integers(0, 9))
def test_fast_agrees_with_plain_sort_on_integer_points(data, k, extra):
    x = data.astype(float)  # integer coordinates: many exact ties and duplicates
    k = min(k, len(x) - 1)
    fast = nearest_neighbours(x, x, k, exclude_self=True, extra=extra)
    plain = nearest_neighbours_plain(x, x, k, exclude_self=True)
    assert np.array_equal(fast[0], plain[0])
    assert np.array_equal(fast[1], plain[1])


def test_fast_agrees_with_plain_on_random_features_across_sets():
    rng = np.random.default_rng(0)
    query, reference = rng.normal(size=(300, 8)), rng.normal(size=(500, 8))
    plain = nearest_neighbours_plain(query, reference, 4)
    for extra, leafsize in ((0, 16), (1, 1), (4, 16), (500, 64)):  # 500: every point is a candidate
        fast = nearest_neighbours(query, reference, 4, extra=extra, leafsize=leafsize)
        assert np.array_equal(fast[0], plain[0])
        assert np.array_equal(fast[1], plain[1])  # the same sums in the same order: bit for bit


def test_clustered_manifold_agrees_with_plain():
    # DANN-like features: a 2-D state manifold pushed through a random ReLU map into 16 dims.
    rng = np.random.default_rng(1)
    states = rng.uniform(size=(2000, 2))
    features = np.maximum(states @ rng.normal(size=(2, 16)) + rng.normal(size=16), 0.0)
    fast = nearest_neighbours(features, features, 5, exclude_self=True)
    plain = nearest_neighbours_plain(features[:300], features, 5, exclude_self=True)
    assert np.array_equal(fast[0][:300], plain[0])
    assert np.array_equal(fast[1][:300], plain[1])


def test_float32_embeddings_of_repeated_states_settle_ties_by_index():
    # DANN embeddings are float32 and explored states repeat: groups of identical samples (all
    # at distance 0 from each other, more of them than the tree's first candidates) and equal
    # distances between groups. The answer must be the stable sort, smallest indices first.
    rng = np.random.default_rng(2)
    states = rng.integers(0, 6, size=(600, 2)).astype(float)  # 36 states, about 17 copies each
    z = np.maximum(states @ rng.normal(size=(2, 8)) + rng.normal(size=8), 0.0).astype(np.float32)
    fast = nearest_neighbours(z, z, 5, exclude_self=True, extra=1)
    plain = nearest_neighbours_plain(z, z, 5, exclude_self=True)
    assert (fast[1] == 0).all()  # every sample has 5 copies at distance 0
    assert np.array_equal(fast[0], plain[0]) and np.array_equal(fast[1], plain[1])
    same = [np.flatnonzero((states == states[i]).all(axis=1)) for i in range(3)]
    assert [row.tolist() for row in fast[0][:3]] == [[j for j in s if j != i][:5] for i, s in enumerate(same)]


def test_squared_distances_sum_the_features_left_to_right():
    # squares 4, then three of 2^-52 (a quarter of 4's last digit each): left to right each one
    # rounds away, 4.0; summed first (or exactly) they make 3/4 of a digit, which rounds up.
    q = np.array([[2.0, 2.0 ** -26, 2.0 ** -26, 2.0 ** -26]])
    d = squared_distances(q, np.zeros((1, 4)), np.array([[0]]))[0, 0]
    assert d == 4.0 and math.fsum(q[0] ** 2) == 4.0 + 2.0 ** -50
    assert nearest_neighbours_plain(q, np.zeros((1, 4)), 1)[1][0, 0] == d


def test_duplicates_are_neighbours_at_distance_zero_but_never_themselves():
    x = np.zeros((4, 2))
    index, dist = nearest_neighbours(x, x, 3, exclude_self=True)
    assert (dist == 0).all()
    assert all(i not in row for i, row in enumerate(index.tolist()))


def test_bad_requests_are_named():
    x, labels = two_lines()
    with pytest.raises(ValueError, match="only 9 candidates"):
        knn_filter(x, labels, KnnConfig(k=10))
    with pytest.raises(ValueError, match="rule"):
        KnnConfig(rule="plurality")
    with pytest.raises(ValueError, match="labels must have shape"):
        knn_filter(x, labels[:3])


def test_keep_mask_is_the_filter_with_its_two_edge_rules():
    x = np.array([[0.0], [0.1], [0.2], [0.3], [5.0], [5.1], [5.2]])
    labels = np.array([0, 0, 1, 0, 1, 1, 1])
    config = KnnConfig(k=3)
    np.testing.assert_array_equal(keep_mask(x, labels, config), knn_filter(x, labels, config))
    alternating = np.arange(7) % 2  # every sample's neighbours mostly disagree: none survives, all are kept
    assert not knn_filter(x[:4], alternating[:4], config).any()
    assert keep_mask(x[:4], alternating[:4], config).all()
    assert keep_mask(x[:3], labels[:3], config).all()  # k samples: nobody has k neighbours


def test_rule_none_keeps_every_sample_and_searches_no_neighbour():
    # The ablation: the filter off. Every sample is kept, even those the majority rule drops
    # (points 2 and 8) and even when no sample has k neighbours (k = 10 of 10 points).
    x, labels = two_lines()
    assert not knn_filter(x, labels, KnnConfig(k=3)).all()
    for k in (1, 3, 10):
        config = KnnConfig(k=k, rule="none")
        assert knn_filter(x, labels, config).tolist() == [True] * 10
        assert keep_mask(x, labels, config).tolist() == [True] * 10
    with pytest.raises(ValueError, match="labels must have shape"):  # the inputs are still checked
        knn_filter(x, labels[:3], KnnConfig(rule="none"))
    with pytest.raises(ValueError, match=r"\('majority', 'unanimity', 'none'\)"):
        KnnConfig(rule="off")


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**16), n=st.integers(8, 60), k=st.integers(1, 7), n_labels=st.integers(1, 4))
def test_unanimity_keeps_a_subset_of_what_majority_keeps(seed, n, k, n_labels):
    # The rules share the neighbours and differ only in the count they ask for: majority keeps
    # agreement > k/2, unanimity agreement == k, so unanimity's survivors are majority's.
    rng = np.random.default_rng(seed)
    x = rng.integers(0, 5, size=(n, 2)).astype(float)      # ties and duplicates
    labels = (x[:, 0] >= 2).astype(int) if n_labels == 1 else rng.integers(0, n_labels, n)
    k = min(k, n - 1)
    majority = knn_filter(x, labels, KnnConfig(k=k, rule="majority"))
    unanimity = knn_filter(x, labels, KnnConfig(k=k, rule="unanimity"))
    assert not (unanimity & ~majority).any()
    agree = neighbour_agreement(nearest_neighbours_plain(x, x, k, exclude_self=True)[0], labels)
    assert majority.tolist() == (2 * agree > k).tolist() and unanimity.tolist() == (agree == k).tolist()
    # keep_mask falls back to every sample only when a rule keeps none; otherwise it is the rule.
    for rule, kept in (("majority", majority), ("unanimity", unanimity)):
        mask = keep_mask(x, labels, KnnConfig(k=k, rule=rule))
        assert mask.tolist() == (kept if kept.any() and n > k else np.ones(n, bool)).tolist()


def test_unanimity_drops_what_majority_keeps_on_a_border():
    # the hand-made lines: with k = 3 unanimity also drops the neighbours of points 2 and 8
    x, labels = two_lines()
    majority = knn_filter(x, labels, KnnConfig(k=3, rule="majority"))
    unanimity = knn_filter(x, labels, KnnConfig(k=3, rule="unanimity"))
    assert not (unanimity & ~majority).any() and unanimity.sum() < majority.sum()
