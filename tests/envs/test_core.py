"""The numba side of the worlds agrees with the plain numpy worlds, draw for draw."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import COMBAT_NAMES, FOURROOM_NAMES, world
from datlan.envs import env_outcomes, env_reset, env_scale, env_state_index, env_step
from datlan.rng import make_rng


def some_states(env, rng, n=60):
    if env.discrete:
        states = env.all_states()
        return states[rng.choice(len(states), size=min(n, len(states)), replace=False)]
    low, high = env.state_low, env.state_high
    states = low + (high - low) * rng.random((n, env.state_dim))
    hp_dims = [2] + [3 + 3 * i + 2 for i in range(env.n_enemies)]
    states[:, hp_dims] = np.round(states[:, hp_dims])  # hit points are whole
    return states


@pytest.mark.parametrize("name", FOURROOM_NAMES + COMBAT_NAMES)
@pytest.mark.parametrize("noise", [True, False])
@settings(max_examples=3, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_env_step_agrees_with_plain_step(name, noise, seed):
    """On every drawn seed (states and draws): the same outcomes and the same draws."""
    env = world(name)
    states = some_states(env, make_rng(seed, "states", name))
    fast_rng, plain_rng = make_rng(seed, "step"), make_rng(seed, "step")
    out = np.empty(env.state_dim)
    for state in states:
        for action in range(env.n_actions):
            reward, done = env_step(env.params, state, action, fast_rng, noise, out)
            plain_next, plain_reward, plain_done = env.step(state, action, plain_rng, noise)
            assert np.array_equal(out, plain_next)
            assert reward == plain_reward and done == plain_done
    assert fast_rng.bit_generator.state == plain_rng.bit_generator.state


@pytest.mark.parametrize("name", ["classic", "env5", "game3"])
@settings(max_examples=3, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_reset_scale_and_index_agree_with_plain(name, seed):
    env = world(name)
    fast_rng, plain_rng = make_rng(seed), make_rng(seed)
    state = np.empty(env.state_dim)
    x = np.empty(env.n_features_in)
    for _ in range(50):
        env_reset(env.params, fast_rng, state)
        plain = env.reset(plain_rng)
        assert np.array_equal(state, plain)
        env_scale(env.params, state, x)
        assert np.array_equal(x, env.scale(plain))
        index = env_state_index(env.params, state)
        assert index == (env.state_index(plain) if env.discrete else -1)
    assert fast_rng.bit_generator.state == plain_rng.bit_generator.state


@pytest.mark.parametrize("name", ["env1", "game5"])
def test_env_outcomes_tries_every_action_in_order(name):
    env = world(name)
    states = some_states(env, make_rng(4), n=7)
    n, a, d = len(states), env.n_actions, env.state_dim
    nxt, rew, done = np.empty((n, a, d)), np.empty((n, a)), np.empty((n, a), dtype=np.bool_)
    env_outcomes(env.params, states, make_rng(5), True, nxt, rew, done)
    rng = make_rng(5)
    for i, state in enumerate(states):
        for action in range(a):
            s2, r, t = env.outcome(state, action, rng)
            assert np.array_equal(nxt[i, action], s2) and rew[i, action] == r and done[i, action] == t
