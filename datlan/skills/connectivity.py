"""The connectivity graph of GSL (Shoeleh & Asadpour 2017; docs/method.md, GSL).

The agent's random experience becomes a weighted undirected graph whose communities are the
accessible regions (:mod:`datlan.skills.regions`).

- Discrete worlds (Four Room): every visited state is a node; an edge joins two states the
  agent moved between, weighted by how often it did (either direction).
- Continuous worlds (Combat): at most ``max_nodes`` visited states, subsampled, are the nodes;
  each transition counts on the edge between the nearest nodes of its two ends; on top, every
  node gets k-nearest-neighbour edges of weight ``exp(-d^2 / sigma)``, sigma the median squared
  kNN distance, so that nearby states stay connected where the walk passed only once.

A transition that stays in its node (a wall hit, or both ends nearest the same node) carries
no connectivity and adds no self-loop: Louvain would count it as internal weight and favour
whatever region holds the walls.

Shapes: ``T`` transitions, ``N`` nodes, ``d`` state dimensions. Points are given in the
coordinates the caller wants distances in; the agents pass the scaled state ``env.scale(s)``.

Example
-------
>>> import numpy as np
>>> s = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
>>> s2 = np.array([[0.0, 1.0], [0.0, 0.0], [0.0, 1.0]])
>>> g = connectivity_graph(s, s2, discrete=True)
>>> g.n_nodes, g.graph[0][1]["weight"]
(2, 3.0)

Building costs O(T log T) for the discrete graph and O(T N + N^2) for the continuous one
(brute-force nearest nodes, compiled).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from datlan.skills.nearest import k_nearest

if TYPE_CHECKING:
    import networkx as nx

__all__ = ["ConnectivityConfig", "ConnectivityGraph", "connectivity_graph"]


@dataclass(frozen=True)
class ConnectivityConfig:
    """Numbers of the connectivity graph (``conf/skills/gsl.yaml``: ``connectivity``).

    Parameters
    ----------
    max_nodes : int
        Continuous worlds: at most this many subsampled states become nodes (docs/method.md, GSL: 2,000).
    n_neighbors : int
        Continuous worlds: k of the k-nearest-neighbour edges (docs/method.md, GSL: 10).
    """

    max_nodes: int = 2000
    n_neighbors: int = 10

    def __post_init__(self) -> None:
        if self.max_nodes < 2:
            raise ValueError(f"max_nodes must be >= 2, got {self.max_nodes}")
        if self.n_neighbors < 1:
            raise ValueError(f"n_neighbors must be >= 1, got {self.n_neighbors}")


@dataclass(frozen=True)
class ConnectivityGraph:
    """Nodes and weighted edges of the connectivity graph.

    Attributes
    ----------
    nodes : ndarray, shape (N, d)
        Coordinates of each node, sorted lexicographically (node ``i`` is ``nodes[i]``).
    graph : networkx.Graph
        Nodes ``0..N-1``, each edge with a float ``weight``.
    discrete : bool
        Whether nodes are the world's states themselves (True) or a subsample (False).
    """

    nodes: np.ndarray
    graph: nx.Graph
    discrete: bool

    @property
    def n_nodes(self) -> int:
        return int(self.nodes.shape[0])

    def edge_array(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Edges as arrays ``(u (M,), v (M,), weight (M,))`` with ``u < v``, sorted."""
        edges = sorted((min(u, v), max(u, v), w) for u, v, w in self.graph.edges(data="weight"))
        if not edges:
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty.copy(), np.zeros(0)
        u, v, w = zip(*edges)
        return np.array(u, dtype=np.int64), np.array(v, dtype=np.int64), np.array(w, dtype=np.float64)


