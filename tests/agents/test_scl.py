"""SCL (skill chaining): bookkeeping by hand, fast-vs-plain agreement (learning and greedy
rollouts, bit for bit on every drawn seed), chains that form, learning."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from datlan.agents.initiation import InitiationConfig
from datlan.agents.sarsa import SarsaLambda
from datlan.agents.scl import (
    GESTATING,
    GOAL,
    TRAINED,
    UNUSED,
    SclConfig,
    SkillChaining,
    _add_negative,
    _available,
    _extend,
    _harvest,
    _reached,
    new_chain,
    task_success,
)
from datlan.agents.reference import scl_plain, scl_rollout_plain
from datlan.metrics.learning import interactions_to_convergence
from datlan.rng import make_rng

from agent_worlds import world

CONF = Path(__file__).resolve().parents[2] / "conf"
WORLDS = ("classic", "env1", "env2", "env3", "env4", "env5", "game1", "game2", "game3", "game4", "game5", "game6")



def small_chain(max_options=4, positive_window=2, negative_window=2, max_negatives=3, d=1):
    cfg = SclConfig(max_options=max_options, positive_window=positive_window, negative_window=negative_window, max_negatives=max_negatives)
    return new_chain(cfg, n_actions=2, n_option_features=1, n_clf_features=1, d=d)


# ---------------------------------------------------------------------------- config


def test_defaults_equal_conf():
    values = yaml.safe_load((CONF / "agent" / "scl.yaml").read_text())
    assert values.pop("name") == "scl"
    values["initiation"] = InitiationConfig(**values["initiation"])
    assert SclConfig(**values) == SclConfig()


def test_bad_config_names_the_value():
    with pytest.raises(ValueError, match="option_timeout must be >= 1, got 0"):
        SclConfig(option_timeout=0)
    with pytest.raises(ValueError, match=r"coverage must be in \[0, 1\], got 1.5"):
        SclConfig(coverage=1.5)


# ---------------------------------------------------------------------------- bookkeeping by hand


def test_extend_builds_a_chain_until_covered_or_capped():
    chain = small_chain(max_options=3)
    _extend(chain, 1.0)
    assert chain.n_created[0] == 1 and chain.status[0] == GESTATING and chain.target[0] == GOAL
    _extend(chain, 1.0)  # option 0 still gestates: nothing new
    assert chain.n_created[0] == 1
    chain.status[0] = TRAINED
    chain.coverage[0] = 0.4
    _extend(chain, 1.0)
    assert chain.n_created[0] == 2 and chain.target[1] == 0 and chain.status[1] == GESTATING
    chain.status[1] = TRAINED
    chain.coverage[0] = 1.0  # start states covered: chaining stops
    _extend(chain, 1.0)
    assert chain.n_created[0] == 2
    chain.coverage[0] = 0.9  # a refit shrank the coverage: chaining resumes
    _extend(chain, 1.0)
    assert chain.n_created[0] == 3 and chain.target[2] == 1
    chain.status[2] = TRAINED
    chain.coverage[0] = 0.0
    _extend(chain, 1.0)  # the cap
    assert chain.n_created[0] == 3
    assert list(chain.status) == [TRAINED] * 3


def test_harvest_splits_the_trail_into_positive_and_negative_examples():
    chain = small_chain(positive_window=2, negative_window=2, max_negatives=5)
    trail = np.array([[3.0], [4.0], [1.0], [2.0]])  # a ring whose oldest entry is row 2
    _harvest(chain, 0, trail, 2, 4, 2)  # order of visits: 1, 2, 3, 4
    assert chain.n_pos[0] == 2 and chain.positives[0, :2, 0].tolist() == [3.0, 4.0]
    assert chain.n_neg[0] == 2 and chain.negatives[0, :2, 0].tolist() == [1.0, 2.0]
    _harvest(chain, 0, trail, 0, 1, 2)  # a hit one step after the episode began: one positive
    assert chain.n_pos[0] == 3 and chain.positives[0, 2, 0] == 3.0 and chain.n_neg[0] == 2


def test_negative_examples_overwrite_the_oldest():
    chain = small_chain(max_negatives=3)
    for value in (1.0, 2.0, 3.0, 4.0):
        _add_negative(chain, 1, np.array([value]))
    assert chain.n_neg[1] == 3
    assert sorted(chain.negatives[1, :, 0].tolist()) == [2.0, 3.0, 4.0]


def test_reached_and_available_follow_the_chain():
    chain = small_chain(max_options=3)
    chain.status[:] = [TRAINED, TRAINED, UNUSED]
    chain.target[:] = [GOAL, 0, GOAL]
    inside = np.array([True, True, False])
    # option 1's target is I_0: reached there, not when the episode ended elsewhere
    assert _reached(chain, 1, False, False, inside)
    assert not _reached(chain, 1, False, True, inside)
    assert _reached(chain, 0, True, True, inside) and not _reached(chain, 0, False, False, inside)
    avail = np.empty(5, dtype=np.int64)
    # in I_0 and I_1, option 1 is not offered: its target already holds
    assert avail[: _available(chain, inside, 2, avail)].tolist() == [0, 1, 2]
    assert avail[: _available(chain, np.array([False, True, False]), 2, avail)].tolist() == [0, 1, 3]


def test_task_success_is_the_goal_or_victory():
    combat = world("game1")
    victory = combat.start_states[0].copy()
    victory[5] = 0.0  # the enemy's HP
    death = combat.start_states[0].copy()
    death[2] = 0.0
    assert task_success(combat.params, victory, True)
    assert not task_success(combat.params, death, True)
    assert not task_success(combat.params, victory, False)
    room = world("classic")
    assert task_success(room.params, room.start_states[0], True)


# ---------------------------------------------------------------------------- fast vs plain


# classic's episode cap cut to 300 steps so that the plain reference stays quick. Kernel and
# reference sum every dot product left to right (datlan.agents.reference): bit for bit on every
# drawn seed, where BLAS-summed references once flipped near-ties of option values.
@pytest.mark.parametrize("name, overrides, n_episodes", [("classic", ("max_steps=300",), 13), ("game1", (), 40)])
@settings(max_examples=2, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_fast_kernel_equals_plain_reference_bit_for_bit(name, overrides, n_episodes, seed):
    env = world(name, *overrides)
    agent = SkillChaining()
    fast_rng, plain_rng = make_rng(seed, "scl", name), make_rng(seed, "scl", name)
    curve = agent.learn(env, n_episodes, fast_rng)
    plain = scl_plain(env, SclConfig(), n_episodes, plain_rng)
    assert np.array_equal(curve.steps, plain["steps"]) and np.array_equal(curve.returns, plain["returns"])
    assert np.array_equal(agent.n_trained_, plain["n_trained"]) and np.array_equal(agent.coverage_, plain["coverage"])
    for field in ("status", "failures", "weights", "clf_weights", "alpha", "n_pos", "n_neg"):
        assert np.array_equal(getattr(agent.chain_, field), getattr(plain["chain"], field)), field
    assert np.array_equal(agent.top_weights_, plain["top_weights"])
    assert fast_rng.bit_generator.state == plain_rng.bit_generator.state

    # greedy rollouts of the learned chain, step by step against the kernel
    fast_rng, plain_rng = make_rng(seed, "eval"), make_rng(seed, "eval")
    for start in env.eval_starts[:: max(1, len(env.eval_starts) // 4)]:
        fast = agent.rollout(env, start, fast_rng, max_steps=300, closed_form=False)
        ref, _ = scl_rollout_plain(agent, env, start, plain_rng, max_steps=300)
        assert fast.done == ref.done and np.array_equal(fast.actions, ref.actions)
        assert np.array_equal(fast.states, ref.states) and np.array_equal(fast.rewards, ref.rewards)
    assert fast_rng.bit_generator.state == plain_rng.bit_generator.state


# The engine's chain mode with other settings: no intra-option value learning (its branch of the
# loop), a short timeout (failures and refits: seed 0 has four).
@settings(max_examples=2, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_chain_mode_without_intra_option_learning_equals_plain_reference(seed):
    env = world("game1")
    config = SclConfig(intra_option=False, option_timeout=10)
    agent = SkillChaining(config)
    fast_rng, plain_rng = make_rng(seed, "scl", "game1"), make_rng(seed, "scl", "game1")
    curve = agent.learn(env, 30, fast_rng)
    plain = scl_plain(env, config, 30, plain_rng)
    assert np.array_equal(curve.steps, plain["steps"]) and np.array_equal(curve.returns, plain["returns"])
    for field in ("status", "failures", "weights", "clf_weights", "alpha", "n_pos", "n_neg"):
        assert np.array_equal(getattr(agent.chain_, field), getattr(plain["chain"], field)), field
    assert np.array_equal(agent.top_weights_, plain["top_weights"])
    assert fast_rng.bit_generator.state == plain_rng.bit_generator.state


def test_the_compared_runs_train_options():
    """The comparison above covers trained options: seed 0 trains one within its episodes."""
    for name, overrides, n_episodes in (("classic", ("max_steps=300",), 13), ("game1", (), 40)):
        agent = SkillChaining()
        agent.learn(world(name, *overrides), n_episodes, make_rng(0, "scl", name))
        assert agent.n_trained_.max() >= 1, name
    agent = SkillChaining(SclConfig(intra_option=False, option_timeout=10))
    agent.learn(world("game1"), 30, make_rng(0, "scl", "game1"))
    assert agent.n_trained_.max() >= 1 and agent.chain_.failures.sum() >= 1


def test_rollout_of_a_trained_option_equals_plain_reference_with_ties():
    """Option 0 trained everywhere, its values and the top level's all tied: every choice draws."""
    env = world("classic")
    agent = trained_everywhere(env)
    fast_rng, plain_rng = make_rng(5, "eval"), make_rng(5, "eval")
    for start in env.eval_starts[::10]:
        fast = agent.rollout(env, start, fast_rng, max_steps=200, closed_form=False)
        ref, choices = scl_rollout_plain(agent, env, start, plain_rng, max_steps=200)
        assert (choices >= env.n_actions).any() or len(choices) < 5  # the option ran somewhere
        assert np.array_equal(fast.actions, ref.actions) and np.array_equal(fast.states, ref.states)
    assert fast_rng.bit_generator.state == plain_rng.bit_generator.state


