"""Aggregates over seeds and scenarios for the figures: the interquartile mean with stratified
bootstrap intervals (Agarwal et al. 2021, "Deep RL at the edge of the statistical precipice",
the method of the rliable library), bootstrap bands of learning curves, and the interval of a
ratio of two means (interactions as a share of SARSA's).

Randomness comes only from the generator the caller passes (``datlan.rng.make_rng``), so the
same inputs give the same intervals.

Shapes: ``B`` seeds, ``E`` episodes, ``R`` bootstrap resamples.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["iqm", "stratified_bootstrap_iqm", "bootstrap_curve_band", "ratio_interval"]


def _check(confidence: float, n_resamples: int) -> None:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if n_resamples < 1:
        raise ValueError(f"n_resamples must be >= 1, got {n_resamples}")


def iqm(scores: np.ndarray, axis: int = -1) -> np.ndarray:
    """Interquartile mean: the mean of the middle 50% of the scores along ``axis``.

    As rliable (``scipy.stats.trim_mean(x, 0.25)``): ``floor(n / 4)`` values are cut from each end
    of the sorted scores.

    >>> float(iqm(np.array([1.0, 2.0, 3.0, 4.0, 100.0, -50.0, 5.0, 6.0])))
    3.5
    """
    x = np.sort(np.asarray(scores, dtype=np.float64), axis=axis)
    n = x.shape[axis]
    if n == 0:
        raise ValueError("iqm of no scores")
    cut = n // 4
    return np.take(x, np.arange(cut, n - cut), axis=axis).mean(axis=axis)


def stratified_bootstrap_iqm(
    scores: Mapping[str, np.ndarray] | Sequence[np.ndarray],
    rng: np.random.Generator,
    confidence: float,
    n_resamples: int,
) -> tuple[float, float, float]:
    """IQM over every run of every task, with a stratified percentile bootstrap interval.

    Each resample draws, within every task separately, as many runs as the task has (with
    replacement), pools the tasks and takes the IQM.

    Parameters
    ----------
    scores : mapping or sequence of array (B_t,)
        One array of per-seed scores per task (scenario); NaN seeds are dropped.
    rng : numpy.random.Generator
    confidence : float
    n_resamples : int

    Returns
    -------
    (iqm, low, high)
        NaN for no scores; ``low == high == iqm`` when every task has one run.
    """
    _check(confidence, n_resamples)
    tasks = list(scores.values()) if isinstance(scores, Mapping) else list(scores)
    tasks = [t[~np.isnan(t)] for t in (np.asarray(t, dtype=np.float64).ravel() for t in tasks)]
    tasks = [t for t in tasks if t.size]
    if not tasks:
        return float("nan"), float("nan"), float("nan")
    point = float(iqm(np.concatenate(tasks)))
    resampled = [t[rng.integers(0, t.size, size=(n_resamples, t.size))] for t in tasks]  # each (R, B_t)
    stats = iqm(np.concatenate(resampled, axis=1), axis=1)  # (R,)
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(stats, [alpha, 1.0 - alpha])
    return point, float(low), float(high)


def bootstrap_curve_band(
    curves: np.ndarray, rng: np.random.Generator, confidence: float, n_resamples: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-episode mean over seeds with a percentile bootstrap interval (seeds resampled whole).

    Parameters
    ----------
    curves : array (B, E)
        One curve per seed.

    Returns
    -------
    (mean, low, high) : arrays (E,)
        ``low``/``high`` NaN with fewer than two seeds.
    """
    _check(confidence, n_resamples)
    curves = np.asarray(curves, dtype=np.float64)
    if curves.ndim != 2:
        raise ValueError(f"bootstrap_curve_band takes curves of shape (B, E), got {curves.shape}")
    mean = curves.mean(axis=0)
    if curves.shape[0] < 2:
        nan = np.full_like(mean, np.nan)
        return mean, nan, nan.copy()
    index = rng.integers(0, curves.shape[0], size=(n_resamples, curves.shape[0]))  # (R, B)
    means = curves[index].mean(axis=1)  # (R, E)
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(means, [alpha, 1.0 - alpha], axis=0)
    return mean, low, high


def ratio_interval(
    numerator: np.ndarray, denominator: np.ndarray, rng: np.random.Generator, confidence: float, n_resamples: int
) -> tuple[float, float, float]:
    """``mean(numerator) / mean(denominator)`` with a percentile bootstrap interval.

    The two samples are independent (different agents' seeds) and are resampled independently;
    NaN entries are dropped first.

    Returns
    -------
    (ratio, low, high)
        NaN when either sample is empty; ``low``/``high`` NaN when either has fewer than two values.

    >>> ratio_interval(np.array([1.0, 3.0]), np.array([4.0, 4.0]), np.random.default_rng(0), 0.9, 50)[0]
    0.5
    """
    _check(confidence, n_resamples)
    a = np.asarray(numerator, dtype=np.float64)
    b = np.asarray(denominator, dtype=np.float64)
    a, b = a[~np.isnan(a)], b[~np.isnan(b)]
    if a.size == 0 or b.size == 0:
        return float("nan"), float("nan"), float("nan")
    ratio = float(a.mean() / b.mean())
    if a.size < 2 or b.size < 2:
        return ratio, float("nan"), float("nan")
    top = a[rng.integers(0, a.size, size=(n_resamples, a.size))].mean(axis=1)  # (R,)
    bottom = b[rng.integers(0, b.size, size=(n_resamples, b.size))].mean(axis=1)  # (R,)
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(top / bottom, [alpha, 1.0 - alpha])
    return ratio, float(low), float(high)
