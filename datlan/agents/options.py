"""The option engine: SMDP SARSA(lambda) over primitive actions and region-to-region options.

GSL (docs/method.md, GSL) and DATL_AN's target agent (docs/method.md, DATL_AN) both learn through this engine; they differ
only in where the options come from and how they start. SARSA(lambda) is the engine with no
options (:mod:`datlan.agents.sarsa`), and SCL's chained options run on the same episode loop
and greedy episode in *chain mode* (:class:`ChainSettings`): an option set with learned
initiation sets, whose rules at four points (observation and initiation, termination, the
learning set and pseudo-reward, the chain's bookkeeping after each step) are hooks in
:mod:`datlan.agents.scl` (docs/scl.md, "On the engine"). The engine is arrays in, arrays out:

- :class:`RegionLookup` gives the region (skill id) of any state: a table over state indices in
  discrete worlds, the majority of the nearest graph nodes in continuous ones
  (:mod:`datlan.skills.nearest`, the same rule as :func:`datlan.skills.regions.skill_id`).
- :class:`OptionSet` holds one option per row ``o``: its source region ``source[o]`` (the
  initiation set, and the option's skill id), its target region ``target[o]``, its policy weights
  ``weights[o]`` (linear Q over Fourier features of order 3), its adaptive step size, the first
  episode from which the top level may choose it (``selectable_from``; earlier it *gestates*:
  it still learns off policy from every transition inside its initiation set) and the top-level
  value it starts with when it becomes selectable (``initial_value``; NaN keeps whatever the
  top level has learned).
- :class:`TopLevel` holds the top-level weights, one row per primitive action then one per
  option, over Fourier features of order 5, and the top level's adaptive step size.
- :func:`run_episodes` (compiled) runs learning episodes and updates the arrays in place,
  :func:`greedy_rollout` a greedy evaluation episode, for every agent (their plain per-step
  references: :mod:`datlan.agents.reference`, one loop each with the same hooks);
  :func:`replay_options` trains the option policies off policy on recorded transitions.

The algorithm, per primitive step ``(s, a, r, s')`` with ``g`` the region of ``s``:

1. Intra-option value learning (Sutton, Precup & Singh 1999): every *other* selectable option
   ``o`` available in ``s`` whose greedy action there is ``a`` moves ``Q(s, o)`` toward
   ``r + gamma U(s', o)``, ``U = Q(s', o)`` while ``s'`` stays in ``source[o]``, else the best
   choice available in ``s'`` (0 at termination).
2. Intra-option policy learning: every option with ``source[o] == g``, gestating or not, does one
   off-policy Q-learning step on its pseudo-reward ``r + subgoal_bonus [region(s') ==
   target[o]]``; the option ends (no bootstrap) when ``s'`` leaves ``g`` or the episode ends.
3. When the running choice ends (after one step for a primitive; for an option on leaving its
   source region, at ``max_option_steps`` or at episode end), the top level makes the SMDP
   SARSA(lambda) update ``delta = R + gamma^k Q(s', c') - Q(s, c)`` with accumulating traces
   ``e <- gamma^k lambda e`` after ``e[c] += phi(s)``, and chooses ``c'`` epsilon-greedily among
   the primitives and the selectable options of the region of ``s'``.

In chain mode (:class:`ChainSettings`) steps 1-3 follow skill chaining's rules instead
(:mod:`datlan.agents.scl`): initiation by classifier, termination on reaching the target or
at the timeout, and the chain's own learning set, with its bookkeeping after each step.

Every weight update uses the per-feature step size ``alpha / ||c_i||`` and the Dabney & Barto
(2012) bound ``alpha <- min(alpha, 1 / |e . (gamma^k phi' - phi)|)`` when that product is
negative (docs/method.md, Learners), with its own ``alpha`` per option and one for the top level.

Shapes: ``A`` primitive actions, ``O`` options, ``C = A + O`` choices, ``F`` top-level features
(order 5), ``G`` option features (order 3), ``S`` state indices of a discrete world, ``N``
graph nodes, ``d`` state dims, ``d'`` scaled dims, ``E`` episodes, ``T`` transitions.

Example
-------
Build the pieces from a world, its exploration, its graph and regions, then learn (what
:class:`datlan.agents.gsl.GSL` does)::

    lookup = region_lookup(world, graph, regions)
    engine = Engine(world, FourierBasis(d, 5), FourierBasis(d, 3), lookup, EngineConfig())
    options = options_from_regions(regions, world.n_actions, engine.option_basis.n_features,
                                   selectable_from=10, bounds=value_bounds(...))
    top = TopLevel.zeros(world.n_actions, options.n_options, engine.top_basis.n_features)
    engine.replay(options, transitions)          # off-policy start from the random episodes
    returns, steps, option_steps = engine.run(top, options, rng, first_episode=10, n_episodes=990)

DATL_AN builds its ``RegionLookup`` from the target states and their DANN skill ids
(:func:`datlan.skills.regions.regions_from_labels` then :func:`region_lookup`), fills
``options.weights`` by its Algorithm 1, sets ``selectable_from`` to the end of gestation and
``initial_value`` to the maximum Q over each option's border states, and calls the same
:meth:`Engine.run`. :meth:`Engine.q_values` gives ``Q(s, c)`` for any states, e.g. ``Q_S(s, a)``
of the primitive actions for the source samples; ``TopLevel.to_arrays`` and
``OptionSet.to_arrays`` name every learned array for saving.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from datlan.agents.runner import Trajectory, Transitions
from datlan.envs.core import FOURROOM, env_reset, env_scale, env_state_index, env_step, env_success
from datlan.envs.world import World
from datlan.features.fourier import FourierBasis, fourier_features
from datlan.skills.connectivity import ConnectivityGraph
from datlan.skills.nearest import nearest_vote, nearest_vote_many
from datlan.skills.regions import AccessibleRegions, skill_id

__all__ = [
    "EngineConfig",
    "ChainSettings",
    "NO_CHAIN",
    "feature_table",
    "repeat_cycle",
    "state_features",
    "single_region",
    "smdp_update",
    "RegionLookup",
    "OptionSet",
    "TopLevel",
    "Engine",
    "region_lookup",
    "region_boxes",
    "option_feature_table",
    "option_features",
    "fourier_repeats",
    "BasisArrays",
    "basis_arrays",
    "crossing_pairs",
    "value_bounds",
    "options_from_regions",
    "activate_options",
    "run_episodes",
    "greedy_rollout",
    "replay_options",
]


@dataclass(frozen=True)
class EngineConfig:
    """Numbers of the option engine (``conf/agent/gsl.yaml``).

    Parameters
    ----------
    gamma, lam, epsilon : float
        docs/method.md, Learners: 0.99, 0.9, 0.05 after exploration.
    option_gamma : float
        Discount of the option policies' own Q-learning. Ours: with 0.99, off-policy linear
        Q-learning on the random-walk data diverges (docs/gsl.md); 0.95 contracts.
    alpha : float
        Starting step size of the top level (Dabney & Barto: 1).
    option_alpha : float
        Starting step size of each option policy (Dabney & Barto: 1, as the top level).
    subgoal_bonus : float
        Pseudo-reward added when an option enters its target region (docs/method.md, GSL).
    max_option_steps : int
        An option that has not left its source region after this many steps ends.
    interrupt : bool
        Interrupt a running option as soon as another available choice has a higher value
        (Sutton, Precup & Singh 1999, section 5); ours, it stops the agent from following a
        poor option to its timeout.
    replay_passes : int
        Passes of off-policy option learning over the exploration transitions.
    """

    gamma: float = 0.99
    lam: float = 0.9
    epsilon: float = 0.05
    alpha: float = 1.0
    option_alpha: float = 1.0
    option_gamma: float = 0.95
    subgoal_bonus: float = 100.0
    max_option_steps: int = 50
    interrupt: bool = True
    replay_passes: int = 5

    def __post_init__(self) -> None:
        for key in ("gamma", "lam", "epsilon", "option_gamma"):
            if not 0.0 <= getattr(self, key) <= 1.0:
                raise ValueError(f"{key} must be in [0, 1], got {getattr(self, key)}")
        for key in ("alpha", "option_alpha"):
            if getattr(self, key) <= 0:
                raise ValueError(f"{key} must be > 0, got {getattr(self, key)}")
        if self.max_option_steps < 1:
            raise ValueError(f"max_option_steps must be >= 1, got {self.max_option_steps}")
        if self.replay_passes < 0:
            raise ValueError(f"replay_passes must be >= 0, got {self.replay_passes}")


def feature_table(env: World, basis: FourierBasis) -> np.ndarray:
    """Features of every state index of a discrete world, ``(n_states, F)``; ``(0, F)`` otherwise.

    Rows of walls stay zero (they are never looked up). Computed by the kernel
    :func:`~datlan.features.fourier.fourier_features`, so a looked-up row is bit-identical to
    the features the kernels compute (:func:`_fourier`).
    """
    if not env.discrete:
        return np.zeros((0, basis.n_features))
    table = np.zeros((env.n_states, basis.n_features))  # (n_states, F)
    states = env.all_states()
    rows = np.array([env.state_index(s) for s in states], dtype=np.int64)
    table[rows] = basis.table(env.scale(states))
    return table


@njit(cache=True, inline="always")
def state_features(params, coefficients, table, state, x_buf, out_phi):
    """``phi(s)`` into ``out_phi`` (F,): a row of ``table`` (S, F) when it has rows, else
    computed from ``coefficients`` (F, d') (``x_buf`` (d',) receives the scaled state)."""
    if table.shape[0] > 0:
        row = env_state_index(params, state)
        for i in range(out_phi.shape[0]):
            out_phi[i] = table[row, i]
    else:
        env_scale(params, state, x_buf)
        fourier_features(coefficients, x_buf, out_phi)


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


class ChainSettings(NamedTuple):
    """What the engine's loop reads of skill chaining (:class:`datlan.agents.scl.SclConfig`).

    ``chain`` False (:data:`NO_CHAIN`): the options are an :class:`OptionSet` of regions (GSL,
    DATL_AN, or none: SARSA) and the rest is unused. True: the options are the chain's
    (:mod:`datlan.agents.scl`): ``gestation_hits``, ``positive_window``, ``negative_window``
    (the trail), ``coverage`` (when chaining stops), ``intra_option`` and the classifier
    fit's ``l2``, ``max_iter``, ``tol`` (:class:`datlan.agents.initiation.InitiationConfig`).
    """

    chain: bool
    gestation_hits: int
    positive_window: int
    negative_window: int
    coverage: float
    intra_option: bool
    l2: float
    max_iter: int
    tol: float


#: The settings of an engine without a chain.
NO_CHAIN = ChainSettings(False, 0, 0, 0, 0.0, False, 0.0, 0, 0.0)


class RegionLookup(NamedTuple):
    """The region of any state, and each region's box, as compiled code reads them.

    ``table (S,)`` is the region of each state index (discrete worlds, -1 for walls), empty for
    continuous worlds, which vote among the ``k`` nearest of ``nodes (N, d')`` (scaled state)
    labelled ``node_labels (N,)``. ``low``, ``high`` (R, d') bound each region's scaled states:
    an option's features are the order-3 Fourier basis of the state rescaled to the box of its
    initiation region, so that its few features resolve the region rather than the whole world.
    """

    table: np.ndarray
    nodes: np.ndarray
    node_labels: np.ndarray
    n_regions: int
    k: int
    low: np.ndarray
    high: np.ndarray


def region_boxes(points: np.ndarray, labels: np.ndarray, n_regions: int) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box of each region's points (M, d'): ``low``, ``high`` (R, d').

    A flat dimension (or an empty region) gets a span of 1 around its value, so that rescaling
    never divides by zero.
    """
    points = np.asarray(points, dtype=np.float64)
    low = np.zeros((n_regions, points.shape[1]))  # (R, d')
    high = np.ones((n_regions, points.shape[1]))  # (R, d')
    for r in range(n_regions):
        members = points[labels == r]
        if len(members):
            low[r], high[r] = members.min(axis=0), members.max(axis=0)
    flat = high - low <= 0.0
    high[flat] = low[flat] + 1.0
    return low, high


class OptionSet(NamedTuple):
    """One option per row; arrays are updated in place by the engine.

    Attributes
    ----------
    source : (O,) int64
        Initiation region; also the option's skill id.
    target : (O,) int64
        The region whose entry is the option's success.
    weights : (O, A, G) float64
        Option policy: ``Q_o(s, a) = weights[o, a] . psi(s)``.
    alpha : (O,) float64
        Each option's adaptive step size.
    selectable_from : (O,) int64
        First episode (0-based, counting exploration episodes) at which the top level may
        choose the option; before it the option gestates.
    initial_value : (O,) float64
        Top-level value ``Q(s, o)`` set when the option becomes selectable; NaN keeps the learned one.
    value_low, value_high : (O,) float64
        Bounds of the option's own values: its bootstrap ``max_a Q_o(s', a)`` is clipped into
        them (the pseudo-return cannot leave them), which keeps off-policy linear Q-learning from
        running away; ``-inf``, ``inf`` to turn the guard off (:func:`value_bounds`).
    """

    source: np.ndarray
    target: np.ndarray
    weights: np.ndarray
    alpha: np.ndarray
    selectable_from: np.ndarray
    initial_value: np.ndarray
    value_low: np.ndarray
    value_high: np.ndarray

    @property
    def n_options(self) -> int:
        return int(self.source.shape[0])

    @classmethod
    def empty(cls, n_actions: int, n_option_features: int) -> "OptionSet":
        """No options: the engine is then SARSA(lambda) over the primitive actions."""
        none = np.zeros(0)
        return cls(np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros((0, n_actions, n_option_features)),
                   none.copy(), np.zeros(0, dtype=np.int64), none.copy(), none.copy(), none.copy())

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Name -> array, for saving (e.g. safetensors through :mod:`datlan.io`)."""
        return {f"options.{k}": np.ascontiguousarray(v) for k, v in self._asdict().items()}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> "OptionSet":
        return cls(**{k: np.array(arrays[f"options.{k}"]) for k in cls._fields})


class TopLevel(NamedTuple):
    """Top-level action values: ``Q(s, c) = weights[c] . phi(s)``, rows ``0..A-1`` primitive.

    ``alpha`` is a (1,) array so that the kernel can shrink it in place.
    """

    weights: np.ndarray  # (C, F)
    alpha: np.ndarray  # (1,)

    @classmethod
    def zeros(cls, n_actions: int, n_options: int, n_features: int, alpha: float = 1.0) -> "TopLevel":
        return cls(np.zeros((n_actions + n_options, n_features)), np.array([float(alpha)]))

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {"top.weights": np.ascontiguousarray(self.weights), "top.alpha": self.alpha.copy()}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> "TopLevel":
        return cls(np.array(arrays["top.weights"]), np.array(arrays["top.alpha"]))


def region_lookup(world: World, graph: ConnectivityGraph, regions: AccessibleRegions) -> RegionLookup:
    """The region lookup of ``world`` for a graph built on its scaled states.

    Discrete worlds get a table over every state index (unvisited states by the nearest-node
    vote, walls -1); continuous worlds keep the nodes for the vote.
    """
    nodes = np.ascontiguousarray(graph.nodes, dtype=np.float64)
    labels = np.ascontiguousarray(regions.labels, dtype=np.int64)
    k = min(regions.n_nearest, graph.n_nodes)
    if world.discrete:
        states = world.all_states()  # (n_valid, d)
        scaled = world.scale(states)
        state_regions = skill_id(scaled, graph, regions)
        table = np.full(world.n_states, -1, dtype=np.int64)  # (S,)
        table[[world.state_index(s) for s in states]] = state_regions
        low, high = region_boxes(scaled, state_regions, regions.n_regions)
        return RegionLookup(table, nodes, labels, regions.n_regions, k, low, high)
    low, high = region_boxes(nodes, labels, regions.n_regions)
    return RegionLookup(np.zeros(0, dtype=np.int64), nodes, labels, regions.n_regions, k, low, high)


def single_region(world: World) -> RegionLookup:
    """One region holding every state (the lookup of an engine without options: SARSA).

    A table of zeros in discrete worlds; elsewhere one node labelled 0 (every vote finds it).
    """
    d = world.n_features_in
    table = np.zeros(world.n_states if world.discrete else 0, dtype=np.int64)
    return RegionLookup(table, np.zeros((1, d)), np.zeros(1, dtype=np.int64), 1, 1, np.zeros((1, d)), np.ones((1, d)))


def option_feature_table(world: World, basis: FourierBasis, lookup: RegionLookup) -> np.ndarray:
    """Option features of every state index in every region's box, (R, S, G); (0, 0, G) for a
    continuous world (computed on the fly)."""
    if not world.discrete:
        return np.zeros((0, 0, basis.n_features))
    states = world.all_states()
    rows = np.array([world.state_index(s) for s in states], dtype=np.int64)
    scaled = world.scale(states)  # (n_valid, d')
    table = np.zeros((lookup.n_regions, world.n_states, basis.n_features))  # (R, S, G)
    for r in range(lookup.n_regions):
        local = np.clip((scaled - lookup.low[r]) / (lookup.high[r] - lookup.low[r]), 0.0, 1.0)
        table[r, rows] = basis.table(local)
    return table


def option_features(basis: FourierBasis, lookup: RegionLookup, x: np.ndarray, regions: np.ndarray) -> np.ndarray:
    """Option features of scaled states ``x`` (M, d') in the boxes of ``regions`` (M,): (M, G)."""
    low, high = lookup.low[regions], lookup.high[regions]
    return basis.features(np.clip((np.atleast_2d(x) - low) / (high - low), 0.0, 1.0))


#: Bases over more dims than this compute every feature: the table of :func:`fourier_repeats`
#: has ``2^d`` rows, 64 for Combat's 6 dims, 256 here; past that it outgrows what it saves.
_REPEAT_MAX_DIMS = 8


def fourier_repeats(coefficients: np.ndarray) -> np.ndarray:
    """Which earlier feature each feature equals when some inputs are 0: (2^d', F) int32.

    Row ``mask`` (bit ``j`` set when ``x_j != 0``) gives, for every feature ``i``, the row
    ``r`` of the basis whose coefficients are ``c_i`` with the zero dims zeroed: there
    ``cos(pi c_i . x) = cos(pi c_r . x)`` exactly, the dropped terms being exact zeros. ``r <= i``
    (rows with fewer non-zero entries come first, :func:`datlan.features.fourier.fourier_coefficients`);
    ``r = i`` means compute. ``(0, F)`` (compute every feature) for more than ``_REPEAT_MAX_DIMS``
    dims or coefficients that are not whole non-negative numbers.

    Examples
    --------
    >>> c = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]])
    >>> fourier_repeats(c).tolist()  # masks 0b00, 0b01 (x_0 != 0), 0b10, 0b11
    [[0, 0, 0, 0], [0, 0, 2, 2], [0, 1, 0, 1], [0, 1, 2, 3]]
    """
    coefficients = np.asarray(coefficients, dtype=np.float64)
    n_features, d = coefficients.shape
    whole = np.array_equal(coefficients, np.round(coefficients)) and not (coefficients < 0).any()
    if d > _REPEAT_MAX_DIMS or not whole or n_features == 0:
        return np.zeros((0, n_features), dtype=np.int32)
    c = coefficients.astype(np.int64)
    place = (int(c.max()) + 1) ** np.arange(d, dtype=np.int64)  # (d,) a row's code: its digits in that base
    codes = c @ place                                            # (F,)
    by_code = np.argsort(codes, kind="stable")
    live = (np.arange(2**d)[:, None] >> np.arange(d)) & 1        # (2^d, d)
    zeroed = (c[None, :, :] * live[:, None, :]) @ place          # (2^d, F) codes with the zero dims dropped
    at = np.minimum(np.searchsorted(codes[by_code], zeroed), n_features - 1)
    own = np.arange(n_features)
    rows = np.where(codes[by_code][at] == zeroed, by_code[at], own)  # a row missing from the basis: compute
    return np.where(rows <= own, rows, own).astype(np.int32)


class BasisArrays(NamedTuple):
    """One Fourier basis as the compiled kernels read it.

    ``coefficients (F, d')``; ``scale (F,)``, the per-feature step size ``1 / ||c_i||`` (1 for
    the bias); ``repeats`` (:func:`fourier_repeats`); ``table``: the features of every state
    index of a discrete world, ``(S, F)`` for the top level and ``(R, S, G)`` (one slice per
    region box) for the options, or an empty array to compute them.
    """

    coefficients: np.ndarray
    scale: np.ndarray
    repeats: np.ndarray
    table: np.ndarray


def basis_arrays(basis: FourierBasis, table: np.ndarray) -> BasisArrays:
    """:class:`BasisArrays` of ``basis`` with its feature ``table`` (empty: computed)."""
    return BasisArrays(np.ascontiguousarray(basis.coefficients_), np.ascontiguousarray(basis.alpha_scale_),
                       fourier_repeats(basis.coefficients_), table)


def crossing_pairs(regions: np.ndarray, next_regions: np.ndarray) -> np.ndarray:
    """Ordered pairs ``(i, j)``, ``i != j``, of the region changes seen in transitions, (P, 2) sorted.

    ``regions``, ``next_regions`` (T,): the regions of each transition's two ends.
    """
    regions = np.asarray(regions, dtype=np.int64)
    next_regions = np.asarray(next_regions, dtype=np.int64)
    moved = (regions != next_regions) & (regions >= 0) & (next_regions >= 0)
    if not moved.any():
        return np.zeros((0, 2), dtype=np.int64)
    return np.unique(np.stack([regions[moved], next_regions[moved]], axis=1), axis=0)


def value_bounds(rewards: np.ndarray, dones: np.ndarray, step_reward: float, subgoal_bonus: float,
                 option_gamma: float) -> tuple[float, float]:
    """Bounds of any option's pseudo-return, from the rewards seen (e.g. in exploration).

    Steps that go on pay at least ``r_lo = min(rewards, step_reward)`` and at most ``r_hi`` (the
    largest reward of a step that did not end the episode); the last step adds at most the
    subgoal bonus. So ``Q_o`` lies in ``[min(r_lo, 0) / (1 - gamma_o), subgoal_bonus + max(r_hi, 0)
    / (1 - gamma_o)]`` (``[-200, 100]`` in Four Room with the default config).
    """
    rewards = np.asarray(rewards, dtype=np.float64)
    going_on = rewards[~np.asarray(dones, dtype=bool)]
    r_lo = min(float(rewards.min()) if rewards.size else step_reward, step_reward)
    r_hi = max(float(going_on.max()) if going_on.size else step_reward, step_reward)
    horizon = 1.0 / (1.0 - option_gamma) if option_gamma < 1.0 else np.inf
    return min(r_lo, 0.0) * horizon, subgoal_bonus + max(r_hi, 0.0) * horizon


def options_from_regions(
    regions: AccessibleRegions,
    n_actions: int,
    n_option_features: int,
    *,
    pairs: np.ndarray | None = None,
    selectable_from: int = 0,
    alpha: float = 1.0,
    bounds: tuple[float, float] = (-np.inf, np.inf),
) -> OptionSet:
    """One option per ordered pair of adjacent regions (docs/method.md, GSL), zero weights.

    ``pairs`` (P, 2) restricts the options to these ordered pairs (e.g. :func:`crossing_pairs`
    of the exploration data, so that no option targets a region that can only be entered
    through the episode's end); by default every ordered pair of adjacent regions.
    """
    if pairs is None:
        pairs = regions.adjacent_pairs()  # (O, 2)
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    n_options = pairs.shape[0]
    return OptionSet(
        source=pairs[:, 0].copy(),
        target=pairs[:, 1].copy(),
        weights=np.zeros((n_options, n_actions, n_option_features)),  # (O, A, G)
        alpha=np.full(n_options, float(alpha)),
        selectable_from=np.full(n_options, int(selectable_from), dtype=np.int64),
        initial_value=np.full(n_options, np.nan),
        value_low=np.full(n_options, float(bounds[0])),
        value_high=np.full(n_options, float(bounds[1])),
    )


# ----------------------------------------------------------------------------------------
# compiled kernels
#
# Every value below is computed with the same floating-point operations in the same order
# whatever the shortcut, so that a faster kernel leaves the artifacts unchanged: work is saved
# by not repeating a computation (a feature equal to an earlier one, a product shared by several
# options, an option's values at a state kept from the previous step) or by skipping an unused
# one (option features of a state whose region starts no option), never by reordering a sum.


@njit(cache=True, inline="always")
def _region(params, lookup, state, x, k_index, k_sq, votes):
    """Region of ``state`` (its scaled form ``x`` already written)."""
    if lookup.table.shape[0] > 0:
        return lookup.table[env_state_index(params, state)]
    return nearest_vote(x, lookup.nodes, lookup.node_labels, lookup.n_regions, lookup.k, k_index, k_sq, votes)


@njit(cache=True, inline="always")
def _fourier(coefficients, repeats, x, out):
    """``cos(pi c_i . x)`` for every row of ``coefficients`` (F, d') into ``out`` (F,).

    A term ``c_ij x_j`` with ``x_j = 0`` adds an exact zero, so feature ``i`` equals feature
    ``repeats[mask, i] < i`` (``mask``: the dims with ``x_j != 0``; :func:`fourier_repeats`),
    already written; every other feature is the sum of :func:`fourier_features`, in its order.
    The values are bit-identical to :func:`fourier_features`; in the box of an option's region
    most states have two or three dims at the box's lower edge, so a 4,096-feature basis of
    Combat game6 computes a few hundred cosines instead of 4,096.
    """
    n_features, d = coefficients.shape
    if repeats.shape[0] == 0:
        fourier_features(coefficients, x, out)
        return
    mask = 0
    for j in range(d):
        if x[j] != 0.0:
            mask |= 1 << j
    row = repeats[mask]
    for i in range(n_features):
        r = row[i]
        if r < i:
            out[i] = out[r]
        else:
            dot = 0.0
            for j in range(d):
                dot += coefficients[i, j] * x[j]
            out[i] = np.cos(np.pi * dot)


@njit(cache=True, inline="always")
def _features(params, state, x, basis, out):
    """``phi(s)`` (F,): the top level's features, from the table or computed."""
    if basis.table.shape[0] > 0:
        row = env_state_index(params, state)
        for i in range(out.shape[0]):
            out[i] = basis.table[row, i]
    else:
        _fourier(basis.coefficients, basis.repeats, x, out)


@njit(cache=True)
def _local_fourier(coefficients, repeats, x, low, high, u, out):
    """Fourier features of ``x`` rescaled to the box ``[low, high]`` (clipped to it); ``u`` (d',)
    receives the rescaled point."""
    for j in range(x.shape[0]):
        u[j] = min(max((x[j] - low[j]) / (high[j] - low[j]), 0.0), 1.0)
    _fourier(coefficients, repeats, u, out)


@njit(cache=True, inline="always")
def _option_features(params, lookup, state, x, region, basis, u, out):
    """``psi(s)`` (G,): order-3 features of ``s`` in the box of its region."""
    if basis.table.shape[0] > 0:
        row = env_state_index(params, state)
        for i in range(out.shape[0]):
            out[i] = basis.table[region, row, i]
    else:
        _local_fourier(basis.coefficients, basis.repeats, x, lookup.low[region], lookup.high[region], u, out)


@njit(cache=True, inline="always")
def _sourced_regions(options, n_regions):
    """``(R,)`` bool: the regions that start some option (only their states need ``psi``)."""
    out = np.zeros(max(n_regions, 1), dtype=np.bool_)
    for o in range(options.source.shape[0]):
        if 0 <= options.source[o] < out.shape[0]:
            out[options.source[o]] = True
    return out


@njit(cache=True, inline="always")
def _observe(params, lookup, state, x, top, opt, sourced, phi, psi, u, k_index, k_sq, votes):
    """Scale ``state`` into ``x``, write ``phi`` (F,) and, if its region starts an option
    (``sourced``), ``psi`` (G,); return its region."""
    env_scale(params, state, x)
    _features(params, state, x, top, phi)
    region = _region(params, lookup, state, x, k_index, k_sq, votes)
    if region >= 0 and sourced[region]:
        _option_features(params, lookup, state, x, region, opt, u, psi)
    return region


@njit(cache=True, inline="always")
def _observe_next(params, lookup, state2, x2, top, opt, sourced, phi2, psi2, u, k_index, k_sq, votes, x, region, phi, psi):
    """:func:`_observe` of ``s'``, given ``s`` observed into ``x``, ``region``, ``phi``, ``psi``.

    Where features and regions are computed from the scaled state (no tables: Combat) and
    ``s'`` scales to exactly ``s`` (a missed shot on both sides), they are copied from ``s``:
    the same values, bit for bit, without the cosines and the nearest-node vote.
    """
    if top.table.shape[0] == 0 and lookup.table.shape[0] == 0 and opt.table.shape[0] == 0:
        env_scale(params, state2, x2)
        same = True
        for j in range(x.shape[0]):
            if x2[j] != x[j]:
                same = False
                break
        if same:
            phi2[:] = phi
            if region >= 0 and sourced[region]:
                psi2[:] = psi
            return region
    return _observe(params, lookup, state2, x2, top, opt, sourced, phi2, psi2, u, k_index, k_sq, votes)


@njit(cache=True, inline="always")
def _dot(w, f):
    total = 0.0
    for i in range(f.shape[0]):
        total += w[i] * f[i]
    return total


@njit(cache=True, inline="always")
def _scaled_dot(scale, a, b):
    total = 0.0
    for i in range(a.shape[0]):
        total += scale[i] * a[i] * b[i]
    return total


@njit(cache=True, inline="always")
def _row_dots(w, f, out):
    """``out[a] = w[a] . f`` for every row of ``w`` (A, G), each sum in the order of :func:`_dot`.

    Up to four rows share one pass over ``f``: four independent sums keep the floating-point
    unit busy where one sum waits on its previous addition (3x faster for 7 x 4,096).
    """
    n_rows, n = w.shape
    a = 0
    while a < n_rows:
        left = n_rows - a
        if left >= 4:
            w0, w1, w2, w3 = w[a], w[a + 1], w[a + 2], w[a + 3]
            s0 = s1 = s2 = s3 = 0.0
            for i in range(n):
                s0 += w0[i] * f[i]
                s1 += w1[i] * f[i]
                s2 += w2[i] * f[i]
                s3 += w3[i] * f[i]
            out[a], out[a + 1], out[a + 2], out[a + 3] = s0, s1, s2, s3
            a += 4
        elif left == 3:
            w0, w1, w2 = w[a], w[a + 1], w[a + 2]
            s0 = s1 = s2 = 0.0
            for i in range(n):
                s0 += w0[i] * f[i]
                s1 += w1[i] * f[i]
                s2 += w2[i] * f[i]
            out[a], out[a + 1], out[a + 2] = s0, s1, s2
            a += 3
        elif left == 2:
            w0, w1 = w[a], w[a + 1]
            s0 = s1 = 0.0
            for i in range(n):
                s0 += w0[i] * f[i]
                s1 += w1[i] * f[i]
            out[a], out[a + 1] = s0, s1
            a += 2
        else:
            out[a] = _dot(w[a], f)
            a += 1


@njit(cache=True, inline="always")
def _chosen_row_dots(w, rows, n_rows, f, out):
    """``out[i] = w[rows[i]] . f`` for ``i < n_rows``, four rows per pass as :func:`_row_dots`."""
    n = f.shape[0]
    i = 0
    while i + 4 <= n_rows:
        w0, w1, w2, w3 = w[rows[i]], w[rows[i + 1]], w[rows[i + 2]], w[rows[i + 3]]
        s0 = s1 = s2 = s3 = 0.0
        for j in range(n):
            s0 += w0[j] * f[j]
            s1 += w1[j] * f[j]
            s2 += w2[j] * f[j]
            s3 += w3[j] * f[j]
        out[i], out[i + 1], out[i + 2], out[i + 3] = s0, s1, s2, s3
        i += 4
    while i + 2 <= n_rows:
        w0, w1 = w[rows[i]], w[rows[i + 1]]
        s0 = s1 = 0.0
        for j in range(n):
            s0 += w0[j] * f[j]
            s1 += w1[j] * f[j]
        out[i], out[i + 1] = s0, s1
        i += 2
    if i < n_rows:
        out[i] = _dot(w[rows[i]], f)


@njit(cache=True, inline="always")
def _scaled_dot_pair(scale, a, b):
    """``(sum scale a a, sum scale a b)`` in one pass, each as :func:`_scaled_dot` sums it."""
    aa = 0.0
    ab = 0.0
    for i in range(a.shape[0]):
        sa = scale[i] * a[i]
        aa += sa * a[i]
        ab += sa * b[i]
    return aa, ab


@njit(cache=True, inline="always")
def _first_max(q):
    best = 0
    for a in range(1, q.shape[0]):
        if q[a] > q[best]:
            best = a
    return best


@njit(cache=True)
def _option_values(weights_o, psi, out_q):
    """``Q_o(s, .)`` into ``out_q`` (A,); returns the first greedy action."""
    _row_dots(weights_o, psi, out_q)
    return _first_max(out_q)


@njit(cache=True, inline="always")
def _cached_values(weights_o, psi, cache_q, cache_stamp, o, tick):
    """``Q_o(s, .)`` (A,) at the state ``s`` of step ``tick``, computed at most once per step.

    ``cache_q`` (2, O, A) holds each option's values at the state of step ``t`` in slot
    ``t & 1``, valid when ``cache_stamp[t & 1, o] == t``; :func:`_update_options` fills the
    next step's slot.
    """
    slot = tick & 1
    if cache_stamp[slot, o] != tick:
        _row_dots(weights_o, psi, cache_q[slot, o])
        cache_stamp[slot, o] = tick
    return cache_q[slot, o]


@njit(cache=True, inline="always")
def _available(options, region, episode, n_actions, out):
    """Write the choices available in ``region`` at ``episode`` into ``out``; return their count."""
    n = 0
    for a in range(n_actions):
        out[n] = a
        n += 1
    for o in range(options.source.shape[0]):
        if options.source[o] == region and options.selectable_from[o] <= episode:
            out[n] = n_actions + o
            n += 1
    return n


@njit(cache=True, inline="always")
def _best_value(weights, phi, avail, n_avail, q_buf):
    """The largest ``Q(s, c)`` among ``avail[:n_avail]``; ``q_buf`` receives the values."""
    _chosen_row_dots(weights, avail, n_avail, phi, q_buf)
    best = -np.inf
    for i in range(n_avail):
        if q_buf[i] > best:
            best = q_buf[i]
    return best


@njit(cache=True, inline="always")
def _greedy_choice(weights, phi, avail, n_avail, q_buf, rng):
    """Greedy among ``avail[:n_avail]``; exact ties by one ``rng.integers(0, n_ties)`` draw
    (the rule of :func:`datlan.agents.sarsa.greedy_action`)."""
    _chosen_row_dots(weights, avail, n_avail, phi, q_buf)
    best = -np.inf
    n_ties = 0
    for i in range(n_avail):
        q = q_buf[i]
        if q > best:
            best = q
            n_ties = 1
        elif q == best:
            n_ties += 1
    pick = rng.integers(0, n_ties) if n_ties > 1 else 0
    for i in range(n_avail):
        if q_buf[i] == best:
            if pick == 0:
                return avail[i]
            pick -= 1
    return avail[n_avail - 1]


@njit(cache=True, inline="always")
def _greedy_of(q, rng):
    """The greedy action of option values ``q`` (A,); exact ties as in :func:`_greedy_choice`."""
    n_actions = q.shape[0]
    best = -np.inf
    n_ties = 0
    for a in range(n_actions):
        if q[a] > best:
            best = q[a]
            n_ties = 1
        elif q[a] == best:
            n_ties += 1
    pick = rng.integers(0, n_ties) if n_ties > 1 else 0
    for a in range(n_actions):
        if q[a] == best:
            if pick == 0:
                return a
            pick -= 1
    return n_actions - 1


@njit(cache=True)
def _greedy_action(weights_o, psi, q_buf, rng):
    """An option's greedy primitive action at ``psi``; ``q_buf`` (>= A,) receives its values."""
    q = q_buf[: weights_o.shape[0]]
    _row_dots(weights_o, psi, q)
    return _greedy_of(q, rng)


@njit(cache=True, inline="always")
def _epsilon_greedy_choice(weights, phi, avail, n_avail, epsilon, q_buf, rng):
    """``rng.random() < epsilon``: a uniform available choice (``rng.integers``), else greedy."""
    if rng.random() < epsilon:
        return avail[rng.integers(0, n_avail)]
    return _greedy_choice(weights, phi, avail, n_avail, q_buf, rng)


@njit(cache=True, inline="always")
def _option_td_step(alpha, o, bound, delta, w, action, scale_opt, psi, psi2, q2, keep):
    """Option ``o``'s one-step update of its row ``action`` by the TD error ``delta``: the step
    size ``alpha[o]`` shrunk to ``-1 / bound`` when the bound is negative (Dabney & Barto 2012),
    then ``w[action] += alpha[o] delta sigma psi``; with ``keep`` (``s'`` is the option's next
    state), the row's new value at ``s'`` written into ``q2[action]`` in the same pass. Shared
    by the region options (:func:`_update_options`) and the chain's
    (:func:`datlan.agents.scl._update_chain_options`)."""
    if bound < 0.0:
        alpha[o] = min(alpha[o], -1.0 / bound)
    step = alpha[o] * delta
    if keep:
        total = 0.0
        for i in range(psi.shape[0]):
            w[action, i] += step * scale_opt[i] * psi[i]
            total += w[action, i] * psi2[i]
        q2[action] = total
    else:
        for i in range(psi.shape[0]):
            w[action, i] += step * scale_opt[i] * psi[i]


@njit(cache=True, inline="always")
def _update_options(options, scale_opt, gamma, bonus, step_reward, region, action, reward, done, next_region, psi, psi2,
                    cache_q, cache_stamp, tick):
    """One off-policy Q-learning step of every option whose initiation set holds ``s``.

    ``cache_q``, ``cache_stamp`` (:func:`_cached_values`) and ``tick``, the step of ``s``: an
    option's ``Q_o(s, a)`` is read there when valid, and when ``s'`` stays in the region its
    values at ``s'`` (computed for the bootstrap) are kept for step ``tick + 1``, the updated
    action's row recomputed in the update's own pass. ``tick < 0``: no next step (replay).
    """
    stays = not done and next_region == region
    keep = stays and tick >= 0
    slot, next_slot = tick & 1, (tick + 1) & 1
    psi_sq = 0.0     # sum sigma psi psi and sum sigma psi psi', shared by the options of the region:
    psi_cross = 0.0  # computed at the first of them
    first = True
    for o in range(options.source.shape[0]):
        if options.source[o] != region:
            continue
        if first:
            if stays:
                psi_sq, psi_cross = _scaled_dot_pair(scale_opt, psi, psi2)
            else:  # psi' is not needed (nor, outside any option's region, computed)
                psi_sq = _scaled_dot(scale_opt, psi, psi)
            first = False
        w = options.weights[o]
        q2 = cache_q[next_slot, o]  # (A,) the option's values at s'
        # the task's prize for ending the episode is not the option's: it pays a step
        pseudo = (step_reward if done else reward) + (bonus if next_region == options.target[o] else 0.0)
        bound = -psi_sq
        target = pseudo
        if stays:
            _row_dots(w, psi2, q2)
            best = _first_max(q2)
            target += gamma * min(max(q2[best], options.value_low[o]), options.value_high[o])
            if best == action:
                bound += gamma * psi_cross
        q_sa = cache_q[slot, o, action] if tick >= 0 and cache_stamp[slot, o] == tick else _dot(w[action], psi)
        _option_td_step(options.alpha, o, bound, target - q_sa, w, action, scale_opt, psi, psi2, q2, keep)
        if keep:
            cache_stamp[next_slot, o] = tick + 1


@njit(cache=True, inline="always")
def _intra_option_values(
    top_w, top_alpha, options, scale_top, gamma, episode, n_actions, running,
    region, action, reward, done, next_region, phi, phi2, psi, avail2, n_avail2, cache_q, cache_stamp, tick, q_buf,
):
    """Intra-option value learning of the selectable options (other than the running one)
    available in ``s`` whose greedy action there is ``action`` (their values at ``s``:
    :func:`_cached_values`).

    The products ``sum sigma phi phi``, ``sum sigma phi phi'`` and, on leaving the region, the
    best value in ``s'`` are the same for every such option (the updated rows are options of
    ``s``'s region, never choices of another region's ``s'``): computed once, at the first.
    """
    phi_sq = 0.0
    phi_cross = 0.0
    best_next = 0.0
    first = True
    for o in range(options.source.shape[0]):
        if o == running or options.source[o] != region or options.selectable_from[o] > episode:
            continue
        q = _cached_values(options.weights[o], psi, cache_q, cache_stamp, o, tick)
        if q[action] < q[_first_max(q)]:
            continue
        if first:
            phi_sq = _scaled_dot(scale_top, phi, phi)
            if not done:
                if next_region == region:
                    phi_cross = _scaled_dot(scale_top, phi, phi2)
                else:
                    best_next = _best_value(top_w, phi2, avail2, n_avail2, q_buf)
            first = False
        row = n_actions + o
        bound = -phi_sq
        target = reward
        if not done:
            if next_region == region:
                target += gamma * _dot(top_w[row], phi2)
                bound += gamma * phi_cross
            else:
                target += gamma * best_next
        delta = target - _dot(top_w[row], phi)
        if bound < 0.0:
            top_alpha[0] = min(top_alpha[0], -1.0 / bound)
        step = top_alpha[0] * delta
        for i in range(phi.shape[0]):
            top_w[row, i] += step * scale_top[i] * phi[i]


@njit(cache=True, inline="always")
def activate_options(options, top_w, n_actions, episode):
    """Give each option that becomes selectable at ``episode`` its initial top-level value."""
    for o in range(options.source.shape[0]):
        if options.selectable_from[o] == episode and not np.isnan(options.initial_value[o]):
            top_w[n_actions + o, :] = 0.0
            top_w[n_actions + o, 0] = options.initial_value[o]  # feature 0 is the bias c = 0


@njit(cache=True, inline="always")
def smdp_update(weights, alpha, trace, traced, scale, first, phi0, ret, discount, next_q, choice, phi, done, lam):
    """The SMDP SARSA(lambda) update of one ended choice, in place (module docstring, step 3).

    ``first`` was chosen in ``phi0`` (F,) and ran ``k`` steps with discounted return ``ret``;
    ``discount = gamma^k``; ``choice`` is the next choice in ``phi`` (ignored when ``done``),
    ``next_q = Q(s', choice)`` (0 when ``done``). Adds ``phi0`` to ``trace[first]``, shrinks
    ``alpha`` (1,) by the Dabney & Barto bound ``b = gamma^k e_c' . (sigma phi) - e_c .
    (sigma phi0)``, adds ``alpha delta sigma e`` to ``weights`` (C, F) and then decays the trace
    by ``gamma^k lambda`` (ready for the next choice's ``phi0``). ``traced`` (C,) marks the
    rows of ``trace`` that may be non-zero; only those (and their non-zero entries) are touched.
    With one step and no options this is SARSA(lambda) (docs/method.md, Learners).
    """
    n_features = phi0.shape[0]
    for j in range(n_features):
        trace[first, j] += phi0[j]
    traced[first] = True
    delta = ret + discount * next_q - _dot(weights[first], phi0)
    bound = -_scaled_dot(scale, trace[first], phi0)
    if not done:
        bound += discount * _scaled_dot(scale, trace[choice], phi)
    if bound < 0.0:
        alpha[0] = min(alpha[0], -1.0 / bound)
    step = alpha[0] * delta
    decay = discount * lam
    for c in range(weights.shape[0]):
        if not traced[c]:
            continue
        for j in range(n_features):
            if trace[c, j] != 0.0:
                weights[c, j] += step * scale[j] * trace[c, j]
                trace[c, j] *= decay


@njit(cache=True)
def run_episodes(
    params, lookup, options, top_w, top_alpha, top, opt, gamma, lam, epsilon, option_gamma, bonus,
    max_option_steps, interrupt, first_episode, n_episodes, rng, out_returns, out_steps, out_option_steps,
    out_success, chain, clf_coef, chained, out_n_trained, out_coverage,
):
    """Learn for ``n_episodes`` episodes numbered from ``first_episode`` (module docstring).

    Parameters
    ----------
    params : EnvParams
    lookup : RegionLookup
    options : OptionSet, updated in place.
    top_w : (C, F) float64, updated in place; top_alpha : (1,) float64, updated in place.
    top, opt : BasisArrays
        The top level's (order 5, F features) and the options' (order 3, G features) bases.
    out_returns : (E,) float64; out_steps, out_option_steps : (E,) int64
        Undiscounted return, primitive steps, and steps taken inside options.
    out_success : (E,) bool
        The episode ended in success (``env_success``: the goal, a victory).
    chain : datlan.agents.scl.Chain, updated in place; clf_coef : (H, d') float64
    chained : ChainSettings
        ``chained.chain`` True runs skill chaining's options (:mod:`datlan.agents.scl`;
        docs/scl.md, "On the engine") instead of ``options`` (then empty); False runs
        ``options`` and leaves the chain (then empty: :func:`datlan.agents.scl.empty_chain`)
        alone.
    out_n_trained : (E,) int64; out_coverage : (E,) float64
        Chain mode: trained options and covered share of start states after each episode.
    """
    n_actions = params.n_actions
    is_chain = chained.chain
    n_options = chain.status.shape[0] if is_chain else options.source.shape[0]
    option_w = chain.weights if is_chain else options.weights  # (O, A, G)
    n_choices = n_actions + n_options
    n_top = top.coefficients.shape[0]
    n_opt = opt.coefficients.shape[0]
    scale_top = top.scale
    scale_opt = opt.scale
    state = np.empty(params.state_dim)
    state2 = np.empty(params.state_dim)
    x = np.empty(params.feature_dims.shape[0])
    x2 = np.empty(params.feature_dims.shape[0])
    u = np.empty(params.feature_dims.shape[0])
    phi = np.empty(n_top)
    phi2 = np.empty(n_top)
    phi0 = np.empty(n_top)
    psi = np.empty(n_opt)
    psi2 = np.empty(n_opt)
    trace = np.zeros((n_choices, n_top))  # (C, F)
    traced = np.zeros(n_choices, dtype=np.bool_)  # rows of trace touched this episode; the others are 0
    avail = np.empty(n_choices, dtype=np.int64)
    avail2 = np.empty(n_choices, dtype=np.int64)
    q_buf = np.empty(max(n_choices, 1))
    cache_q = np.empty((2, n_options, n_actions))  # (2, O, A) option values at s and s'
    cache_stamp = np.full((2, n_options), -1, dtype=np.int64)
    tick = 0  # primitive steps so far: the cache's clock
    sourced = _sourced_regions(options, lookup.n_regions)
    k = max(lookup.k, 1)
    k_index = np.empty(k, dtype=np.int64)
    k_sq = np.empty(k)
    votes = np.empty(max(lookup.n_regions, 1), dtype=np.int64)
    # chain mode: memberships of s and s', the start of the running option, the trail
    inside = np.zeros(n_options if is_chain else 0, dtype=np.bool_)
    inside2 = np.zeros(n_options if is_chain else 0, dtype=np.bool_)
    x0 = np.empty(params.feature_dims.shape[0])
    trail = np.empty((chained.positive_window + chained.negative_window if is_chain else 0, x.shape[0]))  # (W, d')
    trail_state = np.zeros(3, dtype=np.int64)
    success = False
    tables = top.table.shape[0] > 0 or lookup.table.shape[0] > 0 or opt.table.shape[0] > 0
    if is_chain:
        _scl._extend(chain, chained.coverage)
    for i in range(n_episodes):
        episode = first_episode + i
        if not is_chain:
            activate_options(options, top_w, n_actions, episode)
        for c in range(n_choices):
            if traced[c]:
                trace[c, :] = 0.0
                traced[c] = False
        env_reset(params, rng, state)
        tick += 1  # a new start state: nothing kept from the last episode applies
        region = _observe(params, lookup, state, x, top, opt, sourced, phi, psi, u, k_index, k_sq, votes)
        if is_chain:
            _scl._observe_chain(params, chain, clf_coef, state, x, opt, psi, inside)
            _scl._start_episode(chain, inside, trail_state)
            n_avail = _scl._available(chain, inside, n_actions, avail)
        else:
            n_avail = _available(options, region, episode, n_actions, avail)
        choice = _epsilon_greedy_choice(top_w, phi, avail, n_avail, epsilon, q_buf, rng)
        t = 0
        total = 0.0
        in_options = 0
        done = False
        while True:
            first = choice
            running = choice - n_actions  # the option index, negative for a primitive
            phi0[:] = phi
            if is_chain:
                x0[:] = x
            ret = 0.0
            discount = 1.0
            duration = 0
            while True:
                if running < 0:
                    action = choice
                else:
                    action = _greedy_of(_cached_values(option_w[running], psi, cache_q, cache_stamp, running, tick), rng)
                reward, done = env_step(params, state, action, rng, True, state2)
                t += 1
                duration += 1
                total += reward
                if running >= 0:
                    in_options += 1
                region2 = _observe_next(params, lookup, state2, x2, top, opt, sourced, phi2, psi2, u, k_index, k_sq, votes,
                                        x, region, phi, psi)
                if is_chain:
                    success = _scl.task_success(params, state2, done)
                    if not tables and _scl._same(x2, x):  # s' scales to s: what was computed from s holds
                        psi2[:] = psi
                        inside2[:] = inside
                    else:
                        _scl._observe_chain(params, chain, clf_coef, state2, x2, opt, psi2, inside2)
                    n_avail2 = 0
                    if chained.intra_option:
                        n_avail2 = _scl._available(chain, inside2, n_actions, avail2)
                        _scl._chain_intra_option_values(
                            chain, top_w, top_alpha, scale_top, gamma, n_actions, running, inside, inside2, action, reward,
                            success, done, phi, phi2, psi, avail2, n_avail2, cache_q, cache_stamp, tick,
                        )
                    _scl._update_chain_options(chain, scale_opt, option_gamma, bonus, running, action, reward, success, done,
                                               inside, inside2, psi, psi2, cache_q, cache_stamp, tick)
                    _scl._gestation_step(params, chain, trail, trail_state, x, x2, success, done, inside2, top_w, n_actions,
                                         top.coefficients, clf_coef, chained)
                    ends = running < 0 or _scl._option_ends(params, chain, running, success, done, duration,
                                                            max_option_steps, x0, x2, inside2, clf_coef, chained)
                    inside, inside2 = inside2, inside
                else:
                    n_avail2 = _available(options, region2, episode, n_actions, avail2)
                    _intra_option_values(
                        top_w, top_alpha, options, scale_top, gamma, episode, n_actions, running,
                        region, action, reward, done, region2, phi, phi2, psi, avail2, n_avail2, cache_q, cache_stamp, tick,
                        q_buf,
                    )
                    _update_options(options, scale_opt, option_gamma, bonus, params.step_reward, region, action, reward,
                                    done, region2, psi, psi2, cache_q, cache_stamp, tick)
                    ends = running < 0 or region2 != region or duration >= max_option_steps
                tick += 1
                ret += discount * reward
                discount *= gamma
                state, state2 = state2, state
                x, x2 = x2, x
                phi, phi2 = phi2, phi
                psi, psi2 = psi2, psi
                avail, avail2 = avail2, avail
                n_avail = n_avail2
                region = region2
                if done or t >= params.max_steps or ends:
                    break
                if interrupt and _dot(top_w[first], phi) < _best_value(top_w, phi, avail, n_avail, q_buf):
                    break
            # SMDP SARSA(lambda); at the cap the update still bootstraps (a truncation)
            next_q = 0.0
            if not done:
                if is_chain:  # memberships may have changed since s' was observed (a refit, a new option)
                    n_avail = _scl._available(chain, inside, n_actions, avail)
                choice = _epsilon_greedy_choice(top_w, phi, avail, n_avail, epsilon, q_buf, rng)
                next_q = _dot(top_w[choice], phi)
            smdp_update(top_w, top_alpha, trace, traced, scale_top, first, phi0, ret, discount, next_q, choice, phi, done, lam)
            if done or t >= params.max_steps:
                break
        out_returns[i] = total
        out_steps[i] = t
        out_option_steps[i] = in_options
        out_success[i] = done and env_success(params, state)  # the step's swap put s' in state
        if is_chain:
            out_n_trained[i] = _scl._n_trained(chain)
            out_coverage[i] = chain.coverage[0]


@njit(cache=True)
def _n_best(q, n):
    """How many of ``q[:n]`` equal their maximum, counted as :func:`_greedy_choice` and
    :func:`_greedy_of` count ties (more than one: they drew from the generator)."""
    best = -np.inf
    n_ties = 0
    for i in range(n):
        if q[i] > best:
            best = q[i]
            n_ties = 1
        elif q[i] == best:
            n_ties += 1
    return n_ties


@njit(cache=True)
def greedy_rollout(
    params, lookup, options, top_w, top, opt, max_option_steps, interrupt, episode, start, max_steps, rng, noise,
    out_states, out_actions, out_rewards, out_choices, closed_form, chain, clf_coef, chained,
):
    """A greedy episode (no learning) from ``start``, options selectable as at ``episode``.

    ``chain``, ``clf_coef``, ``chained``: as :func:`run_episodes`; in chain mode the chain is
    frozen, an option is available by its classifier and ends on reaching its target, at
    ``max_option_steps`` (SCL's timeout) or at the episode's end.

    ``top``, ``opt``: :class:`BasisArrays`. Fills ``out_states`` (max_steps + 1, d), and
    ``out_actions``, ``out_rewards``, ``out_choices`` (max_steps,) with the primitive action,
    reward and running choice of each step; returns ``(T, done, closed_from)``.

    ``closed_form`` (Four Room only: deterministic moves that draw nothing, regions a table of
    states): at a top-level decision everything that follows is a function of the state alone
    (the choice, the option's actions, its ending by region, timeout or interruption), unless a
    tie draws from ``rng``. So when a decision is made in a state where an earlier decision, at
    step ``j``, was made, and no choice or option action since ``j`` was a tie, the episode
    repeats steps ``j .. t - 1`` until the cap; steps ``closed_from = t .. max_steps - 1`` are
    filled by repeating them (:func:`datlan.agents.sarsa.repeat_cycle`) instead of being run
    (``closed_from = -1``: the episode ran to its end). The arrays, ``(T, done)`` and the
    generator's state are those of the full run (tests/agents/test_options.py).
    """
    n_actions = params.n_actions
    is_chain = chained.chain
    n_options = chain.status.shape[0] if is_chain else options.source.shape[0]
    option_w = chain.weights if is_chain else options.weights  # (O, A, G)
    n_choices = n_actions + n_options
    inside = np.zeros(n_options if is_chain else 0, dtype=np.bool_)
    x = np.empty(params.feature_dims.shape[0])
    u = np.empty(params.feature_dims.shape[0])
    phi = np.empty(top.coefficients.shape[0])
    psi = np.empty(opt.coefficients.shape[0])
    avail = np.empty(n_choices, dtype=np.int64)
    q_buf = np.empty(max(n_choices, 1))
    k = max(lookup.k, 1)
    k_index = np.empty(k, dtype=np.int64)
    k_sq = np.empty(k)
    votes = np.empty(max(lookup.n_regions, 1), dtype=np.int64)
    loops = closed_form and params.kind == FOURROOM
    seen = np.full(params.walls.size * params.n_headings if loops else 0, -1, dtype=np.int64)  # last decision step
    ties_before = np.empty(max_steps + 1 if loops else 0, dtype=np.int64)  # ties drawn before step t
    ties = 0
    out_states[0] = start
    t = 0
    done = False
    sourced = _sourced_regions(options, lookup.n_regions)
    region = _observe(params, lookup, out_states[0], x, top, opt, sourced, phi, psi, u, k_index, k_sq, votes)
    if is_chain:
        _scl._observe_chain(params, chain, clf_coef, out_states[0], x, opt, psi, inside)
    while t < max_steps and not done:
        if loops:
            index = env_state_index(params, out_states[t])
            first = seen[index]
            if first >= 0 and ties_before[first] == ties:
                repeat_cycle(first, t, max_steps, out_states, out_actions, out_rewards)
                for m in range(t, max_steps):
                    out_choices[m] = out_choices[m - (t - first)]
                return max_steps, False, t
            seen[index] = t
            ties_before[t] = ties
        if is_chain:
            n_avail = _scl._available(chain, inside, n_actions, avail)
        else:
            n_avail = _available(options, region, episode, n_actions, avail)
        choice = _greedy_choice(top_w, phi, avail, n_avail, q_buf, rng)
        ties += _n_best(q_buf, n_avail) > 1
        running = choice - n_actions
        start_region = region
        duration = 0
        while True:
            if running < 0:
                action = choice
            else:
                action = _greedy_action(option_w[running], psi, q_buf, rng)
                ties += _n_best(q_buf, n_actions) > 1
            reward, done = env_step(params, out_states[t], action, rng, noise, out_states[t + 1])
            out_actions[t] = action
            out_rewards[t] = reward
            out_choices[t] = choice
            t += 1
            duration += 1
            region = _observe(params, lookup, out_states[t], x, top, opt, sourced, phi, psi, u, k_index, k_sq, votes)
            if is_chain:
                _scl._observe_chain(params, chain, clf_coef, out_states[t], x, opt, psi, inside)
                if running >= 0 and _scl._reached(chain, running, False, False, inside):
                    break
            if done or t >= max_steps or running < 0 or region != start_region or duration >= max_option_steps:
                break
            if interrupt:
                n_avail = _available(options, region, episode, n_actions, avail)
                if _dot(top_w[choice], phi) < _best_value(top_w, phi, avail, n_avail, q_buf):
                    break
    return t, done, -1


@njit(cache=True)
def _observe_options(params, lookup, state, x, opt, sourced, psi, u, k_index, k_sq, votes):
    env_scale(params, state, x)
    region = _region(params, lookup, state, x, k_index, k_sq, votes)
    if region >= 0 and sourced[region]:
        _option_features(params, lookup, state, x, region, opt, u, psi)
    return region


@njit(cache=True)
def replay_options(params, lookup, options, opt, gamma, bonus, states, actions, rewards, next_states, dones, passes):
    """Off-policy option learning over recorded transitions, ``passes`` times in order.

    ``opt``: the options' :class:`BasisArrays`; ``states``, ``next_states`` (T, d); ``actions``
    (T,) int64; ``rewards`` (T,); ``dones`` (T,) bool.
    """
    n = states.shape[0]
    n_opt = opt.coefficients.shape[0]
    x = np.empty(params.feature_dims.shape[0])
    u = np.empty(params.feature_dims.shape[0])
    k = max(lookup.k, 1)
    k_index = np.empty(k, dtype=np.int64)
    k_sq = np.empty(k)
    votes = np.empty(max(lookup.n_regions, 1), dtype=np.int64)
    n_options = options.source.shape[0]
    scratch_q = np.empty((2, n_options, params.n_actions))  # no cache across transitions (tick -1)
    scratch_stamp = np.full((2, n_options), -1, dtype=np.int64)
    sourced = _sourced_regions(options, lookup.n_regions)
    regions = np.empty(n, dtype=np.int64)
    regions2 = np.empty(n, dtype=np.int64)
    psis = np.empty((n, n_opt))  # (T, G)
    psis2 = np.empty((n, n_opt))  # (T, G)
    for t in range(n):
        regions[t] = _observe_options(params, lookup, states[t], x, opt, sourced, psis[t], u, k_index, k_sq, votes)
        regions2[t] = _observe_options(params, lookup, next_states[t], x, opt, sourced, psis2[t], u, k_index, k_sq, votes)
    for _ in range(passes):
        for t in range(n):
            _update_options(options, opt.scale, gamma, bonus, params.step_reward, regions[t], actions[t], rewards[t],
                            dones[t], regions2[t], psis[t], psis2[t], scratch_q, scratch_stamp, -1)


# ----------------------------------------------------------------------------------------
# Python side


class Engine:
    """The option engine bound to one world, its feature bases and its region lookup.

    Parameters
    ----------
    world : World
    top_basis, option_basis : FourierBasis
        Order 5 and order 3 over ``world.n_features_in`` dims (docs/method.md, Learners).
    lookup : RegionLookup
    config : EngineConfig
    """

    def __init__(self, world: World, top_basis: FourierBasis, option_basis: FourierBasis,
                 lookup: RegionLookup, config: EngineConfig = EngineConfig()):
        self.world = world
        self.top_basis = top_basis
        self.option_basis = option_basis
        self.lookup = lookup
        self.config = config
        self.top_arrays_ = basis_arrays(top_basis, feature_table(world, top_basis))  # table (S, F) or (0, F)
        self.option_arrays_ = basis_arrays(option_basis, option_feature_table(world, option_basis, lookup))  # (R, S, G)

    def replay(self, options: OptionSet, transitions: Transitions, passes: int | None = None) -> None:
        """Train the option policies off policy on ``transitions`` (in place)."""
        cfg = self.config
        replay_options(
            self.world.params, self.lookup, options, self.option_arrays_, cfg.option_gamma, cfg.subgoal_bonus,
            np.ascontiguousarray(transitions.state), np.ascontiguousarray(transitions.action, dtype=np.int64),
            np.ascontiguousarray(transitions.reward), np.ascontiguousarray(transitions.next_state),
            np.ascontiguousarray(transitions.done, dtype=np.bool_),
            cfg.replay_passes if passes is None else int(passes),
        )

    def run(self, top: TopLevel, options: OptionSet, rng: np.random.Generator, *, first_episode: int,
            n_episodes: int, epsilon: float | None = None, out_success: np.ndarray | None = None,
            max_steps: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Learn ``n_episodes`` episodes (in place); returns ``returns (E,)``, ``steps (E,)`` and
        the steps spent inside options ``(E,)``; ``out_success (E,)`` bool, when given, receives
        whether each episode ended in success; ``max_steps`` caps each episode (default
        ``world.max_steps``; SARSA's random episodes use ``world.explore_max_steps``)."""
        cfg = self.config
        returns = np.empty(n_episodes)  # (E,)
        steps = np.empty(n_episodes, dtype=np.int64)  # (E,)
        option_steps = np.empty(n_episodes, dtype=np.int64)  # (E,)
        success = np.empty(n_episodes, dtype=np.bool_) if out_success is None else out_success  # (E,)
        if success.shape != (n_episodes,) or success.dtype != np.bool_:
            raise ValueError(f"out_success must be a ({n_episodes},) bool array, got {success.shape} {success.dtype}")
        params = self.world.params if max_steps is None else self.world.params._replace(max_steps=int(max_steps))
        chain, clf_coef = self.no_chain()
        run_episodes(
            params, self.lookup, options, top.weights, top.alpha, self.top_arrays_, self.option_arrays_,
            cfg.gamma, cfg.lam, cfg.epsilon if epsilon is None else float(epsilon), cfg.option_gamma, cfg.subgoal_bonus,
            cfg.max_option_steps, cfg.interrupt, int(first_episode), int(n_episodes), rng, returns, steps, option_steps,
            success, chain, clf_coef, NO_CHAIN, steps, returns,
        )
        return returns, steps, option_steps

    def no_chain(self):
        """The empty chain and classifier coefficients (1, d') that region options pass to the
        kernels (:func:`datlan.agents.scl.empty_chain`)."""
        d = self.world.n_features_in
        return _scl.empty_chain(self.world.n_actions, self.option_basis.n_features, d), np.zeros((1, d))

    def rollout(self, top: TopLevel, options: OptionSet, start: np.ndarray, rng: np.random.Generator, *,
                episode: int, noise: bool = False, max_steps: int | None = None,
                closed_form: bool = True) -> tuple[Trajectory, np.ndarray]:
        """A greedy episode from ``start``: the trajectory and the running choice of each step (T,).

        ``closed_form=False`` runs a looping Four Room episode out instead of repeating its
        cycle (the same result; :func:`greedy_rollout`)."""
        cap = self.world.max_steps if max_steps is None else int(max_steps)
        states = np.empty((cap + 1, self.world.state_dim))  # (T + 1, d)
        actions = np.empty(cap, dtype=np.int64)
        rewards = np.empty(cap)
        choices = np.empty(cap, dtype=np.int64)
        chain, clf_coef = self.no_chain()
        n, done, _ = greedy_rollout(
            self.world.params, self.lookup, options, top.weights, self.top_arrays_, self.option_arrays_,
            self.config.max_option_steps,
            self.config.interrupt, int(episode), np.asarray(start, dtype=np.float64), cap, rng, noise, states, actions, rewards, choices,
            closed_form, chain, clf_coef, NO_CHAIN,
        )
        trajectory = Trajectory(states[: n + 1].copy(), actions[:n].copy(), rewards[:n].copy(), bool(done))
        return trajectory, choices[:n].copy()

    def regions(self, states: np.ndarray) -> np.ndarray:
        """Region (skill id) of each state (M, d): (M,) int64."""
        states = np.atleast_2d(np.asarray(states, dtype=np.float64))
        if self.lookup.table.shape[0] > 0:
            return self.lookup.table[[self.world.state_index(s) for s in states]]
        return nearest_vote_many(np.ascontiguousarray(self.world.scale(states)), self.lookup.nodes,
                                 self.lookup.node_labels, self.lookup.n_regions, self.lookup.k)

    def q_values(self, top: TopLevel, states: np.ndarray) -> np.ndarray:
        """Top-level ``Q(s, c)`` of states (M, d) for every choice: (M, C); columns ``:A`` are
        the primitive actions (``Q_S(s, a)`` of the source samples)."""
        return self.top_basis.features(self.world.scale(states)) @ top.weights.T

    def option_q_values(self, options: OptionSet, states: np.ndarray) -> np.ndarray:
        """Option policies' ``Q_o(s, a)`` of states (M, d): (M, O, A)."""
        states = np.atleast_2d(np.asarray(states, dtype=np.float64))
        psi = option_features(self.option_basis, self.lookup, self.world.scale(states), self.regions(states))  # (M, G)
        return np.einsum("mg,oag->moa", psi, options.weights)


# The chain's hooks (skill chaining's options on this loop). Imported last: scl.py imports this
# module's primitives, and the kernels look the hooks up only when they compile.
from datlan.agents import scl as _scl  # noqa: E402