# ---------------------------------------------------------------------------- closed-form evaluation


def rollouts(agent, env, starts, seed, cap):
    """Closed-form and full greedy episodes from ``starts`` (one generator each, as an
    evaluation runs them): asserts they agree and returns where each closed form began."""
    fast_rng, full_rng = make_rng(seed, "eval"), make_rng(seed, "eval")
    began = []
    for start in starts:
        runs = []
        for rng, closed_form in ((fast_rng, True), (full_rng, False)):
            states, actions = np.empty((cap + 1, env.state_dim)), np.empty(cap, dtype=np.int64)
            rewards, choices = np.empty(cap), np.empty(cap, dtype=np.int64)
            n, done, closed_from = agent.greedy_episode(env, start, rng, False, cap, closed_form,
                                                        states, actions, rewards, choices)
            runs.append(((n, done), states[: n + 1], actions[:n], rewards[:n], choices[:n], closed_from))
        fast, full = runs
        assert fast[0] == full[0] and full[-1] == -1
        for a, b in zip(fast[1:5], full[1:5]):
            assert np.array_equal(a, b)
        began.append(fast[-1])
    assert fast_rng.bit_generator.state == full_rng.bit_generator.state
    return np.array(began)


def trained_everywhere(env, config=SclConfig()):
    """An agent whose option 0 (target: the goal) is trained and may start anywhere."""
    agent = SkillChaining(config)
    agent._setup(env)
    agent.chain_.status[0] = TRAINED
    agent.chain_.n_created[0] = 1
    agent.chain_.clf_weights[0, 0] = 1.0  # feature 0 is the constant: logit 1 everywhere
    return agent


