"""Combat dynamics, hit probability, rewards and termination (docs/method.md, Combat)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import world
from datlan.envs import Combat, CombatConfig, env_step
from datlan.rng import make_rng


def game(**fields) -> Combat:
    return Combat(CombatConfig(**{"name": "test", "enemies": ((3.0, 10.0),), **fields}))


def at(env: Combat, x: float, y: float, hp: float | None = None, enemy_hp=None) -> np.ndarray:
    state = env.start_states[0].copy()
    state[:3] = [x, y, env.config.agent_hp if hp is None else hp]
    for i, value in enumerate(enemy_hp or []):
        state[3 + 3 * i + 2] = value
    return state


def test_state_actions_and_mask_of_the_paper_games():
    env = world("game5")
    assert env.n_actions == 7
    assert env.action_names == ("move_0", "move_1", "move_2", "fire_0", "fire_1", "fire_2", "retreat")
    assert env.state_dim == 3 + 3 * 3 + 2
    assert env.start_states[0].tolist() == [3, 3, 10, 4, 8, 3, 10, 10, 3, 10, 3, 3, 4, 3]
    # enemy positions and weapon ranges are constant within a game: not fed to the learner
    fed = [n for n, keep in zip(env.state_names, env.feature_mask) if keep]
    assert fed == ["x", "y", "hp", "enemy0_hp", "enemy1_hp", "enemy2_hp"]
    assert [world(f"game{k}").n_enemies for k in range(1, 7)] == [1, 1, 2, 2, 3, 3]


def test_agent_hit_rate_is_0_7():
    """Fire from inside the agent's range but outside the enemy's: only the agent's shot draws."""
    env = game()
    state = at(env, 3.0, 6.5)  # 3.5 from the enemy: agent range 4, enemy range 3
    rng = make_rng(0, "hits")
    n = 20_000
    hits = sum(env.step(state, 1, rng, noise=False)[0][5] == 2.0 for _ in range(n))
    # Binomial(n, 0.7): sd = sqrt(0.21 / n) = 0.0032; 5 sd
    assert abs(hits / n - 0.7) < 5 * np.sqrt(0.21 / n)


def test_enemy_hit_rate_is_0_7():
    env = game(hit_prob=0.7)
    state = at(env, 3.0, 8.0)  # 2 from the enemy: it fires
    rng = make_rng(1, "hits")
    n = 20_000
    taken = sum(env.step(state, 2, rng, noise=False)[0][2] < state[2] for _ in range(n))  # retreat
    assert abs(taken / n - 0.7) < 5 * np.sqrt(0.21 / n)


def test_move_and_retreat_are_unit_steps():
    env = game()
    s, r, done = env.step(at(env, 3.0, 3.0), 0, None, noise=False)  # toward (3, 10), out of range
    assert s[:2].tolist() == [3.0, 4.0] and r == -1.0 and not done
    s, _, _ = env.step(at(env, 7.0, 6.0), 2, None, noise=False)  # retreat toward (3, 3)
    assert np.allclose(s[:2], [7.0 - 0.8, 6.0 - 0.6])
    s, _, _ = env.step(at(env, 3.0, 3.5), 2, None, noise=False)  # closer than a step: lands on (3, 3)
    assert s[:2].tolist() == [3.0, 3.0]


def test_old_rules_fire_out_of_range_or_at_a_dead_enemy_does_nothing_and_draws_nothing():
    env = game(fire_out_of_range="stay", dead_target="keep", enemies=((3.0, 10.0), (5.0, 3.0)))
    rng = make_rng(2)
    before = rng.bit_generator.state
    start = at(env, 3.0, 3.0, enemy_hp=[3.0, 0.0])
    s, r, done = env.step(start, 2, rng, noise=False)  # fire_0: enemy 0 is 7 away
    assert np.array_equal(s, start) and r == -1.0 and not done
    s, r, done = env.step(start, 3, rng, noise=False)  # fire_1: enemy 1 is 2 away but dead
    assert np.array_equal(s, start) and r == -1.0 and not done
    assert rng.bit_generator.state == before
    s, _, _ = env.step(start, 1, rng, noise=False)  # move_1 walks toward the dead enemy
    assert s[:2].tolist() == [4.0, 3.0]


