"""Four Room dynamics and rewards (docs/method.md, Four Room)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import world
from datlan.envs import FourRoomConfig, FourRoom, shortest_path_lengths
from datlan.rng import make_rng

NORTH, SOUTH, WEST, EAST = range(4)
FORWARD, BACKWARD, LEFT, RIGHT = range(4)


def test_move_into_wall_leaves_state_and_costs_ten():
    env = world("classic")
    state = np.array([1.0, 1.0])  # top-left corner: walls north and west
    for action in (NORTH, WEST):
        next_state, reward, done = env.step(state, action)
        assert next_state.tolist() == [1.0, 1.0]
        assert reward == -10.0 and not done
    next_state, reward, done = env.step(state, SOUTH)
    assert next_state.tolist() == [2.0, 1.0] and reward == -1.0 and not done


def test_wall_free_episode_of_n_steps_returns_1000_minus_n():
    """Follow breadth-first shortest paths from every start: return = 1000 - steps."""
    env = world("classic")
    dist = shortest_path_lengths(env.layout)
    moves = np.array([[-1, 0], [1, 0], [0, -1], [0, 1]])
    for start in env.start_states:
        state, total, done, n = start, 0.0, False, 0
        while not done:
            row, col = state.astype(int)
            action = next(
                a for a, (dr, dc) in enumerate(moves) if dist[row + dr, col + dc] == dist[row, col] - 1
                and not env.layout.walls[row + dr, col + dc]
            )
            state, reward, done = env.step(state, action)
            total += reward
            n += 1
        assert n == dist[int(start[0]), int(start[1])]
        assert total == 1000.0 - n


def test_goal_bonus_alternative_of_the_paper_text():
    env = world("classic", "goal_bonus=100")
    _, reward, done = env.step(np.array([8.0, 9.0]), NORTH)  # (8, 9) -> goal (7, 9)
    assert done and reward == 99.0


def test_oriented_agent_turns_and_moves_along_its_heading():
    env = world("env5")
    assert env.action_names == ("forward", "backward", "turn_left", "turn_right")
    state = np.array([3.0, 3.0, 0.0])  # facing north, free cells on all four sides
    assert env.step(state, LEFT)[0].tolist() == [3.0, 3.0, 3.0]  # west
    assert env.step(state, RIGHT)[0].tolist() == [3.0, 3.0, 1.0]  # east
    assert env.step(state, LEFT)[1] == -1.0
    expected = {0: [2.0, 3.0], 1: [3.0, 4.0], 2: [4.0, 3.0], 3: [3.0, 2.0]}
    for heading, cell in expected.items():
        s = np.array([3.0, 3.0, heading])
        assert env.step(s, FORWARD)[0].tolist() == cell + [heading]
        back = env.step(s, BACKWARD)[0][:2]
        assert (back - 3.0).tolist() == (3.0 - np.array(cell)).tolist()
    corner = np.array([1.0, 1.0, 0.0])
    next_state, reward, _ = env.step(corner, FORWARD)
    assert next_state.tolist() == corner.tolist() and reward == -10.0


def test_oriented_start_states_cover_every_cell_and_heading():
    env = world("env5")
    assert env.state_dim == 3 and env.feature_mask.all()
    assert len(env.start_states) == 4 * len(env.layout.start_cells())
    assert set(env.start_states[:, 2]) == {0.0, 1.0, 2.0, 3.0}


@pytest.mark.parametrize("name", ["classic", "env5"])
def test_state_index_round_trip(name):
    env = world(name)
    states = env.all_states()
    index = np.array([env.state_index(s) for s in states])
    assert len(set(index.tolist())) == len(states)
    assert index.min() >= 0 and index.max() < env.n_states
    assert all(np.array_equal(env.index_state(i), s) for i, s in zip(index, states))


def test_reset_is_uniform_over_free_non_goal_cells():
    env = world("classic")
    rng = make_rng(0, "test")
    starts = np.array([env.reset(rng) for _ in range(20_000)])
    cells, counts = np.unique(starts, axis=0, return_counts=True)
    assert len(cells) == 103
    assert not any((cells == np.array(env.layout.goal)).all(axis=1))
    # each cell ~ Binomial(20000, 1/103): mean 194, sd 13.9
    assert counts.min() > 194 - 5 * 14 and counts.max() < 194 + 5 * 14


def test_eval_starts_subset_is_spread_and_fixed():
    env = world("env1", "n_eval_starts=10")
    assert env.eval_starts.shape == (10, 2)
    assert np.array_equal(env.eval_starts[0], env.start_states[0])
    assert np.array_equal(env.eval_starts[-1], env.start_states[-1])
    assert len(world("env1").eval_starts) == len(world("env1").start_states)


def test_scale_maps_free_cells_to_unit_square():
    env = world("env4")
    x = env.scale(env.all_states())
    assert x.min() == 0.0 and x.max() == 1.0 and x.shape == (len(env.layout.free_cells()), 2)
    assert env.layout.shape != world("env1").layout.shape  # another state range than the source


def test_outcome_checks_its_arguments():
    env = world("classic")
    rng = make_rng(0)
    with pytest.raises(ValueError, match="shape"):
        env.outcome(np.zeros(3), 0, rng)
    with pytest.raises(ValueError, match="outside"):
        env.outcome(np.array([20.0, 1.0]), 0, rng)
    with pytest.raises(ValueError, match="action"):
        env.outcome(np.array([1.0, 1.0]), 4, rng)
    assert env.outcome(np.array([1.0, 1.0]), SOUTH, rng)[0].tolist() == [2.0, 1.0]


def test_config_rejects_bad_values():
    with pytest.raises(ValueError, match="max_steps"):
        FourRoomConfig(name="x", layout="###\n#G#\n###", max_steps=0)
    with pytest.raises(ValueError, match="n_eval_starts"):
        FourRoomConfig(name="x", layout="###\n#G#\n###", n_eval_starts=-1)


def test_hand_made_corridor():
    env = FourRoom(FourRoomConfig(name="corridor", layout="#####\n#..G#\n#####"))
    assert env.start_states.tolist() == [[1.0, 1.0], [1.0, 2.0]]
    assert env.step(np.array([1.0, 2.0]), EAST)[1:] == (999.0, True)
    assert env.feature_mask.tolist() == [False, True]  # one row only: the row is constant
    assert env.scale(np.array([1.0, 2.0])).tolist() == [0.5]


@settings(max_examples=200, deadline=None)
@given(name=st.sampled_from(["classic", "env3", "env5"]), index=st.integers(0, 10**6), action=st.integers(0, 3))
def test_every_move_lands_on_a_free_cell_with_a_spec_reward(name, index, action):
    env = world(name)
    states = env.start_states  # every valid state but the goal, which is terminal
    state = states[index % len(states)]
    next_state, reward, done = env.step(state, action)
    assert not env.layout.walls[int(next_state[0]), int(next_state[1])]
    assert np.abs(next_state[:2] - state[:2]).sum() <= 1
    assert reward in (-1.0, -10.0, 999.0)
    assert done == (reward == 999.0) == (tuple(next_state[:2].astype(int)) == env.layout.goal)
    assert (reward == -10.0) == np.array_equal(next_state, state)
