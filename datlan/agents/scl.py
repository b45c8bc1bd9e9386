"""SCL: autonomous skill chaining (Konidaris & Barto 2009), the baseline of Table 2 (docs/method.md, SCL).

The chain is built online, while the agent learns the task:

1. Option 0 targets the task goal (Four Room: the goal cell; Combat: victory). It *gestates*:
   it is not yet selectable, its policy learns off policy from every transition, and each
   time an episode that started outside the target first reaches it (a *hit*), the last
   ``positive_window`` (20) states before the hit become positive examples of its
   initiation classifier, the up to ``negative_window`` states before those negative ones.
   One hit per episode at most, so that stepping in and out of a target's border does not
   count as three hits of one state each.
2. After ``gestation_hits`` (3) hits the classifier is fitted
   (:mod:`datlan.agents.initiation`), the option becomes selectable with an optimistic
   top-level value, and option ``o + 1`` starts gestating with target ``I_o``: it is reached
   when the agent enters ``I_o`` from outside.
3. A selectable option that does not reach its target within ``option_timeout`` (100) steps, or
   whose episode ends elsewhere (Combat: death), has failed: the state it started from becomes
   a negative example and its classifier is refitted.
4. Chaining stops while the trained initiation sets cover at least ``coverage`` of the
   world's start states, or when ``max_options`` options exist; if refits shrink the
   coverage below it again, chaining resumes from the last option.

Learning, per primitive step ``(s, a, r, s')``:

- Option policies: one-step off-policy Q-learning, ``Q_o(s, a) <- r_o + gamma max_b Q_o(s',
  b)``, for the gestating option, the running one and every trained option whose initiation
  set holds ``s``. ``r_o = r + subgoal_bonus`` when ``s'`` reaches an intermediate target
  (the goal's own reward serves option 0); no bootstrap when the target is reached or the
  episode ends. Options act greedily on ``Q_o`` (exact ties broken by one ``rng.integers``).
- Top level: SMDP SARSA(lambda) over the primitive actions and the trained options available
  in ``s`` (``s in I_o`` and ``s`` not already in ``o``'s target), with accumulating traces,
  ``delta = R + gamma^k Q(s', c') - Q(s, c)``, epsilon-greedy choices. A newly trained option
  starts at the optimistic value ``max`` over its positive examples of the best top-level
  value there (bias weight only, so the value holds everywhere in ``I_o``). With
  ``intra_option`` (default), every primitive step also updates ``Q(s, o)`` of each other
  available trained option whose greedy action in ``s`` was taken (Sutton, Precup & Singh
  1999), as GSL's engine does: an optimistic option's value falls from experience gathered
  without running it, instead of through many 100-step failures.
- Step sizes: per-feature ``alpha / ||c_i||`` and the Dabney & Barto (2012) bound (docs/method.md, Learners),
  one ``alpha`` per option and one for the top level, exactly as in
  :mod:`datlan.agents.sarsa`. Option features: Fourier order 3; top level: order 5.

The chain runs on the option engine (:mod:`datlan.agents.options`): :class:`SkillChaining`
calls its episode kernel :func:`~datlan.agents.options.run_episodes` and its greedy episode
:func:`~datlan.agents.options.greedy_rollout` in chain mode (a :class:`Chain` and
``ChainSettings(chain=True, ...)``), with one region holding every state and no region
options. The engine's loop, choices, SMDP SARSA(lambda) update, option action, cached option
values and cycle repeat serve SARSA, GSL, DATL_AN and SCL alike; at four points it calls this
module's hooks instead of its region rules (docs/scl.md, "On the engine"):

1. observation and initiation: :func:`_observe_chain` (option features over the whole state
   space, memberships :func:`_membership`), availability :func:`_available`;
2. termination and success: :func:`_reached`, :func:`_option_ends` (target, timeout, the
   episode's end; a failure's refit);
3. the learning set and pseudo-reward: :func:`_update_chain_options`,
   :func:`_chain_intra_option_values`;
4. the chain's bookkeeping after each step: :func:`_start_episode`, :func:`_gestation_step`
   (trail, hits, training, coverage, the chain's extension).

The plain per-step references are :func:`datlan.agents.reference.scl_plain` and
:func:`datlan.agents.reference.scl_rollout_plain`: the shared plain loops of the engine with the
chain's hooks (same random draws in the same order; the classifier fits call the shared compiled
:func:`~datlan.agents.initiation.fit_logistic`, which has its own tests).

Shapes: ``A`` primitive actions, ``O`` options (``max_options``), ``C = A + O`` top-level
choices, ``F`` top-level features, ``G`` option features, ``H`` classifier features, ``d``
state dims, ``d'`` scaled dims, ``P`` positive and ``M`` negative example slots per option,
``W`` trail length (``positive_window + negative_window``), ``K`` start states, ``E`` episodes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit

from datlan.agents.initiation import InitiationConfig, fit_logistic, initiation_logit
from datlan.agents.runner import Evaluation, LearningCurve, Trajectory, evaluate
from datlan.agents.options import (  # the engine: one loop and one numerics for every learner
    _cached_values,
    _dot,
    _first_max,
    _fourier,
    _option_td_step,
    _row_dots,
    _scaled_dot,
    ChainSettings,
    OptionSet,
    basis_arrays,
    feature_table,
    greedy_rollout,
    run_episodes,
    single_region,
)
from datlan.envs.core import FOURROOM, env_scale, env_state_index
from datlan.envs.world import World
from datlan.features.fourier import FourierBasis, FourierConfig, fourier_coefficients, fourier_features

__all__ = [
    "SclConfig",
    "Chain",
    "UNUSED",
    "GESTATING",
    "TRAINED",
    "GOAL",
    "new_chain",
    "task_success",
    "chain_coverage",
    "empty_chain",
    "SkillChaining",
]

#: ``Chain.status``: option slot not created yet.
UNUSED = 0
#: ``Chain.status``: gestating, collecting hits, not selectable.
GESTATING = 1
#: ``Chain.status``: initiation classifier fitted, selectable.
TRAINED = 2
#: ``Chain.target`` of an option whose target is the task goal.
GOAL = -1


@dataclass(frozen=True)
class SclConfig:
    """Skill chaining settings (defaults equal ``conf/agent/scl.yaml``; docs/method.md, Learners and 6).

    Attributes
    ----------
    alpha, lam, gamma, epsilon : float
        As SARSA (docs/method.md, Learners); ``alpha`` starts the top level's and every option's step size.
    agent_order, option_order : int
        Fourier orders of the top level (5) and of the option policies (3).
    basis, max_full_features
        Fourier basis kind and the full-basis threshold (docs/method.md, Learners).
    gestation_hits : int
        Target hits before an option's classifier is fitted (docs/method.md, SCL: 3).
    positive_window : int
        States before each hit that become positive examples (docs/method.md, SCL: 20).
    negative_window : int
        States before those that become negative examples.
    max_negatives : int
        Negative example slots per option (oldest overwritten first).
    option_timeout : int
        Steps after which a running option has failed (docs/method.md, SCL: 100).
    max_options : int
        Cap on the chain's length.
    coverage : float
        Share of start states the trained initiation sets must cover to stop chaining.
    subgoal_bonus : float
        Pseudo-reward of an option on reaching an intermediate target.
    intra_option : bool
        Intra-option value learning of the top level (Sutton, Precup & Singh 1999).
    initiation : InitiationConfig
        The initiation classifiers.
    """

    alpha: float = 1.0
    lam: float = 0.9
    gamma: float = 0.99
    epsilon: float = 0.05
    agent_order: int = 5
    option_order: int = 3
    basis: str = "auto"
    max_full_features: int = 5000
    gestation_hits: int = 3
    positive_window: int = 20
    negative_window: int = 40
    max_negatives: int = 200
    option_timeout: int = 100
    max_options: int = 8
    coverage: float = 1.0
    subgoal_bonus: float = 100.0
    intra_option: bool = True
    initiation: InitiationConfig = field(default_factory=InitiationConfig)

    def __post_init__(self) -> None:
        for key in ("lam", "gamma", "epsilon", "coverage"):
            if not 0.0 <= getattr(self, key) <= 1.0:
                raise ValueError(f"{key} must be in [0, 1], got {getattr(self, key)}")
        if self.alpha <= 0.0:
            raise ValueError(f"alpha must be > 0, got {self.alpha}")
        for key in ("gestation_hits", "positive_window", "max_negatives", "option_timeout", "max_options"):
            if getattr(self, key) < 1:
                raise ValueError(f"{key} must be >= 1, got {getattr(self, key)}")
        if self.negative_window < 0:
            raise ValueError(f"negative_window must be >= 0, got {self.negative_window}")
        if isinstance(self.initiation, dict):
            object.__setattr__(self, "initiation", InitiationConfig(**self.initiation))

    @property
    def agent_fourier(self) -> FourierConfig:
        return FourierConfig(self.agent_order, self.basis, self.max_full_features)

    @property
    def option_fourier(self) -> FourierConfig:
        return FourierConfig(self.option_order, self.basis, self.max_full_features)


class Chain(NamedTuple):
    """The options of skill chaining, as arrays that compiled code updates in place.

    Attributes
    ----------
    status : (O,) int64
        ``UNUSED``, ``GESTATING`` or ``TRAINED``.
    target : (O,) int64
        ``GOAL``, or the option whose initiation set is this option's target.
    hits : (O,) int64
        Target hits collected while gestating.
    weights : (O, A, G) float64
        Option policies ``Q_o(s, a) = weights[o, a] . psi(s)``.
    alpha : (O,) float64
        Each option's Dabney-Barto step size.
    clf_weights : (O, H) float64
        Initiation classifier weights.
    positives : (O, P, d') float64; n_pos : (O,) int64
    negatives : (O, M, d') float64; n_neg, neg_head : (O,) int64
        Example states (scaled); negatives form a ring, ``neg_head`` the next slot.
    n_created : (1,) int64
        Options created so far (slots ``0 .. n_created - 1``).
    coverage : (1,) float64
        Share of start states in some trained initiation set.
    failures : (O,) int64
        Failed executions of each option.
    """

    status: np.ndarray
    target: np.ndarray
    hits: np.ndarray
    weights: np.ndarray
    alpha: np.ndarray
    clf_weights: np.ndarray
    positives: np.ndarray
    n_pos: np.ndarray
    negatives: np.ndarray
    n_neg: np.ndarray
    neg_head: np.ndarray
    n_created: np.ndarray
    coverage: np.ndarray
    failures: np.ndarray


def new_chain(config: SclConfig, n_actions: int, n_option_features: int, n_clf_features: int, d: int) -> Chain:
    """An empty chain with room for ``config.max_options`` options (none created yet)."""
    o = config.max_options
    return Chain(
        status=np.zeros(o, dtype=np.int64),
        target=np.full(o, GOAL, dtype=np.int64),
        hits=np.zeros(o, dtype=np.int64),
        weights=np.zeros((o, n_actions, n_option_features)),  # (O, A, G)
        alpha=np.full(o, float(config.alpha)),  # (O,)
        clf_weights=np.zeros((o, n_clf_features)),  # (O, H)
        positives=np.zeros((o, config.gestation_hits * config.positive_window, d)),  # (O, P, d')
        n_pos=np.zeros(o, dtype=np.int64),
        negatives=np.zeros((o, config.max_negatives, d)),  # (O, M, d')
        n_neg=np.zeros(o, dtype=np.int64),
        neg_head=np.zeros(o, dtype=np.int64),
        n_created=np.zeros(1, dtype=np.int64),
        coverage=np.zeros(1),
        failures=np.zeros(o, dtype=np.int64),
    )


# ----------------------------------------------------------------------------------------
# Chain bookkeeping (compiled; the plain reference calls the same functions on its arrays)
# ----------------------------------------------------------------------------------------


@njit(cache=True)
def task_success(params, next_state, done):
    """True when ``done`` came from the task goal: Four Room's goal cell, Combat's victory."""
    if not done:
        return False
    if params.kind == FOURROOM:
        return True
    for j in range(params.enemy_pos.shape[0]):
        if next_state[3 + 3 * j + 2] > 0.0:
            return False
    return True


@njit(cache=True)
def _same(a, b):
    """``a`` and ``b`` (d',) hold the same values."""
    for j in range(a.shape[0]):
        if a[j] != b[j]:
            return False
    return True


@njit(cache=True)
def _membership(chain, clf_coef, x, out):
    """``out[o]``: trained option ``o``'s classifier accepts the scaled state ``x``."""
    for o in range(out.shape[0]):
        out[o] = chain.status[o] == TRAINED and initiation_logit(x, clf_coef, chain.clf_weights[o]) > 0.0


@njit(cache=True)
def _reached(chain, o, success, done, inside_next):
    """Option ``o`` reached its target in ``s'`` (the task goal counts for every option)."""
    if success:
        return True
    k = chain.target[o]
    return k >= 0 and not done and inside_next[k]


@njit(cache=True)
def _available(chain, inside, n_actions, out):
    """Primitives, then trained options with ``s in I_o`` and ``s`` not in their target."""
    n = 0
    for a in range(n_actions):
        out[n] = a
        n += 1
    for o in range(inside.shape[0]):
        if inside[o]:
            k = chain.target[o]
            if k < 0 or not inside[k]:
                out[n] = n_actions + o
                n += 1
    return n


@njit(cache=True)
def _observe_chain(params, chain, clf_coef, state, x, opt, psi, inside):
    """Chain mode's part of observing ``s`` (its scaled form ``x`` already written): ``psi``
    (G,), the option features over the whole state space (``opt.table`` (1, S, G) or computed),
    and the trained options' memberships ``inside`` (O,) (:func:`_membership`)."""
    if opt.table.shape[0] > 0:
        row = env_state_index(params, state)
        for i in range(psi.shape[0]):
            psi[i] = opt.table[0, row, i]
    else:
        _fourier(opt.coefficients, opt.repeats, x, psi)
    _membership(chain, clf_coef, x, inside)


@njit(cache=True)
def _update_chain_options(
    chain, scale_opt, gamma, bonus, running, action, reward, success, done, inside, inside2, psi, psi2,
    cache_q, cache_stamp, tick,
):
    """One off-policy Q-learning step of the gestating option, the running one and every
    trained option whose initiation set holds ``s``: pseudo-reward ``r``, plus ``bonus`` on
    reaching an intermediate target; no bootstrap on reaching the target or at the episode's
    end; no clipping. As the engine's :func:`~datlan.agents.options._update_options`, an
    option's ``Q_o(s, a)`` is read from ``cache_q`` when valid, and its values at ``s'``,
    computed for the bootstrap, are kept for step ``tick + 1``."""
    slot, next_slot = tick & 1, (tick + 1) & 1
    psi_sq = 0.0  # sum sigma psi psi, the same for every option: computed at the first
    first = True
    for o in range(chain.n_created[0]):
        if not (chain.status[o] == GESTATING or inside[o] or o == running):
            continue
        if first:
            psi_sq = _scaled_dot(scale_opt, psi, psi)
            first = False
        w = chain.weights[o]
        reached = _reached(chain, o, success, done, inside2)
        terminal = reached or done
        bound = -psi_sq
        target = reward + (bonus if reached and chain.target[o] >= 0 else 0.0)
        q2 = cache_q[next_slot, o]  # (A,) the option's values at s'
        if not terminal:
            _row_dots(w, psi2, q2)
            best = _first_max(q2)
            target += gamma * q2[best]
            if best == action:
                bound += gamma * _scaled_dot(scale_opt, psi, psi2)
        q_sa = cache_q[slot, o, action] if cache_stamp[slot, o] == tick else _dot(w[action], psi)
        _option_td_step(chain.alpha, o, bound, target - q_sa, w, action, scale_opt, psi, psi2, q2, not terminal)
        if not terminal:
            cache_stamp[next_slot, o] = tick + 1


@njit(cache=True)
def _chain_intra_option_values(
    chain, top_w, top_alpha, scale_top, gamma, n_actions, running, inside, inside2,
    action, reward, success, done, phi, phi2, psi, avail2, n_avail2, cache_q, cache_stamp, tick,
):
    """Intra-option value learning (Sutton, Precup & Singh 1999) of the top level: every
    trained option other than the running one, available in ``s``, whose first greedy action
    there is ``action`` (its values at ``s``:
    :func:`~datlan.agents.options._cached_values`), moves ``Q(s, o)`` toward ``r + gamma
    U(s', o)``; ``U = Q(s', o)`` while ``o`` continues, the best choice available in ``s'``
    once it has reached its target (recomputed per option: an earlier option's updated row
    may be one of those choices), 0 at the end of the episode."""
    phi_sq = 0.0  # sum sigma phi phi, the same for every option: computed at the first
    first = True
    for o in range(chain.n_created[0]):
        if o == running or not inside[o]:
            continue
        k = chain.target[o]
        if k >= 0 and inside[k]:
            continue
        q = _cached_values(chain.weights[o], psi, cache_q, cache_stamp, o, tick)
        if _first_max(q) != action:  # the first greedy action (no tie draw: a consistency test)
            continue
        if first:
            phi_sq = _scaled_dot(scale_top, phi, phi)
            first = False
        row = n_actions + o
        bound = -phi_sq
        target = reward
        if not done:
            if _reached(chain, o, success, done, inside2):
                best = -np.inf
                for i in range(n_avail2):
                    best = max(best, _dot(top_w[avail2[i]], phi2))
                target += gamma * best
            else:
                target += gamma * _dot(top_w[row], phi2)
                bound += gamma * _scaled_dot(scale_top, phi, phi2)
        delta = target - _dot(top_w[row], phi)
        if bound < 0.0:
            top_alpha[0] = min(top_alpha[0], -1.0 / bound)
        step = top_alpha[0] * delta
        for i in range(phi.shape[0]):
            top_w[row, i] += step * scale_top[i] * phi[i]


@njit(cache=True)
def _add_negative(chain, o, x):
    slots = chain.negatives.shape[1]
    head = chain.neg_head[o]
    chain.negatives[o, head] = x
    chain.neg_head[o] = (head + 1) % slots
    chain.n_neg[o] = min(chain.n_neg[o] + 1, slots)


@njit(cache=True)
def _refit(chain, o, clf_coef, l2, max_iter, tol):
    """Fit option ``o``'s classifier on all its positive and negative examples."""
    n_pos = chain.n_pos[o]
    n_neg = chain.n_neg[o]
    features = np.empty((n_pos + n_neg, clf_coef.shape[0]))  # (N, H)
    labels = np.zeros(n_pos + n_neg, dtype=np.bool_)
    for i in range(n_pos):
        fourier_features(clf_coef, chain.positives[o, i], features[i])
        labels[i] = True
    for i in range(n_neg):
        fourier_features(clf_coef, chain.negatives[o, i], features[n_pos + i])
    chain.clf_weights[o] = fit_logistic(features, labels, l2, max_iter, tol)


@njit(cache=True)
def chain_coverage(params, chain, clf_coef):
    """Share of ``params.start_states`` inside at least one trained initiation set."""
    x = np.empty(params.feature_dims.shape[0])
    n_starts = params.start_states.shape[0]
    covered = 0
    for k in range(n_starts):
        env_scale(params, params.start_states[k], x)
        for o in range(chain.status.shape[0]):
            if chain.status[o] == TRAINED and initiation_logit(x, clf_coef, chain.clf_weights[o]) > 0.0:
                covered += 1
                break
    return covered / n_starts


@njit(cache=True)
def _extend(chain, coverage_goal):
    """Start the next option when none gestates, coverage is short and the cap allows."""
    n = chain.n_created[0]
    if n >= chain.status.shape[0] or (n > 0 and chain.status[n - 1] != TRAINED):
        return
    if n > 0 and chain.coverage[0] >= coverage_goal:
        return
    chain.status[n] = GESTATING
    chain.target[n] = GOAL if n == 0 else n - 1
    chain.n_created[0] = n + 1


@njit(cache=True)
def _gestating(chain):
    n = chain.n_created[0]
    if n > 0 and chain.status[n - 1] == GESTATING:
        return n - 1
    return -1


@njit(cache=True)
def _trail_owner(chain, inside):
    """The gestating option whose trail an episode starting with membership ``inside``
    records: one that starts outside its target; -1 when none."""
    g = _gestating(chain)
    if g >= 0 and chain.target[g] >= 0 and inside[chain.target[g]]:
        return -1
    return g


@njit(cache=True)
def _train(chain, g, top_w, n_actions, coef_top, clf_coef, l2, max_iter, tol):
    """End option ``g``'s gestation: fit its classifier, give it its optimistic value."""
    _refit(chain, g, clf_coef, l2, max_iter, tol)
    chain.status[g] = TRAINED
    phi = np.empty(coef_top.shape[0])
    best = -np.inf
    for i in range(chain.n_pos[g]):
        fourier_features(coef_top, chain.positives[g, i], phi)
        for c in range(top_w.shape[0]):
            if c < n_actions or (chain.status[c - n_actions] == TRAINED and c - n_actions != g):
                best = max(best, _dot(top_w[c], phi))
    top_w[n_actions + g, :] = 0.0
    top_w[n_actions + g, 0] = best  # feature 0 is the bias c = 0


@njit(cache=True)
def _harvest(chain, g, trail, trail_start, trail_len, window):
    """Move the trail into ``g``'s examples: the last ``window`` states positive, the rest
    negative. ``trail`` is a ring of W rows whose oldest entry is ``trail_start``."""
    slots = trail.shape[0]
    n_positive = min(trail_len, window)
    for j in range(trail_len):
        row = trail[(trail_start + j) % slots]
        if j >= trail_len - n_positive:
            chain.positives[g, chain.n_pos[g]] = row
            chain.n_pos[g] += 1
        else:
            _add_negative(chain, g, row)


# ----------------------------------------------------------------------------------------
# The chain's hooks in the engine's episode loop (datlan.agents.options.run_episodes)
# ----------------------------------------------------------------------------------------


@njit(cache=True)
def _start_episode(chain, inside, trail_state):
    """A new episode: an empty trail (``trail_state`` (3,): oldest slot, length, owner), owned
    by the gestating option when the episode starts outside its target."""
    trail_state[0] = 0
    trail_state[1] = 0
    trail_state[2] = _trail_owner(chain, inside)


@njit(cache=True)
def _gestation_step(params, chain, trail, trail_state, x, x2, success, done, inside2, top_w, n_actions, coef_top,
                    clf_coef, settings):
    """After a step from ``x`` (scaled ``s``): the gestating option's trail (:func:`_start_episode`),
    and on a hit its examples (:func:`_harvest`); after ``gestation_hits`` hits it is trained
    (:func:`_train`), the coverage recomputed, the chain extended and ``inside2`` refreshed."""
    g = trail_state[2]
    if g < 0 or g != _gestating(chain):
        return
    slots = trail.shape[0]
    trail[(trail_state[0] + trail_state[1]) % slots] = x
    if trail_state[1] < slots:
        trail_state[1] += 1
    else:
        trail_state[0] = (trail_state[0] + 1) % slots
    if _reached(chain, g, success, done, inside2):
        _harvest(chain, g, trail, trail_state[0], trail_state[1], settings.positive_window)
        trail_state[2] = -1
        chain.hits[g] += 1
        if chain.hits[g] >= settings.gestation_hits:
            _train(chain, g, top_w, n_actions, coef_top, clf_coef, settings.l2, settings.max_iter, settings.tol)
            chain.coverage[0] = chain_coverage(params, chain, clf_coef)
            _extend(chain, settings.coverage)
            _membership(chain, clf_coef, x2, inside2)


@njit(cache=True)
def _option_ends(params, chain, running, success, done, duration, timeout, x0, x2, inside2, clf_coef, settings):
    """Whether the running option ends after this step: it reached its target, or failed (not
    there after ``timeout`` steps, or the episode ended elsewhere). A failure adds its start
    ``x0`` as a negative example, refits the classifier, recomputes the coverage, may extend
    the chain and refreshes ``inside2``."""
    if _reached(chain, running, success, done, inside2):
        return True
    if done or duration >= timeout:
        chain.failures[running] += 1
        _add_negative(chain, running, x0)
        _refit(chain, running, clf_coef, settings.l2, settings.max_iter, settings.tol)
        chain.coverage[0] = chain_coverage(params, chain, clf_coef)
        _extend(chain, settings.coverage)
        _membership(chain, clf_coef, x2, inside2)
        return True
    return False


@njit(cache=True)
def _n_trained(chain):
    n = 0
    for o in range(chain.status.shape[0]):
        if chain.status[o] == TRAINED:
            n += 1
    return n


def empty_chain(n_actions: int, n_option_features: int, d: int) -> Chain:
    """A chain with no option slots: what region options (GSL, DATL_AN) and SARSA pass to the
    engine, with the types of a real chain so that one compiled kernel serves every model."""
    none = np.zeros(0, dtype=np.int64)
    return Chain(none, none.copy(), none.copy(), np.zeros((0, n_actions, n_option_features)), np.zeros(0),
                 np.zeros((0, 1)), np.zeros((0, 1, d)), none.copy(), np.zeros((0, 1, d)), none.copy(), none.copy(),
                 np.zeros(1, dtype=np.int64), np.zeros(1), none.copy())


class SkillChaining:
    """The SCL agent of Table 2 and Figure 5 (implements :class:`~datlan.agents.runner.Agent`).

    Parameters
    ----------
    config : SclConfig

    Attributes
    ----------
    top_basis_, option_basis_ : FourierBasis
        Orders ``agent_order`` and ``option_order`` over the scaled state.
    clf_coefficients_ : (H, d') float64
        Features of the initiation classifiers.
    chain_ : Chain
    top_weights_ : (C, F) float64
    top_alpha_ : (1,) float64
    n_trained_, coverage_, option_steps_ : (E,) arrays
        Per learning episode: trained options, covered share of start states, steps spent
        inside options (all episodes learned so far).

    Examples
    --------
    >>> from datlan.envs import make_env
    >>> from datlan.rng import make_rng
    >>> env = make_env(dict(kind="combat", name="game1", enemies=[[3.0, 10.0]]))
    >>> agent = SkillChaining()
    >>> curve = agent.learn(env, 5, make_rng(0, "scl", "game1"))
    >>> curve.steps.shape, agent.coverage_.shape
    ((5,), (5,))
    """

    name = "scl"

    def __init__(self, config: SclConfig = SclConfig()):
        self.config = config

    def _setup(self, env: World) -> None:
        if getattr(self, "env_name_", None) == env.name:
            return
        cfg = self.config
        d = env.n_features_in
        self.env_name_ = env.name
        self.top_basis_ = FourierBasis.from_config(d, cfg.agent_fourier)
        self.option_basis_ = FourierBasis.from_config(d, cfg.option_fourier)
        init = cfg.initiation
        self.clf_coefficients_ = fourier_coefficients(d, init.order, min(init.max_nonzero, d))  # (H, d')
        self.top_table_ = feature_table(env, self.top_basis_)  # (S, F), or (0, F) to compute
        self.option_table_ = feature_table(env, self.option_basis_)  # (S, G), or (0, G)
        # the engine's view: one region (every state), the option features over the whole state
        # space as the one region's slice (1, S, G), no region options
        self.lookup_ = single_region(env)
        self.top_arrays_ = basis_arrays(self.top_basis_, self.top_table_)
        option_slices = self.option_table_[None] if len(self.option_table_) else np.zeros((0, 0, self.option_basis_.n_features))
        self.option_arrays_ = basis_arrays(self.option_basis_, option_slices)
        self.no_options_ = OptionSet.empty(env.n_actions, self.option_basis_.n_features)
        self.chain_ = new_chain(cfg, env.n_actions, self.option_basis_.n_features, len(self.clf_coefficients_), d)
        self.top_weights_ = np.zeros((env.n_actions + cfg.max_options, self.top_basis_.n_features))  # (C, F)
        self.top_alpha_ = np.array([float(cfg.alpha)])
        self.interactions_ = 0
        self.n_trained_ = np.empty(0, dtype=np.int64)
        self.coverage_ = np.empty(0)
        self.option_steps_ = np.empty(0, dtype=np.int64)

    def learn(self, env: World, n_episodes: int, rng: np.random.Generator) -> LearningCurve:
        """Learn ``n_episodes`` more episodes (continuing from earlier calls on the same env)."""
        self._setup(env)
        cfg = self.config
        returns = np.empty(n_episodes)  # (E,)
        steps = np.empty(n_episodes, dtype=np.int64)  # (E,)
        option_steps = np.empty(n_episodes, dtype=np.int64)  # (E,)
        n_trained = np.empty(n_episodes, dtype=np.int64)  # (E,)
        coverage = np.empty(n_episodes)  # (E,)
        success = np.empty(n_episodes, dtype=np.bool_)  # (E,)
        run_episodes(
            env.params, self.lookup_, self.no_options_, self.top_weights_, self.top_alpha_, self.top_arrays_,
            self.option_arrays_, cfg.gamma, cfg.lam, cfg.epsilon, cfg.gamma, cfg.subgoal_bonus, cfg.option_timeout,
            False, 0, n_episodes, rng, returns, steps, option_steps, success,
            self.chain_, self.clf_coefficients_, self.chain_settings(), n_trained, coverage,
        )
        self.n_trained_ = np.concatenate([self.n_trained_, n_trained])
        self.coverage_ = np.concatenate([self.coverage_, coverage])
        self.option_steps_ = np.concatenate([self.option_steps_, option_steps])
        curve = LearningCurve.from_steps(returns, steps, offset=self.interactions_, success=success)
        self.interactions_ = int(curve.interactions[-1]) if n_episodes else self.interactions_
        return curve

    def initiation_sets(self, env: World, states: np.ndarray) -> np.ndarray:
        """``(N, O)`` bool: which trained option may start in each state (N, d)."""
        x = env.scale(states)  # (N, d')
        logits = np.cos(np.pi * x @ self.clf_coefficients_.T) @ self.chain_.clf_weights.T  # (N, O)
        return (logits > 0.0) & (self.chain_.status == TRAINED)[None, :]

    def rollout(self, env: World, start: np.ndarray, rng: np.random.Generator, noise: bool = False, max_steps: int | None = None,
                closed_form: bool = True) -> Trajectory:
        """A greedy episode from ``start`` (reward noise off by default); ``closed_form=False``
        runs a looping Four Room episode out instead of repeating its cycle (same result)."""
        cap = env.max_steps if max_steps is None else int(max_steps)
        states = np.empty((cap + 1, env.state_dim))  # (T + 1, d)
        actions = np.empty(cap, dtype=np.int64)
        rewards = np.empty(cap)
        choices = np.empty(cap, dtype=np.int64)
        n, done, _ = self.greedy_episode(env, start, rng, noise, cap, closed_form, states, actions, rewards, choices)
        return Trajectory(states[: n + 1].copy(), actions[:n].copy(), rewards[:n].copy(), bool(done))

    def chain_settings(self) -> ChainSettings:
        """What the engine's loop reads of this config (:class:`~datlan.agents.options.ChainSettings`)."""
        cfg, init = self.config, self.config.initiation
        return ChainSettings(True, int(cfg.gestation_hits), int(cfg.positive_window), int(cfg.negative_window),
                             float(cfg.coverage), bool(cfg.intra_option), float(init.l2), int(init.max_iter),
                             float(init.tol))

    def greedy_episode(self, env: World, start: np.ndarray, rng: np.random.Generator, noise: bool, max_steps: int,
                       closed_form: bool, out_states: np.ndarray, out_actions: np.ndarray, out_rewards: np.ndarray,
                       out_choices: np.ndarray) -> tuple[int, bool, int]:
        """The engine's :func:`~datlan.agents.options.greedy_rollout` of the frozen chain into
        the given arrays (``max_steps + 1``, d) and (``max_steps``,); returns ``(T, done, closed_from)``."""
        return greedy_rollout(
            env.params, self.lookup_, self.no_options_, self.top_weights_, self.top_arrays_, self.option_arrays_,
            self.config.option_timeout, False, 0, np.asarray(start, dtype=np.float64), max_steps, rng, noise,
            out_states, out_actions, out_rewards, out_choices, closed_form, self.chain_, self.clf_coefficients_,
            self.chain_settings(),
        )

    def evaluate(self, env: World, rng: np.random.Generator) -> Evaluation:
        """Greedy episodes from every ``env.eval_starts`` row, noise off (:func:`~datlan.agents.runner.evaluate`)."""
        return evaluate(lambda start, r: self.rollout(env, start, r), env, rng)
