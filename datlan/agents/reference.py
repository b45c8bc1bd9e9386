"""Plain per-step references of every learning and rollout kernel, in one place.

Each function here redoes, in plain numpy and Python, what one compiled kernel does, with the
same random draws in the same order, so that the tests can compare them on any seed:

- :func:`run_episodes_plain`, :func:`replay_options_plain`: the option engine's learning
  (:meth:`datlan.agents.options.Engine.run`, :meth:`~datlan.agents.options.Engine.replay`);
  GSL and DATL_AN learn through it.
- :func:`sarsa_plain`: SARSA(lambda) (:meth:`datlan.agents.sarsa.SarsaLambda.learn`), the
  engine with no options.
- :func:`scl_plain`: skill chaining (:func:`datlan.agents.scl.scl_episodes`).
- :func:`engine_rollout_plain`, :func:`scl_rollout_plain`: the greedy episodes that produce
  every evaluation number (:func:`datlan.agents.options.greedy_rollout`, also SARSA's, and
  :func:`datlan.agents.scl.scl_greedy_rollout`), run step by step to their end.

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


class _Plain:
    """The pieces of the plain reference: observation, choice and the three updates."""

    def __init__(self, engine: Engine, options: OptionSet, top: TopLevel, rng: np.random.Generator):
        self.e, self.o, self.top, self.rng = engine, options, top, rng
        self.n_actions = engine.world.n_actions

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

    def available(self, region, episode):
        mine = np.flatnonzero((self.o.source == region) & (self.o.selectable_from <= episode))
        return np.concatenate([np.arange(self.n_actions), self.n_actions + mine])

    def greedy(self, q, items):
        ties = np.flatnonzero(q == q.max())
        pick = int(self.rng.integers(0, len(ties))) if len(ties) > 1 else 0
        return int(items[ties[pick]])

    def choose(self, phi, avail, epsilon):
        if self.rng.random() < epsilon:
            return int(avail[self.rng.integers(0, len(avail))])
        return self.greedy(rows_dot(self.top.weights[avail], phi), avail)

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


def run_episodes_plain(engine: Engine, top: TopLevel, options: OptionSet, rng: np.random.Generator, *,
                       first_episode: int, n_episodes: int, epsilon: float | None = None, max_steps: int | None = None):
    """Plain per-step reference of :meth:`Engine.run` (same updates, same draws in the same order);
    returns ``returns``, ``steps`` and ``option_steps`` (E,)."""
    cfg, world = engine.config, engine.world
    cap = world.max_steps if max_steps is None else int(max_steps)
    eps = cfg.epsilon if epsilon is None else float(epsilon)
    p = _Plain(engine, options, top, rng)
    n_actions, sigma, w = world.n_actions, engine.top_basis.alpha_scale_, top.weights
    returns = np.empty(n_episodes)
    steps = np.empty(n_episodes, dtype=np.int64)
    option_steps = np.empty(n_episodes, dtype=np.int64)
    for i in range(n_episodes):
        episode = first_episode + i
        for o in np.flatnonzero(options.selectable_from == episode):
            if not np.isnan(options.initial_value[o]):
                w[n_actions + o] = 0.0
                w[n_actions + o, 0] = options.initial_value[o]
        trace = np.zeros_like(w)  # (C, F)
        state = world.reset(rng)
        phi, psi, region = p.observe(state)
        avail = p.available(region, episode)
        choice = p.choose(phi, avail, eps)
        t, total, in_options, done = 0, 0.0, 0, False
        while True:
            first, running, phi0 = choice, choice - n_actions, phi
            ret, discount, duration = 0.0, 1.0, 0
            while True:
                action = choice if running < 0 else p.greedy(rows_dot(options.weights[running], psi), np.arange(n_actions))
                state2, reward, done = world.step(state, action, rng, True)
                t, duration, total = t + 1, duration + 1, total + reward
                in_options += running >= 0
                phi2, psi2, region2 = p.observe(state2)
                avail2 = p.available(region2, episode)
                p.intra_option_values(episode, running, region, action, reward, done, region2, phi, phi2, psi, avail2)
                p.update_options(region, action, reward, done, region2, psi, psi2)
                ret += discount * reward
                discount *= cfg.gamma
                left = region2 != region
                state, phi, psi, region, avail = state2, phi2, psi2, region2, avail2
                if done or t >= cap or running < 0 or left or duration >= cfg.max_option_steps:
                    break
                if cfg.interrupt:
                    q = rows_dot(w[avail], phi)
                    if q[avail == first][0] < q.max():
                        break
            next_q, choice = 0.0, -1
            if not done:
                choice = p.choose(phi, avail, eps)
                next_q = dot(w[choice], phi)
            top.alpha[0] = smdp_update_plain(w, trace, sigma, top.alpha[0], first, phi0, ret, discount, next_q,
                                             choice, phi, done, cfg.lam)
            if done or t >= cap:
                break
        returns[i], steps[i], option_steps[i] = total, t, in_options
    return returns, steps, option_steps


def replay_options_plain(engine: Engine, options: OptionSet, transitions: Transitions, passes: int | None = None) -> None:
    """Plain reference of :meth:`Engine.replay`."""
    p = _Plain(engine, options, None, None)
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
    cfg, world = engine.config, engine.world
    cap = world.max_steps if max_steps is None else int(max_steps)
    p = _Plain(engine, options, top, rng)
    n_actions, w = world.n_actions, top.weights
    state = np.asarray(start, dtype=np.float64)
    states, actions, rewards, choices = [state], [], [], []
    phi, psi, region = p.observe(state)
    done = False
    while len(actions) < cap and not done:
        avail = p.available(region, episode)
        choice = p.greedy(rows_dot(w[avail], phi), avail)
        running, start_region, duration = choice - n_actions, region, 0
        while True:
            action = choice if running < 0 else p.greedy(rows_dot(options.weights[running], psi), np.arange(n_actions))
            state, reward, done = world.step(state, action, rng, noise)
            states.append(state)
            actions.append(action)
            rewards.append(reward)
            choices.append(choice)
            duration += 1
            phi, psi, region = p.observe(state)
            if done or len(actions) >= cap or running < 0 or region != start_region or duration >= cfg.max_option_steps:
                break
            if cfg.interrupt:
                q = rows_dot(w[p.available(region, episode)], phi)
                if dot(w[choice], phi) < q.max():
                    break
    trajectory = Trajectory(np.array(states).reshape(len(states), -1), np.array(actions, dtype=np.int64),
                            np.array(rewards, dtype=np.float64), bool(done))
    return trajectory, np.array(choices, dtype=np.int64)


def sarsa_rollout_plain(agent: SarsaLambda, env: World, start: np.ndarray, rng: np.random.Generator, *,
                        noise: bool = False, max_steps: int | None = None) -> Trajectory:
    """Plain reference of :meth:`SarsaLambda.rollout`: the engine's greedy episode with no options."""
    return engine_rollout_plain(agent.engine_, agent.top_, agent.options_, start, rng, episode=0, noise=noise,
                                max_steps=max_steps)[0]


