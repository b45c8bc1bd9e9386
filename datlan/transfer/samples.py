"""Transfer samples (paper eq. 3-4, docs/method.md, DATL_AN): a state and what every action does from it.

For a state ``s`` of a domain with actions ``a_1..a_k`` the sample is::

    x = < s, s'_1 - s, r_1, [Q_1], s'_2 - s, r_2, [Q_2], ..., s'_k - s, r_k, [Q_k] >

The simulators can be queried from any state, so each sample tries every action from ``s``
(``World`` dynamics through the compiled ``env_outcomes``); these ``N x k`` queries are
interactions with the environment and the agents count them. The paper writes ``s'``; we use
the state change ``s' - s``, which carries the same information once ``s`` is in the sample
and makes effects comparable between states (the inter-task action mapping compares them).

One sample per distinct state: the KNN filter's neighbours must be other states, not copies
of the same state (a state visited 50 times would otherwise always agree with itself).
States are kept in order of first visit.

Q-values are off by default (docs/method.md, DATL_AN): target Q-values do not exist before target learning.
With ``include_q``, source Q comes from the learned agent and target Q from discounted
Monte-Carlo returns of the exploration episodes (mean over the visits of each state-action
pair; 0 where a pair was never tried).

Shapes: ``N`` samples, ``d`` state dims, ``A`` actions, ``T`` transitions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from datlan.envs.core import env_outcomes
from datlan.envs.world import World

__all__ = ["SampleConfig", "Samples", "unique_states", "query_samples", "monte_carlo_q"]


@dataclass(frozen=True)
class SampleConfig:
    """Sample settings; defaults equal ``conf/agent/datlan_mf.yaml`` (``samples``).

    Attributes
    ----------
    include_q : bool
        Append each action's Q-value (docs/method.md, DATL_AN ablation; off by default).
    noise : bool
        Query with the learning-time reward noise (Combat); Four Room has none.
    gamma : float
        Discount of the Monte-Carlo target Q-values (docs/method.md, Learners: 0.99).
    """

    include_q: bool = False
    noise: bool = True
    gamma: float = 0.99

    def __post_init__(self) -> None:
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {self.gamma}")


@dataclass(frozen=True)
class Samples:
    """The samples of one domain.

    Attributes
    ----------
    states : (N, d) float64
    next_states : (N, A, d) float64
        Outcome of each action from each state.
    rewards : (N, A) float64
    done : (N, A) bool
    q : (N, A) float64 or None
        Q-values when ``include_q``.
    """

    states: np.ndarray
    next_states: np.ndarray
    rewards: np.ndarray
    done: np.ndarray
    q: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.states.shape[0])

    @property
    def n_actions(self) -> int:
        return int(self.rewards.shape[1])

    @property
    def effects(self) -> np.ndarray:
        """``(s'_a - s, r_a)`` of every action: (N, A, d + 1)."""
        delta = self.next_states - self.states[:, None, :]  # (N, A, d)
        return np.concatenate([delta, self.rewards[:, :, None]], axis=2)

    @property
    def x(self) -> np.ndarray:
        """The sample vectors of eq. 3-4: (N, d + A (d + 1)), or (N, d + A (d + 2)) with Q."""
        per_action = self.effects  # (N, A, d + 1)
        if self.q is not None:
            per_action = np.concatenate([per_action, self.q[:, :, None]], axis=2)
        return np.concatenate([self.states, per_action.reshape(len(self), -1)], axis=1)


def unique_states(states) -> np.ndarray:
    """Distinct rows of ``states (T, d)`` in order of first appearance: (N, d)."""
    states = np.asarray(states, dtype=np.float64)
    _, first = np.unique(states, axis=0, return_index=True)
    return states[np.sort(first)]


def query_samples(env: World, states, rng: np.random.Generator, config: SampleConfig = SampleConfig(),
                  q: np.ndarray | None = None) -> Samples:
    """Try every action of ``env`` from every state (N, d) and build the samples.

    Parameters
    ----------
    env : World
    states : (N, d)
        Valid states of ``env`` (usually :func:`unique_states` of visited states).
    rng : numpy.random.Generator
        Draws the stochastic outcomes (Combat hits, reward noise).
    config : SampleConfig
    q : (N, A), optional
        Q-values to include; required when ``config.include_q``.
    """
    states = np.ascontiguousarray(states, dtype=np.float64)
    if states.ndim != 2 or states.shape[1] != env.state_dim:
        raise ValueError(f"states must be (N, {env.state_dim}) for {env.name}, got {states.shape}")
    if np.any(states < env.state_low) or np.any(states > env.state_high):
        raise ValueError(f"some states lie outside the bounds of {env.name}")
    if config.include_q and (q is None or np.shape(q) != (len(states), env.n_actions)):
        raise ValueError(f"include_q needs q of shape ({len(states)}, {env.n_actions}), "
                         f"got {None if q is None else np.shape(q)}")
    n = states.shape[0]
    next_states = np.empty((n, env.n_actions, env.state_dim))  # (N, A, d)
    rewards = np.empty((n, env.n_actions))                      # (N, A)
    done = np.empty((n, env.n_actions), dtype=np.bool_)          # (N, A)
    env_outcomes(env.params, states, rng, config.noise, next_states, rewards, done)
    return Samples(states, next_states, rewards, done,
                   np.asarray(q, dtype=np.float64) if config.include_q else None)


def monte_carlo_q(episode, state, action, reward, query_states, n_actions: int, gamma: float) -> np.ndarray:
    """Mean discounted return after each (state, action) of the exploration episodes.

    Parameters
    ----------
    episode (T,), state (T, d), action (T,), reward (T,) : time-ordered transitions.
    query_states : (N, d)
        States to report (each must match a row of ``state`` exactly to get a value).
    n_actions : int
    gamma : float

    Returns
    -------
    (N, A) float64
        0 for pairs never tried.

    Examples
    --------
    >>> monte_carlo_q([0, 0], [[0.0], [1.0]], [1, 0], [-1.0, 10.0], [[0.0], [1.0]], 2, 0.5).tolist()
    [[0.0, 4.0], [10.0, 0.0]]
    """
    episode, action = np.asarray(episode), np.asarray(action)
    state, reward = np.asarray(state, dtype=np.float64), np.asarray(reward, dtype=np.float64)
    returns = np.empty(len(reward))
    g = 0.0
    for t in range(len(reward) - 1, -1, -1):
        if t == len(reward) - 1 or episode[t + 1] != episode[t]:
            g = 0.0
        g = reward[t] + gamma * g
        returns[t] = g
    index = {tuple(s): i for i, s in enumerate(np.asarray(query_states, dtype=np.float64))}
    total = np.zeros((len(index), n_actions))
    count = np.zeros((len(index), n_actions))
    for s, a, g in zip(state, action, returns):
        i = index.get(tuple(s))
        if i is not None:
            total[i, a] += g
            count[i, a] += 1
    return np.divide(total, count, out=np.zeros_like(total), where=count > 0)
