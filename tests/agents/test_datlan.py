"""DATL_AN-MF / -TF target agents: the whole transfer on classic, gestation, records, determinism;
the phases (explore, target_samples, DANN and filter, learn_from) and their generators; the ablation
switches (KNN rule none and unanimity, fitness none, regression off, gestation 0, include_q)."""

import dataclasses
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
from datlan.transfer.knn import KnnConfig  # noqa: E402
from datlan.transfer.mapping import inter_task_mapping  # noqa: E402
from datlan.transfer.samples import monte_carlo_q, query_samples, unique_states  # noqa: E402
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
    assert agent.options_.n_options > 0  # else the loop below checks nothing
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
    agents = {flag: DatlanAgent(dataclasses.replace(cfg, regression=flag), source, DANN_CONFIG)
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


def test_config_unknown_keys_are_named_at_composition():
    from datlan.config import ConfigError
    from stages._common import compose

    with pytest.raises(ConfigError, match=r"agents.datlan_mf.gestation"):
        compose(["agents.datlan_mf.gestation=3"], reads=("agents.datlan_mf",))
    with pytest.raises(ConfigError, match=r"agents.datlan_mf.fitness.threshold"):
        compose(["agents.datlan_mf.fitness.threshold=0.5"], reads=("agents.datlan_mf",))
    tf = compose(["agents.datlan_tf.fitness.kind=trajectory"], reads=("agents.datlan_tf",)).agents.datlan_tf
    assert tf.fitness.kind == "trajectory"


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


# -- the ablation switches of issue 14: each changes what it should and nothing else ---------------
# The runs of a switch and of the default share the explore, samples and DANN phases (one seed's
# artifacts, as the pipeline's stages make them), so what differs is the switch's doing alone.

@pytest.fixture(scope="module")
def classic_phases(classic_source):
    """One seed's transitions, target samples, DANN (saved and reloaded) and default transfer inputs."""
    world, _, source = classic_source
    config = make_agent(source).config
    rngs = PhaseRngs.of(11, "datlan_mf", world.name)
    transitions = explore(world, config.n_random_episodes, rngs.explore)
    target = target_samples(world, transitions, config, rngs.samples)
    dann_seed = draw_dann_seed(rngs.dann)
    dann = DANN(DANN_CONFIG).fit(source.samples.x, source.labels, target.x, seed=dann_seed)
    dann = DANN.from_state(dann.state_dict(), dann.config_dict())
    return transitions, target, dann, dann_seed, transfer_inputs(dann, dann_seed, source, target)


def _started(world, source, phases, inputs=None, **changes):
    """An agent of make_agent's config with ``changes`` after its start (the random episodes, the
    transfer, Algorithm 1 and the replay): learn_from with n_random_episodes episodes."""
    transitions, target, _, _, default_inputs = phases
    base = make_agent(source).config
    nested = {k: v for k, v in changes.items() if k in ("fitness", "samples")}
    config = dataclasses.replace(base, **{**changes, **{k: dataclasses.replace(getattr(base, k), **v)
                                                        for k, v in nested.items()}})
    agent = DatlanAgent(config, source, DANN_CONFIG, name="datlan_mf")
    agent.learn_from(world, transitions, target, inputs or default_inputs, config.n_random_episodes,
                     make_rng(11, "datlan_mf", world.name, "learn"))
    return agent


def _assert_same_arrays(a, b, keys):
    arrays_a, arrays_b = a.arrays(), b.arrays()
    for key in keys:
        assert arrays_a[key].tobytes() == arrays_b[key].tobytes(), key


LOOKUP_AND_TRANSFER = ("lookup.table", "lookup.nodes", "lookup.node_labels", "lookup.low", "lookup.high",
                       "transfer.target_labels", "transfer.kept", "transfer.source_index", "transfer.action_map")


def _rule_options(agent, source, transitions, observed_only=True):
    """The source options the transfer's rules allow, fitness aside, recomputed by hand: both
    regions exist in the target and (observed_pairs_only) the exploration crossed i -> j."""
    regions = set(np.unique(agent.lookup_.node_labels).tolist())
    start, end = agent.engine_.regions(transitions.state), agent.engine_.regions(transitions.next_state)
    crossed = {(int(i), int(j)) for i, j in zip(start, end) if i != j}
    return np.array([o for o, (i, j) in enumerate(zip(source.option_source, source.option_target))
                     if i in regions and j in regions and (not observed_only or (int(i), int(j)) in crossed)])


def test_knn_rule_none_keeps_every_target_sample_and_maps_them_all(classic_source, classic_phases):
    world, _, source = classic_source
    transitions, target, dann, dann_seed, inputs = classic_phases
    off = transfer_inputs(dann, dann_seed, source, target, KnnConfig(rule="none"))
    assert not inputs.kept.all() and off.kept.all()  # the default filter drops some on this seed
    assert off.target_labels.tobytes() == inputs.target_labels.tobytes() and off.dann_seed == inputs.dann_seed
    # the mapping is the same rule run on every sample: each sample's nearest source sample is
    # the one it had when kept (the action map standardises over the kept samples, so may move)
    z_target = dann.embed(target.x, "target")
    by_hand = inter_task_mapping(z_target, dann.embed(source.samples.x, "source"), target.effects,
                                 source.samples.effects, inputs.target_labels, source.labels)
    for name in ("source_index", "sq_distance", "action_map"):
        assert getattr(off.mapping, name).tobytes() == getattr(by_hand, name).tobytes(), name
    assert off.mapping.source_index[inputs.kept].tobytes() == inputs.mapping.source_index.tobytes()
    agent, default = _started(world, source, classic_phases, off), _started(world, source, classic_phases)
    assert len(agent.lookup_.nodes) == len(target) and len(default.lookup_.nodes) == inputs.kept.sum()
    assert agent.lookup_.node_labels.tobytes() == inputs.target_labels.tobytes()


def test_unanimity_keeps_a_subset_of_the_majority_survivors(classic_source, classic_phases):
    _, _, source = classic_source
    _, target, dann, dann_seed, inputs = classic_phases
    strict = transfer_inputs(dann, dann_seed, source, target, KnnConfig(rule="unanimity"))
    assert not (strict.kept & ~inputs.kept).any() and strict.kept.sum() < inputs.kept.sum()
    assert strict.target_labels.tobytes() == inputs.target_labels.tobytes()


def test_fitness_none_admits_every_skill_and_the_options_follow_the_same_rules(classic_source, classic_phases):
    world, _, source = classic_source
    transitions = classic_phases[0]
    matching = _started(world, source, classic_phases)
    fitness = matching.transfer_.fitness
    theta = float(np.median(fitness))  # a threshold the matching fitness fails for some skills
    strict = _started(world, source, classic_phases, fitness={"theta": theta})
    off = _started(world, source, classic_phases, fitness={"kind": "none", "theta": theta})
    assert DatlanAgent(off.config, source).name == "datlan_mf"  # MF's ablation, named as MF
    t = off.transfer_
    assert np.isnan(t.fitness).all() and t.fitness.shape == (source.n_regions,) and t.admissible.all()
    assert not strict.transfer_.admissible.all()
    # the options: every one the rules allow, which with a fitness are cut to the admitted skills
    allowed = _rule_options(off, source, transitions)
    assert t.source_option.tolist() == allowed.tolist()
    refused = ~strict.transfer_.admissible[source.option_source[allowed]]
    assert refused.any() and strict.transfer_.source_option.tolist() == allowed[~refused].tolist()
    assert strict.transfer_.fitness.tobytes() == fitness.tobytes()  # theta moves admission only
    # everything before the fitness is the same, and a shared option starts from the same weights
    _assert_same_arrays(off, strict, LOOKUP_AND_TRANSFER)
    shared = np.isin(allowed, strict.transfer_.source_option)
    assert off.options_.weights[shared].tobytes() == strict.options_.weights.tobytes()
    # without observed_pairs_only every option whose two regions exist in the target is kept
    every = _started(world, source, classic_phases, fitness={"kind": "none"}, observed_pairs_only=False)
    assert every.transfer_.source_option.tolist() == _rule_options(every, source, transitions, False).tolist()
    assert len(every.transfer_.source_option) > len(allowed)


def test_regression_off_starts_the_replay_from_zero_and_changes_nothing_else(classic_source, classic_phases,
                                                                                monkeypatch):
    world, _, source = classic_source
    entering = []
    replay = datlan_module.Engine.replay

    def recording_replay(self, options, transitions, passes=None):
        entering.append(options.weights.copy())  # the weights the replay starts from
        return replay(self, options, transitions, passes)

    monkeypatch.setattr(datlan_module.Engine, "replay", recording_replay)
    on = _started(world, source, classic_phases)
    off = _started(world, source, classic_phases, regression=False)
    assert len(entering) == 2 and entering[0].shape == entering[1].shape
    assert not (entering[0] == 0).all() and (entering[1] == 0).all()
    assert not np.allclose(on.options_.weights, off.options_.weights)
    _assert_same_arrays(on, off, LOOKUP_AND_TRANSFER + ("transfer.fitness", "transfer.admissible",
                                                        "transfer.source_option", "options.source",
                                                        "options.target", "options.selectable_from"))


def test_gestation_zero_makes_the_options_selectable_after_the_random_episodes(classic_source, classic_phases):
    world, _, source = classic_source
    agents = {g: _started(world, source, classic_phases, gestation_episodes=g) for g in (0, GESTATION)}
    now, later = agents[0], agents[GESTATION]
    assert (now.options_.selectable_from == 10).all() and (later.options_.selectable_from == 10 + GESTATION).all()
    # no gestation: the initial values are set at the start (the border maxima of the options' Q);
    # with gestation they wait for its end
    assert np.isfinite(now.options_.initial_value).any() and np.isnan(later.options_.initial_value).all()
    top = _started(world, source, classic_phases, gestation_episodes=0, initial_value="top")
    values = top.options_.initial_value  # the untrained top level's border maximum: 0, as every primitive's
    assert (values[np.isfinite(values)] == 0).all() and np.isfinite(values).any()
    _assert_same_arrays(now, later, LOOKUP_AND_TRANSFER + ("transfer.fitness", "transfer.admissible",
                                                         "transfer.source_option", "options.weights"))
    for agent in agents.values():
        agent.learn(world, GESTATION, make_rng(12, "target"))
    assert now.option_steps_[10:].sum() > 0 and later.option_steps_[10:].sum() == 0


def test_include_q_adds_the_q_columns_and_changes_nothing_else_in_the_samples(classic_source, classic_phases):
    world, gsl, source = classic_source
    transitions = classic_phases[0]
    config = make_agent(source).config
    with_q = dataclasses.replace(config, samples=dataclasses.replace(config.samples, include_q=True))
    knowledge = SourceKnowledge.from_gsl(gsl, world, make_rng(0, "source_samples"), with_q.samples)
    for plain, q_samples, q in (
            (target_samples(world, transitions, config, make_rng(3, "samples")),
             target_samples(world, transitions, with_q, make_rng(3, "samples")),
             monte_carlo_q(transitions.episode, transitions.state, transitions.action, transitions.reward,
                           unique_states(transitions.state), world.n_actions, config.samples.gamma)),
            (source.samples, knowledge.samples, gsl.q_values(world, source.samples.states))):
        assert plain.q is None and q_samples.q.tobytes() == np.asarray(q, dtype=np.float64).tobytes()
        for name in ("states", "next_states", "rewards", "done"):
            assert getattr(plain, name).tobytes() == getattr(q_samples, name).tobytes(), name
        d, a = world.state_dim, world.n_actions
        assert q_samples.x.shape == (len(plain), d + a * (d + 2))
        per_action = q_samples.x[:, d:].reshape(len(plain), a, d + 2)
        assert per_action[:, :, -1].tobytes() == q_samples.q.tobytes()
        without = np.concatenate([q_samples.x[:, :d], per_action[:, :, :-1].reshape(len(plain), -1)], axis=1)
        assert without.tobytes() == plain.x.tobytes()
    for name in ("labels", "option_source", "option_target", "option_q", "region_adjacency"):
        assert getattr(knowledge, name).tobytes() == getattr(source, name).tobytes(), name