# ----------------------------------------------------------------------------------------
# skill chaining (SCL)


def scl_plain(env: World, config: SclConfig, n_episodes: int, rng: np.random.Generator) -> dict:
    """Plain per-step numpy reference of :func:`scl_episodes`, from a fresh agent.

    Same algorithm, same random draws in the same order; the classifier fits call the
    shared :func:`~datlan.agents.initiation.fit_logistic`. Returns a dict with ``returns``
    (E,), ``steps`` (E,), ``n_trained`` (E,), ``coverage`` (E,), ``actions`` (every primitive
    action, in order), ``chain`` and ``top_weights``.
    """
    cfg, init = config, config.initiation
    d, n_actions, n_options = env.n_features_in, env.n_actions, config.max_options
    top = FourierBasis.from_config(d, cfg.agent_fourier)
    opt = FourierBasis.from_config(d, cfg.option_fourier)
    clf_coef = fourier_coefficients(d, init.order, min(init.max_nonzero, d))  # (H, d')
    chain = new_chain(cfg, n_actions, opt.n_features, len(clf_coef), d)
    top_w = np.zeros((n_actions + n_options, top.n_features))  # (C, F)
    top_alpha = float(cfg.alpha)
    sigma_top, sigma_opt = top.alpha_scale_, opt.alpha_scale_
    gamma = cfg.gamma
    trained = lambda o: chain.status[o] == TRAINED  # noqa: E731

    def membership(x):
        logits = rows_dot(chain.clf_weights, kernel_features(clf_coef, x))  # (O,)
        return (logits > 0.0) & (chain.status == TRAINED)

    def success(next_state, done):
        if not done:
            return False
        n_enemies = (n_actions - 1) // 2  # Combat: 2n + 1 actions; enemy i's HP at 3 + 3 i + 2
        return env.discrete or bool(np.all(next_state[5 : 3 + 3 * n_enemies : 3] <= 0.0))

    def reached(o, succ, done, inside_next):
        k = chain.target[o]
        return succ or (k >= 0 and not done and bool(inside_next[k]))

    def available(inside):
        return list(range(n_actions)) + [
            n_actions + o for o in range(n_options) if inside[o] and (chain.target[o] < 0 or not inside[chain.target[o]])
        ]

    def pick_tie(q):
        ties = np.flatnonzero(q == q.max())
        return int(ties[0]) if len(ties) == 1 else int(ties[rng.integers(0, len(ties))])

    def choose(phi, avail):
        if rng.random() < cfg.epsilon:
            return avail[int(rng.integers(0, len(avail)))]
        return avail[pick_tie(rows_dot(top_w[avail], phi))]

    def q_step(o, psi, action, pseudo, terminal, psi_next):
        w = chain.weights[o]
        bound = -scaled_dot(sigma_opt, psi, psi)
        target = pseudo
        if not terminal:
            q_next = rows_dot(w, psi_next)
            best = int(np.argmax(q_next))
            target += gamma * q_next[best]
            if best == action:
                bound += gamma * scaled_dot(sigma_opt, psi, psi_next)
        delta = target - dot(w[action], psi)
        if bound < 0.0:
            chain.alpha[o] = min(chain.alpha[o], -1.0 / bound)
        w[action] += chain.alpha[o] * delta * sigma_opt * psi

    def add_negative(o, x):
        head = chain.neg_head[o]
        chain.negatives[o, head] = x
        chain.neg_head[o] = (head + 1) % cfg.max_negatives
        chain.n_neg[o] = min(chain.n_neg[o] + 1, cfg.max_negatives)

    def refit(o):
        examples = np.concatenate([chain.positives[o, : chain.n_pos[o]], chain.negatives[o, : chain.n_neg[o]]])
        labels = np.arange(len(examples)) < chain.n_pos[o]
        chain.clf_weights[o] = fit_logistic(kernel_features(clf_coef, examples), labels, init.l2, init.max_iter, init.tol)

    def coverage():
        logits = np.stack([rows_dot(chain.clf_weights, h) for h in kernel_features(clf_coef, env.scale(env.start_states))])  # (K, O)
        return float(np.mean(np.any((logits > 0.0) & (chain.status == TRAINED), axis=1)))

    def gestating():
        n = chain.n_created[0]
        return n - 1 if n > 0 and chain.status[n - 1] == GESTATING else -1

    def extend():
        n = chain.n_created[0]
        if n >= n_options or (n > 0 and not trained(n - 1)) or (n > 0 and chain.coverage[0] >= cfg.coverage):
            return
        chain.status[n], chain.target[n] = GESTATING, (GOAL if n == 0 else n - 1)
        chain.n_created[0] = n + 1

    def train(g):
        refit(g)
        chain.status[g] = TRAINED
        rows = [c for c in range(n_actions + n_options) if c < n_actions or (trained(c - n_actions) and c - n_actions != g)]
        phis = features(top, chain.positives[g, : chain.n_pos[g]])  # (P, F)
        top_w[n_actions + g] = 0.0
        top_w[n_actions + g, 0] = max(np.max(rows_dot(top_w[rows], f)) for f in phis)

    def observe(state):
        x = env.scale(state)
        return x, features(top, x), features(opt, x), membership(x)

    slots = cfg.positive_window + cfg.negative_window
    returns, steps, n_trained, covered, actions = [], [], [], [], []
    extend()
    for _ in range(n_episodes):
        trace = np.zeros_like(top_w)  # (C, F)
        state = env.reset(rng)
        x, phi, psi, inside = observe(state)
        trail: list[np.ndarray] = []
        owner = gestating()
        if owner >= 0 and chain.target[owner] >= 0 and inside[chain.target[owner]]:
            owner = -1
        choice = choose(phi, available(inside))
        t, total, done = 0, 0.0, False
        while True:
            first, running, phi0, x0 = choice, choice - n_actions, phi, x
            ret, discount, duration = 0.0, 1.0, 0
            while True:
                action = choice if running < 0 else pick_tie(rows_dot(chain.weights[running], psi))
                actions.append(action)
                next_state, reward, done = env.step(state, action, rng, True)
                t, duration, total = t + 1, duration + 1, total + reward
                succ = success(next_state, done)
                x2, phi2, psi2, inside2 = observe(next_state)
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
                            if reached(o, succ, done, inside2):  # as updated by the options before o
                                u += gamma * max(dot(top_w[c], phi2) for c in available(inside2))
                            else:
                                u += gamma * dot(top_w[row], phi2)
                                bound += gamma * scaled_dot(sigma_top, phi, phi2)
                        if bound < 0.0:
                            top_alpha = min(top_alpha, -1.0 / bound)
                        top_w[row] += top_alpha * (u - dot(top_w[row], phi)) * sigma_top * phi
                for o in range(chain.n_created[0]):
                    if chain.status[o] == GESTATING or inside[o] or o == running:
                        hit = reached(o, succ, done, inside2)
                        q_step(o, psi, action, reward + (cfg.subgoal_bonus if hit and chain.target[o] >= 0 else 0.0), hit or done, psi2)
                g = owner
                if g >= 0 and g == gestating():
                    trail = (trail + [x])[-slots:]
                    if reached(g, succ, done, inside2):
                        n_pos = min(len(trail), cfg.positive_window)
                        for row in trail[: len(trail) - n_pos]:
                            add_negative(g, row)
                        chain.positives[g, chain.n_pos[g] : chain.n_pos[g] + n_pos] = trail[len(trail) - n_pos :]
                        chain.n_pos[g] += n_pos
                        owner = -1
                        chain.hits[g] += 1
                        if chain.hits[g] >= cfg.gestation_hits:
                            train(g)
                            chain.coverage[0] = coverage()
                            extend()
                            inside2 = membership(x2)
                ret += discount * reward
                discount *= gamma
                stop = done or t >= env.max_steps or running < 0
                if running >= 0:
                    if reached(running, succ, done, inside2):
                        stop = True
                    elif done or duration >= cfg.option_timeout:
                        stop = True
                        chain.failures[running] += 1
                        add_negative(running, x0)
                        refit(running)
                        chain.coverage[0] = coverage()
                        extend()
                        inside2 = membership(x2)
                state, x, phi, psi, inside = next_state, x2, phi2, psi2, inside2
                if stop:
                    break
            next_q, choice = 0.0, -1
            if not done:
                choice = choose(phi, available(inside))
                next_q = dot(top_w[choice], phi)
            top_alpha = smdp_update_plain(top_w, trace, sigma_top, top_alpha, first, phi0, ret, discount, next_q,
                                          choice, phi, done, cfg.lam)
            if done or t >= env.max_steps:
                break
        returns.append(total)
        steps.append(t)
        n_trained.append(int(np.sum(chain.status == TRAINED)))
        covered.append(float(chain.coverage[0]))
    return {
        "returns": np.array(returns),
        "steps": np.array(steps, dtype=np.int64),
        "n_trained": np.array(n_trained, dtype=np.int64),
        "coverage": np.array(covered),
        "actions": actions,
        "chain": chain,
        "top_weights": top_w,
    }