def _check_transitions(states: np.ndarray, next_states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    states = np.asarray(states, dtype=np.float64)
    next_states = np.asarray(next_states, dtype=np.float64)
    if states.ndim != 2 or states.shape != next_states.shape:
        raise ValueError(
            "states and next_states must both have shape (T, d), got "
            f"{states.shape} and {next_states.shape}"
        )
    if states.shape[0] == 0:
        raise ValueError("no transitions: the connectivity graph needs at least one (state, next_state)")
    return states, next_states


def _graph_from_counts(n_nodes: int, u: np.ndarray, v: np.ndarray, w: np.ndarray) -> nx.Graph:
    """An undirected graph whose edge weights are the sums of ``w`` over (u, v) pairs, self-loops dropped."""
    import networkx as nx  # here, not at the top: stages that only read skill ids skip its import time

    keep = u != v
    lo = np.minimum(u[keep], v[keep])
    hi = np.maximum(u[keep], v[keep])
    w = w[keep]
    graph = nx.Graph()
    graph.add_nodes_from(range(n_nodes))
    if lo.size:
        pairs, inverse = np.unique(np.stack([lo, hi], axis=1), axis=0, return_inverse=True)
        weight = np.bincount(inverse.ravel(), weights=w, minlength=pairs.shape[0])  # (M,)
        graph.add_weighted_edges_from(
            (int(a), int(b), float(c)) for (a, b), c in zip(pairs, weight)
        )
    return graph


def connectivity_graph(
    states: np.ndarray,
    next_states: np.ndarray,
    *,
    discrete: bool,
    config: ConnectivityConfig = ConnectivityConfig(),
    rng: np.random.Generator | None = None,
) -> ConnectivityGraph:
    """The connectivity graph of the transitions ``states[t] -> next_states[t]``.

    Parameters
    ----------
    states, next_states : ndarray, shape (T, d)
        Both ends of each transition (the scaled state of the random exploration episodes).
    discrete : bool
        True for worlds with finitely many states (every visited state is a node).
    config : ConnectivityConfig
        ``max_nodes`` and ``n_neighbors`` (used when ``discrete`` is False).
    rng : numpy.random.Generator, optional
        Draws the node subsample; needed only when a continuous world visited more than
        ``max_nodes`` distinct states.

    Returns
    -------
    ConnectivityGraph
    """
    states, next_states = _check_transitions(states, next_states)
    n_transitions = states.shape[0]
    visited = np.unique(np.concatenate([states, next_states]), axis=0)  # (V, d), sorted
    if discrete:
        nodes = visited
        both = np.concatenate([states, next_states])
        _, index = np.unique(both, axis=0, return_inverse=True)
        index = index.ravel()
        u, v = index[:n_transitions], index[n_transitions:]
        graph = _graph_from_counts(nodes.shape[0], u, v, np.ones(n_transitions))
        return ConnectivityGraph(nodes=nodes, graph=graph, discrete=True)

    if visited.shape[0] > config.max_nodes:
        if rng is None:
            raise ValueError(
                f"{visited.shape[0]} distinct states exceed max_nodes={config.max_nodes}: "
                "pass rng to draw the node subsample"
            )
        pick = np.sort(rng.choice(visited.shape[0], size=config.max_nodes, replace=False))
        nodes = visited[pick]
    else:
        nodes = visited
    n_nodes = nodes.shape[0]
    u, _ = k_nearest(states, nodes, 1)
    v, _ = k_nearest(next_states, nodes, 1)
    u_all, v_all, w_all = [u[:, 0]], [v[:, 0]], [np.ones(n_transitions)]
    k = min(config.n_neighbors, n_nodes - 1)
    if k >= 1:
        # k+1 nearest of each node among the nodes: the first is the node itself
        neighbors, sq_dist = k_nearest(nodes, nodes, k + 1)
        neighbors, sq_dist = neighbors[:, 1:], sq_dist[:, 1:]  # (N, k)
        sigma = float(np.median(sq_dist))
        if sigma <= 0.0:
            sigma = 1.0  # every neighbour coincides: any positive scale gives weight 1
        source = np.repeat(np.arange(n_nodes), k)
        # a pair that are each other's neighbours appears twice: keep one
        lo = np.minimum(source, neighbors.ravel())
        hi = np.maximum(source, neighbors.ravel())
        pairs, first = np.unique(np.stack([lo, hi], axis=1), axis=0, return_index=True)
        weight = np.exp(-sq_dist.ravel()[first] / sigma)
        u_all.append(pairs[:, 0])
        v_all.append(pairs[:, 1])
        w_all.append(weight)
    graph = _graph_from_counts(
        n_nodes, np.concatenate(u_all), np.concatenate(v_all), np.concatenate(w_all)
    )
    return ConnectivityGraph(nodes=nodes, graph=graph, discrete=False)
