"""GSL: graph-based skill learning (Shoeleh & Asadpour 2017, reconstructed; docs/method.md, GSL).

The no-transfer skill learner of the paper's comparison and the source of DATL_AN's skills:

1. the first ``n_random_episodes`` episodes act at random (they are learning episodes 1-10,
   capped at ``env.explore_max_steps``); their transitions build the connectivity graph
   (:mod:`datlan.skills.connectivity`);
2. Louvain communities of the graph are the accessible regions (:mod:`datlan.skills.regions`);
   each ordered pair of adjacent regions the exploration crossed becomes an option;
3. the option policies learn off policy from the exploration transitions, then the option
   engine (:mod:`datlan.agents.options`) runs SMDP SARSA(lambda) over primitives and options
   for the remaining episodes, the options still learning from every transition.

:class:`GSL` implements the runner's ``Agent`` protocol (``learn``, ``evaluate``) like
:class:`datlan.agents.sarsa.SarsaLambda`, and exposes what the transfer needs: the graph, the
regions, the options, ``q_values`` (``Q_S(s, a)`` of primitive actions) and ``arrays()`` (every
learned array by name, for safetensors).

Shapes: ``A`` actions, ``O`` options, ``C = A + O`` choices, ``F`` top-level features, ``G``
option features, ``E`` episodes, ``N`` states, ``d`` state dims.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from datlan.agents.options import (
    Engine,
    EngineConfig,
    TopLevel,
    crossing_pairs,
    options_from_regions,
    region_lookup,
    value_bounds,
)
from datlan.agents.runner import Evaluation, LearningCurve, Trajectory, explore
from datlan.envs.world import World
from datlan.features.fourier import FourierBasis
from datlan.skills.connectivity import ConnectivityConfig, connectivity_graph
from datlan.skills.regions import RegionConfig, accessible_regions

__all__ = ["GslConfig", "GSL"]


@dataclass(frozen=True)
class GslConfig:
    """Settings of the GSL agent (defaults: ``conf/agent/gsl.yaml``).

    Attributes
    ----------
    n_random_episodes : int
        docs/method.md, GSL: the first 10 episodes act at random and build the graph.
    order, option_order : int
        Fourier orders of the top level and of the option policies (docs/method.md, Learners: 5 and 3).
    basis : str
        Fourier basis kind (:class:`datlan.features.FourierBasis`).
    max_full_features : int
    observed_pairs_only : bool
        Options only for the ordered region pairs the exploration crossed (an option from the
        goal's region back out cannot be demonstrated: the episode ends there).
    connectivity, regions, engine
        The nested configs of the graph, the regions and the option engine.
    """

    n_random_episodes: int = 10
    order: int = 5
    option_order: int = 3
    basis: str = "auto"
    max_full_features: int = 5000
    observed_pairs_only: bool = True
    connectivity: ConnectivityConfig = field(default_factory=ConnectivityConfig)
    regions: RegionConfig = field(default_factory=RegionConfig)
    engine: EngineConfig = field(default_factory=EngineConfig)

    def __post_init__(self) -> None:
        if self.n_random_episodes < 1:
            raise ValueError(
                f"n_random_episodes must be >= 1 (the graph needs transitions), got {self.n_random_episodes}"
            )
        for key in ("order", "option_order"):
            if getattr(self, key) < 0:
                raise ValueError(f"{key} must be >= 0, got {getattr(self, key)}")

    @classmethod
    def from_dict(cls, values: dict) -> "GslConfig":
        """Build from a plain mapping (``conf/agent/gsl.yaml``); unknown keys raise ``ValueError``."""
        nested = {"connectivity": ConnectivityConfig, "regions": RegionConfig, "engine": EngineConfig}
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown gsl keys {unknown}; valid keys: {sorted(known)}")
        kwargs = {}
        for key, value in values.items():
            if key in nested:
                sub = nested[key]
                sub_known = {f.name for f in fields(sub)}
                bad = sorted(set(value) - sub_known)
                if bad:
                    raise ValueError(f"unknown gsl.{key} keys {bad}; valid keys: {sorted(sub_known)}")
                value = sub(**dict(value))
            kwargs[key] = value
        return cls(**kwargs)


class GSL:
    """The GSL agent (implements ``datlan.agents.runner.Agent``).

    Parameters
    ----------
    config : GslConfig

    Attributes
    ----------
    transitions_ : Transitions
        The random exploration episodes.
    graph_ : ConnectivityGraph
    regions_ : AccessibleRegions
    lookup_ : RegionLookup
    options_ : OptionSet
    top_ : TopLevel
    engine_ : Engine
    episodes_ : int
        Episodes learned so far (exploration included).
    """

    name = "gsl"

    def __init__(self, config: GslConfig = GslConfig()):
        self.config = config

    # -- learning ---------------------------------------------------------------------

    def _build(self, env: World, rng: np.random.Generator) -> LearningCurve:
        """Exploration, graph, regions, options and their off-policy start; the first episodes' curve."""
        cfg = self.config
        self.env_name_ = env.name
        self.transitions_ = explore(env, cfg.n_random_episodes, rng)
        tr = self.transitions_
        self.graph_ = connectivity_graph(
            env.scale(tr.state), env.scale(tr.next_state), discrete=env.discrete,
            config=cfg.connectivity, rng=rng,
        )
        self.regions_ = accessible_regions(self.graph_, cfg.regions, seed=int(rng.integers(2**31)))
        self.lookup_ = region_lookup(env, self.graph_, self.regions_)
        self.top_basis_ = FourierBasis(env.n_features_in, cfg.order, cfg.basis, cfg.max_full_features)
        self.option_basis_ = FourierBasis(env.n_features_in, cfg.option_order, cfg.basis, cfg.max_full_features)
        self.engine_ = Engine(env, self.top_basis_, self.option_basis_, self.lookup_, cfg.engine)
        pairs = None
        if cfg.observed_pairs_only:
            observed = crossing_pairs(self.engine_.regions(tr.state), self.engine_.regions(tr.next_state))
            adjacent = {tuple(p) for p in self.regions_.adjacent_pairs().tolist()}
            pairs = np.array([p for p in observed.tolist() if tuple(p) in adjacent], dtype=np.int64).reshape(-1, 2)
        self.options_ = options_from_regions(
            self.regions_, env.n_actions, self.option_basis_.n_features, pairs=pairs,
            selectable_from=cfg.n_random_episodes, alpha=cfg.engine.option_alpha,
            bounds=value_bounds(tr.reward, tr.done, env.params.step_reward, cfg.engine.subgoal_bonus, cfg.engine.option_gamma),
        )
        self.top_ = TopLevel.zeros(env.n_actions, self.options_.n_options, self.top_basis_.n_features, cfg.engine.alpha)
        self.engine_.replay(self.options_, tr)
        self.episodes_ = cfg.n_random_episodes
        return LearningCurve.from_steps(tr.episode_returns(), tr.episode_steps(),
                                        success=tr.episode_success(env.params))

    def learn(self, env: World, n_episodes: int, rng: np.random.Generator) -> LearningCurve:
        """Learn ``n_episodes`` episodes; the first call starts with the random episodes.

        A later call on the same env continues learning from where the last one stopped.
        """
        if n_episodes < 0:
            raise ValueError(f"n_episodes must be >= 0, got {n_episodes}")
        parts: list[LearningCurve] = []
        remaining = n_episodes
        if getattr(self, "env_name_", None) != env.name:
            if n_episodes < self.config.n_random_episodes:
                raise ValueError(
                    f"GSL needs at least n_random_episodes={self.config.n_random_episodes} episodes "
                    f"to build its graph, got n_episodes={n_episodes}"
                )
            parts.append(self._build(env, rng))
            remaining -= self.config.n_random_episodes
            self.interactions_ = 0
        success = np.empty(remaining, dtype=np.bool_)  # (E,)
        returns, steps, _ = self.engine_.run(
            self.top_, self.options_, rng, first_episode=self.episodes_, n_episodes=remaining, out_success=success
        )
        self.episodes_ += remaining
        parts.append(LearningCurve.from_steps(returns, steps, success=success))
        all_returns = np.concatenate([p.returns for p in parts])
        all_steps = np.concatenate([p.steps for p in parts])
        all_success = np.concatenate([p.success for p in parts])
        curve = LearningCurve.from_steps(all_returns, all_steps, offset=self.interactions_, success=all_success)
        if n_episodes:
            self.interactions_ = int(curve.interactions[-1])
        return curve

    # -- using what was learned -------------------------------------------------------

    def rollout(self, env: World, start: np.ndarray, rng: np.random.Generator, noise: bool = False,
                max_steps: int | None = None) -> Trajectory:
        """A greedy episode from ``start`` over primitives and options (reward noise off by default)."""
        trajectory, _ = self.engine_.rollout(
            self.top_, self.options_, start, rng, episode=self.episodes_, noise=noise, max_steps=max_steps
        )
        return trajectory

    def evaluate(self, env: World, rng: np.random.Generator) -> Evaluation:
        """Greedy episodes from every ``env.eval_starts`` row, noise off."""
        return Evaluation.from_trajectories([self.rollout(env, s, rng) for s in env.eval_starts])

    def q_values(self, env: World, states: np.ndarray) -> np.ndarray:
        """Top-level ``Q(s, a)`` of the primitive actions for states (N, d): (N, A)."""
        return self.engine_.q_values(self.top_, states)[:, : env.n_actions]

    def skill_ids(self, env: World, states: np.ndarray) -> np.ndarray:
        """The skill id (region) of each state (N, d): (N,) int64."""
        return self.engine_.regions(states)

    def arrays(self) -> dict[str, np.ndarray]:
        """Every learned array by name (top level, options, region lookup), for saving."""
        out = {**self.top_.to_arrays(), **self.options_.to_arrays()}
        out.update({f"lookup.{k}": np.atleast_1d(np.asarray(v)) for k, v in self.lookup_._asdict().items()})
        out["regions.labels"] = self.regions_.labels
        out["regions.adjacency"] = self.regions_.adjacency
        out["regions.border"] = self.regions_.border
        return out
