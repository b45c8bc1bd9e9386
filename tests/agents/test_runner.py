"""Runner: the agent protocol, records, greedy evaluation, long tables, random exploration."""

from __future__ import annotations


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from datlan.agents import (
    Agent,
    Evaluation,
    LearningCurve,
    SarsaLambda,
    Trajectory,
    evaluate,
    explore,
    explore_plain,
    learning_table,
    run_seeds,
)
from datlan.envs import make_env
from datlan.rng import make_rng

from agent_worlds import world




class AlwaysEast:
    """A hand-made agent: learning does nothing, every episode walks east."""

    name = "east"

    def learn(self, env, n_episodes, rng):
        return LearningCurve.from_steps(np.zeros(n_episodes), np.ones(n_episodes, dtype=np.int64))

    def rollout(self, env, start, rng):
        states, rewards, state, done = [start], [], start, False
        while not done and len(rewards) < 20:
            state, reward, done = env.step(state, 3, rng, noise=False)
            states.append(state)
            rewards.append(reward)
        return Trajectory(np.array(states), np.full(len(rewards), 3), np.array(rewards), done)

    def evaluate(self, env, rng):
        return evaluate(lambda start, r: self.rollout(env, start, r), env, rng)


def test_sarsa_and_hand_made_agents_implement_the_protocol():
    assert isinstance(SarsaLambda(), Agent) and isinstance(AlwaysEast(), Agent)


def test_hand_made_agent_evaluation_is_known():
    """In the one-row corridor, walking east from column c reaches the goal in 3 - c steps."""
    env = make_env({"kind": "fourroom", "name": "corridor", "layout": "#####\n#..G#\n#####"})
    [record] = run_seeds(lambda seed: AlwaysEast(), env, [0], n_episodes=4)
    assert record.steps.tolist() == [1, 1, 1, 1] and record.interactions.tolist() == [1, 2, 3, 4]
    assert record.evaluation.steps.tolist() == [2, 1]
    assert record.evaluation.returns.tolist() == [998.0, 999.0]
    assert [t.states.shape for t in record.evaluation.trajectories] == [(3, 2), (2, 2)]


def test_evaluate_runs_one_rollout_per_start_in_order_with_one_generator():
    """The one evaluation: starts in ``env.eval_starts`` order, as float64, sharing ``rng``."""
    env = make_env({"kind": "fourroom", "name": "corridor", "layout": "#####\n#..G#\n#####"})
    seen = []

    def rollout(start, rng):
        seen.append((start.dtype, start.tolist(), int(rng.integers(0, 1000))))
        return Trajectory(start[None, :], np.zeros(0, dtype=np.int64), np.zeros(0), False)

    result = evaluate(rollout, env, make_rng(4))
    draws = make_rng(4).integers(0, 1000, size=len(env.eval_starts)).tolist()
    assert seen == [(np.dtype(np.float64), s.tolist(), d) for s, d in zip(env.eval_starts, draws)]
    assert isinstance(result, Evaluation) and result.steps.tolist() == [0] * len(env.eval_starts)


def test_run_seeds_records_and_evaluates_every_seed():
    env = world("game1")
    records = run_seeds(lambda seed: SarsaLambda(), env, [3, 4], n_episodes=20)
    assert [(r.agent, r.env, r.seed) for r in records] == [("sarsa", "game1", 3), ("sarsa", "game1", 4)]
    for r in records:
        assert r.returns.shape == r.steps.shape == r.interactions.shape == (20,)
        assert np.array_equal(r.interactions, np.cumsum(r.steps))
        assert (r.steps <= env.max_steps).all()
        ev = r.evaluation
        assert ev.returns.shape == ev.steps.shape == (len(env.eval_starts),)
        for t, start in zip(ev.trajectories, env.eval_starts):
            assert np.array_equal(t.states[0], start) and t.states.shape == (t.steps + 1, env.state_dim)
            assert t.ret == pytest.approx(t.rewards.sum())
            # evaluation is noise-free: every reward is a whole number in Table 2's reading
            assert np.array_equal(t.rewards, np.round(t.rewards))
    again = run_seeds(lambda seed: SarsaLambda(), env, [3], n_episodes=20)[0]
    assert np.array_equal(again.returns, records[0].returns)
    assert np.array_equal(again.evaluation.returns, records[0].evaluation.returns)
    assert not np.array_equal(records[0].returns, records[1].returns)


def test_learning_table_is_long_format():
    env = world("classic")
    records = run_seeds(lambda seed: SarsaLambda(), env, [0, 1], n_episodes=3, evaluate=False)
    table = learning_table(records, "S0")
    assert list(table.columns) == ["scenario", "env", "agent", "seed", "episode", "return", "steps", "interactions"]
    assert len(table) == 6 and table["episode"].tolist() == [1, 2, 3, 1, 2, 3]
    assert table["seed"].tolist() == [0, 0, 0, 1, 1, 1]
    assert records[0].evaluation is None


@pytest.mark.parametrize("name", ["classic", "env5", "game5"])
@settings(max_examples=3, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_explore_agrees_with_plain_and_is_consistent(name, seed):
    """On every drawn seed: the same transitions and the same draws."""
    env = world(name)
    fast_rng, plain_rng = make_rng(seed, "explore", name), make_rng(seed, "explore", name)
    fast = explore(env, 6, fast_rng, seed=seed)
    plain = explore_plain(env, 6, plain_rng, seed=seed)
    for field in ("seed", "episode", "t", "state", "action", "reward", "next_state", "done"):
        assert np.array_equal(getattr(fast, field), getattr(plain, field)), field
    assert fast_rng.bit_generator.state == plain_rng.bit_generator.state
    assert (fast.seed == seed).all() and set(fast.episode) == set(range(6))
    steps = fast.episode_steps()
    assert (steps >= 1).all() and (steps <= env.explore_max_steps).all()
    for ep in range(6):
        rows = np.flatnonzero(fast.episode == ep)
        assert fast.t[rows].tolist() == list(range(len(rows)))
        assert np.array_equal(fast.next_state[rows[:-1]], fast.state[rows[1:]])  # a chain
        assert not fast.done[rows[:-1]].any()  # only the last step may terminate
        assert fast.done[rows[-1]] or len(rows) == env.explore_max_steps
    assert (fast.action >= 0).all() and (fast.action < env.n_actions).all()


def test_explore_is_random_and_reaches_every_action():
    env = world("classic")
    transitions = explore(env, 10, make_rng(0, "explore", "classic"))
    counts = np.bincount(transitions.action, minlength=4)
    n = counts.sum()
    assert (np.abs(counts / n - 0.25) < 5 * np.sqrt(0.1875 / n)).all()
    assert len(explore(env, 0, make_rng(0))) == 0
    capped = explore(env, 3, make_rng(0), max_steps=2)
    assert capped.episode_steps().max() <= 2