def test_fire_out_of_range_approaches_like_a_move_and_draws_nothing():
    env = game()  # default fire_out_of_range: approach
    rng = make_rng(2)
    before = rng.bit_generator.state
    start = at(env, 3.0, 3.0)  # the enemy at (3, 10) is 7 away, beyond the range 4
    s, r, done = env.step(start, 1, rng, noise=False)
    assert s.tolist() == env.step(start, 0, rng, noise=False)[0].tolist()  # the same as move_0
    assert s[:2].tolist() == [3.0, 4.0] and s[5] == 3.0 and r == -1.0 and not done
    assert rng.bit_generator.state == before
    s, _, _ = env.step(at(env, 3.0, 6.0), 1, make_rng(2), noise=False)  # exactly 4 away: it fires
    assert s[:2].tolist() == [3.0, 6.0]


def test_move_and_fire_at_a_dead_enemy_act_on_the_nearest_living_one():
    # default dead_target: nearest; certain hits, and enemies that never fire back
    env = game(hit_prob=1.0, enemy_range=0.0, enemies=((3.0, 10.0), (6.0, 3.0), (3.0, 6.0)))
    state = at(env, 3.0, 3.0, enemy_hp=[0.0, 3.0, 3.0])  # enemy 0 dead; 1 and 2 both 3 away
    s, r, _ = env.step(state, 0, make_rng(3), noise=False)  # move_0: toward enemy 1 (tie: lower index)
    assert s[:2].tolist() == [4.0, 3.0] and r == -1.0
    s, r, _ = env.step(state, 3, make_rng(3), noise=False)  # fire_0: shoots enemy 1
    assert s[[5, 8, 11]].tolist() == [0.0, 2.0, 3.0] and s[:2].tolist() == [3.0, 3.0]
    state[8] = 0.0  # enemy 1 dead too: enemy 2 at (3, 6) is the nearest living one
    s, _, _ = env.step(state, 4, make_rng(3), noise=False)  # fire_1
    assert s[[5, 8, 11]].tolist() == [0.0, 0.0, 2.0]
    s, _, _ = env.step(state, 1, make_rng(3), noise=False)  # move_1
    assert s[:2].tolist() == [3.0, 4.0]
    far = at(env, 13.0, 13.0, enemy_hp=[0.0, 0.0, 3.0])  # nearest living is out of range
    s, _, _ = game(enemies=env.config.enemies, fire_out_of_range="stay").step(far, 3, make_rng(3), noise=False)
    assert s.tolist() == far.tolist()
    s, _, _ = env.step(far, 3, make_rng(3), noise=False)  # approach: a step toward enemy 2 at (3, 6)
    assert np.allclose(s[:2], [13.0, 13.0] + np.array([-10.0, -7.0]) / np.hypot(10.0, 7.0))


def test_wasted_fire_reward_is_added_only_when_a_fire_does_nothing():
    env = game(fire_out_of_range="stay", wasted_fire_reward=-9.0, hit_prob=1.0)
    assert env.step(at(env, 3.0, 3.0), 1, make_rng(4), noise=False)[1] == -1.0 - 9.0  # out of range
    assert env.step(at(env, 3.0, 3.0), 0, make_rng(4), noise=False)[1] == -1.0  # a move
    assert env.step(at(env, 3.0, 6.5), 1, make_rng(4), noise=False)[1] == 10.0 - 1.0  # a hit
    approach = game(wasted_fire_reward=-9.0)  # approaching is not a wasted fire
    assert approach.step(at(approach, 3.0, 3.0), 1, make_rng(4), noise=False)[1] == -1.0


