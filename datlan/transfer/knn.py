"""Exact k-nearest neighbours and the KNN filter of negative target samples (paper section 4.3).

After the DANN assigns a skill id to every target sample, a sample whose k nearest target
neighbours in the shared feature space do not agree with its own id is dropped: it is noisy
or lies on a region border, and transferring through it would be negative transfer. The rule
is ``majority`` (more than half of the k neighbours share the id; docs/method.md, DATL_AN default, k = 5) or
``unanimity`` (all k do). ``none`` is the ablation that turns the filter off: every target
sample is kept and no neighbour is searched (docs/transfer.md, "KNN filter").

The neighbour search is exact. ``scipy.spatial.cKDTree`` proposes ``k + extra`` candidates
per query; their squared distances are recomputed in one fixed order (the features summed
left to right, :func:`squared_distances`) and the candidates sorted stably by ``(distance,
index)``. The tree's own distances differ from those in the last digits, and it settles ties
its own way, so a query is accepted only when the tree proves that no point it left out can
come first: every left-out point is at tree distance at least the last candidate's, and that
distance (squared) exceeds the recomputed k-th distance by more than any rounding of a sum of
``F`` squares (relative ``1e-9``). Queries that fail (exact ties at the k-th distance, such as
duplicated samples: many states are explored more than once) are asked again with four times
the candidates, up to all ``R`` points. The result equals a stable sort of the recomputed
distances (:func:`nearest_neighbours_plain`, which the tests compare with). Memory ``O(R + Q
(k + extra))``; time ``O(R log R)`` to build the tree plus a tree search per query: on DANN
embeddings (a low-dimensional manifold of states, clustered by skill) 100,000 samples take
about a second (``bench/bench_knn.py``; docs/transfer.md, "Speed").

Shapes: ``N`` samples, ``Q`` queries, ``R`` references, ``F`` feature width, ``k`` neighbours.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["KnnConfig", "nearest_neighbours", "nearest_neighbours_plain", "squared_distances", "neighbour_agreement",
           "knn_filter", "keep_mask"]

_RULES = ("majority", "unanimity", "none")


@dataclass(frozen=True)
class KnnConfig:
    """KNN filter settings; defaults equal ``conf/knn/default.yaml``.

    Attributes
    ----------
    k : int
        Neighbours consulted (docs/method.md, DATL_AN: 5).
    rule : str
        ``majority``, ``unanimity`` or ``none`` (the ablation: the filter off, every sample kept).
    extra : int
        Candidates asked of the tree beyond ``k`` (speed only, see the module docstring).
    leafsize : int
        ``cKDTree``'s leaf size (speed only; scipy's default).
    """

    k: int = 5
    rule: str = "majority"
    extra: int = 4
    leafsize: int = 16

    def __post_init__(self) -> None:
        if self.k < 1:
            raise ValueError(f"k must be >= 1, got {self.k}")
        if self.rule not in _RULES:
            raise ValueError(f"rule must be one of {_RULES}, got {self.rule!r}")
        if self.extra < 0:
            raise ValueError(f"extra must be >= 0, got {self.extra}")
        if self.leafsize < 1:
            raise ValueError(f"leafsize must be >= 1, got {self.leafsize}")


def squared_distances(query, reference, index) -> np.ndarray:
    """``|query[i] - reference[index[i, j]]|^2`` for every pair: (Q, m) float64.

    The features are summed left to right (``d += diff * diff``), one order for every pair:
    the distances every neighbour search of this module returns and sorts by.

    Parameters
    ----------
    query : float64 array (Q, F)
    reference : float64 array (R, F)
    index : int array (Q, m) of reference rows
    """
    total = np.zeros(index.shape)                        # (Q, m)
    columns = np.ascontiguousarray(reference.T)          # (F, R)
    for f in range(query.shape[1]):
        diff = query[:, f, None] - columns[f][index]     # (Q, m)
        total += diff * diff
    return total


_ROUNDING = 1e-9   # relative margin over the rounding of a sum of F squares (about F * 2^-52)
_CHUNK = 8192      # queries recomputed at once: bounds the (chunk, m) work arrays


def _certified(query, reference, tree, rows, k, m, exclude_self, out_index, out_dist):
    """Try ``m`` candidates for the queries ``rows``; fill the certified ones, return the rest."""
    n_ref = reference.shape[0]
    tree_dist, cand = tree.query(query[rows], k=m)
    tree_dist = tree_dist.reshape(len(rows), m)          # (n, m)
    cand = cand.reshape(len(rows), m).astype(np.int64)   # (n, m)
    exact = squared_distances(query[rows], reference, cand)
    if exclude_self:
        exact[cand == rows[:, None]] = np.inf            # sorts last, never among the k
    order = np.lexsort((cand, exact), axis=-1)[:, :k]    # (n, k) by (distance, index)
    best_i = np.take_along_axis(cand, order, axis=1)
    best_d = np.take_along_axis(exact, order, axis=1)
    if m >= n_ref:
        done = np.ones(len(rows), dtype=bool)            # every point was a candidate
    else:
        done = tree_dist[:, -1] ** 2 > best_d[:, -1] * (1.0 + _ROUNDING)
    out_index[rows[done]] = best_i[done]
    out_dist[rows[done]] = best_d[done]
    return rows[~done]


def _check_features(x, name: str) -> np.ndarray:
    x = np.ascontiguousarray(x, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array (samples, features), got shape {x.shape}")
    return x


def nearest_neighbours(query, reference, k: int, exclude_self: bool = False, extra: int = 4,
                       leafsize: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Exact k nearest reference rows of every query row (Euclidean).

    Parameters
    ----------
    query : array (Q, F)
    reference : array (R, F)
    k : int
        Neighbours per query; needs ``k <= R`` (``k <= R - 1`` with ``exclude_self``).
    exclude_self : bool
        ``query`` is ``reference``: a row is not its own neighbour.
    extra : int
        Candidates asked of the tree beyond ``k`` (speed only: any value gives the same result).
    leafsize : int
        ``cKDTree``'s leaf size (speed only).

    Returns
    -------
    index : int64 array (Q, k)
        Neighbour rows in increasing distance, ties to the smaller index.
    sq_distance : float64 array (Q, k)
        Their squared distances (:func:`squared_distances`).
    """
    from scipy.spatial import cKDTree  # loaded on first use: stages without a search skip it

    query = _check_features(query, "query")
    reference = _check_features(reference, "reference")
    if query.shape[1] != reference.shape[1]:
        raise ValueError(f"query has {query.shape[1]} features but reference has {reference.shape[1]}")
    if exclude_self and query.shape[0] != reference.shape[0]:
        raise ValueError("exclude_self needs query and reference to be the same samples")
    available = reference.shape[0] - (1 if exclude_self else 0)
    if not 1 <= k <= available:
        raise ValueError(f"k = {k} neighbours asked but only {available} candidates exist; lower k")
    if extra < 0 or leafsize < 1:
        raise ValueError(f"extra must be >= 0 and leafsize >= 1, got extra={extra}, leafsize={leafsize}")
    n_ref = reference.shape[0]
    tree = cKDTree(reference, leafsize=int(leafsize), balanced_tree=True, compact_nodes=True)
    index = np.empty((query.shape[0], k), dtype=np.int64)   # (Q, k)
    sq_distance = np.empty((query.shape[0], k))             # (Q, k)
    m = k + int(extra) + (1 if exclude_self else 0)
    pending = np.arange(query.shape[0], dtype=np.int64)
    while pending.size:
        m = min(m, n_ref)
        left = [_certified(query, reference, tree, pending[i:i + _CHUNK], k, m, exclude_self, index, sq_distance)
                for i in range(0, pending.size, _CHUNK)]
        pending = np.concatenate(left)
        m *= 4
    return index, sq_distance


