"""The option engine: fast kernel against the plain reference (learning, replay and greedy
rollouts, bit for bit on every drawn seed), gestation, initial values, same-seed reruns, and
option policies that reach their target region."""

import functools

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from datlan.agents.options import (
    Engine,
    EngineConfig,
    OptionSet,
    TopLevel,
    _dot,
    _fourier,
    _row_dots,
    activate_options,
    crossing_pairs,
    fourier_repeats,
    options_from_regions,
    region_boxes,
    region_lookup,
    value_bounds,
)
from datlan.agents.reference import engine_rollout_plain, replay_options_plain, run_episodes_plain
from datlan.agents.gsl import GslConfig
from datlan.agents.runner import explore
from datlan.features.fourier import FourierBasis, fourier_features
from datlan.skills.connectivity import ConnectivityConfig, connectivity_graph
from datlan.skills.regions import RegionConfig, accessible_regions, regions_from_labels

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "skills"))
from gsl_worlds import classic_room, load_world  # noqa: E402


def _setup(world_name, seed=0, n_random=10, option_order=3, **world_overrides):
    world = load_world(world_name, **world_overrides)
    rng = np.random.default_rng(seed)
    tr = explore(world, n_random, rng)
    graph = connectivity_graph(
        world.scale(tr.state), world.scale(tr.next_state), discrete=world.discrete,
        config=ConnectivityConfig(max_nodes=150), rng=rng,
    )
    regions = accessible_regions(graph, RegionConfig(), seed=seed)
    lookup = region_lookup(world, graph, regions)
    engine = Engine(world, FourierBasis(world.n_features_in, 5), FourierBasis(world.n_features_in, option_order),
                    lookup, EngineConfig(max_option_steps=20))
    return world, tr, graph, regions, engine


def _fresh(engine, regions, selectable_from=0):
    options = options_from_regions(regions, engine.world.n_actions, engine.option_basis.n_features,
                                   selectable_from=selectable_from)
    top = TopLevel.zeros(engine.world.n_actions, options.n_options, engine.top_basis.n_features)
    return options, top


def _copy(options, top):
    return OptionSet(*(a.copy() for a in options)), TopLevel(top.weights.copy(), top.alpha.copy())


@pytest.fixture(scope="module")
def classic():
    return _setup("classic")


def test_region_lookup_table_agrees_with_the_graph(classic):
    world, tr, graph, regions, engine = classic
    cells = np.rint(graph.nodes * (world.state_high - world.state_low) + world.state_low)
    np.testing.assert_array_equal(engine.regions(cells), regions.labels)
    every = engine.regions(world.all_states())
    assert np.all((every >= 0) & (every < regions.n_regions))
    low, high = engine.lookup.low, engine.lookup.high
    assert np.all(high > low)


def test_fast_replay_matches_plain(classic):
    world, tr, graph, regions, engine = classic
    fast, _ = _fresh(engine, regions)
    plain, _ = _fresh(engine, regions)
    engine.replay(fast, tr, passes=2)
    replay_options_plain(engine, plain, tr, passes=2)
    assert np.abs(fast.weights).max() > 1.0  # it learned something
    assert np.array_equal(fast.weights, plain.weights)
    assert np.array_equal(fast.alpha, plain.alpha)


@functools.lru_cache(maxsize=None)
def _setup_cached(world_name, seed):
    return _setup(world_name, seed=seed)


# game5: 6 dims, so the options' full order-3 basis has 4^6 = 4,096 features (the kernel reuses
# repeated features and shares products between options). Kernel and reference sum every dot
# product left to right (datlan.agents.reference), so they agree bit for bit on every seed;
# game5 with world seed 3 is the world where a BLAS-summed reference once flipped a tie.
@pytest.mark.parametrize("world_name, world_seed, interrupt", [("classic", 0, False), ("classic", 0, True),
                                                               ("game1", 3, False), ("game5", 3, True)])
