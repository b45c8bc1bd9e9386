"""The GSL agent: config file, learning classic, reruns, every world, env1 against SARSA."""

import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from datlan.agents.gsl import GSL, GslConfig
from datlan.agents.runner import Agent, run_seeds
from datlan.agents.sarsa import SarsaConfig, SarsaLambda
from datlan.envs import shortest_path_lengths
from datlan.metrics.learning import interactions_to_convergence
from datlan.rng import make_rng

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "skills"))
from gsl_worlds import load_world  # noqa: E402

CONF = Path(__file__).resolve().parents[2] / "conf"


def _conf(name):
    data = yaml.safe_load((CONF / "agent" / f"{name}.yaml").read_text())
    data.pop("name")
    return data


def test_conf_file_is_the_default_config():
    assert GslConfig.from_dict(_conf("gsl")) == GslConfig()


def test_unknown_keys_are_named():
    with pytest.raises(ValueError, match="resolutoin"):
        GslConfig.from_dict({"regions": {"resolutoin": 1.0}})
    with pytest.raises(ValueError, match="n_random_episodes"):
        GslConfig(n_random_episodes=0)


def test_run_seeds_learns_with_the_stream_of_seed_agent_and_env():
    # the runner's contract, which the stages rely on: seed s learns with make_rng(s, "gsl", env)
    world = load_world("classic")
    (record,) = run_seeds(lambda seed: GSL(), world, [3], 12, evaluate=False)
    agent = GSL()
    assert isinstance(agent, Agent) and (record.agent, record.env, record.seed) == ("gsl", world.name, 3)
    curve = agent.learn(world, 12, make_rng(3, "gsl", world.name))
    np.testing.assert_array_equal(record.curve.steps, curve.steps)
    np.testing.assert_array_equal(record.curve.returns, curve.returns)


def test_learns_classic_and_reruns_identically():
    world = load_world("classic")
    runs = []
    for _ in range(2):
        agent = GSL()
        curve = agent.learn(world, 150, make_rng(0, "gsl", "classic"))
        runs.append((agent, curve))
    (a, c1), (b, c2) = runs
    np.testing.assert_array_equal(c1.steps, c2.steps)
    np.testing.assert_array_equal(c1.returns, c2.returns)
    for key, value in a.arrays().items():
        np.testing.assert_array_equal(value, b.arrays()[key], err_msg=key)
    assert c1.steps.shape == (150,)
    assert c1.interactions[-1] == c1.steps.sum()
    # the exploration episodes are episodes 1-10
    np.testing.assert_array_equal(c1.steps[:10], a.transitions_.episode_steps())
    assert a.regions_.n_regions == 4
    # learned: the last 50 episodes average a few steps more than the optimum (7.6, docs/method.md, Four Room)
    assert c1.steps[-50:].mean() < 15
    assert c1.steps[10:30].mean() > c1.steps[-50:].mean()


def test_continuing_learn_and_evaluation():
    world = load_world("classic")
    agent = GSL()
    rng = make_rng(1, "gsl", "classic")
    first = agent.learn(world, 60, rng)
    second = agent.learn(world, 20, rng)
    assert agent.episodes_ == 80
    assert second.interactions[0] == first.interactions[-1] + second.steps[0]
    evaluation = agent.evaluate(world, make_rng(1, "gsl", "classic", "eval"))
    assert evaluation.steps.shape == (len(world.eval_starts),)
    q = agent.q_values(world, world.all_states())
    assert q.shape == (len(world.all_states()), world.n_actions)
    ids = agent.skill_ids(world, world.all_states())
    assert set(np.unique(ids)) <= set(range(agent.regions_.n_regions))


@pytest.mark.parametrize("name, overrides", [
    ("env5", {"n_eval_starts": 3, "max_steps": 2000}),
    ("game1", {}),
    ("game5", {}),
])
def test_runs_in_every_kind_of_world(name, overrides):
    world = load_world(name, **overrides)
    agent = GSL()
    curve = agent.learn(world, 14, make_rng(0, "gsl", name))
    assert curve.steps.shape == (14,)
    assert np.all(np.isfinite(curve.returns))
    assert agent.regions_.n_regions >= 1
    assert agent.lookup_.table.size == (world.n_states if world.discrete else 0)
    evaluation = agent.evaluate(world, make_rng(0, "gsl", name, "eval"))
    assert np.all(evaluation.steps >= 1)


@pytest.mark.slow
def test_env1_near_optimal_and_fewer_interactions_than_sarsa():
    """The issue's claim on a small seed set: GSL's greedy policy is near optimal on env1 and it
    needs fewer interactions to converge (docs/method.md, Metrics) than SARSA, on average over the seeds.

    (the docs/method.md (Metrics) convergence is relative to an agent's own final level, so a SARSA run that never
    learns can "converge" early; the mean over two seeds is what GSL must beat.)"""
    world = load_world("env1", n_eval_starts=40)
    seeds = [0, 1]
    gsl = run_seeds(lambda s: GSL(), world, seeds, 1000)
    sarsa = run_seeds(lambda s: SarsaLambda(SarsaConfig(**_conf("sarsa"))), world, seeds, 1000, evaluate=False)
    metric = dict(window=20, tolerance=0.05, n_final=100)  # conf/metrics/default.yaml

    def to_converge(records):
        out = np.array([interactions_to_convergence(r.steps, r.interactions, **metric) for r in records])
        return np.where(np.isnan(out), np.inf, out)  # never converging needs more than any number

    assert to_converge(gsl).mean() < to_converge(sarsa).mean()
    distance = shortest_path_lengths(world.layout)
    optimal = np.array([distance[int(p[0]), int(p[1])] for p in world.eval_starts])
    for record in gsl:
        reached = record.evaluation.steps < world.max_steps
        assert reached.mean() >= 0.75
        assert np.median(record.evaluation.steps[reached] / optimal[reached]) <= 1.2
        assert record.steps[-100:].mean() < 1.5 * optimal.mean() + 10  # epsilon = 0.05 costs a few steps
