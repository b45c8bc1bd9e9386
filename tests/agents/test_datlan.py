"""DATL_AN-MF / -TF target agents: the whole transfer on classic, gestation, records, determinism;
the phases (explore, target_samples, DANN and filter, learn_from) and their generators."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "skills"))
from gsl_worlds import load_world  # noqa: E402

import datlan.agents.datlan as datlan_module  # noqa: E402
from datlan.agents.datlan import (  # noqa: E402
    DatlanAgent,
    DatlanConfig,
    SourceKnowledge,
    TransferInputs,
    draw_dann_seed,
    target_samples,
    transfer_inputs,
)
from datlan.agents.gsl import GSL  # noqa: E402
from datlan.agents.runner import PhaseRngs, explore, run_seeds  # noqa: E402
from datlan.rng import make_rng  # noqa: E402
from datlan.transfer.dann import DANN, DannConfig  # noqa: E402
from datlan.transfer.samples import query_samples, unique_states  # noqa: E402
from datlan.transfer.fitness import FitnessConfig  # noqa: E402
from datlan.transfer.gestation import border_mask  # noqa: E402

DANN_CONFIG = DannConfig(n_steps=300, eval_every=100)
GESTATION = 3


@pytest.fixture(scope="module")
def classic_source():
    world = load_world("classic")
    gsl = GSL()
    gsl.learn(world, 40, make_rng(0, "source"))
    return world, gsl, SourceKnowledge.from_gsl(gsl, world, make_rng(0, "source_samples"))


def make_agent(source, kind="matching", gestation=GESTATION, initial_value="option", initial_border="exit"):
    cfg = DatlanConfig(gestation_episodes=gestation, fitness=FitnessConfig(kind=kind), initial_value=initial_value,
                       initial_border=initial_border)
    return DatlanAgent(cfg, source, DANN_CONFIG)


def test_source_knowledge_shapes_and_round_trip(classic_source):
    world, gsl, source = classic_source
    n = len(source.samples)
    assert source.samples.x.shape == (n, 2 + 4 * 3)
    assert source.option_q.shape == (n, gsl.options_.n_options, 4)
    assert np.array_equal(source.labels, gsl.skill_ids(world, source.samples.states))
    again = SourceKnowledge.from_arrays(source.to_arrays())
    assert np.array_equal(again.samples.x, source.samples.x) and np.array_equal(again.option_q, source.option_q)


def test_same_world_transfer_recovers_the_source_skills(classic_source):
    world, gsl, source = classic_source
    agent = make_agent(source)
    curve = agent.learn(world, 10, make_rng(1, "target"))
    t = agent.transfer_
    # The target is the source world: the DANN labels must match the source regions closely
    # and every skill is admissible (its share of samples barely changes).
    true_regions = gsl.skill_ids(world, t.target_samples.states)
    assert np.mean(t.target_labels == true_regions) > 0.9
    assert t.admissible.all() and agent.options_.n_options > 0
    # Interactions: the 10 random episodes' steps, then every action tried from every sample.
    queries = len(t.target_samples) * world.n_actions
    assert t.queries == queries
    assert curve.interactions[-1] == curve.steps.sum() + queries
    assert curve.interactions[-2] == curve.steps[:-1].sum()


def test_gestating_skills_are_never_selected_and_enter_with_the_border_maximum(classic_source):
    world, _, source = classic_source
    agent = make_agent(source, initial_border="region")
    rng = make_rng(2, "target")
    agent.learn(world, 10 + GESTATION, rng)
    assert (agent.option_steps_[: 10 + GESTATION] == 0).all()
    assert (agent.options_.selectable_from == 10 + GESTATION).all()
    # The initial values, recomputed by hand from the options' Q at the border states.
    states = agent.transfer_.target_samples.states
    regions = agent.engine_.regions(states)
    next_states = agent.transfer_.target_samples.next_states
    border = border_mask(regions, agent.engine_.regions(next_states.reshape(-1, 2)).reshape(len(states), -1))
    q = agent.engine_.option_q_values(agent.options_, states)
    for o, region in enumerate(agent.options_.source):
        members = border & (regions == region)
        assert agent.options_.initial_value[o] == q[members, o].max()
    # Once selectable, the options are used, and the top level started from those values.
    agent.learn(world, 5, rng)
    assert agent.option_steps_[10 + GESTATION:].sum() > 0


def test_top_level_reading_of_the_border_maximum(classic_source):
    world, _, source = classic_source
    agent = make_agent(source, initial_value="top", initial_border="region")
    agent.learn(world, 10 + GESTATION, make_rng(2, "target"))
    states = agent.transfer_.target_samples.states
    regions = agent.engine_.regions(states)
    next_states = agent.transfer_.target_samples.next_states
    border = border_mask(regions, agent.engine_.regions(next_states.reshape(-1, 2)).reshape(len(states), -1))
    top_q = agent.engine_.q_values(agent.top_, states)[:, : world.n_actions]
    for o, region in enumerate(agent.options_.source):
        assert agent.options_.initial_value[o] == top_q[border & (regions == region)].max()


def test_exit_reading_of_the_border_maximum(classic_source):
    # The default: each option i -> j enters at the top level's best Q over the states of i
    # from which some action enters j (its own exit), not over every border state of i.
    world, _, source = classic_source
    agent = make_agent(source, initial_value="top", initial_border="exit")
    agent.learn(world, 10 + GESTATION, make_rng(2, "target"))
    states = agent.transfer_.target_samples.states
    regions = agent.engine_.regions(states)
    next_regions = agent.engine_.regions(agent.transfer_.target_samples.next_states.reshape(-1, 2)).reshape(len(states), -1)
    top_q = agent.engine_.q_values(agent.top_, states)[:, : world.n_actions].max(axis=1)
    opts = agent.options_
    by_region = {}
    for o, (i, j) in enumerate(zip(opts.source, opts.target)):
        exits = (regions == i) & (next_regions == j).any(axis=1)
        assert exits.any()
        assert opts.initial_value[o] == top_q[exits].max()
        by_region.setdefault(int(i), set()).add(float(opts.initial_value[o]))
    # classic has regions with two exits: their options no longer share one value.
    assert any(len(values) > 1 for values in by_region.values())
    region_agent = make_agent(source, initial_value="top", initial_border="region")
    region_agent.learn(world, 10 + GESTATION, make_rng(2, "target"))
    assert all(len({float(v) for v, i2 in zip(region_agent.options_.initial_value, region_agent.options_.source)
                    if i2 == i}) == 1 for i in set(region_agent.options_.source.tolist()))


def test_regression_ablation_starts_the_options_at_zero(classic_source):
    # regression: false skips Algorithm 1 (a): the options are what the replay of the target
    # exploration makes from zero weights, while the default starts the replay from the
    # regressed weights (so the two differ).
    world, _, source = classic_source
    cfg = make_agent(source).config
    agents = {flag: DatlanAgent(DatlanConfig.from_dict({**cfg.__dict__, "regression": flag}), source, DANN_CONFIG)
              for flag in (True, False)}
    for agent in agents.values():
        agent.learn(world, 10, make_rng(4, "target"))
    ablated = agents[False]
    zero = ablated.options_._replace(weights=np.zeros_like(ablated.options_.weights),
                                     alpha=np.full(ablated.options_.n_options, cfg.engine.option_alpha))
    ablated.engine_.replay(zero, ablated.transitions_)
    assert np.array_equal(zero.weights, ablated.options_.weights)
    assert not np.allclose(agents[True].options_.weights, ablated.options_.weights)


def test_same_seed_same_learning(classic_source):
    world, _, source = classic_source
    curves = [make_agent(source).learn(world, 15, make_rng(3, "target")) for _ in range(2)]
    assert np.array_equal(curves[0].returns, curves[1].returns)
    assert np.array_equal(curves[0].interactions, curves[1].interactions)


def _pipeline_phases(world, source, seed: int, name: str, config: DatlanConfig, scenario=None):
    """What explore, export_samples, train_dann and filter_knn make for an agent, each phase
    with its own generator: ``(transitions, target samples, transfer inputs)``."""
    rngs = PhaseRngs.of(seed, name, world.name, scenario)
    transitions = explore(world, config.n_random_episodes, rngs.explore)
    target = target_samples(world, transitions, config, rngs.samples)
    by_hand = query_samples(world, unique_states(transitions.state), make_rng(seed, "samples", world.name),
                            config.samples)
    assert target.x.tobytes() == by_hand.x.tobytes()  # eq. 4: every action from every distinct state
    dann_seed = draw_dann_seed(rngs.dann)
    dann = DANN(DANN_CONFIG).fit(source.samples.x, source.labels, target.x, seed=dann_seed)
    dann = DANN.from_state(dann.state_dict(), dann.config_dict())  # as train_dann saves it
    return transitions, target, transfer_inputs(dann, dann_seed, source, target)


def _same(agent_a, agent_b, curve_a, curve_b, world, seed):
    eval_a, eval_b = (agent.evaluate(world, make_rng(seed, "eval")) for agent in (agent_a, agent_b))
    for a, b in ((curve_a.returns, curve_b.returns), (curve_a.steps, curve_b.steps),
                 (curve_a.interactions, curve_b.interactions), (curve_a.success, curve_b.success),
                 (eval_a.returns, eval_b.returns)):
        assert a.tobytes() == b.tobytes()
    arrays_a, arrays_b = agent_a.arrays(), agent_b.arrays()
    assert arrays_a.keys() == arrays_b.keys()
    for key in arrays_a:
        assert arrays_a[key].tobytes() == arrays_b[key].tobytes(), key


@pytest.mark.parametrize("kind", ["matching", "trajectory"])
def test_the_phases_learn_exactly_as_the_one_call(classic_source, kind):
    # the pipeline's path (the phases' artifacts, learn_from) and the library's one call, which
    # trains its own DANN, give the same curve, evaluation and learned arrays
    world, _, source = classic_source
    config = make_agent(source, kind).config
    n = 10 + GESTATION + 4
    computed = DatlanAgent(config, source, DANN_CONFIG)
    curve_a = computed.learn(world, n, PhaseRngs.of(5, computed.name, world.name, "S"))
    transitions, target, inputs = _pipeline_phases(world, source, 5, computed.name, config, "S")
    given = DatlanAgent(config, source, DANN_CONFIG)
    curve_b = given.learn_from(world, transitions, target, inputs, n, make_rng(5, computed.name, world.name, "learn"))
    assert computed.dann_ is not None and given.dann_ is None
    _same(computed, given, curve_a, curve_b, world, 5)
    assert computed.option_steps_[10 + GESTATION:].sum() > 0  # the transferred options were used
    # the constructor's transfer inputs take the DANN's place in the one call too
    handed = DatlanAgent(config, source, DANN_CONFIG, transfer=inputs)
    _same(computed, handed, curve_a, handed.learn(world, n, PhaseRngs.of(5, computed.name, world.name, "S")), world, 5)


def test_an_extra_draw_in_the_samples_phase_changes_no_later_phase(classic_source, monkeypatch):
    world, _, source = classic_source
    config = make_agent(source).config
    plain = DatlanAgent(config, source, DANN_CONFIG)
    curve = plain.learn(world, 12, PhaseRngs.of(8, plain.name, world.name))
    draws = []

    def samples_and_draw(env, transitions, cfg, rng):
        out = target_samples(env, transitions, cfg, rng)
        draws.append(rng.random())
        return out

    monkeypatch.setattr(datlan_module, "target_samples", samples_and_draw)
    extra = DatlanAgent(config, source, DANN_CONFIG)
    _same(plain, extra, curve, extra.learn(world, 12, PhaseRngs.of(8, plain.name, world.name)), world, 8)
    assert len(draws) == 1


def test_transfer_inputs_of_another_run_are_refused(classic_source):
    world, _, source = classic_source
    config = make_agent(source).config
    transitions, target, inputs = _pipeline_phases(world, source, 6, "datlan_mf", config)
    short = TransferInputs(inputs.dann_seed, inputs.target_labels[:-1], inputs.kept, inputs.mapping)
    with pytest.raises(ValueError, match="target_labels has shape"):
        DatlanAgent(config, source, DANN_CONFIG).learn_from(world, transitions, target, short, 12, make_rng(6, "l"))
    with pytest.raises(ValueError, match="target_labels has shape"):
        DatlanAgent(config, source, DANN_CONFIG, transfer=short).learn(world, 12, make_rng(6, "target"))
    with pytest.raises(ValueError, match="transitions hold 3 random episodes"):
        DatlanAgent(config, source, DANN_CONFIG).learn_from(
            world, explore(world, 3, make_rng(6, "e")), target, inputs, 12, make_rng(6, "l"))


def test_trajectory_fitness_agent_through_the_runner(classic_source):
    world, _, source = classic_source
    records = run_seeds(lambda seed: make_agent(source, "trajectory"), world, [0], 14)
    record = records[0]
    assert record.agent == "datlan_tf"
    assert record.returns.shape == (14,) and record.evaluation is not None


def test_heterogeneous_target_oriented_agent(classic_source):
    _, _, source = classic_source
    target = load_world("classic", oriented=True, explore_max_steps=300, max_steps=300)
    agent = make_agent(source)
    curve = agent.learn(target, 12, make_rng(4, "target"))
    assert agent.transfer_.target_samples.x.shape[1] == 3 + 4 * 4
    assert not agent.dann_.network_.tied
    assert agent.transfer_.mapping.action_map.shape[1] == 4
    assert curve.returns.shape == (12,)


def test_config_from_dict_names_unknown_keys():
    with pytest.raises(ValueError, match="unknown datlan keys"):
        DatlanConfig.from_dict({"gestation": 3})
    with pytest.raises(ValueError, match="unknown datlan.fitness keys"):
        DatlanConfig.from_dict({"fitness": {"threshold": 0.5}})
    assert DatlanConfig.from_dict({"name": "datlan_tf", "fitness": {"kind": "trajectory"}}).fitness.kind == "trajectory"


def test_conf_matches_the_dataclass_and_shares_gsl_engine():
    from stages._common import compose  # conf/agent/*.yaml as composed (the engine: conf/agent/engine/option.yaml)

    agents = compose(reads=("agents",)).agents
    for name, kind in (("datlan_mf", "matching"), ("datlan_tf", "trajectory")):
        cfg = getattr(agents, name)
        assert cfg.engine == agents.gsl.engine, f"{name}: the engine must stay GSL's"
        assert cfg == DatlanConfig(fitness=FitnessConfig(kind=kind)), f"{name} defaults drifted from DatlanConfig"
    with pytest.raises(ValueError, match="initial_value"):
        DatlanConfig(initial_value="max")
    with pytest.raises(ValueError, match="initial_border"):
        DatlanConfig(initial_border="all")
