"""KNN filter: hand-made sets, exact agreement with a plain sort for any cell count, ties."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from datlan.transfer.knn import KnnConfig, keep_mask, knn_filter, nearest_neighbours, nearest_neighbours_plain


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
       k=st.integers(1, 6), cells=st.integers(0, 9))
def test_fast_agrees_with_plain_sort_on_integer_points(data, k, cells):
    x = data.astype(float)  # integer coordinates: both distance formulas are exact, ties included
    k = min(k, len(x) - 1)
    fast = nearest_neighbours(x, x, k, exclude_self=True, n_cells=cells)
    plain = nearest_neighbours_plain(x, x, k, exclude_self=True)
    assert np.array_equal(fast[0], plain[0])
    assert np.array_equal(fast[1], plain[1])


def test_fast_agrees_with_plain_on_random_features_across_sets():
    rng = np.random.default_rng(0)
    query, reference = rng.normal(size=(300, 8)), rng.normal(size=(500, 8))
    plain = nearest_neighbours_plain(query, reference, 4)
    for cells in (0, 1, 7, 500):  # 1: brute force; 500: a cell per point
        fast = nearest_neighbours(query, reference, 4, n_cells=cells)
        assert np.array_equal(fast[0], plain[0])
        assert np.allclose(fast[1], plain[1], rtol=1e-12, atol=0)


def test_clustered_manifold_agrees_with_plain():
    # DANN-like features: a 2-D state manifold pushed through a random ReLU map into 16 dims.
    rng = np.random.default_rng(1)
    states = rng.uniform(size=(2000, 2))
    features = np.maximum(states @ rng.normal(size=(2, 16)) + rng.normal(size=16), 0.0)
    fast = nearest_neighbours(features, features, 5, exclude_self=True)
    plain = nearest_neighbours_plain(features[:300], features, 5, exclude_self=True)
    assert np.array_equal(fast[0][:300], plain[0])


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
