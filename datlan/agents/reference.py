"""Plain per-step references of every learning and rollout kernel, in one place.

Each function here redoes, in plain numpy and Python, what one compiled kernel does, with the
same random draws in the same order, so that the tests can compare them on any seed:

- :func:`run_episodes_plain`, :func:`replay_options_plain`: the option engine's learning
  (:meth:`datlan.agents.options.Engine.run`, :meth:`~datlan.agents.options.Engine.replay`);
  GSL and DATL_AN learn through it.
- :func:`sarsa_plain`: SARSA(lambda) (:meth:`datlan.agents.sarsa.SarsaLambda.learn`), the
  engine with no options.
- :func:`scl_plain`: skill chaining (:meth:`datlan.agents.scl.SkillChaining.learn`, the
  engine's :func:`~datlan.agents.options.run_episodes` in chain mode).
- :func:`engine_rollout_plain`, :func:`scl_rollout_plain`: the greedy episodes that produce
  every evaluation number (:func:`datlan.agents.options.greedy_rollout`, for every agent), run
  step by step to their end.

As the engine has one episode loop and one greedy episode, so has this module:
:func:`_episodes` and :func:`_rollout`, each taking the option model's hooks, :class:`_Regions`
(region options; none for SARSA) or :class:`_Chain` (skill chaining's options, at the
engine's four hook points: docs/scl.md, "On the engine"). The functions above are thin calls
of those two.

One numerics convention (docs/method.md, Learners): every dot product is one left-to-right
sum over the features in their order, ``((w_0 f_0 + w_1 f_1) + w_2 f_2) + ...``, with no fused
multiply-add. The kernels sum that way (:func:`datlan.agents.options._dot`; several rows share
one pass, each row its own sum) and so does :func:`dot` here (``np.cumsum`` adds in order,
unlike ``@``, whose BLAS blocks and threads the sum). With features computed by the same
compiled :func:`~datlan.features.fourier.fourier_features` (:func:`features`; the numpy
``FourierBasis.features`` differs from it by an ulp now and then), a reference and its kernel
agree bit for bit: the tests compare them with ``==``, on every seed they draw. Left to right
was chosen over four partial sums or BLAS because it is what the option engine already did
(GSL's and DATL_AN's artifacts do not move), it is the same on every machine and BLAS build,
and a reference can reproduce it exactly.

The references are slow (Python per step): for tests and benchmarks only.
"""

from __future__ import annotations

import numpy as np

from datlan.agents.initiation import fit_logistic
from datlan.agents.options import Engine, OptionSet, TopLevel
from datlan.agents.runner import Trajectory, Transitions
from datlan.agents.sarsa import SarsaLambda
from datlan.agents.scl import GESTATING, GOAL, TRAINED, SclConfig, SkillChaining, new_chain
from datlan.envs.world import World
from datlan.features.fourier import FourierBasis, fourier_coefficients, fourier_features

__all__ = [
    "dot",
    "rows_dot",
    "scaled_dot",
    "features",
    "kernel_features",
    "run_episodes_plain",
    "replay_options_plain",
    "smdp_update_plain",
    "sarsa_plain",
    "scl_plain",
    "engine_rollout_plain",
    "sarsa_rollout_plain",
    "scl_rollout_plain",
]


def dot(w: np.ndarray, f: np.ndarray) -> float:
    """``w . f`` (F,) summed left to right, as the kernels sum it (0 for no features)."""
    products = np.asarray(w, dtype=np.float64) * f
    return float(np.cumsum(products)[-1]) if products.size else 0.0


