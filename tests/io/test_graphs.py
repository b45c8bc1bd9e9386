"""Node-link JSON graphs: round trips, stable bytes, tuple ids, corrupt files."""

import json

import networkx as nx
import numpy as np
import pytest

from datlan.io.errors import CorruptArtifactError, MissingArtifactError
from datlan.io.graphs import graph_metadata, read_graph, write_graph


def _region_graph():
    g = nx.Graph(env="classic", seed=np.int64(3), coordinates="row_col")
    for node, (row, col, region) in enumerate([(1, 1, 0), (1, 2, 0), (1, 3, 1), (2, 3, 1)]):
        g.add_node(node, state=np.array([row, col], dtype=float), region=np.int64(region))
    g.add_weighted_edges_from([(0, 1, 2.0), (1, 2, np.float64(1.5)), (2, 3, 4.0)])
    return g


def _same(a, b):
    assert list(a.nodes(data=True)) == list(b.nodes(data=True))
    assert list(a.edges(data=True)) == list(b.edges(data=True))
    assert a.graph == b.graph and a.is_directed() == b.is_directed()


def test_metadata_is_stored_apart_from_the_graph_attributes(tmp_path):
    facts = {"stage": "extract_skills", "seeds": [0, 1], "versions": {"numpy": "2.0"}}
    path = write_graph(tmp_path / "g.graph.json", _region_graph(), metadata=facts)
    assert graph_metadata(path) == facts
    assert read_graph(path).graph == {"env": "classic", "seed": 3, "coordinates": "row_col"}
    assert json.loads(path.read_text())["graph"]["datlan_metadata"] == facts
    assert graph_metadata(write_graph(tmp_path / "plain.json", _region_graph())) == {}
    g = _region_graph()
    g.graph["datlan_metadata"] = {}
    with pytest.raises(ValueError, match="'datlan_metadata' is reserved"):
        write_graph(tmp_path / "bad.json", g)


def test_round_trip_with_numpy_attributes(tmp_path):
    g = _region_graph()
    back = read_graph(write_graph(tmp_path / "g.graph.json", g))
    assert back.graph == {"env": "classic", "seed": 3, "coordinates": "row_col"}
    assert back.nodes[2] == {"state": [1.0, 3.0], "region": 1}
    assert list(back.edges(data="weight")) == [(0, 1, 2.0), (1, 2, 1.5), (2, 3, 4.0)]
    # a second round trip is exact
    _same(back, read_graph(write_graph(tmp_path / "h.graph.json", back)))


def test_tuple_node_ids_and_directed_multigraph(tmp_path):
    g = nx.MultiDiGraph()
    g.add_edge((0, 1), (0, 2), key=0, weight=1.0)
    g.add_edge((0, 1), (0, 2), key=1, weight=2.0)
    back = read_graph(write_graph(tmp_path / "g.json", g))
    assert isinstance(back, nx.MultiDiGraph)
    assert sorted(back.edges(keys=True, data="weight")) == [((0, 1), (0, 2), 0, 1.0), ((0, 1), (0, 2), 1, 2.0)]


def test_same_graph_same_bytes_and_sorted_keys(tmp_path):
    a = write_graph(tmp_path / "a.json", _region_graph())
    b = write_graph(tmp_path / "b.json", read_graph(a))
    assert a.read_bytes() == b.read_bytes()
    text = a.read_text()
    assert text.endswith("\n")
    assert text == json.dumps(json.loads(text), sort_keys=True, separators=(",", ":")) + "\n"


def test_any_networkx_user_can_read_it(tmp_path):
    path = write_graph(tmp_path / "g.json", _region_graph())
    g = nx.node_link_graph(json.loads(path.read_text()), edges="edges")
    assert g.number_of_nodes() == 4 and g.number_of_edges() == 3


def test_nan_attribute_refused(tmp_path):
    g = _region_graph()
    g.nodes[0]["value"] = float("nan")
    with pytest.raises(ValueError):
        write_graph(tmp_path / "g.json", g)
    assert not (tmp_path / "g.json").exists()


@pytest.mark.parametrize("content, match", [
    (b'{"nodes": [', "no datlan_sha256 checksum field"),
    (b"\x89PNG garbage", "no datlan_sha256 checksum field"),
    (b"[1, 2]", "not a node-link graph"),
    (b'{"nodes": [], "edges": [], "graph": {}}', "graph format None"),
    (b'{"nodes": [{"x": 1}], "edges": [], "graph": {"datlan_format": "node_link/1"}}', "malformed"),
])
def test_corrupt_graph_refused(tmp_path, content, match):
    """Files with a valid checksum whose content is wrong (as a buggy writer would make) are refused too."""
    import json

    from datlan.io.checksum import PLACEHOLDER, seal

    path = tmp_path / "g.json"
    if content.startswith(b"{") and content.endswith(b"}"):
        content = seal(json.dumps({**json.loads(content), "datlan_sha256": PLACEHOLDER}).encode())
    elif content == b"[1, 2]":
        content = seal(b'[1, 2, "datlan_sha256", "' + PLACEHOLDER.encode() + b'"]')
    path.write_bytes(content)
    with pytest.raises(CorruptArtifactError, match=rf"g\.json: .*{match}.*dvc repro extract_skills"):
        read_graph(path, producer="extract_skills")


def test_truncated_graph_refused(tmp_path):
    path = write_graph(tmp_path / "g.json", _region_graph())
    path.write_bytes(path.read_bytes()[:-30])
    with pytest.raises(CorruptArtifactError, match="corrupt: checksum mismatch"):
        read_graph(path)


def test_missing_graph(tmp_path):
    with pytest.raises(MissingArtifactError, match="dvc repro extract_skills"):
        read_graph(tmp_path / "g.json", producer="extract_skills")
