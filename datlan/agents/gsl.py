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

The phases are functions over typed artifacts, each with its own generator
(:class:`datlan.agents.runner.PhaseRngs`): :func:`datlan.agents.runner.explore` gives the
:class:`Transitions`, :func:`build_skills` the :class:`Skills` (steps 1-3 up to the replay), and
:meth:`GSL.learn_from` learns on from both. :meth:`GSL.learn` is their composition, one call;
the pipeline runs them as the explore, extract_skills and learn stages.

:class:`GSL` implements the runner's ``Agent`` protocol (``learn``, ``evaluate``) like
:class:`datlan.agents.sarsa.SarsaLambda`, and exposes what the transfer needs: the graph, the
regions, the options, ``q_values`` (``Q_S(s, a)`` of primitive actions) and ``arrays()`` (every
learned array by name, for safetensors).

Shapes: ``A`` actions, ``O`` options, ``C = A + O`` choices, ``F`` top-level features, ``G``
option features, ``E`` episodes, ``N`` states, ``d`` state dims.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from datlan.agents.options import (
    Engine,
    EngineConfig,
    OptionSet,
    RegionLookup,
    TopLevel,
    crossing_pairs,
    options_from_regions,
    region_lookup,
    value_bounds,
)
from datlan.agents.runner import (
    Evaluation,
    LearningCurve,
    PhaseRngs,
    Trajectory,
    Transitions,
    evaluate,
    explore,
    learning_rng,
)
from datlan.envs.world import World
from datlan.features.fourier import FourierBasis
from datlan.skills.connectivity import ConnectivityConfig, ConnectivityGraph, connectivity_graph
from datlan.skills.regions import AccessibleRegions, RegionConfig, accessible_regions

__all__ = ["GslConfig", "GSL", "Skills", "build_skills"]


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


