"""Accessible regions, the region graph, border states and skill ids (docs/method.md, GSL).

GSL's skills are the communities of the connectivity graph ("accessible regions"). Here:

- :func:`accessible_regions` runs Louvain (networkx) with a configurable resolution, merges
  every community under ``min_region_size`` nodes into its best-connected neighbour, and
  numbers the regions canonically (by their lowest node);
- :func:`region_adjacency` is the region graph as a symmetric matrix of crossing weights;
- :func:`border_states` marks the nodes with an edge leaving their region;
- :func:`skill_id` gives any state, seen or unseen, the majority region of its nearest nodes.

The skill id of an option is its source region, so a state's skill id is also the region whose
options may start there.

Shapes: ``N`` nodes, ``R`` regions, ``M`` query states, ``d`` dimensions.

Example
-------
>>> import numpy as np
>>> from datlan.skills.connectivity import connectivity_graph
>>> pairs = [(0, 1), (1, 2), (0, 2), (2, 3), (3, 4), (4, 5), (3, 5)]  # two triangles
>>> s = np.array([[float(a)] for a, _ in pairs])
>>> s2 = np.array([[float(b)] for _, b in pairs])
>>> g = connectivity_graph(s, s2, discrete=True)
>>> regions = accessible_regions(g, RegionConfig(resolution=1.0, min_region_size=1), seed=0)
>>> regions.labels.tolist(), regions.border.tolist()
([0, 0, 0, 1, 1, 1], [False, False, True, True, False, False])
>>> skill_id(np.array([[4.2]]), g, regions).tolist()
[1]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from datlan.skills.connectivity import ConnectivityGraph
from datlan.skills.nearest import nearest_vote_many

__all__ = [
    "RegionConfig",
    "AccessibleRegions",
    "accessible_regions",
    "merge_small_regions",
    "regions_from_labels",
    "region_adjacency",
    "border_states",
    "skill_id",
]


@dataclass(frozen=True)
class RegionConfig:
    """Numbers of the accessible regions (``conf/skills/gsl.yaml``: ``regions``).

    Parameters
    ----------
    resolution : float
        Louvain resolution; 0.5 recovers the four rooms of ``classic`` (docs/method.md, GSL).
    min_region_size : int
        Communities with fewer nodes merge into their best-connected neighbour.
    n_nearest : int
        k of the nearest-node vote that gives unseen states their skill id.
    """

    resolution: float = 0.5
    min_region_size: int = 8
    n_nearest: int = 5

    def __post_init__(self) -> None:
        if self.resolution <= 0:
            raise ValueError(f"resolution must be > 0, got {self.resolution}")
        if self.min_region_size < 1:
            raise ValueError(f"min_region_size must be >= 1, got {self.min_region_size}")
        if self.n_nearest < 1:
            raise ValueError(f"n_nearest must be >= 1, got {self.n_nearest}")


@dataclass(frozen=True)
class AccessibleRegions:
    """The regions of a connectivity graph.

    Attributes
    ----------
    labels : ndarray of int64, shape (N,)
        Region of each node, ``0..R-1``, numbered by each region's lowest node.
    adjacency : ndarray, shape (R, R)
        Total edge weight between regions (symmetric, zero diagonal); ``> 0`` means adjacent.
    border : ndarray of bool, shape (N,)
        Nodes with an edge into another region.
    n_nearest : int
        k of the nearest-node vote used by :func:`skill_id`.
    """

    labels: np.ndarray
    adjacency: np.ndarray
    border: np.ndarray
    n_nearest: int

    @property
    def n_regions(self) -> int:
        return int(self.adjacency.shape[0])

    def sizes(self) -> np.ndarray:
        """Nodes per region, shape (R,)."""
        return np.bincount(self.labels, minlength=self.n_regions)

    def adjacent_pairs(self) -> np.ndarray:
        """Ordered pairs ``(i, j)`` of adjacent regions, shape (P, 2), sorted: one option each."""
        i, j = np.nonzero(self.adjacency > 0)
        return np.stack([i, j], axis=1).astype(np.int64)


def _canonical(labels: np.ndarray) -> np.ndarray:
    """Renumber labels 0..R-1 in the order of each label's first (lowest) node."""
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return rank[inverse.ravel()].astype(np.int64)


