"""KNN filter: the exact tree search (cKDTree candidates, certified) over 100,000 samples against a per-row sort.

The fast run is :func:`datlan.transfer.knn.knn_filter` on ``N`` samples of width ``F`` (the
DANN's embedding width, ``conf/dann/default.yaml``) shaped like DANN embeddings: 3-D states
(e.g. row, col, heading) pushed through a random ReLU layer, labelled by a grid of 8 "regions";
the plain run is :func:`datlan.transfer.knn.nearest_neighbours_plain` (one stable sort per query) on
the first queries of the same set, against all ``N``. Rates are queries per second.
"""

from __future__ import annotations

import numpy as np

from bench.harness import BenchResult, timed
from datlan.transfer.dann import DannConfig
from datlan.transfer.knn import KnnConfig, knn_filter, nearest_neighbours_plain

N_SAMPLES = 100_000  # issue 5: "100,000 samples take seconds, not minutes"
N_PLAIN = 200        # plain queries: a per-row sort of 100,000 distances is slow by design


def _features(n: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    states = rng.uniform(size=(n, 3))                                          # (N, 3)
    labels = (states[:, 0] > 0.5) * 4 + (states[:, 1] > 0.5) * 2 + (states[:, 2] > 0.5)
    features = np.maximum(states @ rng.normal(size=(3, width)) + rng.normal(size=width), 0.0)  # (N, F)
    return features, labels


def run(quick: bool = False) -> list[BenchResult]:
    n = 20_000 if quick else N_SAMPLES
    width = DannConfig().feature_widths[-1]
    config = KnnConfig()
    x, labels = _features(n, width)
    knn_filter(x[:50], labels[:50], config)  # compile (or load the numba cache) outside the timing
    keep, seconds = timed(lambda: knn_filter(x, labels, config))
    _, ref_seconds = timed(lambda: nearest_neighbours_plain(x[:N_PLAIN], x, config.k, exclude_self=True))
    return [BenchResult(f"knn filter (N={n:,}, F={width}, k={config.k})", n, seconds, N_PLAIN, ref_seconds,
                        note=f"kept {keep.mean():.1%}; rates are queries/s")]
