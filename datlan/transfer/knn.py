"""Exact k-nearest neighbours and the KNN filter of negative target samples (paper section 4.3).

After the DANN assigns a skill id to every target sample, a sample whose k nearest target
neighbours in the shared feature space do not agree with its own id is dropped: it is noisy
or lies on a region border, and transferring through it would be negative transfer. The rule
is ``majority`` (more than half of the k neighbours share the id; SPEC 7 default, k = 5) or
``unanimity`` (all k do).

The neighbour search is exact and compiled. The reference rows are split into ``C`` cells
around pivots chosen by farthest-point traversal; a query visits the cells in increasing
triangle-inequality lower bound ``|q - p| - r`` and stops as soon as that bound passes its
current k-th distance, and inside a cell a partial distance stops as soon as it passes it too.
Nothing is approximated: a skipped cell or point provably holds no nearer neighbour. Ties are
broken by the smaller reference index, so the result equals a stable sort of the distances
(:func:`nearest_neighbours_plain`, which the tests compare with). Memory ``O(R + C)``. Time is
``O(R C F)`` for the cells plus, per query, ``O(C log C)`` and the points of the visited cells:
on DANN embeddings (a low-dimensional manifold of states, clustered by skill) a query visits a
few cells, so 100,000 samples take seconds (``bench/bench_knn.py``); on structureless
high-dimensional noise it degrades to brute force, ``O(Q R F)``.

Shapes: ``N`` samples, ``Q`` queries, ``R`` references, ``F`` feature width, ``k`` neighbours.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["KnnConfig", "nearest_neighbours", "nearest_neighbours_plain", "neighbour_agreement", "knn_filter",
           "keep_mask"]

_RULES = ("majority", "unanimity")


@dataclass(frozen=True)
class KnnConfig:
    """KNN filter settings; defaults equal ``conf/knn/default.yaml``.

    Attributes
    ----------
    k : int
        Neighbours consulted (SPEC 7: 5).
    rule : str
        ``majority`` or ``unanimity``.
    n_cells : int
        Cells of the exact search's partition; 0 picks ``ceil(sqrt(N))``.
    """

    k: int = 5
    rule: str = "majority"
    n_cells: int = 0

    def __post_init__(self) -> None:
        if self.k < 1:
            raise ValueError(f"k must be >= 1, got {self.k}")
        if self.rule not in _RULES:
            raise ValueError(f"rule must be one of {_RULES}, got {self.rule!r}")
        if self.n_cells < 0:
            raise ValueError(f"n_cells must be >= 0 (0: ceil(sqrt(N))), got {self.n_cells}")


@njit(cache=True)
def _sq_distance(a, b):
    total = 0.0
    for f in range(a.shape[0]):
        diff = a[f] - b[f]
        total += diff * diff
    return total


@njit(cache=True)
def _farthest_points(x, n_pivots):
    """Rows of ``x`` chosen by farthest-point traversal from row 0: (n_pivots,) int64.

    Also returns each row's nearest pivot (ties to the earlier pivot) and its squared distance.
    """
    n = x.shape[0]
    pivots = np.empty(n_pivots, dtype=np.int64)
    cell = np.zeros(n, dtype=np.int64)
    best = np.empty(n)
    pivots[0] = 0
    for i in range(n):
        best[i] = _sq_distance(x[i], x[0])
    for c in range(1, n_pivots):
        far = 0
        for i in range(n):
            if best[i] > best[far]:
                far = i
        pivots[c] = far
        for i in range(n):
            d = _sq_distance(x[i], x[far])
            if d < best[i]:
                best[i] = d
                cell[i] = c
    return pivots, cell, best


@njit(cache=True)
def _search(query, reference, members, cell_start, pivot_rows, radius, self_index, k, out_index, out_dist):
    """Exact k nearest reference rows of each query row, visiting cells by their lower bound.

    A cell with pivot ``p`` and radius ``r`` holds no point nearer to ``q`` than
    ``|q - p| - r`` (triangle inequality); cells are visited in increasing bound and the search
    stops when the bound exceeds the current k-th distance. Candidates are ordered by
    ``(distance, index)``, so ties go to the smaller index, exactly as a stable sort would.
    """
    n_cells = pivot_rows.shape[0]
    bound = np.empty(n_cells)
    for i in range(query.shape[0]):
        q = query[i]
        best_d = out_dist[i]
        best_i = out_index[i]
        best_d[:] = np.inf
        best_i[:] = np.iinfo(np.int64).max
        for c in range(n_cells):
            bound[c] = np.sqrt(_sq_distance(q, reference[pivot_rows[c]])) - radius[c]
        order = np.argsort(bound)
        for c in order:
            if best_d[k - 1] < np.inf and bound[c] > np.sqrt(best_d[k - 1]) * (1.0 + 1e-9) + 1e-12:
                break  # the margin covers rounding in the bound: a skipped cell is truly farther
            for m in range(cell_start[c], cell_start[c + 1]):
                j = members[m]
                if j == self_index[i]:
                    continue
                limit = best_d[k - 1]
                d = 0.0
                r = reference[j]
                for f in range(q.shape[0]):
                    diff = q[f] - r[f]
                    d += diff * diff
                    if d > limit:
                        break  # partial sums only grow: this point cannot enter
                if d < limit or (d == limit and j < best_i[k - 1]):
                    p = k - 1
                    while p > 0 and (best_d[p - 1] > d or (best_d[p - 1] == d and best_i[p - 1] > j)):
                        best_d[p] = best_d[p - 1]
                        best_i[p] = best_i[p - 1]
                        p -= 1
                    best_d[p] = d
                    best_i[p] = j


def _check_features(x, name: str) -> np.ndarray:
    x = np.ascontiguousarray(x, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array (samples, features), got shape {x.shape}")
    return x


def nearest_neighbours(query, reference, k: int, exclude_self: bool = False,
                       n_cells: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Exact k nearest reference rows of every query row (Euclidean).

    Parameters
    ----------
    query : array (Q, F)
    reference : array (R, F)
    k : int
        Neighbours per query; needs ``k <= R`` (``k <= R - 1`` with ``exclude_self``).
    exclude_self : bool
        ``query`` is ``reference``: a row is not its own neighbour.
    n_cells : int
        Cells of the reference partition; 0 picks ``ceil(sqrt(R))``.

    Returns
    -------
    index : int64 array (Q, k)
        Neighbour rows in increasing distance, ties to the smaller index.
    sq_distance : float64 array (Q, k)
        Their squared distances.
    """
    query = _check_features(query, "query")
    reference = _check_features(reference, "reference")
    if query.shape[1] != reference.shape[1]:
        raise ValueError(f"query has {query.shape[1]} features but reference has {reference.shape[1]}")
    if exclude_self and query.shape[0] != reference.shape[0]:
        raise ValueError("exclude_self needs query and reference to be the same samples")
    available = reference.shape[0] - (1 if exclude_self else 0)
    if not 1 <= k <= available:
        raise ValueError(f"k = {k} neighbours asked but only {available} candidates exist; lower k")
    n_ref = reference.shape[0]
    n_cells = int(np.ceil(np.sqrt(n_ref))) if n_cells <= 0 else min(int(n_cells), n_ref)
    pivot_rows, cell, sq_to_pivot = _farthest_points(reference, n_cells)
    members = np.argsort(cell, kind="stable").astype(np.int64)                # (R,) grouped by cell
    cell_start = np.searchsorted(cell[members], np.arange(n_cells + 1))        # (C + 1,)
    radius = np.zeros(n_cells)                                                 # (C,)
    np.maximum.at(radius, cell, np.sqrt(sq_to_pivot))
    self_index = (np.arange(query.shape[0], dtype=np.int64) if exclude_self
                  else np.full(query.shape[0], -1, dtype=np.int64))
    index = np.empty((query.shape[0], k), dtype=np.int64)   # (Q, k)
    sq_distance = np.empty((query.shape[0], k))             # (Q, k)
    _search(query, reference, members, cell_start, pivot_rows, radius, self_index, k, index, sq_distance)
    return index, sq_distance


