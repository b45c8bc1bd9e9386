"""Transfer metrics of Taylor & Stone (2009), as docs/method.md (Metrics) defines them.

Shapes: ``E`` episodes; ``(..., E)`` means one return curve ``(E,)`` or a batch of seeds
``(B, E)``, and results keep the leading axes. Episode numbers are 1-based positions.
"TL" is the transferring agent (DATL_AN), "baseline" the agent without transfer (GSL).

How seeds enter. The paper reports each metric as mean and std over 30 runs; runs of
different agents are independent, so nothing pairs TL seed ``b`` with baseline seed ``b``.
Per-seed values therefore compare one TL run with the baseline's *seed-mean*:

- ``jumpstart``: TL run's early mean return minus the baseline's early mean over its seeds;
- ``transfer_ratio``: TL run's area against the baseline's mean-curve area, with the shift
  taken from the two mean curves. Areas are linear in the curve, so the mean over seeds of
  the per-seed ratios equals the ratio of the mean curves, which is the docs/method.md (Metrics) definition;
- ``time_to_threshold``: the threshold is the baseline's asymptotic performance (mean over
  its seeds), and each TL run either reaches it or does not.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from datlan.metrics.learning import final_level, moving_average

__all__ = [
    "early_performance",
    "jumpstart",
    "asymptotic_performance",
    "area_under_curve",
    "transfer_ratio",
    "ThresholdTime",
    "time_to_threshold",
]


def early_performance(returns: np.ndarray, first: int, last: int) -> np.ndarray:
    """Mean return over episodes ``first .. last`` (1-based, inclusive).

    Parameters
    ----------
    returns : array (..., E)
    first, last : int
        docs/method.md, Metrics: 11 and 20, the first ten episodes after exploration.

    Returns
    -------
    array (...)
    """
    returns = np.asarray(returns, dtype=np.float64)
    if not 1 <= first <= last:
        raise ValueError(f"episode range must satisfy 1 <= first <= last, got {first}..{last}")
    if returns.shape[-1] < last:
        raise ValueError(f"episodes {first}..{last} need {last} episodes, got {returns.shape[-1]}")
    return returns[..., first - 1 : last].mean(axis=-1)


def jumpstart(tl_returns: np.ndarray, baseline_returns: np.ndarray, first: int, last: int) -> np.ndarray:
    """Jumpstart: early mean return of the TL agent minus that of the baseline.

    Parameters
    ----------
    tl_returns : array (..., E)
        Return curves of the transferring agent, one per seed (or one mean curve).
    baseline_returns : array (..., E')
        Return curves of the baseline; all its curves are averaged (see module docstring).
    first, last : int
        1-based inclusive episode range (docs/method.md, Metrics: 11..20).

    Returns
    -------
    array, shape of ``tl_returns`` without the last axis

    >>> jumpstart(np.array([[0.0, 4.0, 6.0]]), np.array([[0.0, 1.0, 1.0], [0.0, 3.0, 3.0]]), 2, 3)
    array([3.])
    """
    baseline = early_performance(baseline_returns, first, last).mean()
    return early_performance(tl_returns, first, last) - baseline


def asymptotic_performance(returns: np.ndarray, n_final: int) -> np.ndarray:
    """Asymptotic performance: mean return over the last ``n_final`` learning episodes.

    Parameters
    ----------
    returns : array (..., E)
    n_final : int
        docs/method.md, Metrics: 100.

    Returns
    -------
    array (...)
    """
    return final_level(returns, n_final)


def area_under_curve(returns: np.ndarray, floor: float) -> np.ndarray:
    """Area between a return curve and ``floor``: ``sum_k (returns[k] - floor)``, one unit per episode.

    Parameters
    ----------
    returns : array (..., E)
    floor : float
        The shift; docs/method.md, Metrics uses the lowest mean return either compared curve reaches, which makes
        both areas non-negative.

    Returns
    -------
    array (...)
    """
    return (np.asarray(returns, dtype=np.float64) - floor).sum(axis=-1)


def transfer_ratio(tl_returns: np.ndarray, baseline_curve: np.ndarray, floor: float | None = None) -> np.ndarray:
    """Transfer ratio in percent: ``100 (A_TL - A_base) / |A_base|``.

    Parameters
    ----------
    tl_returns : array (..., E)
        The TL agent's mean return curve, or its per-seed curves.
    baseline_curve : array (E,)
        The baseline's mean return curve.
    floor : float, optional
        Shift of both curves before taking areas. Default: the lowest value either curve reaches,
        which is the docs/method.md (Metrics) definition when both arguments are mean curves. For per-seed values pass
        the floor of the two mean curves (see the module docstring).

    Returns
    -------
    array (...)
        NaN where the baseline area is zero (a flat baseline at the floor).

    >>> transfer_ratio(np.array([0.0, 2.0, 4.0]), np.array([0.0, 1.0, 2.0]))
    array(100.)
    """
    tl_returns = np.asarray(tl_returns, dtype=np.float64)
    baseline_curve = np.asarray(baseline_curve, dtype=np.float64)
    if baseline_curve.ndim != 1 or baseline_curve.shape[0] != tl_returns.shape[-1]:
        raise ValueError(
            f"baseline_curve must be one curve of {tl_returns.shape[-1]} episodes, got shape {baseline_curve.shape}"
        )
    if floor is None:
        floor = float(min(tl_returns.min(), baseline_curve.min()))
    area_tl = area_under_curve(tl_returns, floor)
    area_base = float(area_under_curve(baseline_curve, floor))
    if area_base == 0.0:
        return np.full(area_tl.shape, np.nan)
    return np.asarray(100.0 * (area_tl - area_base) / abs(area_base))


class ThresholdTime(NamedTuple):
    """Result of :func:`time_to_threshold`.

    Attributes
    ----------
    episode : array (...) of float
        1-based episode at which the moving average first reaches the threshold; NaN if never.
    reached : array (...) of bool
        Whether the threshold was reached within the run.
    """

    episode: np.ndarray
    reached: np.ndarray


def time_to_threshold(returns: np.ndarray, threshold: float, window: int) -> ThresholdTime:
    """Time to threshold: first episode whose ``window``-episode moving average return is ``>= threshold``.

    Parameters
    ----------
    returns : array (..., E)
        Return curves of the TL agent.
    threshold : float
        docs/method.md, Metrics: the baseline's asymptotic performance.
    window : int
        docs/method.md, Metrics: 10. The average exists from episode ``window`` on, so the answer is ``>= window``.

    Returns
    -------
    ThresholdTime
        ``episode`` NaN and ``reached`` False where the run never reaches the threshold.

    >>> time_to_threshold(np.array([0.0, 2.0, 4.0, 6.0]), threshold=3.0, window=2)
    ThresholdTime(episode=array(3.), reached=array(True))
    """
    average = moving_average(returns, window)  # (..., E - w + 1)
    above = average >= threshold
    reached = above.any(axis=-1)
    episode = np.where(reached, np.argmax(above, axis=-1) + window, np.nan)
    return ThresholdTime(episode=episode, reached=np.asarray(reached))
