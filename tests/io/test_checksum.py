"""Checksums: any changed byte of an artifact is refused on read, and sealing is deterministic.

For a small artifact of each kind (parquet, safetensors, MCAP, graph JSON) every byte position is
flipped, with three masks (lowest bit, highest bit, all bits), and the reader must raise an
``ArtifactError`` naming the file and the producing stage every time.
"""

from __future__ import annotations

import hashlib
import os

import networkx as nx
import numpy as np
import pytest

from datlan.io import ArtifactError, CorruptArtifactError, load_model, read_table, save_model, write_table
from datlan.io.checksum import PLACEHOLDER, ChecksumError, seal, verify
from datlan.io.graphs import read_graph, write_graph
from datlan.io.inspect import summarize
from datlan.io.mcap import McapWriter, read_mcap


def _parquet(path):
    write_table(path, {"scenario": ["S1", "S2"], "agent": ["gsl", "sarsa"], "seed": [0, 1],
                       "metric": ["jumpstart", "jumpstart"], "value": [1.5, None]}, "metrics",
                metadata={"profile": "smoke", "seeds": [0, 1]})
    return lambda p: read_table(p, "metrics", producer="compute_metrics")


def _safetensors(path):
    save_model(path, {"w": np.arange(6, dtype=np.float32).reshape(2, 3), "b": np.ones(2)}, metadata={"profile": "smoke"})
    return lambda p: load_model(p, producer="train_dann")


def _mcap(path):
    with McapWriter(path, metadata={"env": "env1"}) as log:
        for episode in range(3):
            log.write("/explore/env1/seed_0", "exploration_step", {
                "seed": 0, "episode": episode, "t": 0, "state": [0.0, 0.0], "action": 3, "reward": -1.0,
                "next_state": [0.0, 1.0], "done": False})
    return lambda p: list(read_mcap(p, producer="explore"))


def _graph(path):
    graph = nx.Graph(env="env1", seed=0)
    graph.add_edge(0, 1, weight=2.0)
    graph.nodes[0]["region"], graph.nodes[1]["region"] = 0, 1
    write_graph(path, graph)
    return lambda p: read_graph(p, producer="extract_skills")


KINDS = {"m.parquet": _parquet, "m.safetensors": _safetensors, "e.mcap": _mcap, "g.json": _graph}


def _flip_every_byte(tmp_path, name, masks_of):
    path = tmp_path / name
    reader = KINDS[name](path)
    raw = path.read_bytes()
    reader(path)  # the intact file reads
    assert len(raw) < 4096  # small enough to try every position
    missed = []
    for i in range(len(raw)):
        for mask in masks_of(i):
            damaged = bytearray(raw)
            damaged[i] ^= mask
            path.write_bytes(bytes(damaged))
            try:
                reader(path)
            except ArtifactError as err:
                assert str(path) in str(err) and "run `dvc repro" in str(err)
            else:
                missed.append((mask, i))
    assert missed == []


@pytest.mark.parametrize("name", list(KINDS))
def test_every_flipped_byte_is_refused(tmp_path, name):
    """Every position, one nonzero XOR mask per position drawn from a seeded generator."""
    masks = np.random.default_rng(13).integers(1, 256, size=4096)
    _flip_every_byte(tmp_path, name, lambda i: (int(masks[i]),))


#: The long forms of the fault tests run with ``DATLAN_LONG_FAULTS=1`` (docs/artifacts.md, "Fault tests").
LONG = pytest.mark.skipif(not os.environ.get("DATLAN_LONG_FAULTS"), reason="long form: set DATLAN_LONG_FAULTS=1")


@pytest.mark.slow
@LONG
@pytest.mark.parametrize("name", list(KINDS))
def test_every_bit_pattern_flip_is_refused(tmp_path, name):
    """The long form: every position with the lowest bit, the highest bit and all bits flipped."""
    _flip_every_byte(tmp_path, name, lambda i: (0x01, 0x80, 0xFF))


@pytest.mark.parametrize("name", list(KINDS))
def test_truncated_files_are_refused_and_inspect_says_so(tmp_path, name):
    path = tmp_path / name
    reader = KINDS[name](path)
    raw = path.read_bytes()
    for cut in sorted({1, 8, len(raw) // 2, len(raw) - 8, len(raw) - 1}):
        path.write_bytes(raw[:cut])
        with pytest.raises(ArtifactError):
            reader(path)
    path.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ArtifactError) as err:
        summarize(path)
    assert any(word in str(err.value) for word in ("corrupt", "truncated", "not a", "cannot be read"))


@pytest.mark.parametrize("name", list(KINDS))
def test_the_checksum_is_deterministic(tmp_path, name):
    digests = []
    for run in ("a", "b"):
        (tmp_path / run).mkdir()
        KINDS[name](tmp_path / run / name)
        digests.append(hashlib.sha256((tmp_path / run / name).read_bytes()).hexdigest())
    assert digests[0] == digests[1]


def test_seal_and_verify_known_answer():
    body = b'{"a": 1, "datlan_sha256": "' + PLACEHOLDER.encode() + b'"}'
    sealed = seal(body)
    assert len(sealed) == len(body)
    assert sealed[:27] + PLACEHOLDER.encode() + sealed[91:] == body
    assert sealed[27:91] == hashlib.sha256(body).hexdigest().encode()
    verify(sealed)
    with pytest.raises(ChecksumError, match="checksum mismatch"):
        verify(sealed.replace(b'"a": 1', b'"a": 2'))
    with pytest.raises(ChecksumError, match="no datlan_sha256 checksum field"):
        verify(b'{"a": 1}')
    with pytest.raises(ValueError, match="placeholder"):
        seal(sealed)


def test_a_corrupt_upstream_file_names_the_stage_that_makes_it(tmp_path):
    path = tmp_path / "samples.parquet"
    reader = _parquet(path)
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 3] ^= 0x10
    path.write_bytes(bytes(raw))
    with pytest.raises(CorruptArtifactError, match=r"samples.parquet: corrupt: .*'compute_metrics'"):
        reader(path)