@dataclass(frozen=True)
class Skills:
    """What GSL builds from its random episodes before it learns (docs/method.md, GSL).

    Attributes
    ----------
    graph : ConnectivityGraph
    regions : AccessibleRegions
        The Louvain regions of the graph: the skill ids.
    lookup : RegionLookup
        The region of any state, as the option engine reads it.
    options : OptionSet
        One option per crossed pair of adjacent regions, after the off-policy replay of the
        random episodes. An agent that learns from these skills works on a copy.
    """

    graph: ConnectivityGraph
    regions: AccessibleRegions
    lookup: RegionLookup
    options: OptionSet

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Every array by name, for safetensors; :meth:`from_arrays` rebuilds these skills exactly."""
        u, v, w = self.graph.edge_array()
        out = {"graph.nodes": self.graph.nodes, "graph.edge_u": u, "graph.edge_v": v, "graph.edge_weight": w,
               "graph.discrete": np.array([self.graph.discrete]),
               "regions.labels": self.regions.labels, "regions.adjacency": self.regions.adjacency,
               "regions.border": self.regions.border, "regions.n_nearest": np.array([self.regions.n_nearest]),
               **self.options.to_arrays()}
        out.update({f"lookup.{k}": np.atleast_1d(np.asarray(v)) for k, v in self.lookup._asdict().items()})
        return {k: np.ascontiguousarray(v) for k, v in out.items()}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> "Skills":
        """The skills that :meth:`to_arrays` wrote (arrays as numpy, e.g. ``tensor.numpy()``)."""
        import networkx as nx  # only where a graph is rebuilt

        a = {k: np.asarray(v) for k, v in arrays.items()}
        missing = sorted({"graph.nodes", "regions.labels", "options.weights", "lookup.table"} - set(a))
        if missing:
            raise ValueError(f"skill arrays lack {missing}: not written by Skills.to_arrays (rerun extract_skills)")
        graph = nx.Graph()
        graph.add_nodes_from(range(len(a["graph.nodes"])))
        graph.add_weighted_edges_from(zip(a["graph.edge_u"].tolist(), a["graph.edge_v"].tolist(),
                                          a["graph.edge_weight"].tolist()))
        lookup = RegionLookup(**{k: a[f"lookup.{k}"].copy() for k in RegionLookup._fields})
        lookup = lookup._replace(n_regions=int(lookup.n_regions[0]), k=int(lookup.k[0]))
        return cls(graph=ConnectivityGraph(a["graph.nodes"].copy(), graph, bool(a["graph.discrete"][0])),
                   regions=AccessibleRegions(a["regions.labels"].astype(np.int64), a["regions.adjacency"].copy(),
                                             a["regions.border"].astype(np.bool_), int(a["regions.n_nearest"][0])),
                   lookup=lookup, options=OptionSet.from_arrays(a))


def _bases(env: World, cfg: GslConfig) -> tuple[FourierBasis, FourierBasis]:
    """The top-level and option Fourier bases of ``env`` (docs/method.md, Learners)."""
    return (FourierBasis(env.n_features_in, cfg.order, cfg.basis, cfg.max_full_features),
            FourierBasis(env.n_features_in, cfg.option_order, cfg.basis, cfg.max_full_features))


def build_skills(env: World, transitions: Transitions, config: GslConfig, rng: np.random.Generator) -> Skills:
    """GSL's skills from its random episodes: graph, regions, region lookup, options after the replay.

    ``rng`` is the skills phase's own generator (``PhaseRngs.skills``): the graph's subsample
    (continuous worlds) and Louvain's seed. Pure: the same arguments give the same skills.
    """
    cfg, tr = config, transitions
    if len(tr) == 0:
        raise ValueError(f"{env.name}: no transitions to build skills from (explore at least one episode)")
    graph = connectivity_graph(env.scale(tr.state), env.scale(tr.next_state), discrete=env.discrete,
                               config=cfg.connectivity, rng=rng)
    regions = accessible_regions(graph, cfg.regions, seed=int(rng.integers(2**31)))
    lookup = region_lookup(env, graph, regions)
    top_basis, option_basis = _bases(env, cfg)
    engine = Engine(env, top_basis, option_basis, lookup, cfg.engine)
    pairs = None
    if cfg.observed_pairs_only:
        observed = crossing_pairs(engine.regions(tr.state), engine.regions(tr.next_state))
        adjacent = {tuple(p) for p in regions.adjacent_pairs().tolist()}
        pairs = np.array([p for p in observed.tolist() if tuple(p) in adjacent], dtype=np.int64).reshape(-1, 2)
    options = options_from_regions(
        regions, env.n_actions, option_basis.n_features, pairs=pairs,
        selectable_from=cfg.n_random_episodes, alpha=cfg.engine.option_alpha,
        bounds=value_bounds(tr.reward, tr.done, env.params.step_reward, cfg.engine.subgoal_bonus, cfg.engine.option_gamma),
    )
    engine.replay(options, tr)
    return Skills(graph, regions, lookup, options)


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

    def start(self, env: World, transitions: Transitions, skills: Skills) -> LearningCurve:
        """Take the random episodes and the skills built from them; the curve of those episodes.

        The options are copied (the engine updates its own in place), so ``skills`` stays as
        built.
        """
        cfg = self.config
        n_explored = int(transitions.episode_steps().shape[0])
        if n_explored != cfg.n_random_episodes:
            raise ValueError(f"{env.name}: the transitions hold {n_explored} random episodes, but GSL's "
                             f"n_random_episodes is {cfg.n_random_episodes} (explore as many)")
        self.env_name_ = env.name
        self.transitions_ = transitions
        self.graph_, self.regions_, self.lookup_ = skills.graph, skills.regions, skills.lookup
        self.options_ = OptionSet(*(np.array(a, copy=True) for a in skills.options))
        self.top_basis_, self.option_basis_ = _bases(env, cfg)
        self.engine_ = Engine(env, self.top_basis_, self.option_basis_, self.lookup_, cfg.engine)
        self.top_ = TopLevel.zeros(env.n_actions, self.options_.n_options, self.top_basis_.n_features, cfg.engine.alpha)
        self.episodes_ = cfg.n_random_episodes
        tr = transitions
        curve = LearningCurve.from_steps(tr.episode_returns(), tr.episode_steps(), success=tr.episode_success(env.params))
        self.interactions_ = int(curve.interactions[-1])
        return curve

    def learn_from(self, env: World, transitions: Transitions, skills: Skills, n_episodes: int,
                   rng: np.random.Generator) -> LearningCurve:
        """Learn ``n_episodes`` episodes in all, the first ``n_random_episodes`` being ``transitions``
        and the skills built from them; ``rng`` is the learning phase's generator."""
        self._check_episodes(n_episodes)
        first = self.start(env, transitions, skills)
        rest = self._run(n_episodes - self.config.n_random_episodes, rng)
        return LearningCurve(np.concatenate([first.returns, rest.returns]), np.concatenate([first.steps, rest.steps]),
                             np.concatenate([first.interactions, rest.interactions]),
                             np.concatenate([first.success, rest.success]))

    def learn(self, env: World, n_episodes: int, rng: "np.random.Generator | PhaseRngs") -> LearningCurve:
        """Learn ``n_episodes`` episodes; the first call starts with the random episodes.

        The first call on an env explores, builds the skills and learns on, each phase with its
        own generator: ``rng`` is a :class:`PhaseRngs` (the pipeline's generators:
        ``PhaseRngs.of(seed, "gsl", env.name)``) or a Generator whose children the phases get
        (:meth:`PhaseRngs.split`). A later call on the same env continues learning from where the
        last one stopped, with ``rng`` (its ``learn`` generator for a PhaseRngs).
        """
        if getattr(self, "env_name_", None) == env.name:
            if n_episodes < 0:
                raise ValueError(f"n_episodes must be >= 0, got {n_episodes}")
            return self._run(n_episodes, learning_rng(rng))
        self._check_episodes(n_episodes)
        rngs = PhaseRngs.split(rng)
        transitions = explore(env, self.config.n_random_episodes, rngs.explore)
        skills = build_skills(env, transitions, self.config, rngs.skills)
        return self.learn_from(env, transitions, skills, n_episodes, rngs.learn)

    def _check_episodes(self, n_episodes: int) -> None:
        if n_episodes < self.config.n_random_episodes:
            raise ValueError(
                f"GSL needs at least n_random_episodes={self.config.n_random_episodes} episodes "
                f"to build its graph, got n_episodes={n_episodes}"
            )

    def _run(self, n_episodes: int, rng: np.random.Generator) -> LearningCurve:
        """``n_episodes`` engine episodes after the ones learned so far; their curve."""
        success = np.empty(n_episodes, dtype=np.bool_)  # (E,)
        returns, steps, _ = self.engine_.run(
            self.top_, self.options_, rng, first_episode=self.episodes_, n_episodes=n_episodes, out_success=success
        )
        self.episodes_ += n_episodes
        curve = LearningCurve.from_steps(returns, steps, offset=self.interactions_, success=success)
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
        """Greedy episodes from every ``env.eval_starts`` row, noise off (:func:`~datlan.agents.runner.evaluate`)."""
        return evaluate(lambda start, r: self.rollout(env, start, r), env, rng)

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