def nearest_neighbours_plain(query, reference, k: int, exclude_self: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Reference implementation of :func:`nearest_neighbours`: one stable sort per query row."""
    query = _check_features(query, "query")
    reference = _check_features(reference, "reference")
    index = np.empty((query.shape[0], k), dtype=np.int64)
    sq_distance = np.empty((query.shape[0], k))
    for i, q in enumerate(query):
        d = ((reference - q) ** 2).sum(axis=1)
        if exclude_self:
            d[i] = np.inf
        order = np.argsort(d, kind="stable")[:k]
        index[i], sq_distance[i] = order, d[order]
    return index, sq_distance


def neighbour_agreement(neighbour_index, labels) -> np.ndarray:
    """How many of each sample's neighbours ``(N, k)`` share its label ``(N,)``: int array (N,)."""
    labels = np.asarray(labels)
    return (labels[neighbour_index] == labels[:, None]).sum(axis=1)


def knn_filter(features, labels, config: KnnConfig = KnnConfig()) -> np.ndarray:
    """Mask of target samples that survive the KNN filter.

    Parameters
    ----------
    features : array (N, F)
        Target samples in the DANN feature space (``DANN.embed``).
    labels : int array (N,)
        Their predicted skill ids.
    config : KnnConfig

    Returns
    -------
    keep : bool array (N,)
        True where more than ``k / 2`` (majority) or all ``k`` (unanimity) of the sample's k
        nearest other target samples carry its label.

    Examples
    --------
    >>> x = np.array([[0.0], [0.1], [0.2], [0.3], [5.0], [5.1], [5.2]])
    >>> knn_filter(x, np.array([0, 0, 1, 0, 1, 1, 1]), KnnConfig(k=3)).tolist()
    [True, True, False, True, True, True, True]
    """
    features = _check_features(features, "features")
    labels = np.asarray(labels)
    if labels.shape != (features.shape[0],):
        raise ValueError(f"labels must have shape ({features.shape[0]},), got {labels.shape}")
    index, _ = nearest_neighbours(features, features, config.k, exclude_self=True, n_cells=config.n_cells)
    agree = neighbour_agreement(index, labels)
    if config.rule == "majority":
        return 2 * agree > config.k
    return agree == config.k


def keep_mask(features, labels, config: KnnConfig = KnnConfig()) -> np.ndarray:
    """The KNN filter as DATL_AN applies it to its target samples: :func:`knn_filter` with two
    edge rules.

    With ``k`` or fewer samples no sample has ``k`` neighbours: all are kept. When no sample
    survives, all are kept too: the target regions are built on the kept samples, and none
    would leave the target without regions.

    Parameters
    ----------
    features : array (N, F)
    labels : int array (N,)
    config : KnnConfig

    Returns
    -------
    bool array (N,)

    Examples
    --------
    >>> keep_mask(np.zeros((3, 1)), np.array([0, 1, 2]), KnnConfig(k=5)).tolist()
    [True, True, True]
    """
    features = _check_features(features, "features")
    if len(features) <= config.k:
        return np.ones(len(features), dtype=bool)
    kept = knn_filter(features, labels, config)
    return kept if kept.any() else np.ones(len(features), dtype=bool)
