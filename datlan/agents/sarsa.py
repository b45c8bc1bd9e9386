"""SARSA(lambda) with linear Fourier features (docs/method.md, Learners): the plain agent and the shared kernels.

``Q(s, a) = w_a . phi(s)`` with ``phi`` a Fourier basis of the scaled state. Per step, from
``(s, a)``: act, observe ``(r, s')``; pick ``a'`` epsilon-greedily (unless terminal); then

- ``delta = r + gamma w_a' . phi(s') - w_a . phi(s)`` (``phi(s') = 0`` when terminal),
- accumulating trace ``e <- gamma lam e``, then ``e_a <- e_a + phi(s)``,
- Dabney & Barto (2012) bound, with the per-feature scaling ``sigma_i = 1 / ||c_i||``:
  ``b = sum_i sigma_i (gamma e_a',i phi_i(s') - e_a,i phi_i(s))``; if ``b < 0`` then
  ``alpha <- min(alpha, -1 / b)``,
- ``w <- w + alpha delta (sigma * e)``.

``alpha`` starts at ``config.alpha`` and only ever shrinks, across episodes. Traces reset at the
start of every episode. At the episode cap the step is a normal bootstrapped update (the cap
is a truncation, not a terminal state); then the episode ends.

epsilon-greedy draws ``rng.random()``; below ``epsilon`` it draws ``rng.integers(0, A)``;
otherwise it takes the greedy action, breaking exact ties uniformly with one more
``rng.integers(0, n_ties)`` draw (none without a tie).

Shapes: ``A`` actions, ``F`` features, ``d'`` fed dims, ``E`` episodes, ``n_states`` the
discrete state index space (a feature table has ``(n_states, F)``; ``(0, F)`` means compute).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from datlan.agents.runner import Evaluation, LearningCurve, Trajectory
from datlan.envs.core import FOURROOM, env_reset, env_scale, env_state_index, env_step, env_success
from datlan.envs.world import World
from datlan.features.fourier import FourierBasis, FourierConfig, fourier_features, fourier_features_sparse

__all__ = [
    "SarsaConfig",
    "SarsaLambda",
    "feature_table",
    "state_features",
    "greedy_action",
    "epsilon_greedy",
    "sarsa_lambda_step",
    "sarsa_lambda_episodes",
    "greedy_rollout",
    "repeat_cycle",
    "sarsa_lambda_plain",
]


@dataclass(frozen=True)
class SarsaConfig:
    """SARSA(lambda) settings (defaults: conf/agent/sarsa.yaml, docs/method.md, Learners).

    Attributes
    ----------
    alpha : float
        Initial step size; the Dabney-Barto bound only lowers it.
    lam, gamma, epsilon : float
    n_random_episodes : int
        Leading episodes with epsilon = 1, capped at ``env.explore_max_steps``.
    order, basis, max_full_features
        The Fourier basis (:class:`~datlan.features.FourierConfig`).
    """

    alpha: float = 1.0
    lam: float = 0.9
    gamma: float = 0.99
    epsilon: float = 0.05
    n_random_episodes: int = 0
    order: int = 5
    basis: str = "auto"
    max_full_features: int = 5000

    def __post_init__(self) -> None:
        for key in ("lam", "gamma", "epsilon"):
            if not 0.0 <= getattr(self, key) <= 1.0:
                raise ValueError(f"{key} must be in [0, 1], got {getattr(self, key)}")
        if self.alpha <= 0.0:
            raise ValueError(f"alpha must be > 0, got {self.alpha}")
        if self.n_random_episodes < 0:
            raise ValueError(f"n_random_episodes must be >= 0, got {self.n_random_episodes}")

    @property
    def fourier(self) -> FourierConfig:
        return FourierConfig(self.order, self.basis, self.max_full_features)


def feature_table(env: World, basis: FourierBasis) -> np.ndarray:
    """Features of every state index of a discrete world, ``(n_states, F)``; ``(0, F)`` otherwise.

    Rows of walls stay zero (they are never looked up).
    """
    if not env.discrete:
        return np.zeros((0, basis.n_features))
    table = np.zeros((env.n_states, basis.n_features))  # (n_states, F)
    states = env.all_states()
    rows = np.array([env.state_index(s) for s in states], dtype=np.int64)
    table[rows] = basis.table(env.scale(states))
    return table


@njit(cache=True, inline="always")
def _row_dot(matrix, row, vector):
    """``matrix[row] . vector`` with four partial sums (a fixed order: the same on every machine).

    Four independent accumulators let the CPU overlap the additions that one running sum
    would serialise; the result differs from a left-to-right sum only by rounding.
    """
    n = vector.shape[0]
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    i = 0
    while i + 4 <= n:
        s0 += matrix[row, i] * vector[i]
        s1 += matrix[row, i + 1] * vector[i + 1]
        s2 += matrix[row, i + 2] * vector[i + 2]
        s3 += matrix[row, i + 3] * vector[i + 3]
        i += 4
    while i < n:
        s0 += matrix[row, i] * vector[i]
        i += 1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def state_features(params, coefficients, table, state, x_buf, out_phi):
    """``phi(s)`` into ``out_phi`` (F,): a row of ``table`` when it has rows, else computed."""
    if table.shape[0] > 0:
        row = env_state_index(params, state)
        for i in range(out_phi.shape[0]):
            out_phi[i] = table[row, i]
    else:
        env_scale(params, state, x_buf)
        fourier_features(coefficients, x_buf, out_phi)


@njit(cache=True, inline="always")
def _state_features_sparse(params, nonzero_dims, nonzero_mults, table, state, x_buf, cos_buf, sin_buf, out_phi):
    """:func:`state_features` with the sparse coefficients of the kernels' fast path."""
    if table.shape[0] > 0:
        row = env_state_index(params, state)
        for i in range(out_phi.shape[0]):
            out_phi[i] = table[row, i]
    else:
        env_scale(params, state, x_buf)
        fourier_features_sparse(nonzero_dims, nonzero_mults, x_buf, cos_buf, sin_buf, out_phi)


