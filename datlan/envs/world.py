"""What every world offers in Python: the interface shared by Four Room and Combat.

Shapes: ``d`` state dims, ``d'`` fed dims (``feature_mask.sum()``), ``K`` start states,
``N`` states of a batch.
"""

from __future__ import annotations

import numpy as np

from datlan.envs.core import EnvParams

__all__ = ["World", "check_world_set"]


def check_world_set(name: str) -> None:
    """Refuse a world-set name that is not a plain identifier (``main``, ``large``)."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"world_set must be a plain name such as 'main' or 'large', got {name!r}")


class World:
    """Base of the worlds: start states, bounds, scaling; subclasses define ``step``.

    A subclass sets, in its constructor: ``name``, ``n_actions``, ``action_names``,
    ``state_names``, ``state_low`` and ``state_high`` (d,), ``feature_mask`` (d,) bool,
    ``start_states`` (K, d), ``eval_starts`` (K_eval, d), ``max_steps``,
    ``explore_max_steps``, ``discrete`` and ``params`` (:class:`EnvParams`).
    """

    name: str
    discrete: bool
    n_actions: int
    action_names: tuple[str, ...]
    state_names: tuple[str, ...]
    state_low: np.ndarray
    state_high: np.ndarray
    feature_mask: np.ndarray
    start_states: np.ndarray
    eval_starts: np.ndarray
    max_steps: int
    explore_max_steps: int
    params: EnvParams

    @property
    def state_dim(self) -> int:
        """Number of state variables ``d`` (the full state, including constant ones)."""
        return int(self.state_low.shape[0])

    @property
    def n_features_in(self) -> int:
        """Number of dims ``d'`` that :meth:`scale` returns."""
        return int(self.feature_mask.sum())

    def reset(self, rng: np.random.Generator) -> np.ndarray:
        """A start state (d,) drawn uniformly from ``start_states`` (no draw when K = 1)."""
        n_starts = self.start_states.shape[0]
        k = int(rng.integers(0, n_starts)) if n_starts > 1 else 0
        return self.start_states[k].copy()

    def step(
        self, state: np.ndarray, action: int, rng: np.random.Generator, noise: bool = True
    ) -> tuple[np.ndarray, float, bool]:
        """Plain numpy dynamics: ``(s', r, done)``; ``done`` is termination, not the cap."""
        raise NotImplementedError

    def outcome(
        self, state: np.ndarray, action: int, rng: np.random.Generator, noise: bool = True
    ) -> tuple[np.ndarray, float, bool]:
        """The result of ``action`` from any valid ``state``, without side effects.

        Same as :meth:`step` after checking the state and action, so that sample export can
        query states the agent never stood in.
        """
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (self.state_dim,):
            raise ValueError(f"state must have shape ({self.state_dim},), got {state.shape}")
        if np.any(state < self.state_low) or np.any(state > self.state_high):
            raise ValueError(f"state {state.tolist()} is outside the bounds of {self.name}")
        if not 0 <= int(action) < self.n_actions:
            raise ValueError(f"action must be in [0, {self.n_actions}), got {action}")
        return self.step(state, int(action), rng, noise)

    def scale(self, states: np.ndarray) -> np.ndarray:
        """The fed dims of ``states`` (..., d) scaled to ``[0, 1]``: shape (..., d')."""
        states = np.asarray(states, dtype=np.float64)
        low = self.state_low[self.feature_mask]
        span = self.state_high[self.feature_mask] - low
        return (states[..., self.feature_mask] - low) / span