def test_closed_form_of_an_option_that_bumps_a_wall_until_its_timeout():
    """Option 0 chosen everywhere, its policy 'north': from a start ``d`` cells below a wall it
    walks up and bumps the wall until its timeout; the next two decisions are at the wall cell,
    so the closed form starts at the third, step ``2 * timeout`` (``timeout`` when ``d = 0``)."""
    env = world("classic")
    config = SclConfig(option_timeout=30)
    agent = trained_everywhere(env, config)
    constant = np.flatnonzero((agent.top_basis_.coefficients_ == 0).all(axis=1))[0]
    option_constant = np.flatnonzero((agent.option_basis_.coefficients_ == 0).all(axis=1))[0]
    agent.top_weights_[env.n_actions, constant] = 100.0
    agent.chain_.weights[0, 0, option_constant] = 1.0  # north, untied
    walls, goal = env.params.walls, tuple(env.params.goal)
    starts, expected = [], []
    for start in env.eval_starts:
        row, col = int(start[0]), int(start[1])
        d = 0
        while not walls[row - d - 1, col] and (row - d - 1, col) != goal:
            d += 1
        if (row - d - 1, col) != goal and d < config.option_timeout:
            starts.append(start)
            expected.append(2 * config.option_timeout if d > 0 else config.option_timeout)
    assert len(starts) > 20
    np.testing.assert_array_equal(rollouts(agent, env, starts, 0, 400), expected)