def rows_dot(w: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``w[r] . f`` for every row of ``w`` (R, F), each summed left to right: (R,)."""
    products = np.asarray(w, dtype=np.float64) * f  # (R, F)
    if products.shape[-1] == 0:
        return np.zeros(products.shape[:-1])
    return np.cumsum(products, axis=-1)[..., -1]


def scaled_dot(scale: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """``sum_i (scale_i a_i) b_i``, left to right."""
    return dot(scale * a, b)


def kernel_features(coefficients: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``cos(pi c . x)`` of points ``x`` (d',) or (M, d') by the compiled kernel: (F,) or (M, F)."""
    coefficients = np.ascontiguousarray(coefficients, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    points = np.atleast_2d(x)
    out = np.empty((points.shape[0], coefficients.shape[0]))  # (M, F)
    for i in range(points.shape[0]):
        fourier_features(coefficients, np.ascontiguousarray(points[i]), out[i])
    return out[0] if x.ndim == 1 else out


def features(basis: FourierBasis, x: np.ndarray) -> np.ndarray:
    """The features of scaled states ``x`` as the kernels compute them (:func:`kernel_features`)."""
    return kernel_features(basis.coefficients_, x)


# ----------------------------------------------------------------------------------------
# the option engine (GSL, DATL_AN, SARSA)


def smdp_update_plain(w: np.ndarray, trace: np.ndarray, sigma: np.ndarray, alpha: float, first: int,
                      phi0: np.ndarray, ret: float, discount: float, next_q: float, choice: int,
                      phi: np.ndarray, done: bool, lam: float) -> float:
    """Plain reference of the SMDP SARSA(lambda) update of a top level after one choice (the
    engine's and SCL's): ``w`` and ``trace`` ``(C, F)`` change in place; returns the step size
    after the Dabney-Barto bound.

    ``first`` was chosen at features ``phi0``; the choice returned ``ret`` (the discounted sum of
    its rewards) after ``discount`` (gamma to its duration); ``choice`` is the next choice at
    ``phi`` with value ``next_q`` (unused when ``done``).
    """
    trace[first] += phi0
    delta = ret + discount * next_q - dot(w[first], phi0)
    bound = -scaled_dot(sigma, trace[first], phi0)
    if not done:
        bound += discount * scaled_dot(sigma, trace[choice], phi)
    if bound < 0.0:
        alpha = min(alpha, -1.0 / bound)
    w += alpha * delta * sigma * trace
    trace *= discount * lam
    return alpha


def _vote_plain(x: np.ndarray, lookup: RegionLookup) -> int:
    sq = ((lookup.nodes - x) ** 2).sum(axis=1)
    order = np.argsort(sq, kind="stable")[: lookup.k]
    if sq[order[0]] == 0.0:
        return int(lookup.node_labels[order[0]])
    labels = lookup.node_labels[order]
    votes = np.bincount(labels, minlength=lookup.n_regions)
    best = labels[0]
    for label in labels[1:]:
        if votes[label] > votes[best]:
            best = label
    return int(best)


class _Regions:
    """The hooks of region options (GSL, DATL_AN; none: SARSA) in the shared plain loops
    (:func:`_episodes`, :func:`_rollout`): an observation is ``(phi, psi, region)``."""

    def __init__(self, engine: Engine, options: OptionSet, top: TopLevel, rng: np.random.Generator):
        self.e, self.o, self.top, self.rng = engine, options, top, rng
        self.n_actions = engine.world.n_actions
        self.weights = options.weights  # (O, A, G)
        self.max_option_steps = engine.config.max_option_steps

    def start_episode(self, episode):
        """Options that become selectable now get their initial top-level value."""
        w = self.top.weights
        for o in np.flatnonzero(self.o.selectable_from == episode):
            if not np.isnan(self.o.initial_value[o]):
                w[self.n_actions + o] = 0.0
                w[self.n_actions + o, 0] = self.o.initial_value[o]

    def begin(self, obs):
        pass

    def observe(self, state):
        x = self.e.world.scale(state)
        phi = features(self.e.top_basis, x)
        if self.e.lookup.table.shape[0] > 0:
            region = int(self.e.lookup.table[self.e.world.state_index(state)])
        else:
            region = _vote_plain(x, self.e.lookup)
        low, high = self.e.lookup.low[region], self.e.lookup.high[region]
        psi = features(self.e.option_basis, np.clip((x - low) / (high - low), 0.0, 1.0))
        return phi, psi, region

    def available(self, obs, episode):
        mine = np.flatnonzero((self.o.source == obs[2]) & (self.o.selectable_from <= episode))
        return np.concatenate([np.arange(self.n_actions), self.n_actions + mine])

    def greedy(self, q, items):
        ties = np.flatnonzero(q == q.max())
        pick = int(self.rng.integers(0, len(ties))) if len(ties) > 1 else 0
        return int(items[ties[pick]])

    def choose(self, phi, avail, epsilon):
        if self.rng.random() < epsilon:
            return int(avail[self.rng.integers(0, len(avail))])
        return self.greedy(rows_dot(self.top.weights[avail], phi), avail)

    def learn(self, episode, running, obs, action, reward, done, obs2, state2, duration, obs0):
        """The step's updates (intra-option values, option policies); returns whether the
        running choice ends here, and ``obs2``."""
        (phi, psi, region), (phi2, psi2, region2) = obs, obs2
        avail2 = self.available(obs2, episode)
        self.intra_option_values(episode, running, region, action, reward, done, region2, phi, phi2, psi, avail2)
        self.update_options(region, action, reward, done, region2, psi, psi2)
        return running < 0 or region2 != region or duration >= self.max_option_steps, obs2

    def interrupts(self, first, obs, episode):
        """An interruption (``interrupt``): another available choice is worth more than ``first``."""
        if not self.e.config.interrupt:
            return False
        q = rows_dot(self.top.weights[self.available(obs, episode)], obs[0])
        return dot(self.top.weights[first], obs[0]) < q.max()

    def rollout_ends(self, running, obs0, obs, duration):
        return obs[2] != obs0[2] or duration >= self.max_option_steps

    def update_options(self, region, action, reward, done, next_region, psi, psi2):
        cfg, sigma = self.e.config, self.e.option_basis.alpha_scale_
        for o in np.flatnonzero(self.o.source == region):
            w = self.o.weights[o]
            base = self.e.world.params.step_reward if done else reward
            target = base + (cfg.subgoal_bonus if next_region == self.o.target[o] else 0.0)
            bound = -scaled_dot(sigma, psi, psi)
            if not done and next_region == region:
                q2 = rows_dot(w, psi2)
                best = int(np.argmax(q2))
                target += cfg.option_gamma * min(max(q2[best], self.o.value_low[o]), self.o.value_high[o])
                if best == action:
                    bound += cfg.option_gamma * scaled_dot(sigma, psi, psi2)
            delta = target - dot(w[action], psi)
            if bound < 0.0:
                self.o.alpha[o] = min(self.o.alpha[o], -1.0 / bound)
            w[action] += self.o.alpha[o] * delta * sigma * psi

    def intra_option_values(self, episode, running, region, action, reward, done, next_region, phi, phi2, psi, avail2):
        cfg, sigma, w = self.e.config, self.e.top_basis.alpha_scale_, self.top.weights
        for o in range(self.o.n_options):
            if o == running or self.o.source[o] != region or self.o.selectable_from[o] > episode:
                continue
            q = rows_dot(self.o.weights[o], psi)
            if q[action] < q.max():
                continue
            row = self.n_actions + o
            bound = -scaled_dot(sigma, phi, phi)
            target = reward
            if not done:
                if next_region == region:
                    target += cfg.gamma * dot(w[row], phi2)
                    bound += cfg.gamma * scaled_dot(sigma, phi, phi2)
                else:
                    target += cfg.gamma * np.max(rows_dot(w[avail2], phi2))
            delta = target - dot(w[row], phi)
            if bound < 0.0:
                self.top.alpha[0] = min(self.top.alpha[0], -1.0 / bound)
            w[row] += self.top.alpha[0] * delta * sigma * phi


class _Chain(_Regions):
    """The hooks of skill chaining's options (:mod:`datlan.agents.scl`) in the same loops, on a
    set-up agent's arrays (updated in place): an observation is ``(phi, psi, (x, inside))``,
    ``inside`` (O,) the trained options whose classifier accepts ``s``."""

    def __init__(self, agent: SkillChaining, env: World, top: TopLevel, rng: np.random.Generator):
        self.agent, self.env, self.top, self.rng = agent, env, top, rng
        self.cfg, self.chain = agent.config, agent.chain_
        self.n_actions, self.n_options = env.n_actions, agent.config.max_options
        self.weights = self.chain.weights  # (O, A, G)
        self.max_option_steps = self.cfg.option_timeout
        self.trail: list[np.ndarray] = []
        self.owner = -1

    # the chain's bookkeeping (datlan.agents.scl, module docstring)

    def membership(self, x):
        chain = self.chain
        logits = rows_dot(chain.clf_weights, kernel_features(self.agent.clf_coefficients_, x))  # (O,)
        return (logits > 0.0) & (chain.status == TRAINED)

    def success(self, next_state, done):
        if not done:
            return False
        n_enemies = (self.n_actions - 1) // 2  # Combat: 2n + 1 actions; enemy i's HP at 3 + 3 i + 2
        return self.env.discrete or bool(np.all(next_state[5 : 3 + 3 * n_enemies : 3] <= 0.0))

    def reached(self, o, succ, done, inside_next):
        k = self.chain.target[o]
        return succ or (k >= 0 and not done and bool(inside_next[k]))

    def add_negative(self, o, x):
        chain, slots = self.chain, self.cfg.max_negatives
        head = chain.neg_head[o]
        chain.negatives[o, head] = x
        chain.neg_head[o] = (head + 1) % slots
        chain.n_neg[o] = min(chain.n_neg[o] + 1, slots)

    def refit(self, o):
        chain, init = self.chain, self.cfg.initiation
        examples = np.concatenate([chain.positives[o, : chain.n_pos[o]], chain.negatives[o, : chain.n_neg[o]]])
        labels = np.arange(len(examples)) < chain.n_pos[o]
        chain.clf_weights[o] = fit_logistic(kernel_features(self.agent.clf_coefficients_, examples), labels, init.l2,
                                            init.max_iter, init.tol)

    def coverage(self):
        starts = kernel_features(self.agent.clf_coefficients_, self.env.scale(self.env.start_states))  # (K, H)
        logits = np.stack([rows_dot(self.chain.clf_weights, h) for h in starts])  # (K, O)
        return float(np.mean(np.any((logits > 0.0) & (self.chain.status == TRAINED), axis=1)))

    def gestating(self):
        n = self.chain.n_created[0]
        return n - 1 if n > 0 and self.chain.status[n - 1] == GESTATING else -1

    def extend(self):
        chain, n = self.chain, self.chain.n_created[0]
        if n >= self.n_options or (n > 0 and chain.status[n - 1] != TRAINED) or (n > 0 and chain.coverage[0] >= self.cfg.coverage):
            return
        chain.status[n], chain.target[n] = GESTATING, (GOAL if n == 0 else n - 1)
        chain.n_created[0] = n + 1

    def train(self, g):
        chain, w, n_actions = self.chain, self.top.weights, self.n_actions
        self.refit(g)
        chain.status[g] = TRAINED
        rows = [c for c in range(n_actions + self.n_options)
                if c < n_actions or (chain.status[c - n_actions] == TRAINED and c - n_actions != g)]
        phis = features(self.agent.top_basis_, chain.positives[g, : chain.n_pos[g]])  # (P, F)
        w[n_actions + g] = 0.0
        w[n_actions + g, 0] = max(np.max(rows_dot(w[rows], f)) for f in phis)

    # the hooks

    def start_episode(self, episode):
        pass

    def begin(self, obs):
        self.trail = []
        owner, inside = self.gestating(), obs[2][1]
        self.owner = -1 if owner >= 0 and self.chain.target[owner] >= 0 and inside[self.chain.target[owner]] else owner

    def observe(self, state):
        x = self.env.scale(state)
        return features(self.agent.top_basis_, x), features(self.agent.option_basis_, x), (x, self.membership(x))

    def available(self, obs, episode):
        inside, chain = obs[2][1], self.chain
        return np.array(list(range(self.n_actions)) + [
            self.n_actions + o for o in range(self.n_options)
            if inside[o] and (chain.target[o] < 0 or not inside[chain.target[o]])], dtype=np.int64)

    def learn(self, episode, running, obs, action, reward, done, obs2, state2, duration, obs0):
        cfg, chain, w, n_actions = self.cfg, self.chain, self.top.weights, self.n_actions
        sigma_top, sigma_opt, gamma = self.agent.top_basis_.alpha_scale_, self.agent.option_basis_.alpha_scale_, cfg.gamma
        (phi, psi, (x, inside)), (phi2, psi2, (x2, inside2)) = obs, obs2
        succ = self.success(state2, done)
        if cfg.intra_option:
            for o in range(chain.n_created[0]):
                k = chain.target[o]
                if o == running or not inside[o] or (k >= 0 and inside[k]):
                    continue
                if int(np.argmax(rows_dot(chain.weights[o], psi))) != action:
                    continue
                row = n_actions + o
                u, bound = reward, -scaled_dot(sigma_top, phi, phi)
                if not done:
                    if self.reached(o, succ, done, inside2):  # as updated by the options before o
                        u += gamma * max(dot(w[c], phi2) for c in self.available(obs2, episode))
                    else:
                        u += gamma * dot(w[row], phi2)
                        bound += gamma * scaled_dot(sigma_top, phi, phi2)
                if bound < 0.0:
                    self.top.alpha[0] = min(self.top.alpha[0], -1.0 / bound)
                w[row] += self.top.alpha[0] * (u - dot(w[row], phi)) * sigma_top * phi
        for o in range(chain.n_created[0]):
            if chain.status[o] == GESTATING or inside[o] or o == running:
                hit = self.reached(o, succ, done, inside2)
                pseudo = reward + (cfg.subgoal_bonus if hit and chain.target[o] >= 0 else 0.0)
                ow = chain.weights[o]
                bound, target = -scaled_dot(sigma_opt, psi, psi), pseudo
                if not (hit or done):
                    q_next = rows_dot(ow, psi2)
                    best = int(np.argmax(q_next))
                    target += gamma * q_next[best]
                    if best == action:
                        bound += gamma * scaled_dot(sigma_opt, psi, psi2)
                delta = target - dot(ow[action], psi)
                if bound < 0.0:
                    chain.alpha[o] = min(chain.alpha[o], -1.0 / bound)
                ow[action] += chain.alpha[o] * delta * sigma_opt * psi
        g = self.owner
        if g >= 0 and g == self.gestating():
            self.trail = (self.trail + [x])[-(cfg.positive_window + cfg.negative_window):]
            if self.reached(g, succ, done, inside2):
                trail = self.trail
                n_pos = min(len(trail), cfg.positive_window)
                for row in trail[: len(trail) - n_pos]:
                    self.add_negative(g, row)
                chain.positives[g, chain.n_pos[g] : chain.n_pos[g] + n_pos] = trail[len(trail) - n_pos :]
                chain.n_pos[g] += n_pos
                self.owner = -1
                chain.hits[g] += 1
                if chain.hits[g] >= cfg.gestation_hits:
                    self.train(g)
                    chain.coverage[0] = self.coverage()
                    self.extend()
                    inside2 = self.membership(x2)
        ends = running < 0
        if running >= 0:
            if self.reached(running, succ, done, inside2):
                ends = True
            elif done or duration >= cfg.option_timeout:
                ends = True
                chain.failures[running] += 1
                self.add_negative(running, obs0[2][0])
                self.refit(running)
                chain.coverage[0] = self.coverage()
                self.extend()
                inside2 = self.membership(x2)
        return ends, (phi2, psi2, (x2, inside2))

    def interrupts(self, first, obs, episode):
        return False

    def rollout_ends(self, running, obs0, obs, duration):
        target = self.chain.target[running]
        return duration >= self.max_option_steps or (target >= 0 and bool(obs[2][1][target]))


def _episodes(model, world: World, top: TopLevel, rng: np.random.Generator, *, first_episode: int, n_episodes: int,
              epsilon: float, cap: int, gamma: float, lam: float, sigma: np.ndarray):
    """The plain episode loop of :func:`datlan.agents.options.run_episodes` for either option
    model's hooks (:class:`_Regions`, :class:`_Chain`); returns ``returns``, ``steps``,
    ``option_steps`` (E,)."""
    n_actions, w = world.n_actions, top.weights
    returns = np.empty(n_episodes)
    steps = np.empty(n_episodes, dtype=np.int64)
    option_steps = np.empty(n_episodes, dtype=np.int64)
    for i in range(n_episodes):
        episode = first_episode + i
        model.start_episode(episode)
        trace = np.zeros_like(w)  # (C, F)
        state = world.reset(rng)
        obs = model.observe(state)
        model.begin(obs)
        choice = model.choose(obs[0], model.available(obs, episode), epsilon)
        t, total, in_options, done = 0, 0.0, 0, False
        while True:
            first, running, obs0 = choice, choice - n_actions, obs
            ret, discount, duration = 0.0, 1.0, 0
            while True:
                action = choice if running < 0 else model.greedy(rows_dot(model.weights[running], obs[1]), np.arange(n_actions))
                state2, reward, done = world.step(state, action, rng, True)
                t, duration, total = t + 1, duration + 1, total + reward
                in_options += running >= 0
                ends, obs2 = model.learn(episode, running, obs, action, reward, done, model.observe(state2), state2,
                                         duration, obs0)
                ret += discount * reward
                discount *= gamma
                state, obs = state2, obs2
                if done or t >= cap or ends:
                    break
                if model.interrupts(first, obs, episode):
                    break
            next_q, choice = 0.0, -1
            if not done:
                choice = model.choose(obs[0], model.available(obs, episode), epsilon)
                next_q = dot(w[choice], obs[0])
            top.alpha[0] = smdp_update_plain(w, trace, sigma, top.alpha[0], first, obs0[0], ret, discount, next_q,
                                             choice, obs[0], done, lam)
            if done or t >= cap:
                break
        returns[i], steps[i], option_steps[i] = total, t, in_options
    return returns, steps, option_steps


def _rollout(model, world: World, start: np.ndarray, rng: np.random.Generator, *, episode: int, noise: bool,
             cap: int) -> tuple[Trajectory, np.ndarray]:
    """The plain greedy episode of :func:`datlan.agents.options.greedy_rollout` for either
    option model's hooks, run step by step to its end: the trajectory and the running choice
    of each step (T,)."""
    n_actions, w = world.n_actions, model.top.weights
    state = np.asarray(start, dtype=np.float64)
    states, actions, rewards, choices = [state], [], [], []
    obs = model.observe(state)
    done = False
    while len(actions) < cap and not done:
        avail = model.available(obs, episode)
        choice = model.greedy(rows_dot(w[avail], obs[0]), avail)
        running, obs0, duration = choice - n_actions, obs, 0
        while True:
            action = choice if running < 0 else model.greedy(rows_dot(model.weights[running], obs[1]), np.arange(n_actions))
            state, reward, done = world.step(state, action, rng, noise)
            states.append(state)
            actions.append(action)
            rewards.append(reward)
            choices.append(choice)
            duration += 1
            obs = model.observe(state)
            if done or len(actions) >= cap or running < 0 or model.rollout_ends(running, obs0, obs, duration):
                break
            if model.interrupts(choice, obs, episode):
                break
    trajectory = Trajectory(np.array(states).reshape(len(states), -1), np.array(actions, dtype=np.int64),
                            np.array(rewards, dtype=np.float64), bool(done))
    return trajectory, np.array(choices, dtype=np.int64)


def run_episodes_plain(engine: Engine, top: TopLevel, options: OptionSet, rng: np.random.Generator, *,
                       first_episode: int, n_episodes: int, epsilon: float | None = None, max_steps: int | None = None):
    """Plain per-step reference of :meth:`Engine.run` (same updates, same draws in the same order);
    returns ``returns``, ``steps`` and ``option_steps`` (E,)."""
    cfg, world = engine.config, engine.world
    return _episodes(_Regions(engine, options, top, rng), world, top, rng, first_episode=first_episode,
                     n_episodes=n_episodes, epsilon=cfg.epsilon if epsilon is None else float(epsilon),
                     cap=world.max_steps if max_steps is None else int(max_steps), gamma=cfg.gamma, lam=cfg.lam,
                     sigma=engine.top_basis.alpha_scale_)


def replay_options_plain(engine: Engine, options: OptionSet, transitions: Transitions, passes: int | None = None) -> None:
    """Plain reference of :meth:`Engine.replay`."""
    p = _Regions(engine, options, None, None)
    observed = [(p.observe(s), p.observe(s2)) for s, s2 in zip(transitions.state, transitions.next_state)]
    for _ in range(engine.config.replay_passes if passes is None else int(passes)):
        for ((_, psi, g), (_, psi2, g2)), a, r, d in zip(observed, transitions.action, transitions.reward, transitions.done):
            p.update_options(g, int(a), float(r), bool(d), g2, psi, psi2)


def sarsa_plain(agent: SarsaLambda, env: World, n_episodes: int, rng: np.random.Generator):
    """Plain reference of ``agent.learn(env, n_episodes, rng)`` from the agent's current state
    (set up by ``agent._setup(env)``; its arrays are updated in place): the engine with no options,
    the first ``n_random_episodes`` at epsilon = 1 capped at ``env.explore_max_steps``.
    Returns ``returns``, ``steps`` (E,)."""
    n_random = min(agent.config.n_random_episodes, n_episodes)
    parts = [run_episodes_plain(agent.engine_, agent.top_, agent.options_, rng, first_episode=0, n_episodes=n_random,
                                epsilon=1.0, max_steps=env.explore_max_steps),
             run_episodes_plain(agent.engine_, agent.top_, agent.options_, rng, first_episode=n_random,
                                n_episodes=n_episodes - n_random)]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def engine_rollout_plain(engine: Engine, top: TopLevel, options: OptionSet, start: np.ndarray, rng: np.random.Generator, *,
                         episode: int, noise: bool = False, max_steps: int | None = None) -> tuple[Trajectory, np.ndarray]:
    """Plain reference of :meth:`Engine.rollout` (:func:`~datlan.agents.options.greedy_rollout`),
    run step by step to its end: the trajectory and the running choice of each step (T,)."""
    cap = engine.world.max_steps if max_steps is None else int(max_steps)
    return _rollout(_Regions(engine, options, top, rng), engine.world, start, rng, episode=episode, noise=noise, cap=cap)


def sarsa_rollout_plain(agent: SarsaLambda, env: World, start: np.ndarray, rng: np.random.Generator, *,
                        noise: bool = False, max_steps: int | None = None) -> Trajectory:
    """Plain reference of :meth:`SarsaLambda.rollout`: the engine's greedy episode with no options."""
    return engine_rollout_plain(agent.engine_, agent.top_, agent.options_, start, rng, episode=0, noise=noise,
                                max_steps=max_steps)[0]


def scl_plain(env: World, config: SclConfig, n_episodes: int, rng: np.random.Generator) -> dict:
    """Plain reference of ``SkillChaining(config).learn(env, n_episodes, rng)`` from a fresh
    agent: the shared loop with the chain's hooks (:class:`_Chain`); the classifier fits call
    the shared compiled :func:`~datlan.agents.initiation.fit_logistic`. Returns a dict with
    ``returns``, ``steps``, ``n_trained``, ``coverage`` (E,), ``chain`` and ``top_weights``."""
    agent = SkillChaining(config)
    agent._setup(env)
    top = TopLevel(agent.top_weights_, agent.top_alpha_)
    model = _Chain(agent, env, top, rng)
    model.extend()
    returns, steps, n_trained, covered = [], [], [], []
    for _ in range(n_episodes):  # one episode at a time, for the chain's per-episode counts
        r, s, _ = _episodes(model, env, top, rng, first_episode=0, n_episodes=1, epsilon=config.epsilon,
                            cap=env.max_steps, gamma=config.gamma, lam=config.lam, sigma=agent.top_basis_.alpha_scale_)
        returns.append(r[0])
        steps.append(s[0])
        n_trained.append(int(np.sum(agent.chain_.status == TRAINED)))
        covered.append(float(agent.chain_.coverage[0]))
    return {
        "returns": np.array(returns),
        "steps": np.array(steps, dtype=np.int64),
        "n_trained": np.array(n_trained, dtype=np.int64),
        "coverage": np.array(covered),
        "chain": agent.chain_,
        "top_weights": agent.top_weights_,
    }


def scl_rollout_plain(agent: SkillChaining, env: World, start: np.ndarray, rng: np.random.Generator, *,
                      noise: bool = False, max_steps: int | None = None) -> tuple[Trajectory, np.ndarray]:
    """Plain reference of :meth:`SkillChaining.rollout` (the chain frozen): the shared greedy
    loop with the chain's hooks, run to its end; the trajectory and the running choice of each step."""
    cap = env.max_steps if max_steps is None else int(max_steps)
    model = _Chain(agent, env, TopLevel(agent.top_weights_, agent.top_alpha_), rng)
    return _rollout(model, env, start, rng, episode=0, noise=noise, cap=cap)
