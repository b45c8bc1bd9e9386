"""Fourier basis (Konidaris, Osentoski & Thomas 2011), docs/method.md, Learners.

``phi_i(x) = cos(pi c_i . x)`` for ``x`` in ``[0, 1]^d``; the per-feature step size is
``alpha_i = alpha / ||c_i||`` (``alpha`` for the bias ``c = 0``).

Shapes: ``d`` input dims, ``F`` features, ``N`` points.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = [
    "FourierConfig",
    "FourierBasis",
    "fourier_coefficients",
    "sparse_coefficients",
    "fourier_features",
    "fourier_features_sparse",
]

_KINDS = ("auto", "full", "coupled", "independent")


@dataclass(frozen=True)
class FourierConfig:
    """Which Fourier basis a learner uses (defaults: conf/agent/sarsa.yaml).

    Attributes
    ----------
    order : int
        Highest frequency per dimension (docs/method.md, Learners: agent 5, options 3).
    kind : str
        ``auto`` (full while ``(order + 1)^d <= max_full_features``, else coupled),
        ``full``, ``coupled`` (at most 2 non-zero entries per c) or ``independent``
        (at most 1: ``1 + d * order`` features).
    max_full_features : int
        docs/method.md, Learners: the full basis is used up to 5,000 features.
    """

    order: int = 5
    kind: str = "auto"
    max_full_features: int = 5000


def fourier_coefficients(d: int, order: int, max_nonzero: int) -> np.ndarray:
    """Every ``c`` in ``{0..order}^d`` with at most ``max_nonzero`` non-zero entries.

    Sorted by number of non-zero entries, then lexicographically, so that the bias
    ``c = 0`` is row 0. Returns (F, d) float64.

    >>> fourier_coefficients(2, 1, 2).tolist()
    [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]]
    """
    rows = [np.zeros(d, dtype=np.int64)]
    for k in range(1, min(max_nonzero, d) + 1):
        for dims in itertools.combinations(range(d), k):
            for values in itertools.product(range(1, order + 1), repeat=k):
                c = np.zeros(d, dtype=np.int64)
                c[list(dims)] = values
                rows.append(c)
    coefficients = np.array(rows, dtype=np.float64).reshape(-1, d)  # (F, d)
    counts = (coefficients > 0).sum(axis=1)
    keys = [tuple(row) for row in coefficients]
    order_ = sorted(range(len(rows)), key=lambda i: (counts[i], keys[i]))
    return coefficients[order_]


def sparse_coefficients(coefficients: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The non-zero entries of each row of ``coefficients`` (F, d) of whole numbers.

    Returns ``(dims, mults)``, both (F, K) int64 with ``K`` the largest number of non-zero
    entries in a row (at least 1); unused slots hold dim 0 and multiple 0.

    >>> dims, mults = sparse_coefficients(np.array([[0.0, 0.0], [0.0, 2.0], [1.0, 3.0]]))
    >>> dims.tolist(), mults.tolist()
    ([[0, 0], [1, 0], [0, 1]], [[0, 0], [2, 0], [1, 3]])
    """
    if not np.array_equal(coefficients, np.round(coefficients)) or (coefficients < 0).any():
        raise ValueError("Fourier coefficients must be non-negative whole numbers")
    counts = (coefficients != 0).sum(axis=1)
    k = max(1, int(counts.max()) if len(counts) else 1)
    dims = np.zeros((coefficients.shape[0], k), dtype=np.int64)
    mults = np.zeros((coefficients.shape[0], k), dtype=np.int64)
    for i, row in enumerate(coefficients):
        nz = np.flatnonzero(row)
        dims[i, : len(nz)] = nz
        mults[i, : len(nz)] = row[nz]
    return dims, mults


