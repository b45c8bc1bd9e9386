"""DATL_AN target agents: DATL_AN-MF and DATL_AN-TF (paper section 4, docs/method.md, DATL_AN).

The agent learns a target task with the skills of a source agent, moved across by a DANN:

1. the first ``n_random_episodes`` episodes act at random (learning episodes 1-10, as GSL);
2. each distinct visited state becomes a target sample (eq. 4): every action is tried from it,
   and these queries count as interactions;
3. a DANN (:class:`datlan.transfer.dann.DANN`) learns from the source samples labelled with
   skill ids and the unlabelled target samples; it gives each target sample a skill id;
4. the KNN filter drops target samples whose neighbours in the DANN feature space disagree,
   and the inter-task mapping pairs each kept sample with a source sample and action;
5. the kept samples define the target regions (a state's region is the majority skill id of
   its nearest kept samples, in the target's scaled state space) and the inter-task mapping;
6. the fitness (matching for MF, trajectory for TF) admits skills; each admissible source
   option ``i -> j`` whose target region ``j`` exists in the target becomes a target option;
7. Algorithm 1 sets the options' policies: regression onto the mapped source values, then
   off-policy replay of the exploration transitions;
8. the options gestate ``gestation_episodes`` episodes (not selectable, still learning), then
   join the choices with the maximum Q over their border states (by default the states where
   the option ``i -> j`` enters ``j``);
9. the option engine (:mod:`datlan.agents.options`, the same SMDP SARSA(lambda) as GSL) learns
   the rest of the episodes.

:class:`SourceKnowledge` is everything the transfer needs from the source (samples, labels,
option values, region graph), made from a learned :class:`datlan.agents.gsl.GSL`.
:class:`DatlanAgent` implements the runner's ``Agent`` protocol. Its phases are functions over
typed artifacts, each with its own generator (:class:`datlan.agents.runner.PhaseRngs`):
:func:`datlan.agents.runner.explore` (steps 1, the explore phase GSL shares), :func:`target_samples`
(step 2), the DANN and :func:`transfer_inputs` (steps 3-4, a :class:`TransferInputs`), and
:meth:`DatlanAgent.learn_from` (steps 5-9 from those three). :meth:`DatlanAgent.learn` is their
composition, one call; the pipeline runs them as the explore, export_samples, train_dann,
filter_knn and learn_target stages, so the DANN is trained once per scenario and seed, not once
per agent.

Shapes: ``N_S``/``N_T`` source/target samples, ``A``/``A_S`` target/source actions, ``O``/``O_S``
target/source options, ``R`` source regions, ``G`` option features, ``d`` state dims.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from datlan.agents.gsl import GSL
from datlan.agents.options import (
    Engine,
    EngineConfig,
    OptionSet,
    RegionLookup,
    TopLevel,
    crossing_pairs,
    option_features,
    region_boxes,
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
from datlan.skills.nearest import nearest_vote_many
from datlan.transfer.algorithm1 import regress_option_weights, regression_targets
from datlan.transfer.dann_config import DannConfig
from datlan.transfer.fitness import FitnessConfig, admissible, admit_all, matching_fitness, trajectory_fitness
from datlan.transfer.gestation import border_initial_values, border_mask, exit_mask
from datlan.transfer.knn import KnnConfig, keep_mask
from datlan.transfer.mapping import InterTaskMapping, inter_task_mapping
from datlan.transfer.samples import SampleConfig, Samples, monte_carlo_q, query_samples, unique_states

if TYPE_CHECKING:  # torch loads only when an agent trains its own DANN (the library path)
    from datlan.transfer.dann import DANN

__all__ = ["DatlanConfig", "SourceKnowledge", "TransferInputs", "target_samples", "draw_dann_seed", "transfer_inputs",
           "TransferResult", "DatlanAgent", "target_region_lookup"]


@dataclass(frozen=True)
class DatlanConfig:
    """Settings of a DATL_AN target agent (``conf/agent/datlan_mf.yaml``, ``datlan_tf.yaml``).

    Attributes
    ----------
    n_random_episodes : int
        docs/method.md, GSL/7: the first 10 episodes act at random.
    gestation_episodes : int
        docs/method.md, DATL_AN: transferred skills gestate 10 episodes.
    order, option_order, basis, max_full_features
        Fourier bases of the top level and the options (docs/method.md, Learners: 5 and 3).
    n_nearest : int
        k of the nearest-kept-sample vote that gives unsampled target states their region.
    ridge : float
        Ridge of Algorithm 1's offline regression.
    initial_value : str
        Whose Q the border-state maximum reads when gestation ends: ``option`` (the option's own
        ``max_a Q_o``, on its pseudo-reward scale) or ``top`` (the top level's ``max_a Q(s, a)``
        over primitives, on the scale of the choices the option joins). The paper's sentence
        allows both; docs/transfer.md says why ``top`` is the default.
    initial_border : str
        Which border states the maximum runs over: ``exit`` (the states of the option's region
        ``i`` with an action into its target region ``j``: where ``i -> j`` succeeds) or
        ``region`` (every border state of ``i``, so every option out of ``i`` gets the value of
        the best exit of ``i``). The paper has one skill per region; docs/diagnosis_transfer.md
        says why ``exit`` is its reading for our options per region pair.
    regression : bool
        Algorithm 1 (a), the offline regression of the options onto the mapped source values
        (the paper's method). ``False`` is an ablation: the options start at zero and learn only
        from the replay (b) and online, as GSL's, so that what the mapped values bring is measured.
    observed_pairs_only : bool
        Transfer only options ``i -> j`` whose crossing the target exploration saw (GSL's rule:
        an option between regions the target does not join cannot succeed).
    fitness, samples, engine
        Nested configs: admissibility, sample building, option engine.
    """

    n_random_episodes: int = 10
    gestation_episodes: int = 10
    order: int = 5
    option_order: int = 3
    basis: str = "auto"
    max_full_features: int = 5000
    n_nearest: int = 5
    ridge: float = 1e-3
    initial_value: str = "top"
    initial_border: str = "exit"
    regression: bool = True
    observed_pairs_only: bool = True
    fitness: FitnessConfig = field(default_factory=FitnessConfig)
    samples: SampleConfig = field(default_factory=SampleConfig)
    engine: EngineConfig = field(default_factory=EngineConfig)

    def __post_init__(self) -> None:
        if self.n_random_episodes < 1:
            raise ValueError(f"n_random_episodes must be >= 1 (the target samples come from them), "
                             f"got {self.n_random_episodes}")
        for key in ("gestation_episodes", "order", "option_order"):
            if getattr(self, key) < 0:
                raise ValueError(f"{key} must be >= 0, got {getattr(self, key)}")
        if self.n_nearest < 1:
            raise ValueError(f"n_nearest must be >= 1, got {self.n_nearest}")
        if self.ridge <= 0:
            raise ValueError(f"ridge must be > 0, got {self.ridge}")
        if self.initial_value not in ("option", "top"):
            raise ValueError(f"initial_value must be 'option' or 'top', got {self.initial_value!r}")
        if self.initial_border not in ("exit", "region"):
            raise ValueError(f"initial_border must be 'exit' or 'region', got {self.initial_border!r}")


@dataclass(frozen=True)
class SourceKnowledge:
    """What DATL_AN carries from the source task.

    Attributes
    ----------
    samples : Samples
        Source samples (eq. 3), one per distinct visited source state.
    labels : (N_S,) int64
        Skill id (source region) of each sample.
    option_source, option_target : (O_S,) int64
        Source options ``i -> j``.
    option_q : (N_S, O_S, A_S) float64
        Source options' ``Q_S(s, a)`` at the sample states.
    region_adjacency : (R, R) float64
        Source region graph (``> 0``: adjacent).
    """

    samples: Samples
    labels: np.ndarray
    option_source: np.ndarray
    option_target: np.ndarray
    option_q: np.ndarray
    region_adjacency: np.ndarray

    @property
    def n_regions(self) -> int:
        return int(self.region_adjacency.shape[0])

    @classmethod
    def from_gsl(cls, gsl: GSL, env: World, rng: np.random.Generator,
                 config: SampleConfig = SampleConfig()) -> "SourceKnowledge":
        """Samples of the states a learned GSL agent visited in its exploration, with its skill ids.

        The source agent's exploration states are the nodes its regions (skill ids) were
        built on; Q-values come from its learned top level (only with ``include_q``).
        """
        states = unique_states(gsl.transitions_.state)  # (N_S, d)
        q = gsl.q_values(env, states) if config.include_q else None
        samples = query_samples(env, states, rng, config, q)
        return cls(samples=samples, labels=gsl.skill_ids(env, states).astype(np.int64),
                   option_source=gsl.options_.source.copy(), option_target=gsl.options_.target.copy(),
                   option_q=gsl.engine_.option_q_values(gsl.options_, states),
                   region_adjacency=gsl.regions_.adjacency.astype(np.float64))

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Name -> array, for saving through :mod:`datlan.io`."""
        out = {"samples.states": self.samples.states, "samples.next_states": self.samples.next_states,
               "samples.rewards": self.samples.rewards, "samples.done": self.samples.done,
               "labels": self.labels, "option_source": self.option_source,
               "option_target": self.option_target, "option_q": self.option_q,
               "region_adjacency": self.region_adjacency}
        if self.samples.q is not None:
            out["samples.q"] = self.samples.q
        return {k: np.ascontiguousarray(v) for k, v in out.items()}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> "SourceKnowledge":
        samples = Samples(np.asarray(arrays["samples.states"]), np.asarray(arrays["samples.next_states"]),
                          np.asarray(arrays["samples.rewards"]), np.asarray(arrays["samples.done"], dtype=bool),
                          np.asarray(arrays["samples.q"]) if "samples.q" in arrays else None)
        return cls(samples, *(np.asarray(arrays[k]) for k in
                              ("labels", "option_source", "option_target", "option_q", "region_adjacency")))


@dataclass(frozen=True)
class TransferInputs:
    """The results of the DANN and the KNN filter on an agent's target samples (steps 3-4).

    :func:`transfer_inputs` computes them from a fitted DANN; the pipeline reads them from
    train_dann's predictions and filter_knn's kept samples. A :class:`DatlanAgent` given them
    skips its own DANN, filter and mapping.

    Attributes
    ----------
    dann_seed : int
        Seed of the DANN that labelled the samples (the draw of the DANN phase's generator,
        ``PhaseRngs.dann``), kept with the inputs as a record.
    target_labels : (N_T,) int64
        DANN skill id of every target sample.
    kept : (N_T,) bool
        Survivors of the KNN filter (:func:`datlan.transfer.knn.keep_mask`).
    mapping : InterTaskMapping
        Of the kept samples, in sample order (``(n_kept,)`` rows).
    """

    dann_seed: int
    target_labels: np.ndarray
    kept: np.ndarray
    mapping: InterTaskMapping

    def check(self, n_samples: int, n_actions: int) -> None:
        """Fail unless these inputs fit ``n_samples`` target samples of ``n_actions`` actions."""
        if np.asarray(self.kept).dtype != np.bool_:
            raise ValueError(f"transfer inputs: kept must be a bool mask, got dtype {np.asarray(self.kept).dtype}")
        n_kept = int(np.count_nonzero(self.kept))
        shapes = {"target_labels": (np.shape(self.target_labels), (n_samples,)),
                  "kept": (np.shape(self.kept), (n_samples,)),
                  "mapping.source_index": (np.shape(self.mapping.source_index), (n_kept,)),
                  "mapping.action_map": (np.shape(self.mapping.action_map), (n_kept, n_actions))}
        for name, (got, want) in shapes.items():
            if got != want:
                raise ValueError(f"transfer inputs: {name} has shape {got}, expected {want} for "
                                 f"{n_samples} target samples of {n_actions} actions")
        if n_kept == 0:
            raise ValueError("transfer inputs keep no target sample; the KNN filter keeps all rather than none")


def target_samples(env: World, transitions: Transitions, config: DatlanConfig, rng: np.random.Generator) -> Samples:
    """Step 2: the target samples of the random episodes' distinct states (``N_T``, every action
    tried from each; paper eq. 4).

    ``rng`` is the samples phase's own generator (``PhaseRngs.samples``: the queries' stochastic
    outcomes). Pure: the same arguments give the same samples.
    """
    tr = transitions
    if len(tr) == 0:
        raise ValueError(f"{env.name}: no transitions to build target samples from (explore at least one episode)")
    states = unique_states(tr.state)  # (N_T, d)
    q = (monte_carlo_q(tr.episode, tr.state, tr.action, tr.reward, states, env.n_actions, config.samples.gamma)
         if config.samples.include_q else None)
    return query_samples(env, states, rng, config.samples, q)


def draw_dann_seed(rng: np.random.Generator) -> int:
    """The DANN's seed: the first draw of the DANN phase's generator (``PhaseRngs.dann``)."""
    return int(rng.integers(2**31))


def transfer_inputs(dann: DANN, dann_seed: int, source: SourceKnowledge, target: Samples,
                    knn: KnnConfig = KnnConfig()) -> TransferInputs:
    """Steps 3-4 with a fitted DANN: skill ids of the target samples, KNN filter, mapping M.

    Parameters
    ----------
    dann : DANN
        Fitted on ``source.samples.x`` (labelled) and ``target.x``.
    dann_seed : int
        The seed it was fitted with.
    source : SourceKnowledge
    target : Samples
        The agent's target samples (``N_T``).
    knn : KnnConfig
    """
    labels = dann.predict(target.x, "target").astype(np.int64)  # (N_T,)
    z_target = dann.embed(target.x, "target")                   # (N_T, F)
    kept = keep_mask(z_target, labels, knn)                     # (N_T,)
    mapping = inter_task_mapping(z_target[kept], dann.embed(source.samples.x, "source"), target.effects[kept],
                                 source.samples.effects, labels[kept], source.labels)
    return TransferInputs(int(dann_seed), labels, kept, mapping)


@dataclass(frozen=True)
class TransferResult:
    """What the transfer phase produced, for inspection and the pipeline's artifacts.

    Attributes
    ----------
    target_samples : Samples
    target_labels : (N_T,) int64
        DANN skill id of every target sample.
    kept : (N_T,) bool
        Survivors of the KNN filter.
    mapping : InterTaskMapping
        Over the kept samples.
    fitness : (R,) float64
        Fitness of every source skill (NaN with fitness kind ``none``: no score computed).
    admissible : (R,) bool
    source_option : (O,) int64
        Source option each target option came from.
    queries : int
        Environment queries spent building the target samples.
    """

    target_samples: Samples
    target_labels: np.ndarray
    kept: np.ndarray
    mapping: InterTaskMapping
    fitness: np.ndarray
    admissible: np.ndarray
    source_option: np.ndarray
    queries: int


def target_region_lookup(env: World, states, labels, n_regions: int, k: int) -> RegionLookup:
    """The option engine's region lookup of ``env`` from labelled target states.

    ``states (M, d)`` with ``labels (M,)`` (the kept target samples) are the nodes; any other
    state takes the majority label of its ``k`` nearest nodes in scaled state space (a node
    itself keeps its own label: the vote's distance-0 rule). Discrete worlds get the table over
    every state index, as :func:`datlan.agents.options.region_lookup` builds for GSL.
    """
    states = np.asarray(states, dtype=np.float64)
    nodes = np.ascontiguousarray(env.scale(states))
    node_labels = np.ascontiguousarray(labels, dtype=np.int64)
    k = min(int(k), len(nodes))
    if env.discrete:
        every = env.all_states()
        scaled = np.ascontiguousarray(env.scale(every))
        every_labels = nearest_vote_many(scaled, nodes, node_labels, n_regions, k)
        table = np.full(env.n_states, -1, dtype=np.int64)
        table[[env.state_index(s) for s in every]] = every_labels
        low, high = region_boxes(scaled, every_labels, n_regions)
        return RegionLookup(table, nodes, node_labels, n_regions, k, low, high)
    low, high = region_boxes(nodes, node_labels, n_regions)
    return RegionLookup(np.zeros(0, dtype=np.int64), nodes, node_labels, n_regions, k, low, high)


class DatlanAgent:
    """A DATL_AN target agent (implements ``datlan.agents.runner.Agent``).

    Parameters
    ----------
    config : DatlanConfig
        ``fitness.kind`` ``matching`` is DATL_AN-MF, ``trajectory`` DATL_AN-TF, ``none`` the
        ablation that admits every skill (DATL_AN-MF's ablation: named ``datlan_mf`` by default).
    source : SourceKnowledge
    dann : DannConfig
    knn : KnnConfig
        Used only when ``transfer`` is not given.
    name : str
        Agent name in the records (``datlan_mf`` or ``datlan_tf``; by default from ``fitness.kind``).
    transfer : TransferInputs, optional
        The DANN's and the KNN filter's results for this agent's seed, made beforehand (the
        pipeline's train_dann and filter_knn); by default the agent computes them.

    Attributes
    ----------
    transitions_ : Transitions
    dann_ : DANN or None
        The DANN the agent trained; None when it was given ``transfer``.
    transfer_ : TransferResult
    lookup_ : RegionLookup
    options_ : OptionSet
    top_ : TopLevel
    engine_ : Engine
    episodes_ : int
    option_steps_ : (E,) int64
        Primitive steps taken inside options in each episode (0 during exploration).
    """

    def __init__(self, config: DatlanConfig, source: SourceKnowledge, dann: DannConfig = DannConfig(),
                 knn: KnnConfig = KnnConfig(), name: str | None = None, transfer: TransferInputs | None = None):
        self.config = config
        self.source = source
        self.dann = dann
        self.knn = knn
        self.name = name or ("datlan_tf" if config.fitness.kind == "trajectory" else "datlan_mf")
        self.transfer = transfer

    # -- the transfer (episodes 1-10 and what follows them) ---------------------------------

    def start(self, env: World, transitions: Transitions, target: Samples, inputs: TransferInputs) -> LearningCurve:
        """Steps 5-8 from the random episodes, their target samples and the DANN's and filter's
        results; the curve of the random episodes (the sample queries count at their end)."""
        cfg, src = self.config, self.source
        n_explored = int(transitions.episode_steps().shape[0])
        if n_explored != cfg.n_random_episodes:
            raise ValueError(f"{env.name}: the transitions hold {n_explored} random episodes, but the agent's "
                             f"n_random_episodes is {cfg.n_random_episodes} (explore as many)")
        inputs.check(len(target), env.n_actions)
        self.env_name_ = env.name
        self.transitions_ = tr = transitions
        queries = len(target) * env.n_actions
        labels, kept, mapping = inputs.target_labels, inputs.kept, inputs.mapping

        self.lookup_ = target_region_lookup(env, target.states[kept], labels[kept], src.n_regions, cfg.n_nearest)
        self.top_basis_ = FourierBasis(env.n_features_in, cfg.order, cfg.basis, cfg.max_full_features)
        self.option_basis_ = FourierBasis(env.n_features_in, cfg.option_order, cfg.basis, cfg.max_full_features)
        self.engine_ = Engine(env, self.top_basis_, self.option_basis_, self.lookup_, cfg.engine)

        skills = np.arange(src.n_regions)
        present = np.isin(skills, src.labels)
        fitness = np.zeros(src.n_regions)
        if cfg.fitness.kind == "none":  # the ablation: no score (NaN), every skill admissible
            fitness, is_admissible = admit_all(src.n_regions)
        else:
            if cfg.fitness.kind == "matching":
                fitness[present] = matching_fitness(src.labels, labels[kept], skills[present])
            else:
                edges = np.argwhere(src.region_adjacency > 0)
                fitness = trajectory_fitness(self.engine_.regions(tr.state), self.engine_.regions(tr.next_state),
                                             edges, skills)
            is_admissible = admissible(fitness, cfg.fitness.theta)
        target_regions = np.unique(self.lookup_.node_labels)
        usable = (is_admissible[src.option_source] & np.isin(src.option_target, target_regions)
                  & np.isin(src.option_source, target_regions))
        if cfg.observed_pairs_only:
            seen = {tuple(p) for p in crossing_pairs(self.engine_.regions(tr.state),
                                                     self.engine_.regions(tr.next_state)).tolist()}
            usable &= np.array([(int(i), int(j)) in seen for i, j in zip(src.option_source, src.option_target)],
                               dtype=bool)
        chosen = np.flatnonzero(usable)
        selectable_from = cfg.n_random_episodes + cfg.gestation_episodes
        n_options = len(chosen)
        low, high = value_bounds(tr.reward, tr.done, env.params.step_reward, cfg.engine.subgoal_bonus,
                                 cfg.engine.option_gamma)
        self.options_ = OptionSet(
            source=src.option_source[chosen].astype(np.int64),
            target=src.option_target[chosen].astype(np.int64),
            weights=np.zeros((n_options, env.n_actions, self.option_basis_.n_features)),  # (O, A, G)
            alpha=np.full(n_options, float(cfg.engine.option_alpha)),
            selectable_from=np.full(n_options, selectable_from, dtype=np.int64),
            initial_value=np.full(n_options, np.nan),
            value_low=np.full(n_options, low),    # the engine clips bootstraps into these bounds
            value_high=np.full(n_options, high),  # (as GSL's options; value_bounds)
        )
        if cfg.regression:
            self._algorithm1(env, target.states[kept], labels[kept], mapping, chosen)
        self.engine_.replay(self.options_, tr)
        self.top_ = TopLevel.zeros(env.n_actions, n_options, self.top_basis_.n_features, cfg.engine.alpha)

        next_regions = self.engine_.regions(target.next_states.reshape(-1, env.state_dim)).reshape(len(target), -1)
        sample_regions = self.engine_.regions(target.states)
        if cfg.initial_border == "exit":  # (N_T, O): the states where each option succeeds
            self._border = exit_mask(sample_regions, next_regions, self.options_.source, self.options_.target)
        else:                             # (N_T,): every border state of the option's region
            self._border = border_mask(sample_regions, next_regions)
        self._target_states = target.states
        self.transfer_ = TransferResult(
            target_samples=target, target_labels=labels, kept=kept, mapping=mapping, fitness=fitness,
            admissible=is_admissible, source_option=chosen.astype(np.int64), queries=int(queries))
        self.episodes_ = cfg.n_random_episodes
        self.option_steps_ = np.zeros(cfg.n_random_episodes, dtype=np.int64)
        self._maybe_end_gestation()
        steps = tr.episode_steps()
        interactions = np.cumsum(steps, dtype=np.int64)
        interactions[-1] += queries  # the sample queries follow the random episodes
        self.interactions_ = int(interactions[-1])
        return LearningCurve(np.asarray(tr.episode_returns(), dtype=np.float64), steps, interactions,
                             tr.episode_success(env.params))

    def _algorithm1(self, env: World, states, labels, mapping: InterTaskMapping, chosen) -> None:
        """Algorithm 1 (a): regress each option onto the mapped source option values."""
        psi = option_features(self.option_basis_, self.lookup_, env.scale(states), labels)  # (M, G)
        for o, source_option in enumerate(chosen):
            rows = np.flatnonzero(labels == self.options_.source[o])
            if len(rows) == 0:
                continue
            targets = regression_targets(self.source.option_q, mapping.source_index[rows],
                                         mapping.action_map[rows], int(source_option))  # (m, A)
            self.options_.weights[o] = regress_option_weights(psi[rows], targets, self.config.ridge)

    def _maybe_end_gestation(self) -> None:
        """At the end of gestation, give each option the best Q over its region's border states."""
        end = self.config.n_random_episodes + self.config.gestation_episodes
        if self.episodes_ != end or getattr(self, "gestation_done_", False):
            return
        if self.config.initial_value == "option":
            option_q = self.engine_.option_q_values(self.options_, self._target_states)  # (N_T, O, A)
        else:
            top_q = self.engine_.q_values(self.top_, self._target_states)[:, : self.top_.weights.shape[0]
                                                                            - self.options_.n_options]  # (N_T, A)
            option_q = np.repeat(top_q[:, None, :], self.options_.n_options, axis=1)  # (N_T, O, A)
        regions = self.engine_.regions(self._target_states)
        self.options_.initial_value[:] = border_initial_values(option_q, regions, self._border, self.options_.source)
        self.gestation_done_ = True

    # -- the runner's protocol ----------------------------------------------------------------

    def learn_from(self, env: World, transitions: Transitions, target: Samples, inputs: TransferInputs,
                   n_episodes: int, rng: np.random.Generator) -> LearningCurve:
        """Learn ``n_episodes`` episodes in all from the random episodes ``transitions``, their
        target samples and the transfer inputs; ``rng`` is the learning phase's generator."""
        self._check_episodes(n_episodes)
        self.dann_ = getattr(self, "dann_", None)
        first = self.start(env, transitions, target, inputs)
        return self._concat([first, *self._run(n_episodes - self.config.n_random_episodes, rng)])

    def learn(self, env: World, n_episodes: int, rng: "np.random.Generator | PhaseRngs") -> LearningCurve:
        """Learn ``n_episodes`` episodes; the first call starts with exploration and transfer.

        The first call on an env runs every phase, each with its own generator: ``rng`` is a
        :class:`PhaseRngs` (the pipeline's: ``PhaseRngs.of(seed, name, env.name, scenario)``) or a
        Generator whose children the phases get (:meth:`PhaseRngs.split`). The agent trains its
        own DANN unless it was given ``transfer``. A later call continues learning with ``rng``
        (its ``learn`` generator for a PhaseRngs).
        """
        if getattr(self, "env_name_", None) == env.name:
            if n_episodes < 0:
                raise ValueError(f"n_episodes must be >= 0, got {n_episodes}")
            return self._concat(self._run(n_episodes, learning_rng(rng)))
        self._check_episodes(n_episodes)
        rngs = PhaseRngs.split(rng)
        tr = explore(env, self.config.n_random_episodes, rngs.explore)
        target = target_samples(env, tr, self.config, rngs.samples)
        if self.transfer is None:
            from datlan.transfer.dann import DANN

            seed = draw_dann_seed(rngs.dann)
            self.dann_ = DANN(self.dann).fit(self.source.samples.x, self.source.labels, target.x, seed=seed)
            inputs = transfer_inputs(self.dann_, seed, self.source, target, self.knn)
        else:
            self.dann_ = None
            inputs = self.transfer
        return self.learn_from(env, tr, target, inputs, n_episodes, rngs.learn)

    def _check_episodes(self, n_episodes: int) -> None:
        if n_episodes < self.config.n_random_episodes:
            raise ValueError(f"DATL_AN needs at least n_random_episodes={self.config.n_random_episodes} "
                             f"episodes to collect its target samples, got n_episodes={n_episodes}")

    def _run(self, n_episodes: int, rng: np.random.Generator) -> list[LearningCurve]:
        """``n_episodes`` engine episodes after the ones learned so far, split at the end of gestation."""
        parts: list[LearningCurve] = []
        remaining = n_episodes
        end = self.config.n_random_episodes + self.config.gestation_episodes
        while remaining > 0:
            n = min(remaining, end - self.episodes_) if self.episodes_ < end else remaining
            success = np.empty(n, dtype=np.bool_)  # (n,)
            returns, steps, option_steps = self.engine_.run(self.top_, self.options_, rng, first_episode=self.episodes_,
                                                 n_episodes=n, out_success=success)
            self.episodes_ += n
            self.option_steps_ = np.concatenate([self.option_steps_, option_steps])
            remaining -= n
            curve = LearningCurve.from_steps(returns, steps, offset=self.interactions_, success=success)
            self.interactions_ = int(curve.interactions[-1])
            parts.append(curve)
            self._maybe_end_gestation()
        return parts

    def _concat(self, parts: list[LearningCurve]) -> LearningCurve:
        if not parts:
            return LearningCurve.from_steps(np.zeros(0), np.zeros(0, dtype=np.int64), offset=self.interactions_,
                                            success=np.zeros(0, dtype=np.bool_))
        return LearningCurve(np.concatenate([p.returns for p in parts]), np.concatenate([p.steps for p in parts]),
                             np.concatenate([p.interactions for p in parts]), np.concatenate([p.success for p in parts]))

    def rollout(self, env: World, start: np.ndarray, rng: np.random.Generator, noise: bool = False,
                max_steps: int | None = None) -> Trajectory:
        """A greedy episode from ``start`` over primitives and the selectable options."""
        trajectory, _ = self.engine_.rollout(self.top_, self.options_, start, rng, episode=self.episodes_,
                                             noise=noise, max_steps=max_steps)
        return trajectory

    def evaluate(self, env: World, rng: np.random.Generator) -> Evaluation:
        """Greedy episodes from every ``env.eval_starts`` row, noise off (:func:`~datlan.agents.runner.evaluate`)."""
        return evaluate(lambda start, r: self.rollout(env, start, r), env, rng)

    def arrays(self) -> dict[str, np.ndarray]:
        """Every learned array by name (top level, options, lookup, transfer), for saving."""
        out = {**self.top_.to_arrays(), **self.options_.to_arrays()}
        out.update({f"lookup.{k}": np.atleast_1d(np.asarray(v)) for k, v in self.lookup_._asdict().items()})
        t = self.transfer_
        out.update({"transfer.target_labels": t.target_labels, "transfer.kept": t.kept,
                    "transfer.source_index": t.mapping.source_index, "transfer.action_map": t.mapping.action_map,
                    "transfer.fitness": t.fitness, "transfer.admissible": t.admissible,
                    "transfer.source_option": t.source_option})
        return out