def nearest_neighbours_plain(query, reference, k: int, exclude_self: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Reference implementation of :func:`nearest_neighbours`: every distance, one stable sort
    per query row."""
    query = _check_features(query, "query")
    reference = _check_features(reference, "reference")
    index = np.empty((query.shape[0], k), dtype=np.int64)
    sq_distance = np.empty((query.shape[0], k))
    for i, q in enumerate(query):
        d = np.zeros(len(reference))
        for f in range(reference.shape[1]):  # left to right, as squared_distances sums
            diff = q[f] - reference[:, f]
            d += diff * diff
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
        nearest other target samples carry its label; everywhere with rule ``none``.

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
    if config.rule == "none":  # the ablation: the filter off
        return np.ones(features.shape[0], dtype=bool)
    index, _ = nearest_neighbours(features, features, config.k, exclude_self=True, extra=config.extra,
                                  leafsize=config.leafsize)
    agree = neighbour_agreement(index, labels)
    if config.rule == "majority":
        return 2 * agree > config.k
    return agree == config.k


def keep_mask(features, labels, config: KnnConfig = KnnConfig()) -> np.ndarray:
    """The KNN filter as DATL_AN applies it to its target samples: :func:`knn_filter` with two
    edge rules.

    With ``k`` or fewer samples no sample has ``k`` neighbours: all are kept. When no sample
    survives, all are kept too: the target regions are built on the kept samples, and none
    would leave the target without regions. Rule ``none`` (the ablation) keeps all.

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