@njit(cache=True, inline="always")
def greedy_action(weights, phi, rng):
    """``argmax_a w_a . phi``; exact ties broken by one ``rng.integers(0, n_ties)`` draw."""
    n_actions = weights.shape[0]
    best = -np.inf
    best_action = 0
    n_ties = 0
    for a in range(n_actions):
        value = _row_dot(weights, a, phi)
        if value > best:
            best = value
            best_action = a
            n_ties = 1
        elif value == best:
            n_ties += 1
    if n_ties == 1:
        return best_action
    # rare: recompute the values (the same sums) to find the chosen tie
    pick = rng.integers(0, n_ties)
    for a in range(n_actions):
        if _row_dot(weights, a, phi) == best:
            if pick == 0:
                return a
            pick -= 1
    return best_action


@njit(cache=True, inline="always")
def epsilon_greedy(weights, phi, epsilon, rng):
    """epsilon-greedy: ``rng.random() < epsilon`` then ``rng.integers(0, A)``, else greedy."""
    if rng.random() < epsilon:
        return rng.integers(0, weights.shape[0])
    return greedy_action(weights, phi, rng)


@njit(cache=True, inline="always")
def sarsa_lambda_step(weights, traces, alpha_scale, alpha, gamma, lam, phi, action, reward, phi_next, next_action, terminal):
    """One SARSA(lambda) update in place (see the module docstring); returns the new alpha.

    Parameters
    ----------
    weights, traces : (A, F) float64, updated in place.
    alpha_scale : (F,) float64, ``1 / ||c_i||``.
    phi, phi_next : (F,) float64; ``phi_next`` is ignored when ``terminal``.
    """
    n_actions, n_features = weights.shape
    decay = gamma * lam
    q = _row_dot(weights, action, phi)
    q_next = 0.0 if terminal else _row_dot(weights, next_action, phi_next)
    delta = reward + gamma * q_next - q
    for a in range(n_actions):
        for i in range(n_features):
            traces[a, i] *= decay
    for i in range(n_features):
        traces[action, i] += phi[i]
    # Dabney & Barto: b = e . (gamma phi(s', a') - phi(s, a)), each feature scaled by 1 / ||c_i||
    bound = 0.0
    if terminal:
        for i in range(n_features):
            bound -= alpha_scale[i] * traces[action, i] * phi[i]
    else:
        for i in range(n_features):
            bound += alpha_scale[i] * (gamma * traces[next_action, i] * phi_next[i] - traces[action, i] * phi[i])
    if bound < 0.0:
        alpha = min(alpha, -1.0 / bound)
    step = alpha * delta
    for a in range(n_actions):
        for i in range(n_features):
            weights[a, i] += step * alpha_scale[i] * traces[a, i]
    return alpha