class FourierBasis:
    """A Fourier basis over ``[0, 1]^d``.

    Parameters
    ----------
    d : int
        Input dims (the world's ``n_features_in``).
    order : int
    kind : {"auto", "full", "coupled", "independent"}
    max_full_features : int
        Threshold of ``auto``.

    Attributes
    ----------
    coefficients_ : (F, d) float64
        Row 0 is the bias ``c = 0``.
    alpha_scale_ : (F,) float64
        ``1 / ||c_i||``, 1 for the bias.
    kind_ : str
        The resolved kind (``auto`` becomes ``full`` or ``coupled``).
    nonzero_dims_, nonzero_mults_ : (F, K) int64
        The non-zero entries of each ``c_i`` (padded with multiple 0), ``K`` the most non-zero
        entries of any row: the input of :func:`fourier_features_sparse`.

    Examples
    --------
    >>> FourierBasis(2, 5).n_features
    36
    >>> FourierBasis(6, 5).kind_, FourierBasis(6, 5).n_features
    ('coupled', 406)
    """

    def __init__(self, d: int, order: int, kind: str = "auto", max_full_features: int = 5000):
        if d < 1:
            raise ValueError(f"d must be >= 1, got {d}")
        if order < 0:
            raise ValueError(f"order must be >= 0, got {order}")
        if kind not in _KINDS:
            raise ValueError(f"kind must be one of {_KINDS}, got {kind!r}")
        self.d = d
        self.order = order
        self.kind = kind
        self.max_full_features = max_full_features
        if kind == "auto":
            kind = "full" if (order + 1) ** d <= max_full_features else "coupled"
        self.kind_ = kind
        max_nonzero = {"full": d, "coupled": 2, "independent": 1}[kind]
        self.coefficients_ = fourier_coefficients(d, order, max_nonzero)  # (F, d)
        self.nonzero_dims_, self.nonzero_mults_ = sparse_coefficients(self.coefficients_)  # (F, K)
        norms = np.linalg.norm(self.coefficients_, axis=1)
        self.alpha_scale_ = np.where(norms > 0, 1.0 / np.where(norms > 0, norms, 1.0), 1.0)  # (F,)

    @classmethod
    def from_config(cls, d: int, config: FourierConfig) -> "FourierBasis":
        return cls(d, config.order, config.kind, config.max_full_features)

    @property
    def n_features(self) -> int:
        return int(self.coefficients_.shape[0])

    def features(self, x: np.ndarray) -> np.ndarray:
        """``cos(pi c . x)`` of points ``x`` (..., d): shape (..., F)."""
        x = np.asarray(x, dtype=np.float64)
        return np.cos(np.pi * (x @ self.coefficients_.T))

    def table(self, xs: np.ndarray) -> np.ndarray:
        """Features of every row of ``xs`` (N, d), computed by the kernel: (N, F).

        Discrete worlds precompute this for every state index so that kernels look
        features up instead of computing cosines.
        """
        xs = np.ascontiguousarray(xs, dtype=np.float64)
        out = np.empty((xs.shape[0], self.n_features))  # (N, F)
        for i in range(xs.shape[0]):
            fourier_features(self.coefficients_, xs[i], out[i])
        return out


@njit(cache=True, inline="always")
def fourier_features(coefficients, x, out):
    """Write ``cos(pi c_i . x)`` for every row ``c_i`` of ``coefficients`` (F, d) into ``out`` (F,)."""
    n_features, d = coefficients.shape
    for i in range(n_features):
        dot = 0.0
        for j in range(d):
            dot += coefficients[i, j] * x[j]
        out[i] = np.cos(np.pi * dot)


@njit(cache=True, inline="always")
def fourier_features_sparse(nonzero_dims, nonzero_mults, x, cos_buf, sin_buf, out):
    """``cos(pi c_i . x)`` from the sparse form of the coefficients, into ``out`` (F,).

    Takes ``cos`` and ``sin`` of ``pi x_j`` once per dim, fills ``cos_buf`` and ``sin_buf``
    (d, order + 1) with ``cos(pi m x_j)``, ``sin(pi m x_j)`` by angle addition, then combines
    each feature's non-zero terms by angle addition: 2 d trigonometric calls instead of F
    cosines (4x faster on the 406-feature coupled basis of game5). Agrees with
    :func:`fourier_features` to a few ulps.
    """
    d, width = cos_buf.shape
    for j in range(d):
        c1 = np.cos(np.pi * x[j])
        s1 = np.sin(np.pi * x[j])
        cos_buf[j, 0] = 1.0
        sin_buf[j, 0] = 0.0
        for m in range(1, width):
            cos_buf[j, m] = cos_buf[j, m - 1] * c1 - sin_buf[j, m - 1] * s1
            sin_buf[j, m] = sin_buf[j, m - 1] * c1 + cos_buf[j, m - 1] * s1
    n_features, k = nonzero_dims.shape
    for i in range(n_features):
        c = 1.0
        s = 0.0
        for q in range(k):
            j = nonzero_dims[i, q]
            m = nonzero_mults[i, q]
            c, s = c * cos_buf[j, m] - s * sin_buf[j, m], s * cos_buf[j, m] + c * sin_buf[j, m]
        out[i] = min(1.0, max(-1.0, c))  # rounding may pass 1 by an ulp
