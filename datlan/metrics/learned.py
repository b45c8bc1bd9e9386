"""Whether a run learned its task, and comparisons of interactions where some runs did not.

A run has *learned* when its final level is a success (docs/metrics.md, "Learned runs"):

- Four Room (:data:`STEPS`): the mean length of the last ``n_final`` learning episodes is at
  most ``factor`` times the optimal mean path over the learning start states (known exactly by
  breadth-first search); the greedy evaluation is judged the same way against the optimal mean
  over the evaluation starts, and reported apart;
- Combat (:data:`VICTORY`): the share of victories among the last ``n_final`` learning episodes
  is at least ``level``.

Interactions to convergence exist only for learned runs. A run that did not learn is
*censored*: it would have needed more interactions than it had, and a comparison treats it as
needing more than any run that learned (ranked last, tied with the other censored runs).
:func:`censored_superiority` and :func:`censored_rank_test` compare two samples that way: the
probability that a run of the first needs fewer interactions than a run of the second (ties
count half), and a one-sided Mann-Whitney test on the same ranks. With every censored value
above every observed one, Gehan's generalized Wilcoxon test for censored samples is exactly
this Mann-Whitney test.

Shapes: ``E`` episodes; any leading axes (``B`` seeds) are kept.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats

from datlan.metrics.learning import final_level

__all__ = [
    "STEPS",
    "VICTORY",
    "SuccessTarget",
    "learned_by_steps",
    "victory_rate",
    "learned_by_victory",
    "censor",
    "censored_superiority",
    "censored_rank_test",
]

#: A world whose success is reaching a goal on a short path (Four Room).
STEPS = "steps"
#: A world whose success is winning the episode (Combat).
VICTORY = "victory"


@dataclass(frozen=True)
class SuccessTarget:
    """What a successful final level is in one world.

    Attributes
    ----------
    kind : str
        :data:`STEPS` or :data:`VICTORY`.
    optimal_steps : float
        :data:`STEPS` only: the optimal mean path length over the learning start states
        (learning episodes start uniformly over ``world.start_states``).
    optimal_eval_steps : float
        :data:`STEPS` only: the optimal mean path length over ``world.eval_starts``.
    """

    kind: str
    optimal_steps: float = math.nan
    optimal_eval_steps: float = math.nan

    def __post_init__(self) -> None:
        if self.kind not in (STEPS, VICTORY):
            raise ValueError(f"success target kind must be {STEPS!r} or {VICTORY!r}, got {self.kind!r}")
        if self.kind == STEPS:
            for name in ("optimal_steps", "optimal_eval_steps"):
                value = getattr(self, name)
                if not (value > 0 and math.isfinite(value)):
                    raise ValueError(f"a steps target needs {name} > 0 (an optimal mean path), got {value}")


def learned_by_steps(steps: np.ndarray, optimal: float, factor: float, n_final: int) -> np.ndarray:
    """Final-window mean steps within ``factor`` of the optimal mean path.

    Parameters
    ----------
    steps : array (..., E)
        Episode lengths.
    optimal : float
        Optimal mean path length over the states the episodes start from.
    factor : float
        Allowed ratio (``metrics.learned_factor``).
    n_final : int
        Episodes of the final window.

    Returns
    -------
    array (...) of bool

    >>> learned_by_steps(np.array([[90.0, 12.0, 10.0], [90.0, 80.0, 80.0]]), 5.0, 3.0, 2)
    array([ True, False])
    """
    return final_level(steps, n_final) <= factor * optimal


def victory_rate(success: np.ndarray, n_final: int) -> np.ndarray:
    """Share of successful episodes among the last ``n_final``.

    Parameters
    ----------
    success : array (..., E) of bool or 0/1

    Returns
    -------
    array (...) of float

    >>> victory_rate(np.array([0, 0, 1, 1, 0, 1]), 4)
    np.float64(0.75)
    """
    return final_level(np.asarray(success, dtype=np.float64), n_final)


def learned_by_victory(success: np.ndarray, level: float, n_final: int) -> np.ndarray:
    """Victory rate over the last ``n_final`` episodes at least ``level`` (``>=``).

    >>> learned_by_victory(np.array([[0, 1, 1, 1], [1, 1, 0, 1]]), 0.75, 4)
    array([ True,  True])
    """
    return victory_rate(success, n_final) >= level


def censor(values: np.ndarray, learned: np.ndarray) -> np.ndarray:
    """Values with every run that did not learn set to +inf (needs more than any learned run).

    Parameters
    ----------
    values : array (B,)
        Interactions to convergence (NaN where not learned).
    learned : array (B,) of bool, or float with NaN where undetermined

    Returns
    -------
    array (n,)
        The runs whose learned status is known: their value where learned, +inf where not. A
        learned run without a value (its moving average never settled within the tolerance of
        its final level during the run) is censored as well: it had not converged by the end.
    """
    values = np.asarray(values, dtype=np.float64)
    learned = np.asarray(learned, dtype=np.float64)
    known = ~np.isnan(learned)
    values, learned = values[known], learned[known] == 1.0
    return np.where(learned & ~np.isnan(values), values, np.inf)


def censored_superiority(a: np.ndarray, b: np.ndarray) -> float:
    """``P(A < B) + P(A = B) / 2`` over all pairs of a run of ``a`` and a run of ``b``.

    Censored runs (+inf, from :func:`censor`) are above every finite value and tie with each
    other. 1 means every run of ``a`` needs fewer interactions than every run of ``b``; NaN when a
    sample is empty.

    >>> censored_superiority(np.array([1.0, 2.0]), np.array([3.0, np.inf]))
    1.0
    >>> censored_superiority(np.array([1.0, np.inf]), np.array([2.0, np.inf]))
    0.625
    """
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.size == 0 or b.size == 0:
        return math.nan
    less = (a[:, None] < b[None, :]).mean()
    tie = (a[:, None] == b[None, :]).mean()  # inf == inf: censored runs tie
    return float(less + 0.5 * tie)


def censored_rank_test(a: np.ndarray, b: np.ndarray, alternative: str) -> float:
    """One-sided p-value of the Mann-Whitney test on censored samples (:func:`censor`).

    Censored runs take one common value above every finite value of both samples, so they are
    ranked last and tied; the test then is Gehan's generalized Wilcoxon test for this censoring.

    Parameters
    ----------
    a, b : array
        Samples with +inf for censored runs.
    alternative : str
        ``"less"``: ``a`` needs fewer interactions than ``b``; ``"greater"``: more.

    Returns
    -------
    float
        The p-value; 1.0 when every value of both samples is the same (no evidence either way),
        NaN when a sample has fewer than 2 runs.
    """
    if alternative not in ("less", "greater"):
        raise ValueError(f"alternative must be 'less' or 'greater', got {alternative!r}")
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.size < 2 or b.size < 2:
        return math.nan
    both = np.concatenate([a, b])
    finite = both[np.isfinite(both)]
    top = (finite.max() + 1.0) if finite.size else 0.0
    a, b = np.where(np.isfinite(a), a, top), np.where(np.isfinite(b), b, top)
    if np.all(a == a[0]) and np.all(b == a[0]):
        return 1.0
    with warnings.catch_warnings():  # ties switch scipy to the normal approximation; it says so
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(stats.mannwhitneyu(a, b, alternative=alternative, method="auto").pvalue)