@njit(cache=True)
def sarsa_lambda_episodes(params, weights, alpha, alpha_scale, nonzero_dims, nonzero_mults, order, table, n_episodes, n_random, epsilon, gamma, lam, rng, out_returns, out_steps, out_success):
    """Learn for ``n_episodes`` episodes; the first ``n_random`` use epsilon = 1.

    Parameters
    ----------
    params : EnvParams
    weights : (A, F) float64, updated in place.
    alpha : float, the current step size.
    nonzero_dims, nonzero_mults : (F, K) int64
        The basis in sparse form (``FourierBasis.nonzero_dims_``, ``nonzero_mults_``).
    order : int, the basis order.
    table : (n_states, F) float64, or (0, F) to compute features.
    out_returns : (E,) float64; out_steps : (E,) int64; out_success : (E,) bool, the episode ended in
    success (``env_success``: the goal, a victory).

    Returns
    -------
    alpha : float, the step size after learning.
    """
    n_actions, n_features = weights.shape
    traces = np.zeros((n_actions, n_features))  # (A, F)
    phi = np.empty(n_features)
    phi_next = np.empty(n_features)
    x_buf = np.empty(params.feature_dims.shape[0])
    cos_buf = np.empty((params.feature_dims.shape[0], order + 1))
    sin_buf = np.empty((params.feature_dims.shape[0], order + 1))
    state = np.empty(params.state_dim)
    next_state = np.empty(params.state_dim)
    for ep in range(n_episodes):
        random_phase = ep < n_random
        eps = 1.0 if random_phase else epsilon
        cap = params.explore_max_steps if random_phase else params.max_steps
        traces[:] = 0.0
        env_reset(params, rng, state)
        _state_features_sparse(params, nonzero_dims, nonzero_mults, table, state, x_buf, cos_buf, sin_buf, phi)
        action = epsilon_greedy(weights, phi, eps, rng)
        total = 0.0
        t = 0
        done = False
        while t < cap:
            reward, done = env_step(params, state, action, rng, True, next_state)
            total += reward
            t += 1
            next_action = 0
            if not done:
                _state_features_sparse(params, nonzero_dims, nonzero_mults, table, next_state, x_buf, cos_buf, sin_buf, phi_next)
                next_action = epsilon_greedy(weights, phi_next, eps, rng)
            alpha = sarsa_lambda_step(weights, traces, alpha_scale, alpha, gamma, lam, phi, action, reward, phi_next, next_action, done)
            if done:
                break
            state, next_state = next_state, state
            phi, phi_next = phi_next, phi
            action = next_action
        out_returns[ep] = total
        out_steps[ep] = t
        out_success[ep] = done and env_success(params, next_state)  # at done the loop breaks before the swap
    return alpha


@njit(cache=True, inline="always")
def _greedy_action_tied(weights, phi, rng):
    """:func:`greedy_action` (the same sums and draws), and whether an exact tie drew from ``rng``."""
    n_actions = weights.shape[0]
    best = -np.inf
    best_action = 0
    n_ties = 0
    for a in range(n_actions):
        value = _row_dot(weights, a, phi)
        if value > best:
            best = value
            best_action = a
            n_ties = 1
        elif value == best:
            n_ties += 1
    if n_ties == 1:
        return best_action, False
    pick = rng.integers(0, n_ties)
    for a in range(n_actions):
        if _row_dot(weights, a, phi) == best:
            if pick == 0:
                return a, True
            pick -= 1
    return best_action, True


@njit(cache=True)
def repeat_cycle(first, t, max_steps, out_states, out_actions, out_rewards):
    """Fill steps ``t .. max_steps - 1`` by repeating the cycle of steps ``first .. t - 1``.

    ``out_states[t]`` equals ``out_states[first]`` and the steps between drew nothing from the
    generator, so a deterministic greedy episode repeats them until the cap: step ``m`` is step
    ``m - (t - first)``. Writes what running the episode out would write.
    """
    period = t - first
    for m in range(t, max_steps):
        out_actions[m] = out_actions[m - period]
        out_rewards[m] = out_rewards[m - period]
        out_states[m + 1] = out_states[m + 1 - period]


