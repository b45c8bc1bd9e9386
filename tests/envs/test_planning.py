"""Exact planning and the representability of Q* (datlan/envs/planning.py): known answers on
classic (docs/diagnosis_fourroom.md, experiment 1), an analytic corridor, turn counting."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import world
from datlan.envs import make_env
from datlan.envs.layout import shortest_path_lengths
from datlan.envs.planning import (
    fit_reach,
    goal_indices,
    greedy_rollout_steps,
    optimal_mean_steps,
    shortest_steps,
    transition_model,
    valid_indices,
    value_iteration,
)

GAMMA = 0.99  # conf/agent/sarsa.yaml: gamma
CORRIDOR = "######\n#...G#\n######"  # starts (1,1) (1,2) (1,3), goal (1,4)


def _corridor(**fields):
    return make_env({"kind": "fourroom", "name": "corridor", "layout": CORRIDOR, **fields})


def test_classic_optimal_path_known_answers():
    env = world("classic")
    steps = shortest_steps(env)
    assert len(steps) == 103 and steps.max() == 14 and steps.min() == 1
    assert optimal_mean_steps(env) == pytest.approx(782 / 103)  # 7.59
    assert round(optimal_mean_steps(env), 2) == 7.59


def test_classic_order5_fit_reaches_every_start():
    fit = fit_reach(world("classic"), 5, GAMMA)
    assert fit.n_starts == 103 and fit.n_reached == 103 and fit.reach == 1.0
    assert fit.greedy_optimal == 1.0
    assert fit.mean_steps == pytest.approx(optimal_mean_steps(world("classic")))
    assert fit.kind == "full" and fit.order == 5
    assert 0.0 < fit.rmse < 10.0  # an approximation, not an interpolation (36 features, 103 cells)


def test_classic_order3_fit_is_worse():
    fit = fit_reach(world("classic"), 3, GAMMA)
    assert fit.reach < 1.0 and fit.greedy_optimal < 1.0
    assert fit.rmse > fit_reach(world("classic"), 5, GAMMA).rmse


def test_corridor_q_star_is_analytic():
    env = _corridor()
    q = value_iteration(env, GAMMA)
    idx = [env.state_index(np.array([1.0, c])) for c in (1, 2, 3)]
    north, south, west, east = range(4)

    def v(d):  # value d moves from the goal: d - 1 steps of -1, then -1 + 1000
        return -(1 - GAMMA ** (d - 1)) / (1 - GAMMA) + GAMMA ** (d - 1) * 999.0

    for i, d in zip(idx, (3, 2, 1)):
        assert q[i, east] == pytest.approx(v(d), rel=1e-12)
        assert q[i].max() == q[i, east]
        for bump in (north, south):
            assert q[i, bump] == pytest.approx(-10 + GAMMA * v(d), rel=1e-12)
    assert q[idx[0], west] == pytest.approx(-10 + GAMMA * v(3), rel=1e-12)
    assert q[idx[1], west] == pytest.approx(-1 + GAMMA * v(3), rel=1e-12)
    assert np.all(q[goal_indices(env)] == 0.0)


def test_corridor_model_and_steps():
    env = _corridor()
    next_index, reward, done = transition_model(env)
    assert next_index.shape == reward.shape == done.shape == (env.n_states, 4)
    s13 = env.state_index(np.array([1.0, 3.0]))
    assert next_index[s13, 3] == env.state_index(np.array([1.0, 4.0]))
    assert reward[s13, 3] == 999.0 and done[s13, 3]
    assert reward[s13, 0] == -10.0 and next_index[s13, 0] == s13 and not done[s13, 0]
    assert shortest_steps(env).tolist() == [3, 2, 1]
    assert optimal_mean_steps(env) == 2.0
    assert optimal_mean_steps(env, np.array([[1.0, 1.0]])) == 3.0
    fit = fit_reach(env, 1, GAMMA)
    assert fit.reach == 1.0 and fit.mean_steps == 2.0


def test_oriented_corridor_counts_turns():
    """Facing east: 3 forward; facing west: 3 backward; north or south: one turn, then 3."""
    env = _corridor(oriented=True)
    starts = np.array([[1.0, 1.0, h] for h in range(4)])  # heading 0-3 = N, E, S, W
    assert shortest_steps(env, starts).tolist() == [4, 3, 4, 3]
    assert len(goal_indices(env)) == 4


@pytest.mark.parametrize("name", ["classic", "env1", "env3"])
def test_unoriented_steps_agree_with_layout_bfs(name):
    env = world(name)
    bfs = shortest_path_lengths(env.layout)
    expect = [bfs[int(r), int(c)] for r, c in env.start_states]
    assert shortest_steps(env).tolist() == expect


@pytest.mark.parametrize("name", ["classic", "env5"])
def test_transition_model_is_the_worlds_step(name):
    env = world(name)
    next_index, reward, done = transition_model(env)
    rng = np.random.default_rng(0)
    states = env.all_states()
    for k in rng.choice(len(states), 40, replace=False):
        s = states[k]
        if (int(s[0]), int(s[1])) == env.layout.goal:
            continue
        for a in range(env.n_actions):
            nxt, r, d = env.step(s, a)
            i = env.state_index(s)
            assert (next_index[i, a], reward[i, a], done[i, a]) == (env.state_index(nxt), r, d)
    invalid = np.setdiff1d(np.arange(env.n_states), valid_indices(env))
    assert np.all(next_index[invalid] == invalid[:, None]) and done[invalid].all()


def test_q_star_greedy_walks_the_shortest_path():
    env = world("env5")
    next_index, _, done = transition_model(env)
    q = value_iteration(env, GAMMA)
    starts = np.array([env.state_index(s) for s in env.start_states])
    steps = greedy_rollout_steps(next_index, done, q.argmax(axis=1), starts)
    assert np.array_equal(steps, shortest_steps(env))


def test_rollout_detects_loops():
    next_index = np.array([[1], [0], [2]])
    done = np.array([[False], [False], [True]])
    assert greedy_rollout_steps(next_index, done, np.zeros(3, dtype=np.int64), np.array([0, 2])).tolist() == [-1, 1]


def test_errors_name_the_problem():
    with pytest.raises(ValueError, match="gamma"):
        value_iteration(_corridor(), 1.0)
    with pytest.raises(ValueError, match="discrete"):
        transition_model(world("game1"))