def region_adjacency(graph: ConnectivityGraph, labels: np.ndarray) -> np.ndarray:
    """Crossing edge weight between each pair of regions, shape (R, R), symmetric."""
    labels = np.asarray(labels, dtype=np.int64)
    n_regions = int(labels.max()) + 1 if labels.size else 0
    adjacency = np.zeros((n_regions, n_regions))  # (R, R)
    u, v, w = graph.edge_array()
    a, b = labels[u], labels[v]
    cross = a != b
    np.add.at(adjacency, (a[cross], b[cross]), w[cross])
    np.add.at(adjacency, (b[cross], a[cross]), w[cross])
    return adjacency


def border_states(graph: ConnectivityGraph, labels: np.ndarray) -> np.ndarray:
    """Nodes with at least one edge into another region, shape (N,) bool."""
    labels = np.asarray(labels, dtype=np.int64)
    border = np.zeros(graph.n_nodes, dtype=bool)
    u, v, _ = graph.edge_array()
    cross = labels[u] != labels[v]
    border[u[cross]] = True
    border[v[cross]] = True
    return border


def merge_small_regions(graph: ConnectivityGraph, labels: np.ndarray, min_size: int) -> np.ndarray:
    """Merge every region under ``min_size`` nodes into its best-connected neighbour.

    The smallest region (lowest label among equals) goes first, into the neighbour sharing the
    most edge weight with it (lowest label among equals); a region with no edge to any other
    joins the region of the nearest node outside it. Repeats until every region has at least
    ``min_size`` nodes or one region is left. Returns canonical labels, shape (N,).
    """
    labels = _canonical(np.asarray(labels, dtype=np.int64))
    while True:
        sizes = np.bincount(labels)
        if sizes.size <= 1 or sizes.min() >= min_size:
            return labels
        small = int(np.argmin(sizes))
        weights = region_adjacency(graph, labels)[small]
        if weights.max() > 0:
            into = int(np.argmax(weights))
        else:
            inside = labels == small
            outside = np.nonzero(~inside)[0]
            diff = graph.nodes[outside][:, None, :] - graph.nodes[inside][None, :, :]
            nearest = outside[int(np.argmin((diff**2).sum(axis=2).min(axis=1)))]
            into = int(labels[nearest])
        labels = _canonical(np.where(labels == small, into, labels))


def regions_from_labels(graph: ConnectivityGraph, labels: np.ndarray, n_nearest: int = RegionConfig.n_nearest) -> AccessibleRegions:
    """The :class:`AccessibleRegions` of given node labels (N,), renumbered canonically.

    For regions that come from elsewhere than Louvain (hand-made rooms in tests, or target
    regions from DANN-assigned skill ids).
    """
    labels = _canonical(np.asarray(labels, dtype=np.int64))
    return AccessibleRegions(
        labels=labels,
        adjacency=region_adjacency(graph, labels),
        border=border_states(graph, labels),
        n_nearest=int(n_nearest),
    )


def accessible_regions(
    graph: ConnectivityGraph, config: RegionConfig = RegionConfig(), *, seed: int
) -> AccessibleRegions:
    """Louvain communities of the connectivity graph, small ones merged.

    Parameters
    ----------
    graph : ConnectivityGraph
    config : RegionConfig
    seed : int
        Louvain's seed (draw it from the consumer's generator: ``int(rng.integers(2**31))``).

    Returns
    -------
    AccessibleRegions
    """
    import networkx as nx  # here, not at the top: stages that only read skill ids skip its import time

    if graph.n_nodes == 0:
        raise ValueError("the connectivity graph has no nodes")
    communities = nx.community.louvain_communities(
        graph.graph, weight="weight", resolution=config.resolution, seed=int(seed)
    )
    labels = np.empty(graph.n_nodes, dtype=np.int64)
    for label, members in enumerate(communities):
        labels[list(members)] = label
    labels = merge_small_regions(graph, labels, config.min_region_size)
    return regions_from_labels(graph, labels, config.n_nearest)


def skill_id(points: np.ndarray, graph: ConnectivityGraph, regions: AccessibleRegions) -> np.ndarray:
    """The skill id (region) of each state: its node's region if it is a node, else the
    majority region of its ``regions.n_nearest`` nearest nodes.

    Parameters
    ----------
    points : ndarray, shape (M, d)
        States in the graph's coordinates.

    Returns
    -------
    ndarray of int64, shape (M,)
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != graph.nodes.shape[1]:
        raise ValueError(f"points must have shape (M, {graph.nodes.shape[1]}), got {points.shape}")
    k = min(regions.n_nearest, graph.n_nodes)
    return nearest_vote_many(
        points, np.ascontiguousarray(graph.nodes), regions.labels, regions.n_regions, k
    )