@settings(max_examples=3, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_fast_run_equals_plain_bit_for_bit(world_name, world_seed, interrupt, seed):
    world, tr, graph, regions, engine = _setup_cached(world_name, world_seed)
    engine = Engine(world, engine.top_basis, engine.option_basis, engine.lookup,
                    dataclasses.replace(engine.config, interrupt=interrupt))
    options, top = _fresh(engine, regions)
    engine.replay(options, tr, passes=1)
    fast_o, fast_t = _copy(options, top)
    plain_o, plain_t = _copy(options, top)
    n = 6
    fast_rng, plain_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    r1, s1, k1 = engine.run(fast_t, fast_o, fast_rng, first_episode=0, n_episodes=n)
    r2, s2, k2 = run_episodes_plain(engine, plain_t, plain_o, plain_rng, first_episode=0, n_episodes=n)
    assert k1.sum() > 0  # options ran on this seed: the comparison covers option steps, not primitives alone
    assert np.array_equal(s1, s2) and np.array_equal(k1, k2) and np.array_equal(r1, r2)
    assert np.array_equal(fast_t.weights, plain_t.weights) and np.array_equal(fast_o.weights, plain_o.weights)
    assert np.array_equal(fast_t.alpha, plain_t.alpha) and np.array_equal(fast_o.alpha, plain_o.alpha)
    assert fast_rng.bit_generator.state == plain_rng.bit_generator.state

    # greedy rollouts of what was learned, options selectable, ties drawn alike
    fast_rng, plain_rng = np.random.default_rng(seed + 1), np.random.default_rng(seed + 1)
    starts = world.eval_starts[:: max(1, len(world.eval_starts) // 4)]
    for start in starts:
        fast, fast_choices = engine.rollout(fast_t, fast_o, start, fast_rng, episode=n, max_steps=300, closed_form=False)
        plain, plain_choices = engine_rollout_plain(engine, fast_t, fast_o, start, plain_rng, episode=n, max_steps=300)
        assert fast.done == plain.done and np.array_equal(fast_choices, plain_choices)
        assert np.array_equal(fast.states, plain.states) and np.array_equal(fast.actions, plain.actions)
        assert np.array_equal(fast.rewards, plain.rewards)
    assert fast_rng.bit_generator.state == plain_rng.bit_generator.state


def test_options_ran_in_the_compared_runs():
    """The comparison above exercises options: on classic they run in the first episodes."""
    world, tr, graph, regions, engine = _setup_cached("classic", 0)
    options, top = _fresh(engine, regions)
    _, _, in_options = engine.run(top, options, np.random.default_rng(11), first_episode=0, n_episodes=6)
    assert in_options.sum() > 0


def test_same_seed_same_run(classic):
    world, tr, graph, regions, engine = classic
    results = []
    for _ in range(2):
        options, top = _fresh(engine, regions)
        engine.replay(options, tr, passes=1)
        out = engine.run(top, options, np.random.default_rng(5), first_episode=0, n_episodes=5)
        results.append((out, top.weights.copy(), options.weights.copy()))
    for a, b in zip(results[0][0], results[1][0]):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(results[0][1], results[1][1])
    np.testing.assert_array_equal(results[0][2], results[1][2])


def test_gestating_options_learn_but_are_never_chosen(classic):
    world, tr, graph, regions, engine = classic
    options, top = _fresh(engine, regions, selectable_from=10**6)
    before = options.weights.copy()
    _, steps, option_steps = engine.run(top, options, np.random.default_rng(2), first_episode=0, n_episodes=3)
    assert option_steps.sum() == 0
    assert steps.sum() > 0
    assert not np.array_equal(before, options.weights)  # off-policy updates inside the initiation sets
    np.testing.assert_array_equal(top.weights[world.n_actions:], 0.0)  # never valued while gestating


def test_initial_value_when_selectable():
    options = OptionSet(
        source=np.array([0, 1]), target=np.array([1, 0]), weights=np.zeros((2, 4, 3)),
        alpha=np.ones(2), selectable_from=np.array([5, 7]), initial_value=np.array([42.0, np.nan]),
        value_low=np.full(2, -np.inf), value_high=np.full(2, np.inf),
    )
    top = np.full((6, 3), 9.0)
    activate_options(options, top, 4, 4)
    np.testing.assert_array_equal(top, 9.0)  # not yet
    activate_options(options, top, 4, 5)
    np.testing.assert_array_equal(top[4], [42.0, 0.0, 0.0])  # Q(s, o) = 42 everywhere (bias feature)
    activate_options(options, top, 4, 7)
    np.testing.assert_array_equal(top[5], 9.0)  # NaN keeps the learned value


def test_arrays_round_trip(classic):
    world, tr, graph, regions, engine = classic
    options, top = _fresh(engine, regions)
    engine.replay(options, tr, passes=1)
    again = OptionSet.from_arrays(options.to_arrays())
    for a, b in zip(options, again):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(TopLevel.from_arrays(top.to_arrays()).weights, top.weights)


def test_q_values_shapes(classic):
    world, tr, graph, regions, engine = classic
    options, top = _fresh(engine, regions)
    states = world.all_states()[:7]
    assert engine.q_values(top, states).shape == (7, world.n_actions + options.n_options)
    assert engine.option_q_values(options, states).shape == (7, options.n_options, world.n_actions)


def test_region_boxes_known_answer():
    low, high = region_boxes(np.array([[0.0, 0.5], [0.2, 0.5], [1.0, 1.0]]), np.array([0, 0, 1]), 3)
    np.testing.assert_array_equal(low, [[0.0, 0.5], [1.0, 1.0], [0.0, 0.0]])
    np.testing.assert_array_equal(high, [[0.2, 1.5], [2.0, 2.0], [1.0, 1.0]])


def test_value_bounds_known_answer():
    low, high = value_bounds(np.array([-1.0, -10.0, 999.0]), np.array([False, False, True]), -1.0, 100.0, 0.95)
    assert (low, high) == pytest.approx((-200.0, 100.0))


def test_crossing_pairs_are_directed():
    np.testing.assert_array_equal(crossing_pairs([0, 1, 1, 2, 0], [1, 1, 2, 2, 1]), [[0, 1], [1, 2]])


def test_option_policies_reach_their_target_room():
    """The issue's known answer: on classic, options learned off policy from random episodes
    reach their target region from every state of their initiation set.

    Regions are the true rooms (each hallway given to one of its rooms), so that the test is
    about option learning alone; options exist for the room pairs the walk crossed.
    """
    world = load_world("classic")
    rng = np.random.default_rng(0)
    tr = explore(world, 40, rng)
    graph = connectivity_graph(world.scale(tr.state), world.scale(tr.next_state), discrete=True)
    cells = np.rint(graph.nodes * (world.state_high - world.state_low) + world.state_low).astype(int)
    hallway_room = {(3, 6): 0, (6, 2): 0, (7, 9): 3, (10, 6): 2}
    regions = regions_from_labels(graph, [hallway_room.get(tuple(c), classic_room(c)) for c in cells])
    lookup = region_lookup(world, graph, regions)
    cfg = GslConfig()
    # order 5, not the paper's 3: with 3 features per axis an option cannot resolve a one-cell
    # doorway and fails from part of its room (docs/gsl.md has the measured table)
    engine = Engine(world, FourierBasis(2, cfg.order), FourierBasis(2, 5), lookup, cfg.engine)
    pairs = crossing_pairs(engine.regions(tr.state), engine.regions(tr.next_state))
    options = options_from_regions(regions, world.n_actions, engine.option_basis.n_features, pairs=pairs)
    engine.replay(options, tr)
    assert options.n_options == 7  # 8 ordered room pairs, minus the one out of the goal's room
    goal = tuple(world.layout.goal)
    for o in range(options.n_options):
        for start in world.all_states():
            if engine.regions(start)[0] != options.source[o] or tuple(start.astype(int)) == goal:
                continue
            state = start
            for _ in range(cfg.engine.max_option_steps):
                action = int(np.argmax(engine.option_q_values(options, state)[0, o]))
                state, _, done = world.step(state, action)
                if done or engine.regions(state)[0] != options.source[o]:
                    break
            assert engine.regions(state)[0] == options.target[o], (o, start)


@pytest.mark.parametrize("d, order, kind", [(2, 3, "full"), (6, 3, "full"), (6, 5, "coupled"), (4, 2, "independent")])
def test_fourier_repeats_name_the_row_with_the_zero_dims_dropped(d, order, kind):
    basis = FourierBasis(d, order, kind)
    repeats = fourier_repeats(basis.coefficients_)
    assert repeats.shape == (2**d, basis.n_features)
    for mask in range(2**d):
        live = (mask >> np.arange(d)) & 1
        np.testing.assert_array_equal(basis.coefficients_[repeats[mask]], basis.coefficients_ * live)
        assert (repeats[mask] <= np.arange(basis.n_features)).all()  # filled before it is copied
    np.testing.assert_array_equal(repeats[-1], np.arange(basis.n_features))  # no zero: compute all


def test_fourier_repeats_off_for_coefficients_it_cannot_encode():
    assert fourier_repeats(np.array([[0.0, 0.5], [1.0, 0.0]])).shape == (0, 2)
    assert fourier_repeats(np.zeros((1, 9))).shape == (0, 1)  # more dims than the table covers


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from([0.0, 0.0, 1.0, 0.25, 1.0 / 3.0, 0.7071]), min_size=6, max_size=6),
       st.sampled_from([(6, 3, "full"), (6, 5, "coupled")]))
def test_fourier_with_repeats_is_bit_identical_to_fourier_features(x, basis_args):
    basis = FourierBasis(*basis_args)
    x = np.array(x)
    fast, plain = np.empty(basis.n_features), np.empty(basis.n_features)
    _fourier(basis.coefficients_, fourier_repeats(basis.coefficients_), x, fast)
    fourier_features(basis.coefficients_, x, plain)
    assert fast.tobytes() == plain.tobytes()


@pytest.mark.parametrize("n_rows", [1, 2, 3, 4, 5, 7, 9])
def test_row_dots_are_bit_identical_to_one_dot_per_row(n_rows):
    rng = np.random.default_rng(n_rows)
    w, f = rng.normal(size=(n_rows, 4096)), rng.normal(size=4096)
    out = np.empty(n_rows)
    _row_dots(w, f, out)
    assert out.tobytes() == np.array([_dot(row, f) for row in w]).tobytes()



def test_a_run_in_two_calls_learns_what_one_call_learns():
    """The kernel keeps each option's values from one step to the next (and skips features no
    option reads); none of that may carry over between episodes or calls."""
    world, tr, graph, regions, engine = _setup("game1", seed=3)
    options, top = _fresh(engine, regions)
    engine.replay(options, tr, passes=1)
    (one_o, one_t), (two_o, two_t) = _copy(options, top), _copy(options, top)
    rng_one, rng_two = np.random.default_rng(4), np.random.default_rng(4)
    whole = engine.run(one_t, one_o, rng_one, first_episode=0, n_episodes=8)
    parts = [engine.run(two_t, two_o, rng_two, first_episode=e, n_episodes=4) for e in (0, 4)]
    for a, b in zip(whole, zip(*parts)):
        assert a.tobytes() == np.concatenate(b).tobytes()
    assert whole[2].sum() > 0  # options ran
    assert one_o.weights.tobytes() == two_o.weights.tobytes() and one_t.weights.tobytes() == two_t.weights.tobytes()


def _rollouts(engine, top, options, starts, seed, episode, cap):
    """Closed-form and full greedy episodes from ``starts`` (one generator each, as an
    evaluation runs them): asserts they agree and returns where each closed form began."""
    from datlan.agents.options import NO_CHAIN, greedy_rollout

    fast_rng, full_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    began = []
    for start in starts:
        runs = []
        for rng, closed_form in ((fast_rng, True), (full_rng, False)):
            states, actions = np.empty((cap + 1, engine.world.state_dim)), np.empty(cap, dtype=np.int64)
            rewards, choices = np.empty(cap), np.empty(cap, dtype=np.int64)
            n, done, closed_from = greedy_rollout(
                engine.world.params, engine.lookup, options, top.weights, engine.top_arrays_, engine.option_arrays_,
                engine.config.max_option_steps, engine.config.interrupt, episode, np.asarray(start, dtype=np.float64),
                cap, rng, False, states, actions, rewards, choices, closed_form, *engine.no_chain(), NO_CHAIN)
            runs.append(((n, done), states[: n + 1], actions[:n], rewards[:n], choices[:n], closed_from))
        (fast, full) = runs
        assert fast[0] == full[0] and full[-1] == -1
        for a, b in zip(fast[1:5], full[1:5]):
            assert np.array_equal(a, b)
        began.append(fast[-1])
    assert fast_rng.bit_generator.state == full_rng.bit_generator.state
    return np.array(began)


def test_closed_form_of_an_option_that_bumps_a_wall_until_its_timeout(classic):
    """One option chosen wherever it is available; its policy is 'north'. From a start in its
    region whose column runs north to a wall inside the region, the option bumps the wall until
    its timeout; the next decision is at the wall cell, and so is the one after it: the cycle is
    one option run, and the closed form starts at the third decision."""
    world, tr, graph, regions, engine = classic
    options, top = _fresh(engine, regions)
    o, steps = 0, engine.config.max_option_steps
    constant = np.flatnonzero((engine.top_basis.coefficients_ == 0).all(axis=1))[0]
    option_constant = np.flatnonzero((engine.option_basis.coefficients_ == 0).all(axis=1))[0]
    top.weights[world.n_actions + o, constant] = 100.0        # outside its region the primitives tie
    options.weights[o, 0, option_constant] = 1.0              # north, untied
    walls, goal = world.params.walls, tuple(world.params.goal)
    starts, expected = [], []
    for state in world.all_states():
        row, col = int(state[0]), int(state[1])
        column = [(r, col) for r in range(row, 0, -1) if not walls[r, col]]
        column = column[: next((i for i in range(1, len(column)) if column[i][0] != column[i - 1][0] - 1), len(column))]
        d = len(column) - 1
        inside = all(engine.regions(np.array(c, float))[0] == options.source[o] for c in column)
        if inside and goal not in column and d < steps:
            starts.append(state)
            expected.append(2 * steps if d > 0 else steps)
    assert len(starts) > 5
    began = _rollouts(engine, top, options, starts, 0, 10**6, 300)
    np.testing.assert_array_equal(began, expected)


@pytest.mark.parametrize("interrupt, max_option_steps", [(False, 20), (True, 20), (False, 3), (True, 5)])
def test_closed_form_equals_the_full_run_for_random_and_tied_policies(classic, interrupt, max_option_steps):
    world, tr, graph, regions, engine = classic
    engine = Engine(world, engine.top_basis, engine.option_basis, engine.lookup,
                    dataclasses.replace(engine.config, interrupt=interrupt, max_option_steps=max_option_steps))
    constant = np.flatnonzero((engine.top_basis.coefficients_ == 0).all(axis=1))[0]
    rng = np.random.default_rng(1)
    closed = 0
    for trial in range(6):
        options, top = _fresh(engine, regions)
        top.weights[:] = rng.normal(size=top.weights.shape)
        top.weights[world.n_actions:, constant] += 2.0  # options are chosen often
        options.weights[:] = rng.normal(size=options.weights.shape)
        if trial % 3 == 2:
            options.weights[:, 1] = options.weights[:, 0]  # options' north and south tie: draws
        began = _rollouts(engine, top, options, world.eval_starts[::6], trial, 10**6, 400)
        closed += (began >= 0).sum()
    assert closed > 0


def test_closed_form_equals_the_full_run_for_a_learned_engine(classic):
    world, tr, graph, regions, engine = classic
    options, top = _fresh(engine, regions)
    engine.replay(options, tr, passes=1)
    engine.run(top, options, np.random.default_rng(3), first_episode=0, n_episodes=8)
    began = _rollouts(engine, top, options, world.eval_starts, 4, 8, 2000)
    assert (began >= 0).any()
    trajectory, choices = engine.rollout(top, options, world.eval_starts[0], np.random.default_rng(4), episode=8)
    full, full_choices = engine.rollout(top, options, world.eval_starts[0], np.random.default_rng(4), episode=8,
                                        closed_form=False)
    assert np.array_equal(trajectory.states, full.states) and np.array_equal(choices, full_choices)
