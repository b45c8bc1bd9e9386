"""SARSA(lambda) with linear Fourier features (docs/method.md, Learners): the option engine with no options.

``Q(s, a) = w_a . phi(s)`` with ``phi`` a Fourier basis of the scaled state. Per step, from
``(s, a)``: act, observe ``(r, s')``; pick ``a'`` epsilon-greedily (unless terminal); then

- ``delta = r + gamma w_a' . phi(s') - w_a . phi(s)`` (``phi(s') = 0`` when terminal),
- accumulating trace ``e <- gamma lam e``, then ``e_a <- e_a + phi(s)``,
- Dabney & Barto (2012) bound, with the per-feature scaling ``sigma_i = 1 / ||c_i||``:
  ``b = gamma e_a' . (sigma phi(s')) - e_a . (sigma phi(s))``; if ``b < 0`` then
  ``alpha <- min(alpha, -1 / b)``,
- ``w <- w + alpha delta (sigma * e)``.

This is the SMDP update of :mod:`datlan.agents.options` (:func:`~datlan.agents.options.smdp_update`)
when every choice is a primitive action (``k = 1``): :class:`SarsaLambda` runs the option
engine with an empty :class:`~datlan.agents.options.OptionSet` and one region, so SARSA, GSL,
DATL_AN share one kernel, one tie-broken greedy choice, one rollout and one plain reference
(:mod:`datlan.agents.reference`).

``alpha`` starts at ``config.alpha`` and only ever shrinks, across episodes. Traces reset at the
start of every episode. At the episode cap the step is a normal bootstrapped update (the cap
is a truncation, not a terminal state); then the episode ends.

epsilon-greedy draws ``rng.random()``; below ``epsilon`` it draws ``rng.integers(0, A)``;
otherwise it takes the greedy action, breaking exact ties uniformly with one more
``rng.integers(0, n_ties)`` draw (none without a tie).

Shapes: ``A`` actions, ``F`` features, ``E`` episodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from datlan.agents.options import Engine, EngineConfig, OptionSet, TopLevel, feature_table, single_region
from datlan.agents.runner import Evaluation, LearningCurve, Trajectory, evaluate
from datlan.envs.world import World
from datlan.features.fourier import FourierBasis, FourierConfig

__all__ = [
    "SarsaConfig",
    "SarsaLambda",
    "feature_table",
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


class SarsaLambda:
    """The plain SARSA(lambda) agent of the paper's comparison (implements ``Agent``).

    Runs the option engine (:class:`~datlan.agents.options.Engine`) with no options.

    Parameters
    ----------
    config : SarsaConfig

    Attributes
    ----------
    basis_ : FourierBasis
    engine_ : Engine
    top_ : TopLevel
        ``top_.weights`` (A, F) and the Dabney-Barto step size ``top_.alpha`` (1,).
    """

    name = "sarsa"

    def __init__(self, config: SarsaConfig = SarsaConfig()):
        self.config = config

    def _setup(self, env: World) -> None:
        if getattr(self, "env_name_", None) == env.name:
            return
        cfg = self.config
        self.env_name_ = env.name
        self.basis_ = FourierBasis.from_config(env.n_features_in, cfg.fourier)
        engine_config = EngineConfig(gamma=cfg.gamma, lam=cfg.lam, epsilon=cfg.epsilon, alpha=cfg.alpha)
        # no options: the option basis is never evaluated (order 0, one feature)
        self.engine_ = Engine(env, self.basis_, FourierBasis(env.n_features_in, 0), single_region(env), engine_config)
        self.options_ = OptionSet.empty(env.n_actions, 1)
        self.top_ = TopLevel.zeros(env.n_actions, 0, self.basis_.n_features, cfg.alpha)
        self.interactions_ = 0

    @property
    def weights_(self) -> np.ndarray:
        """``w`` (A, F)."""
        return self.top_.weights

    @property
    def alpha_(self) -> float:
        """The current Dabney-Barto step size."""
        return float(self.top_.alpha[0])

    def learn(self, env: World, n_episodes: int, rng: np.random.Generator) -> LearningCurve:
        """Learn ``n_episodes`` more episodes (continuing from earlier calls on the same env); the
        first ``n_random_episodes`` of the call use epsilon = 1, capped at ``env.explore_max_steps``."""
        self._setup(env)
        n_random = min(self.config.n_random_episodes, n_episodes)
        success = np.empty(n_episodes, dtype=np.bool_)  # (E,)
        parts = []
        for first, n, epsilon, cap in ((0, n_random, 1.0, env.explore_max_steps), (n_random, n_episodes - n_random, None, None)):
            if n:
                returns, steps, _ = self.engine_.run(self.top_, self.options_, rng, first_episode=first, n_episodes=n,
                                                     epsilon=epsilon, out_success=success[first:first + n], max_steps=cap)
                parts.append((returns, steps))
        returns = np.concatenate([p[0] for p in parts]) if parts else np.empty(0)
        steps = np.concatenate([p[1] for p in parts]) if parts else np.empty(0, dtype=np.int64)
        curve = LearningCurve.from_steps(returns, steps, offset=self.interactions_, success=success)
        self.interactions_ = int(curve.interactions[-1]) if n_episodes else self.interactions_
        return curve

    def q_values(self, env: World, states: np.ndarray) -> np.ndarray:
        """``Q(s, .)`` of states (N, d): (N, A)."""
        return self.engine_.q_values(self.top_, states)

    def rollout(self, env: World, start: np.ndarray, rng: np.random.Generator, noise: bool = False, max_steps: int | None = None,
                closed_form: bool = True) -> Trajectory:
        """A greedy episode from ``start`` (reward noise off by default); ``closed_form=False``
        runs a looping Four Room episode out instead of repeating its cycle (same result)."""
        trajectory, _ = self.engine_.rollout(self.top_, self.options_, start, rng, episode=0, noise=noise,
                                             max_steps=max_steps, closed_form=closed_form)
        return trajectory

    def evaluate(self, env: World, rng: np.random.Generator) -> Evaluation:
        """Greedy episodes from every ``env.eval_starts`` row, noise off (:func:`~datlan.agents.runner.evaluate`)."""
        return evaluate(lambda start, r: self.rollout(env, start, r), env, rng)
