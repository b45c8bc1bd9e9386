"""Pooling several sources' knowledge into one source domain (datlan/agents/pooled.py): known
answers on hand-made knowledge, one source is the identity, and a multi-source DATL_AN learns
end to end on tiny Four Room worlds."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "skills"))
from gsl_worlds import load_world  # noqa: E402

from datlan.agents.datlan import DatlanAgent, DatlanConfig, SourceKnowledge  # noqa: E402
from datlan.agents.gsl import GSL  # noqa: E402
from datlan.agents.pooled import pool_knowledge, region_offsets, sample_offsets  # noqa: E402
from datlan.rng import make_rng  # noqa: E402
from datlan.transfer.dann import DannConfig  # noqa: E402
from datlan.transfer.samples import Samples  # noqa: E402


def hand_made(n: int, n_regions: int, options: list[tuple[int, int]], base: float, d: int = 2, a: int = 3,
              q: bool = False) -> SourceKnowledge:
    """``n`` samples of a ``d``-dimensional, ``a``-action world whose values all start at ``base``
    (so that each source's entries are recognisable in the pool)."""
    states = base + np.arange(n * d, dtype=np.float64).reshape(n, d)
    next_states = base + 100 + np.arange(n * a * d, dtype=np.float64).reshape(n, a, d)
    rewards = base + np.arange(n * a, dtype=np.float64).reshape(n, a)
    done = (np.arange(n * a).reshape(n, a) % 2).astype(bool)
    samples = Samples(states, next_states, rewards, done, base + np.ones((n, a)) if q else None)
    labels = np.arange(n, dtype=np.int64) % n_regions
    source = np.array([i for i, _ in options], dtype=np.int64)
    target = np.array([j for _, j in options], dtype=np.int64)
    option_q = base + np.arange(n * len(options) * a, dtype=np.float64).reshape(n, len(options), a) + 1
    adjacency = np.zeros((n_regions, n_regions))
    for i, j in options:
        adjacency[i, j] = adjacency[j, i] = 1.0
    return SourceKnowledge(samples, labels, source, target, option_q, adjacency)


A = hand_made(4, 2, [(0, 1), (1, 0)], base=0.0)
B = hand_made(3, 3, [(0, 2), (2, 1), (1, 2)], base=1000.0)


def test_one_source_is_returned_unchanged():
    assert pool_knowledge([A]) is A
    pooled = pool_knowledge([A], ["env1"])
    for key, value in A.to_arrays().items():
        assert pooled.to_arrays()[key].tobytes() == value.tobytes(), key


def test_offsets_are_the_earlier_sources_counts():
    assert region_offsets([A, B]).tolist() == [0, 2]
    assert sample_offsets([A, B]).tolist() == [0, 4]
    assert region_offsets([A, B, A]).tolist() == [0, 2, 5]
    assert sample_offsets([B, A, B]).tolist() == [0, 3, 7]


def test_two_sources_pool_by_known_answers():
    pooled = pool_knowledge([A, B], ["a", "b"])
    # samples in source order
    assert np.array_equal(pooled.samples.states, np.concatenate([A.samples.states, B.samples.states]))
    assert np.array_equal(pooled.samples.x, np.concatenate([A.samples.x, B.samples.x]))
    assert pooled.samples.q is None
    # A's labels 0,1,0,1 stay; B's 0,1,2 become 2,3,4: pooled skill id = offset + skill
    assert pooled.labels.tolist() == [0, 1, 0, 1, 2, 3, 4]
    assert pooled.labels.dtype == np.int64
    assert pooled.n_regions == 5
    # options i -> j of B live inside B: offset by 2
    assert pooled.option_source.tolist() == [0, 1, 2, 4, 3]
    assert pooled.option_target.tolist() == [1, 0, 4, 3, 4]
    # option_q: A's rows hold A's two options, B's rows B's three; zeros elsewhere
    assert pooled.option_q.shape == (7, 5, 3)
    assert np.array_equal(pooled.option_q[:4, :2], A.option_q)
    assert np.array_equal(pooled.option_q[4:, 2:], B.option_q)
    assert not pooled.option_q[:4, 2:].any() and not pooled.option_q[4:, :2].any()
    # the region graph is block diagonal
    assert np.array_equal(pooled.region_adjacency[:2, :2], A.region_adjacency)
    assert np.array_equal(pooled.region_adjacency[2:, 2:], B.region_adjacency)
    assert not pooled.region_adjacency[:2, 2:].any() and not pooled.region_adjacency[2:, :2].any()
    # it saves and loads as any source knowledge
    again = SourceKnowledge.from_arrays(pooled.to_arrays())
    assert np.array_equal(again.option_q, pooled.option_q) and np.array_equal(again.labels, pooled.labels)


def test_every_option_reads_only_its_own_sources_samples():
    """Algorithm 1 reads option_q[sample, :, option] for the samples of the option's own pooled
    skill: those rows are the option's own source's, with its own values."""
    pooled = pool_knowledge([A, B, A])
    sources = [A, B, A]
    owner = np.repeat(np.arange(3), [len(k.option_source) for k in sources])  # source of each pooled option
    for o, i in enumerate(pooled.option_source):
        rows = np.flatnonzero(pooled.labels == i)
        first = sample_offsets(sources)[owner[o]]
        assert ((rows >= first) & (rows < first + len(sources[owner[o]].labels))).all(), o
        local = o - np.flatnonzero(owner == owner[o])[0]
        assert np.array_equal(pooled.option_q[rows, o], sources[owner[o]].option_q[rows - first, local])


def test_sample_q_values_pool_too():
    qa, qb = hand_made(2, 1, [], base=0.0, q=True), hand_made(2, 1, [], base=5.0, q=True)
    pooled = pool_knowledge([qa, qb])
    assert pooled.samples.q.tolist() == [[1.0] * 3] * 2 + [[6.0] * 3] * 2
    assert pooled.option_q.shape == (4, 0, 3) and pooled.option_source.shape == (0,)


@pytest.mark.parametrize("other, message", [
    (hand_made(2, 1, [], base=0.0, d=3), "dimension 3 and 3 actions"),
    (hand_made(2, 1, [], base=0.0, a=4), "dimension 2 and 4 actions"),
    (hand_made(2, 1, [], base=0.0, q=True), "include_q"),
])
def test_sources_of_another_shape_are_refused(other, message):
    with pytest.raises(ValueError, match=message) as err:
        pool_knowledge([A, other], ["env1", "env9"])
    assert "env9" in str(err.value)


def test_no_source_or_names_of_another_count_are_refused():
    with pytest.raises(ValueError, match="at least one"):
        pool_knowledge([])
    with pytest.raises(ValueError, match="2 sources but 1 names"):
        pool_knowledge([A, B], ["a"])


@pytest.fixture(scope="module")
def two_sources():
    out = []
    for k, name in enumerate(("classic", "env2")):
        world = load_world(name)
        gsl = GSL()
        gsl.learn(world, 30, make_rng(k, "source", name))
        out.append(SourceKnowledge.from_gsl(gsl, world, make_rng(k, "source_samples", name)))
    return out


def test_a_multi_source_agent_learns_end_to_end(two_sources):
    pooled = pool_knowledge(two_sources, ["classic", "env2"])
    first_regions = two_sources[0].n_regions
    target = load_world("env3")
    agent = DatlanAgent(DatlanConfig(gestation_episodes=2), pooled, DannConfig(n_steps=200, eval_every=100))
    curve = agent.learn(target, 14, make_rng(3, "target"))
    t = agent.transfer_
    assert curve.returns.shape == (14,) and np.isfinite(curve.returns).all()
    assert t.fitness.shape == (pooled.n_regions,) and t.admissible.shape == (pooled.n_regions,)
    # the target's skill ids are pooled ones, and every mapped source sample has its target sample's skill
    kept_labels = t.target_labels[t.kept]
    assert np.array_equal(pooled.labels[t.mapping.source_index], kept_labels)
    # each option lives inside one source: its pooled i and j are on the same side of the offset
    opts = agent.options_
    assert np.array_equal(opts.source >= first_regions, opts.target >= first_regions)
    assert agent.evaluate(target, make_rng(3, "eval")) is not None
    # same seed, same learning
    again = DatlanAgent(DatlanConfig(gestation_episodes=2), pool_knowledge(two_sources),
                        DannConfig(n_steps=200, eval_every=100))
    curve_again = again.learn(target, 14, make_rng(3, "target"))
    assert curve_again.returns.tobytes() == curve.returns.tobytes()
    assert curve_again.interactions.tobytes() == curve.interactions.tobytes()
