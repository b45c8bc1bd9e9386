"""Learning speed: moving averages, the convergence episode and interactions (docs/method.md, Metrics).

Shapes: ``E`` episodes of one learning run; any leading axes (``B`` seeds, ...) are kept, so
every function works on one curve ``(E,)`` or on a batch ``(B, E)``. Episode numbers are
1-based positions: episode ``k`` is entry ``k - 1`` of the last axis.

Convergence, precisely. Let ``L`` be episode lengths (primitive steps), ``w`` the window and
``F = mean(L[E - n_final:])`` the final level. The moving average ``M_k`` is the mean of
episodes ``k - w + 1 .. k`` and is defined only from episode ``k = w`` on (full windows; no
shorter windows at the start). The convergence episode is the first ``k >= w`` with
``|M_k - F| <= tolerance * |F|``; when no episode qualifies it is NaN. Interactions to
convergence are the cumulative interactions at the end of that episode.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

__all__ = [
    "moving_average",
    "final_level",
    "convergence_episode",
    "interactions_to_convergence",
    "total_interactions",
]


def _check_episodes(x: np.ndarray, need: int, what: str) -> None:
    if x.shape[-1] < need:
        raise ValueError(
            f"{what} needs at least {need} episodes, got {x.shape[-1]}; "
            "run more episodes or shrink the window in conf/metrics"
        )


def moving_average(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average over full windows.

    Parameters
    ----------
    x : array (..., E)
        Per-episode values.
    window : int
        Window length ``w >= 1``.

    Returns
    -------
    array (..., E - w + 1)
        Entry ``j`` is the mean of episodes ``j + 1 .. j + w`` (1-based), i.e. the moving
        average *at* episode ``j + w``.

    >>> moving_average(np.array([1.0, 2.0, 3.0, 4.0]), 2)
    array([1.5, 2.5, 3.5])
    """
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    x = np.asarray(x, dtype=np.float64)
    _check_episodes(x, window, f"a {window}-episode moving average")
    return sliding_window_view(x, window, axis=-1).mean(axis=-1)


def final_level(x: np.ndarray, n_final: int) -> np.ndarray:
    """Mean of the last ``n_final`` episodes.

    Parameters
    ----------
    x : array (..., E)
    n_final : int

    Returns
    -------
    array (...)
    """
    x = np.asarray(x, dtype=np.float64)
    _check_episodes(x, n_final, f"the mean of the last {n_final} episodes")
    return x[..., x.shape[-1] - n_final :].mean(axis=-1)


def convergence_episode(steps: np.ndarray, window: int, tolerance: float, n_final: int) -> np.ndarray:
    """First episode at which the moving average of episode length is within tolerance of its final level.

    Parameters
    ----------
    steps : array (..., E)
        Episode lengths in primitive steps.
    window : int
        Moving-average window ``w`` (docs/method.md, Metrics: 20); the average exists from episode ``w`` on.
    tolerance : float
        Relative tolerance (docs/method.md, Metrics: 0.05).
    n_final : int
        Episodes whose mean length is the final level (docs/method.md, Metrics: 100).

    Returns
    -------
    array (...) of float
        1-based convergence episode, NaN where the moving average never comes within tolerance.

    >>> convergence_episode(np.array([9.0, 7.0, 5.0, 5.0, 5.0]), window=2, tolerance=0.0, n_final=3)
    array(4.)
    """
    steps = np.asarray(steps, dtype=np.float64)
    average = moving_average(steps, window)  # (..., E - w + 1)
    final = final_level(steps, n_final)[..., None]  # (..., 1)
    close = np.abs(average - final) <= tolerance * np.abs(final)
    first = np.argmax(close, axis=-1)
    return np.where(close.any(axis=-1), first + window, np.nan)


def interactions_to_convergence(
    steps: np.ndarray, interactions: np.ndarray, window: int, tolerance: float, n_final: int
) -> np.ndarray:
    """Cumulative interactions up to and including the convergence episode.

    Parameters
    ----------
    steps : array (..., E)
        Episode lengths.
    interactions : array (..., E)
        Cumulative primitive environment steps at the end of each episode, including the
        exploration episodes and the sample queries.
    window, tolerance, n_final
        As in :func:`convergence_episode`.

    Returns
    -------
    array (...) of float
        ``interactions[k - 1]`` for convergence episode ``k``; NaN where there is none.
    """
    interactions = np.asarray(interactions, dtype=np.float64)
    if interactions.shape != np.shape(steps):
        raise ValueError(f"steps {np.shape(steps)} and interactions {interactions.shape} must have one shape")
    episode = convergence_episode(steps, window, tolerance, n_final)
    reached = ~np.isnan(episode)
    index = np.where(reached, episode, 1).astype(np.int64) - 1
    taken = np.take_along_axis(interactions, index[..., None], axis=-1)[..., 0]
    return np.where(reached, taken, np.nan)


def total_interactions(interactions: np.ndarray) -> np.ndarray:
    """Interactions over the whole run: the last cumulative count.

    Parameters
    ----------
    interactions : array (..., E)
        Cumulative interactions per episode.

    Returns
    -------
    array (...)
    """
    interactions = np.asarray(interactions, dtype=np.float64)
    _check_episodes(interactions, 1, "total interactions")
    return interactions[..., -1]
