"""Several sources as one: the pooled source knowledge of a multi-source DATL_AN (docs/transfer.md, "Several sources").

The paper transfers from one source task and names several as future work (its conclusion).
Here a multi-source scenario pools its sources into ONE source domain, so that the DANN, the
KNN filter, the inter-task mapping and Algorithm 1 run unchanged on it:

- the samples are concatenated in source order;
- each sample's skill id becomes its pooled skill id ``offset_k + r`` (source ``k``'s skill
  ``r``; ``offset_k`` is the number of regions of the sources before ``k``), so a pooled skill
  is a ``(source, skill)`` pair;
- every source option ``i -> j`` lives inside its own source: it becomes ``offset_k + i ->
  offset_k + j``;
- ``option_q`` is block-structured: a sample's row holds its own source's options' values and
  zeros elsewhere. Algorithm 1 reads ``option_q[source_index, action, option]`` only for a
  source sample of the option's own pooled skill (the mapping pairs a target sample only with
  source samples of its own skill), so the zeros are never read;
- the region graph is block diagonal: no region of one source is adjacent to a region of
  another.

Pooling a single source returns it unchanged (the same object), so a single-source scenario
takes exactly the paper's path.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from datlan.agents.datlan import SourceKnowledge
from datlan.transfer.samples import Samples

__all__ = ["region_offsets", "sample_offsets", "pool_knowledge"]


def region_offsets(knowledge: Sequence[SourceKnowledge]) -> np.ndarray:
    """``(K,)`` int64: the first pooled skill id of each source (the regions of the sources before it)."""
    counts = np.array([k.n_regions for k in knowledge], dtype=np.int64)
    return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)


def sample_offsets(knowledge: Sequence[SourceKnowledge]) -> np.ndarray:
    """``(K,)`` int64: the index of each source's first sample among the pooled samples."""
    counts = np.array([len(k.labels) for k in knowledge], dtype=np.int64)
    return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)


def _check(knowledge: Sequence[SourceKnowledge], names: Sequence[str]) -> None:
    first, name = knowledge[0], names[0]
    for k, other in zip(knowledge[1:], names[1:]):
        if k.samples.states.shape[1] != first.samples.states.shape[1] or k.samples.n_actions != first.samples.n_actions:
            raise ValueError(f"source {other} has states of dimension {k.samples.states.shape[1]} and "
                             f"{k.samples.n_actions} actions, source {name} {first.samples.states.shape[1]} and "
                             f"{first.samples.n_actions}: pooled sources must be worlds of one shape (pool sources "
                             "with the same state variables and actions)")
        if (k.samples.q is None) != (first.samples.q is None):
            raise ValueError(f"source {other} {'has no' if k.samples.q is None else 'has'} sample Q-values and source "
                             f"{name} {'has' if k.samples.q is None else 'has none'}: learn every source with one "
                             "agents.datlan_mf.samples.include_q")


def pool_knowledge(knowledge: Sequence[SourceKnowledge], names: Sequence[str] | None = None) -> SourceKnowledge:
    """The pooled source knowledge of ``knowledge`` (one per source, in source order).

    Parameters
    ----------
    knowledge : sequence of SourceKnowledge
        ``K >= 1`` sources of one state dimension and action count.
    names : sequence of str, optional
        The sources' names, for messages (``source 0``, ``source 1``, ... by default).

    Returns
    -------
    SourceKnowledge
        ``knowledge[0]`` itself when ``K == 1``; otherwise samples concatenated in source
        order (``N = sum N_k``), labels and options offset by :func:`region_offsets`,
        ``option_q (N, sum O_k, A)`` block-structured and ``region_adjacency (R, R)`` block
        diagonal (``R = sum R_k``).
    """
    knowledge = list(knowledge)
    if not knowledge:
        raise ValueError("pool_knowledge needs at least one source's knowledge, got none")
    names = list(names) if names is not None else [f"source {k}" for k in range(len(knowledge))]
    if len(names) != len(knowledge):
        raise ValueError(f"pool_knowledge got {len(knowledge)} sources but {len(names)} names ({names})")
    if len(knowledge) == 1:
        return knowledge[0]
    _check(knowledge, names)
    offsets, starts = region_offsets(knowledge), sample_offsets(knowledge)
    n_samples = int(sum(len(k.labels) for k in knowledge))
    n_options = int(sum(len(k.option_source) for k in knowledge))
    n_regions = int(sum(k.n_regions for k in knowledge))
    n_actions = knowledge[0].option_q.shape[2]
    option_q = np.zeros((n_samples, n_options, n_actions), dtype=np.float64)  # (N, O, A)
    adjacency = np.zeros((n_regions, n_regions), dtype=np.float64)            # (R, R)
    first_option = 0
    for k, offset, start in zip(knowledge, offsets, starts):
        n, o, r = len(k.labels), len(k.option_source), k.n_regions
        option_q[start:start + n, first_option:first_option + o] = k.option_q
        adjacency[offset:offset + r, offset:offset + r] = k.region_adjacency
        first_option += o
    samples = [k.samples for k in knowledge]
    pooled = Samples(np.concatenate([s.states for s in samples]), np.concatenate([s.next_states for s in samples]),
                     np.concatenate([s.rewards for s in samples]), np.concatenate([s.done for s in samples]),
                     None if samples[0].q is None else np.concatenate([s.q for s in samples]))
    return SourceKnowledge(
        samples=pooled,
        labels=np.concatenate([k.labels.astype(np.int64) + off for k, off in zip(knowledge, offsets)]),
        option_source=np.concatenate([k.option_source.astype(np.int64) + off for k, off in zip(knowledge, offsets)]),
        option_target=np.concatenate([k.option_target.astype(np.int64) + off for k, off in zip(knowledge, offsets)]),
        option_q=option_q, region_adjacency=adjacency)
