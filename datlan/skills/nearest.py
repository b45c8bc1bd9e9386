"""Nearest graph nodes and the nearest-node vote, compiled.

The skill id of a state that is not a node (a continuous state, or a cell the random walk
never visited) is the majority region of its ``k`` nearest nodes (docs/method.md, GSL). The same compiled
functions serve the library (:func:`datlan.skills.regions.skill_id`) and the option engine's
inner loop (:mod:`datlan.agents.options`), so both give every state the same region.

Rules, chosen so that the answer is a function of the state alone:

- distance is squared Euclidean; among equal distances the lower node index is nearer;
- a state that coincides with a node (distance 0) takes that node's region;
- otherwise the region with most votes among the ``k`` nearest wins; a tie goes to the tied
  region that holds the nearest voter.

Shapes: ``M`` query points, ``N`` nodes, ``d`` dimensions, ``k`` neighbours.
Brute force, O(M N (d + k)); N is at most a few thousand here.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["k_nearest", "nearest_vote", "nearest_vote_many"]


@njit(cache=True)
def _k_nearest_one(x, nodes, k, out_index, out_sq):
    """Fill ``out_index (k,)`` and ``out_sq (k,)`` with the k nearest nodes of ``x (d,)``."""
    n_nodes, dim = nodes.shape
    filled = 0
    for i in range(n_nodes):
        dist = 0.0
        for j in range(dim):
            diff = nodes[i, j] - x[j]
            dist += diff * diff
        if filled < k:
            pos = filled
            filled += 1
        elif dist < out_sq[k - 1]:
            pos = k - 1
        else:
            continue
        # insertion: strict < keeps the earlier (lower) index first among equal distances
        while pos > 0 and dist < out_sq[pos - 1]:
            out_sq[pos] = out_sq[pos - 1]
            out_index[pos] = out_index[pos - 1]
            pos -= 1
        out_sq[pos] = dist
        out_index[pos] = i


@njit(cache=True)
def _k_nearest_many(points, nodes, k):
    n_points = points.shape[0]
    index = np.empty((n_points, k), dtype=np.int64)
    sq = np.empty((n_points, k), dtype=np.float64)
    for m in range(n_points):
        _k_nearest_one(points[m], nodes, k, index[m], sq[m])
    return index, sq


def k_nearest(points: np.ndarray, nodes: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` nearest nodes of each point.

    Parameters
    ----------
    points : ndarray, shape (M, d)
    nodes : ndarray, shape (N, d)
    k : int
        ``1 <= k <= N``.

    Returns
    -------
    index : ndarray of int64, shape (M, k)
        Node indices, nearest first (lower index first among equal distances).
    sq_dist : ndarray, shape (M, k)
        Their squared distances.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    nodes = np.ascontiguousarray(nodes, dtype=np.float64)
    if points.ndim != 2 or nodes.ndim != 2 or points.shape[1] != nodes.shape[1]:
        raise ValueError(f"points (M, d) and nodes (N, d) must share d, got {points.shape} and {nodes.shape}")
    if not 1 <= k <= nodes.shape[0]:
        raise ValueError(f"k must be in [1, {nodes.shape[0]}] (the node count), got {k}")
    return _k_nearest_many(points, nodes, int(k))


@njit(cache=True)
def nearest_vote(x, nodes, node_labels, n_labels, k, scratch_index, scratch_sq, scratch_votes):
    """The majority label of the ``k`` nearest nodes of ``x (d,)`` (rules in the module docstring).

    ``scratch_index (k,) int64``, ``scratch_sq (k,)`` and ``scratch_votes (n_labels,) int64``
    are work arrays, passed in so that the engine's inner loop allocates nothing.
    """
    _k_nearest_one(x, nodes, k, scratch_index, scratch_sq)
    if scratch_sq[0] == 0.0:
        return node_labels[scratch_index[0]]
    for r in range(n_labels):
        scratch_votes[r] = 0
    for j in range(k):
        scratch_votes[node_labels[scratch_index[j]]] += 1
    best = node_labels[scratch_index[0]]
    for j in range(1, k):
        label = node_labels[scratch_index[j]]
        if scratch_votes[label] > scratch_votes[best]:
            best = label
    return best


@njit(cache=True)
def nearest_vote_many(points, nodes, node_labels, n_labels, k):
    """:func:`nearest_vote` for each row of ``points (M, d)``; returns ``(M,) int64``."""
    out = np.empty(points.shape[0], dtype=np.int64)
    index = np.empty(k, dtype=np.int64)
    sq = np.empty(k, dtype=np.float64)
    votes = np.empty(n_labels, dtype=np.int64)
    for m in range(points.shape[0]):
        out[m] = nearest_vote(points[m], nodes, node_labels, n_labels, k, index, sq, votes)
    return out