def scl_rollout_plain(agent: SkillChaining, env: World, start: np.ndarray, rng: np.random.Generator, *,
                      noise: bool = False, max_steps: int | None = None) -> tuple[Trajectory, np.ndarray]:
    """Plain reference of :meth:`SkillChaining.rollout` (:func:`~datlan.agents.scl.scl_greedy_rollout`,
    the chain frozen), run step by step to its end: the trajectory and the running choice of each step."""
    cap = env.max_steps if max_steps is None else int(max_steps)
    chain, top_w, n_actions = agent.chain_, agent.top_weights_, env.n_actions
    clf_coef = agent.clf_coefficients_

    def inside(state):
        logits = rows_dot(chain.clf_weights, kernel_features(clf_coef, env.scale(state)))  # (O,)
        return (logits > 0.0) & (chain.status == TRAINED)

    def pick(q):
        ties = np.flatnonzero(q == q.max())
        return int(ties[0]) if len(ties) == 1 else int(ties[rng.integers(0, len(ties))])

    state = np.asarray(start, dtype=np.float64)
    states, actions, rewards, choices = [state], [], [], []
    done = False
    while len(actions) < cap and not done:
        here = inside(state)
        avail = list(range(n_actions)) + [n_actions + o for o in range(len(here))
                                          if here[o] and (chain.target[o] < 0 or not here[chain.target[o]])]
        choice = avail[pick(rows_dot(top_w[avail], features(agent.top_basis_, env.scale(state))))]
        running, duration = choice - n_actions, 0
        while True:
            if running < 0:
                action = choice
            else:
                action = pick(rows_dot(chain.weights[running], features(agent.option_basis_, env.scale(state))))
            state, reward, done = env.step(state, action, rng, noise)
            states.append(state)
            actions.append(action)
            rewards.append(reward)
            choices.append(choice)
            duration += 1
            if done or len(actions) >= cap or running < 0 or duration >= agent.config.option_timeout:
                break
            target = chain.target[running]
            if target >= 0 and inside(state)[target]:  # reached: the next state is in I_target
                break
    trajectory = Trajectory(np.array(states).reshape(len(states), -1), np.array(actions, dtype=np.int64),
                            np.array(rewards, dtype=np.float64), bool(done))
    return trajectory, np.array(choices, dtype=np.int64)
