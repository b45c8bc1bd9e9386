"""The GSL agent: config file, learning classic, reruns, every world, env1 against SARSA; its
phases (explore, build_skills, learn_from) and their generators; the Skills artifact."""

import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import datlan.agents.gsl as gsl_module
from datlan.agents.gsl import GSL, GslConfig, Skills, build_skills
from datlan.agents.runner import Agent, PhaseRngs, explore, run_seeds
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
    from stages._common import compose  # conf/agent/gsl.yaml as composed (its engine: conf/agent/engine/option.yaml)

    assert compose(reads=("agents.gsl",)).agents.gsl == GslConfig()


def test_unknown_keys_are_named():
    from datlan.config import ConfigError
    from stages._common import compose

    with pytest.raises(ConfigError, match=r"agents.gsl.regions.resolutoin"):
        compose(["agents.gsl.regions.resolutoin=1.0"], reads=("agents.gsl",))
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
        # median greedy steps over the shortest path: 1.0, 1.22, 1.29, 1.0 on seeds 0-3 since each phase has
        # its own generator (<= 1.2 on seeds 0-1 with the shared stream before); 1.3 is near optimal
        assert np.median(record.evaluation.steps[reached] / optimal[reached]) <= 1.3
        assert record.steps[-100:].mean() < 1.5 * optimal.mean() + 10  # epsilon = 0.05 costs a few steps


# ------------------------------------------------------------------------------------------
# Phases, their generators, the Skills artifact
# ------------------------------------------------------------------------------------------


def _same_agent(a: GSL, b: GSL, curve_a, curve_b) -> None:
    for x, y in ((curve_a.returns, curve_b.returns), (curve_a.steps, curve_b.steps),
                 (curve_a.interactions, curve_b.interactions), (curve_a.success, curve_b.success)):
        assert x.tobytes() == y.tobytes()
    arrays_a, arrays_b = a.arrays(), b.arrays()
    assert arrays_a.keys() == arrays_b.keys()
    for key in arrays_a:
        assert arrays_a[key].tobytes() == arrays_b[key].tobytes(), key


@pytest.mark.parametrize("name", ["classic", "game1"])
def test_one_call_learn_is_the_composition_of_the_phases(name):
    # the pipeline's path (explore, build_skills, learn_from, each with its PhaseRngs generator)
    # and the library's one call give the same curve and learned arrays
    world = load_world(name)
    cfg = GslConfig(n_random_episodes=4)
    one = GSL(cfg)
    curve_one = one.learn(world, 12, PhaseRngs.of(2, "gsl", world.name))
    rngs = PhaseRngs.of(2, "gsl", world.name)
    transitions = explore(world, cfg.n_random_episodes, rngs.explore)
    skills = build_skills(world, transitions, cfg, rngs.skills)
    phased = GSL(cfg)
    _same_agent(one, phased, curve_one, phased.learn_from(world, transitions, skills, 12, rngs.learn))
    assert curve_one.interactions[-1] == curve_one.steps.sum()


def test_an_extra_draw_in_explore_changes_no_later_phase(monkeypatch):
    # each phase has its own generator: one more draw at the end of exploration (same
    # transitions) leaves the skills and the learning unchanged
    world = load_world("game1")
    cfg = GslConfig(n_random_episodes=4)
    plain = GSL(cfg)
    curve = plain.learn(world, 10, PhaseRngs.of(0, "gsl", world.name))

    draws = []

    def explore_and_draw(env, n, rng, *args, **kwargs):
        out = explore(env, n, rng, *args, **kwargs)
        draws.append(rng.random())
        return out

    monkeypatch.setattr(gsl_module, "explore", explore_and_draw)
    extra = GSL(cfg)
    _same_agent(plain, extra, curve, extra.learn(world, 10, PhaseRngs.of(0, "gsl", world.name)))
    assert len(draws) == 1  # the one-call path explored through the wrapper


def test_a_plain_generator_gives_each_phase_a_child_stream():
    world = load_world("classic")
    curves = [GSL().learn(world, 14, make_rng(5, "gsl", "classic")) for _ in range(2)]
    assert curves[0].steps.tobytes() == curves[1].steps.tobytes()
    agent = GSL()
    agent.learn(world, 10, make_rng(5, "gsl", "classic"))
    children = make_rng(5, "gsl", "classic").spawn(5)  # explore, skills, samples, dann, learn
    assert agent.transitions_.state.tobytes() == explore(world, 10, children[0]).state.tobytes()
    assert PhaseRngs.split(children[0]) is not children[0] and PhaseRngs.split(rngs := PhaseRngs.of(
        0, "gsl", "classic")) is rngs
    with pytest.raises(TypeError, match="Generator or PhaseRngs"):
        PhaseRngs.split(5)


@pytest.mark.parametrize("name", ["classic", "game1"])
def test_skills_round_trip_through_their_artifact(tmp_path, name):
    # what extract_skills saves (Skills.to_arrays in safetensors) rebuilds the skills exactly,
    # and GSL learns the same from the rebuilt ones
    from datlan.io import load_model, save_model

    world = load_world(name)
    cfg = GslConfig(n_random_episodes=4)
    rngs = PhaseRngs.of(3, "gsl", world.name)
    transitions = explore(world, cfg.n_random_episodes, rngs.explore)
    skills = build_skills(world, transitions, cfg, rngs.skills)
    save_model(tmp_path / "options.safetensors", skills.to_arrays())
    tensors, _ = load_model(tmp_path / "options.safetensors")
    again = Skills.from_arrays({k: v.numpy() for k, v in tensors.items()})
    assert again.to_arrays().keys() == skills.to_arrays().keys()
    for key, value in skills.to_arrays().items():
        assert again.to_arrays()[key].tobytes() == value.tobytes(), key
        assert again.to_arrays()[key].dtype == value.dtype, key
    assert sorted(again.graph.graph.edges(data="weight")) == sorted(skills.graph.graph.edges(data="weight"))
    assert again.graph.discrete == world.discrete and again.regions.n_nearest == skills.regions.n_nearest
    a, b = GSL(cfg), GSL(cfg)
    _same_agent(a, b, a.learn_from(world, transitions, skills, 9, make_rng(3, "learn")),
                b.learn_from(world, transitions, again, 9, make_rng(3, "learn")))
    # learning works on a copy of the options: the skills stay as built
    for key, value in skills.to_arrays().items():
        assert again.to_arrays()[key].tobytes() == value.tobytes(), key
    with pytest.raises(ValueError, match="rerun extract_skills"):
        Skills.from_arrays({"options.weights": np.zeros(1)})


def test_learn_from_refuses_transitions_of_another_length():
    world = load_world("classic")
    rngs = PhaseRngs.of(0, "gsl", "classic")
    transitions = explore(world, 3, rngs.explore)
    skills = build_skills(world, transitions, GslConfig(), rngs.skills)
    with pytest.raises(ValueError, match="3 random episodes, but GSL's n_random_episodes is 10"):
        GSL().learn_from(world, transitions, skills, 12, rngs.learn)