@njit(cache=True)
def greedy_rollout(params, weights, nonzero_dims, nonzero_mults, order, table, start, max_steps, rng, noise, out_states, out_actions, out_rewards, closed_form):
    """A greedy episode from ``start``; fills ``out_states`` (max_steps + 1, d), ``out_actions``
    and ``out_rewards`` (max_steps,); returns ``(T, done, closed_from)``. Basis arguments as in
    :func:`sarsa_lambda_episodes`.

    ``closed_form`` (Four Room only, whose moves are deterministic and draw nothing): when the
    episode reaches a state it has visited at step ``j`` and no choice since ``j`` was a tie
    (which would draw from ``rng``), it loops until the cap; steps ``closed_from ..
    max_steps - 1`` are then filled by :func:`repeat_cycle` instead of being run
    (``closed_from = -1`` when the episode ran to its end). The arrays, ``(T, done)`` and the
    generator's state are those of the full run (tests/agents/test_sarsa.py).
    """
    n_features = weights.shape[1]
    phi = np.empty(n_features)
    x_buf = np.empty(params.feature_dims.shape[0])
    cos_buf = np.empty((params.feature_dims.shape[0], order + 1))
    sin_buf = np.empty((params.feature_dims.shape[0], order + 1))
    loops = closed_form and params.kind == FOURROOM
    seen = np.full(params.walls.size * params.n_headings if loops else 0, -1, dtype=np.int64)  # last visit step
    ties_before = np.empty(max_steps + 1 if loops else 0, dtype=np.int64)  # ties drawn before step t
    ties = 0
    out_states[0] = start
    done = False
    t = 0
    while t < max_steps:
        if loops:
            index = env_state_index(params, out_states[t])
            first = seen[index]
            if first >= 0 and ties_before[first] == ties:
                repeat_cycle(first, t, max_steps, out_states, out_actions, out_rewards)
                return max_steps, False, t
            seen[index] = t
            ties_before[t] = ties
        _state_features_sparse(params, nonzero_dims, nonzero_mults, table, out_states[t], x_buf, cos_buf, sin_buf, phi)
        action, tied = _greedy_action_tied(weights, phi, rng)
        ties += tied
        reward, done = env_step(params, out_states[t], action, rng, noise, out_states[t + 1])
        out_actions[t] = action
        out_rewards[t] = reward
        t += 1
        if done:
            break
    return t, done, -1