@pytest.mark.parametrize("fire_out_of_range", ["stay", "approach"])
@pytest.mark.parametrize("dead_target", ["keep", "nearest"])
@settings(max_examples=3, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_every_rule_agrees_with_the_numba_side_draw_for_draw(fire_out_of_range, dead_target, seed):
    """On every drawn seed (states and draws)."""
    env = world("game6", f"fire_out_of_range={fire_out_of_range}", f"dead_target={dead_target}",
                "wasted_fire_reward=-2.5")
    rng = make_rng(seed, "states")
    states = env.state_low + (env.state_high - env.state_low) * rng.random((80, env.state_dim))
    hp = [2, 5, 8, 11]
    states[:, hp] = rng.integers(0, 4, size=(80, 4))  # whole hit points, many dead enemies
    states[:, 2] += 1.0  # the agent lives
    fast_rng, plain_rng = make_rng(seed, "step"), make_rng(seed, "step")
    out = np.empty(env.state_dim)
    for state in states:
        for action in range(env.n_actions):
            for noise in (True, False):
                reward, done = env_step(env.params, state, action, fast_rng, noise, out)
                plain_next, plain_reward, plain_done = env.step(state, action, plain_rng, noise)
                assert np.array_equal(out, plain_next) and reward == plain_reward and done == plain_done
    assert fast_rng.bit_generator.state == plain_rng.bit_generator.state


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_with_the_default_rules_a_certain_fire_always_changes_the_state(seed):
    """No fire is a no-op: it hits a living enemy in range or steps toward one (hit_prob 1)."""
    env = Combat(CombatConfig(**{**vars(world("game6").config), "hit_prob": 1.0}))
    rng = np.random.default_rng(seed)
    state = env.state_low + (env.state_high - env.state_low) * rng.random(env.state_dim)
    state[[2, 5, 8, 11]] = [10.0] + rng.integers(0, 4, size=3).tolist()
    if (state[[5, 8, 11]] == 0).all():
        state[5] = 1.0
    for action in range(env.n_enemies, 2 * env.n_enemies):
        next_state, _, _ = env.step(state, action, rng, noise=False)
        assert not np.array_equal(next_state[[0, 1, 5, 8, 11]], state[[0, 1, 5, 8, 11]])


def test_table2_reward_identity_without_damage_taken():
    """Deterministic hits and out-of-reach enemies: an episode of T steps returns 80 + 130 n - T."""
    for k, n in ((1, 1), (3, 2), (5, 3)):
        env = Combat(CombatConfig(**{**vars(world(f"game{k}").config), "hit_prob": 1.0, "enemy_range": 0.0}))
        state, total, steps, done = env.start_states[0], 0.0, 0, False
        rng = make_rng(3)
        for i in range(n):
            while np.hypot(*(env.enemy_pos[i] - state[:2])) > env.config.agent_range:
                state, r, done = env.step(state, i, rng, noise=False)
                total, steps = total + r, steps + 1
            while state[3 + 3 * i + 2] > 0:
                state, r, done = env.step(state, n + i, rng, noise=False)
                total, steps = total + r, steps + 1
        assert done
        assert total == 80 + 130 * n - steps


def test_table2_identity_holds_when_fire_0_alone_wins_the_game():
    """With the default rules fire_0 approaches, shoots, then turns to the nearest living enemy:
    repeated alone it wins every paper game, and an episode of T steps returns 80 + 130 n - T."""
    for k, n in ((1, 1), (2, 1), (3, 2), (4, 2), (5, 3), (6, 3)):
        env = Combat(CombatConfig(**{**vars(world(f"game{k}").config), "hit_prob": 1.0, "enemy_range": 0.0}))
        state, total, steps, done = env.start_states[0], 0.0, 0, False
        rng = make_rng(3)
        while not done:
            state, r, done = env.step(state, n, rng, noise=False)  # fire_0
            total, steps = total + r, steps + 1
            assert steps < env.max_steps
        assert (state[[3 + 3 * i + 2 for i in range(n)]] == 0).all()
        assert total == 80 + 130 * n - steps


def test_rewards_by_hand_for_both_readings():
    rng = make_rng(4)
    # one hit dealt that kills, one taken: table2 = 10 (1 - 1) + 100 + 80 - 1
    env = game(hit_prob=1.0)
    s = at(env, 3.0, 8.0, enemy_hp=[1.0])
    s2, r, done = env.step(s, 1, rng, noise=False)
    assert s2[5] == 0.0 and s2[2] == 10.0 and done  # a dead enemy does not fire
    assert r == 10 * 1 + 100 + 80 - 1
    s2, r, done = env.step(at(env, 3.0, 8.0), 1, rng, noise=False)
    assert s2[5] == 2.0 and s2[2] == 9.0 and not done
    assert r == 10 * (1 - 1) - 1
    # eq9 literal: 10 * sum_i [(dealt_i) - taken + ra - 1], ra = 0 with noise off
    lit = game(hit_prob=1.0, reward="eq9", enemies=((3.0, 10.0), (5.0, 8.0)))
    s = lit.start_states[0].copy()
    s[:2] = [3.0, 8.0]
    _, r, _ = lit.step(s, 2, rng, noise=False)  # fire at enemy 0; both enemies within 3 fire back
    assert r == 10 * ((1 - 2 + 0 - 1) + (0 - 2 + 0 - 1))


def test_reward_noise_is_normal_sigma_one_in_learning_and_off_in_evaluation():
    env = world("game1")
    state = env.start_states[0]
    rng = make_rng(5)
    noisy = np.array([env.step(state, 0, rng, noise=True)[1] for _ in range(20_000)])
    assert abs(noisy.mean() - (-1.0)) < 5 / np.sqrt(20_000)
    assert abs(noisy.std() - 1.0) < 0.03
    assert {env.step(state, 0, rng, noise=False)[1] for _ in range(100)} == {-1.0}


def test_episode_ends_on_victory_or_death():
    env = game(hit_prob=1.0)
    _, _, done = env.step(at(env, 3.0, 8.0, hp=1.0), 2, make_rng(6), noise=False)  # enemy hits: HP 0
    assert done
    state, _, done = env.step(at(env, 3.0, 8.0, hp=1.0, enemy_hp=[1.0]), 1, make_rng(6), noise=False)
    assert done and state[2] == 1.0  # the enemy died before firing: victory


def test_arena_clips_positions():
    env = game(agent_start=(0.0, 0.0), enemies=((0.0, 13.0),))
    state = at(env, 0.0, 12.5)
    s, _, _ = env.step(state, 0, make_rng(7), noise=False)
    assert s[:2].tolist() == [0.0, 13.0]
    assert (s[:2] >= 0).all() and (s[:2] <= 13).all()


@pytest.mark.parametrize(
    "fields, message",
    [({"reward": "paper"}, "reward"), ({"enemies": ()}, "at least one enemy"), ({"hit_prob": 1.5}, "hit_prob"),
     ({"enemies": ((14.0, 1.0),)}, "outside the arena"), ({"max_steps": 0}, "max_steps"),
     ({"fire_out_of_range": "move"}, "fire_out_of_range"), ({"dead_target": "skip"}, "dead_target")],
)
def test_config_rejects_bad_values(fields, message):
    with pytest.raises(ValueError, match=message):
        game(**fields)


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_steps=st.integers(1, 60))
def test_random_play_keeps_the_state_valid(seed, n_steps):
    """Hit points never rise or go below 0, positions stay in the arena, constants stay put."""
    env = world("game6")
    rng = np.random.default_rng(seed)
    state = env.reset(rng)
    constant = ~env.feature_mask
    for _ in range(n_steps):
        next_state, reward, done = env.step(state, int(rng.integers(0, env.n_actions)), rng)
        assert ((next_state >= env.state_low) & (next_state <= env.state_high)).all()
        hp = [2, 5, 8, 11]
        assert (next_state[hp] <= state[hp]).all()
        assert np.array_equal(next_state[constant], state[constant])
        assert np.hypot(*(next_state[:2] - state[:2])) <= env.config.step_length + 1e-12
        if done:
            assert next_state[2] == 0 or (next_state[[5, 8, 11]] == 0).all()
            break
        state = next_state
