"""DATL_AN-MF / -TF target agents: the whole transfer on classic, gestation, records, determinism."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "skills"))
from gsl_worlds import load_world  # noqa: E402

from datlan.agents.datlan import (  # noqa: E402
    DatlanAgent,
    DatlanConfig,
    SourceKnowledge,
    TransferInputs,
    target_samples,
    transfer_inputs,
)
from datlan.agents.gsl import GSL  # noqa: E402
from datlan.agents.runner import explore, run_seeds  # noqa: E402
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


def _pipeline_inputs(world, source, seed_name, config: DatlanConfig) -> TransferInputs:
    """What export_samples, train_dann and filter_knn make for an agent: the same exploration
    and sample queries (same generator), a DANN of its own, then the library's filter and map."""
    rng = make_rng(*seed_name)
    target = query_samples(world, unique_states(explore(world, config.n_random_episodes, rng).state), rng,
                           config.samples)
    dann_seed = int(rng.integers(2**31))
    _, samples, seed = target_samples(world, config, make_rng(*seed_name))  # the library's own helper agrees
    assert samples.x.tobytes() == target.x.tobytes() and seed == dann_seed
    dann = DANN(DANN_CONFIG).fit(source.samples.x, source.labels, target.x, seed=dann_seed)
    dann = DANN.from_state(dann.state_dict(), dann.config_dict())  # as train_dann saves it
    return transfer_inputs(dann, dann_seed, source, target)


@pytest.mark.parametrize("kind", ["matching", "trajectory"])
def test_given_transfer_inputs_learn_exactly_as_computing_them(classic_source, kind):
    world, _, source = classic_source
    seed = (5, "target")
    inputs = _pipeline_inputs(world, source, seed, make_agent(source, kind).config)
    runs = []
    for transfer in (None, inputs):
        agent = DatlanAgent(make_agent(source, kind).config, source, DANN_CONFIG, transfer=transfer)
        curve = agent.learn(world, 10 + GESTATION + 4, make_rng(*seed))
        runs.append((agent, curve, agent.evaluate(world, make_rng(5, "eval"))))
    (computed, curve_a, eval_a), (given, curve_b, eval_b) = runs
    assert computed.dann_ is not None and given.dann_ is None
    for a, b in ((curve_a.returns, curve_b.returns), (curve_a.steps, curve_b.steps),
                 (curve_a.interactions, curve_b.interactions), (eval_a.returns, eval_b.returns)):
        assert a.tobytes() == b.tobytes()
    arrays_a, arrays_b = computed.arrays(), given.arrays()
    assert arrays_a.keys() == arrays_b.keys()
    for key in arrays_a:
        assert arrays_a[key].tobytes() == arrays_b[key].tobytes(), key
    assert computed.option_steps_[10 + GESTATION:].sum() > 0  # the transferred options were used


def test_transfer_inputs_of_another_run_are_refused(classic_source):
    world, _, source = classic_source
    inputs = _pipeline_inputs(world, source, (6, "target"), make_agent(source).config)
    agent = DatlanAgent(make_agent(source).config, source, DANN_CONFIG, transfer=inputs)
    with pytest.raises(ValueError, match="DANN seed"):
        agent.learn(world, 12, make_rng(7, "target"))
    short = TransferInputs(inputs.dann_seed, inputs.target_labels[:-1], inputs.kept, inputs.mapping)
    with pytest.raises(ValueError, match="target_labels has shape"):
        DatlanAgent(make_agent(source).config, source, DANN_CONFIG, transfer=short).learn(world, 12, make_rng(6, "target"))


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
    import yaml

    conf = Path(__file__).resolve().parents[2] / "conf" / "agent"
    gsl_engine = yaml.safe_load((conf / "gsl.yaml").read_text())["engine"]
    for name, kind in (("datlan_mf", "matching"), ("datlan_tf", "trajectory")):
        values = yaml.safe_load((conf / f"{name}.yaml").read_text())
        assert values["engine"] == gsl_engine, f"{name}: the engine must stay GSL's (conf/agent/gsl.yaml)"
        cfg = DatlanConfig.from_dict(values)
        assert cfg == DatlanConfig(fitness=FitnessConfig(kind=kind)), f"{name} defaults drifted from DatlanConfig"
    with pytest.raises(ValueError, match="initial_value"):
        DatlanConfig(initial_value="max")
    with pytest.raises(ValueError, match="initial_border"):
        DatlanConfig(initial_border="all")