class SarsaLambda:
    """The plain SARSA(lambda) agent of the paper's comparison (implements ``Agent``).

    Parameters
    ----------
    config : SarsaConfig

    Attributes
    ----------
    basis_ : FourierBasis
    weights_ : (A, F) float64
    alpha_ : float
        The current Dabney-Barto step size.
    """

    name = "sarsa"

    def __init__(self, config: SarsaConfig = SarsaConfig()):
        self.config = config

    def _setup(self, env: World) -> None:
        if getattr(self, "env_name_", None) == env.name:
            return
        self.env_name_ = env.name
        self.basis_ = FourierBasis.from_config(env.n_features_in, self.config.fourier)
        self.table_ = feature_table(env, self.basis_)
        self.weights_ = np.zeros((env.n_actions, self.basis_.n_features))  # (A, F)
        self.alpha_ = float(self.config.alpha)
        self.interactions_ = 0

    def learn(self, env: World, n_episodes: int, rng: np.random.Generator) -> LearningCurve:
        """Learn ``n_episodes`` more episodes (continuing from earlier calls on the same env)."""
        self._setup(env)
        cfg = self.config
        returns = np.empty(n_episodes)  # (E,)
        steps = np.empty(n_episodes, dtype=np.int64)  # (E,)
        success = np.empty(n_episodes, dtype=np.bool_)  # (E,)
        self.alpha_ = sarsa_lambda_episodes(
            env.params, self.weights_, self.alpha_, self.basis_.alpha_scale_, self.basis_.nonzero_dims_,
            self.basis_.nonzero_mults_, self.basis_.order, self.table_, n_episodes, cfg.n_random_episodes, cfg.epsilon, cfg.gamma, cfg.lam, rng, returns, steps, success,
        )
        curve = LearningCurve.from_steps(returns, steps, offset=self.interactions_, success=success)
        self.interactions_ = int(curve.interactions[-1]) if n_episodes else self.interactions_
        return curve

    def q_values(self, env: World, states: np.ndarray) -> np.ndarray:
        """``Q(s, .)`` of states (N, d): (N, A)."""
        return self.basis_.features(env.scale(states)) @ self.weights_.T

    def rollout(self, env: World, start: np.ndarray, rng: np.random.Generator, noise: bool = False, max_steps: int | None = None,
                closed_form: bool = True) -> Trajectory:
        """A greedy episode from ``start`` (reward noise off by default); ``closed_form=False``
        runs a looping Four Room episode out instead of repeating its cycle (same result)."""
        cap = env.max_steps if max_steps is None else int(max_steps)
        states = np.empty((cap + 1, env.state_dim))  # (T + 1, d)
        actions = np.empty(cap, dtype=np.int64)
        rewards = np.empty(cap)
        start = np.asarray(start, dtype=np.float64)
        basis = self.basis_
        n, done, _ = greedy_rollout(
            env.params, self.weights_, basis.nonzero_dims_, basis.nonzero_mults_, basis.order, self.table_,
            start, cap, rng, noise, states, actions, rewards, closed_form,
        )
        return Trajectory(states[: n + 1].copy(), actions[:n].copy(), rewards[:n].copy(), bool(done))

    def evaluate(self, env: World, rng: np.random.Generator) -> Evaluation:
        """Greedy episodes from every ``env.eval_starts`` row, noise off."""
        return Evaluation.from_trajectories([self.rollout(env, s, rng) for s in env.eval_starts])


def sarsa_lambda_plain(env: World, basis: FourierBasis, weights: np.ndarray, alpha: float, config: SarsaConfig, n_episodes: int, rng: np.random.Generator):
    """Plain per-step numpy reference of :func:`sarsa_lambda_episodes` (same draws).

    ``weights`` (A, F) is updated in place. Returns ``(returns (E,), steps (E,), alpha,
    actions)`` with ``actions`` the list of every action taken, in order.
    """
    sigma = basis.alpha_scale_
    n_actions = env.n_actions
    taken = []

    def choose(phi, eps):
        if rng.random() < eps:
            return int(rng.integers(0, n_actions))
        q = weights @ phi
        ties = np.flatnonzero(q == q.max())
        return int(ties[0]) if len(ties) == 1 else int(ties[rng.integers(0, len(ties))])

    returns = np.empty(n_episodes)
    steps = np.empty(n_episodes, dtype=np.int64)
    zeros = np.zeros(basis.n_features)  # phi(terminal)
    for ep in range(n_episodes):
        random_phase = ep < config.n_random_episodes
        eps = 1.0 if random_phase else config.epsilon
        cap = env.explore_max_steps if random_phase else env.max_steps
        traces = np.zeros_like(weights)  # (A, F)
        state = env.reset(rng)
        phi = basis.features(env.scale(state))
        action = choose(phi, eps)
        total, t = 0.0, 0
        while t < cap:
            taken.append(action)
            next_state, reward, done = env.step(state, action, rng, True)
            total += reward
            t += 1
            td_target = reward
            phi_next = zeros
            next_action = 0
            if not done:
                phi_next = basis.features(env.scale(next_state))
                next_action = choose(phi_next, eps)
                td_target += config.gamma * (weights[next_action] @ phi_next)
            delta = td_target - weights[action] @ phi
            traces *= config.gamma * config.lam
            traces[action] += phi
            bound = sigma @ (config.gamma * traces[next_action] * phi_next - traces[action] * phi)
            if bound < 0.0:
                alpha = min(alpha, -1.0 / bound)
            weights += alpha * delta * (sigma * traces)
            if done:
                break
            state, phi, action = next_state, phi_next, next_action
        returns[ep], steps[ep] = total, t
    return returns, steps, alpha, taken