def test_closed_form_equals_the_full_run_for_random_and_tied_policies():
    env = world("classic")
    rng = np.random.default_rng(0)
    closed = 0
    for trial in range(6):
        agent = trained_everywhere(env, SclConfig(option_timeout=(5, 100)[trial % 2]))
        agent.top_weights_[:] = rng.normal(size=agent.top_weights_.shape)
        agent.chain_.weights[:] = rng.normal(size=agent.chain_.weights.shape)
        if trial >= 4:
            agent.chain_.weights[0, 1] = agent.chain_.weights[0, 0]  # the option's north and south tie
        began = rollouts(agent, env, env.eval_starts[::5], trial, 500)
        closed += (began >= 0).sum()
    assert closed > 0


def test_closed_form_equals_the_full_run_for_a_learned_agent():
    env = world("classic", "max_steps=2000")
    agent = SkillChaining()
    agent.learn(env, 15, make_rng(0, "scl", "classic"))
    began = rollouts(agent, env, env.eval_starts, 2, 2000)
    assert (began >= 0).any()
    evaluation = agent.evaluate(env, make_rng(3))
    full_rng = make_rng(3)
    full = [agent.rollout(env, s, full_rng, closed_form=False) for s in env.eval_starts[:5]]
    assert [t.rewards.tolist() for t in full] == [t.rewards.tolist() for t in evaluation.trajectories[:5]]


# ---------------------------------------------------------------------------- learning


@pytest.mark.parametrize("seed", [0, 1])
def test_learns_game1_to_victory_in_greedy_evaluation(seed):
    env = world("game1")
    agent = SkillChaining()
    agent.learn(env, 300, make_rng(seed, "scl", "game1"))
    evaluation = agent.evaluate(env, make_rng(seed, "scl", "game1", "eval"))
    for trajectory in evaluation.trajectories:
        assert trajectory.done and task_success(env.params, trajectory.states[-1], True)
    assert evaluation.steps.mean() < 12  # Table 2: 11 steps


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="issue 4 asks for it, but this SCL needs more interactions than SARSA on game5 "
    "(docs/scl.md: 30 seeds in bench/bench_scl.py); strict, so that a fix shows up",
)
def test_needs_fewer_interactions_than_sarsa_on_game5():
    env = world("game5")
    seeds = (0, 1)
    spent = {}
    for make in (SkillChaining, SarsaLambda):
        per_seed = []
        for seed in seeds:
            agent = make()
            curve = agent.learn(env, 1000, make_rng(seed, agent.name, "game5"))
            per_seed.append(interactions_to_convergence(curve.steps, curve.interactions, 20, 0.05, 100))
        spent[make.name] = np.mean(per_seed)
    assert spent["scl"] < spent["sarsa"]
