"""Graphs as node-link JSON (networkx's ``node_link_data`` layout, edges under ``"edges"``).

Any networkx user can load a file with
``nx.node_link_graph(json.load(f), edges="edges")``. Nodes and edges keep their insertion
order, attributes are written with sorted keys, and numpy values become JSON numbers and
lists, so the same graph always gives the same bytes. Graph-level attributes
(``graph.graph``) carry facts such as the environment and seed; the writer's ``metadata`` (the
stage's provenance: docs/artifacts.md, "Provenance") is the graph-level attribute
``datlan_metadata``, read back with :func:`graph_metadata` and left out of :func:`read_graph`'s
graph.

Node ids may be integers, strings, or tuples of those (a grid cell ``(row, col)``); tuples are
stored as JSON lists and come back as tuples. Attribute values come back as JSON types
(lists, not arrays).

Conventions read by ``datlan.inspect``: a node's ``region`` (int) is its accessible region and
its ``state`` (list of floats) its coordinates; with ``graph.graph["coordinates"] ==
"row_col"`` the first two are (row, col) of a grid and are drawn as such.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import networkx as nx

from datlan.io.errors import CorruptArtifactError
from datlan.io.jsonfile import read_json, to_jsonable, write_json

__all__ = ["FORMAT_KEY", "METADATA_KEY", "write_graph", "read_graph", "graph_metadata"]

#: Key of the graph-level attribute marking a datlan node-link file.
FORMAT_KEY = "datlan_format"
#: Key of the graph-level attribute holding the writer's ``metadata`` mapping.
METADATA_KEY = "datlan_metadata"
_FORMAT = "node_link/1"


def _node_id(node: Any) -> Any:
    return list(node) if isinstance(node, tuple) else node


def write_graph(path: str | os.PathLike, graph: nx.Graph, *, metadata: Mapping[str, Any] | None = None) -> Path:
    """Write ``graph`` as node-link JSON to ``path`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination, conventionally ``*.graph.json``.
    graph : networkx.Graph
        Directed or not, multigraph or not.
    metadata : mapping, optional
        JSON-serialisable facts about the file (the stage's provenance), stored with sorted keys
        as the graph attribute ``datlan_metadata``; read back with :func:`graph_metadata`.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> g = nx.Graph(env="classic"); g.add_edge((0, 1), (0, 2), weight=3.0)
    >>> out = write_graph(pathlib.Path(tempfile.mkdtemp()) / "g.graph.json", g)
    >>> list(read_graph(out).edges(data="weight"))
    [((0, 1), (0, 2), 3.0)]
    """
    data = nx.node_link_data(graph, edges="edges")
    if METADATA_KEY in data["graph"]:
        raise ValueError(f"graph attribute {METADATA_KEY!r} is reserved for the writer's metadata")
    data["graph"] = {**data["graph"], FORMAT_KEY: _FORMAT, **({METADATA_KEY: dict(metadata)} if metadata else {})}
    for node in data["nodes"]:
        node["id"] = _node_id(node["id"])
    for edge in data["edges"]:
        edge["source"], edge["target"] = _node_id(edge["source"]), _node_id(edge["target"])
    return write_json(path, to_jsonable(data), indent=None, checksum=True)


def _tuples(value: Any) -> Any:
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def _read_data(path: str | os.PathLike, producer: str | None) -> dict[str, Any]:
    data = read_json(path, producer=producer, require_checksum=True)
    if not isinstance(data, dict) or not {"nodes", "edges", "graph"} <= set(data):
        raise CorruptArtifactError(path, "not a node-link graph (needs 'nodes', 'edges' and 'graph')", producer)
    if data["graph"].get(FORMAT_KEY) != _FORMAT:
        raise CorruptArtifactError(path, f"graph format {data['graph'].get(FORMAT_KEY)!r}, expected {_FORMAT!r}", producer)
    return data


def graph_metadata(path: str | os.PathLike, *, producer: str | None = None) -> dict[str, Any]:
    """The ``metadata`` mapping given to :func:`write_graph` (empty if none)."""
    return dict(_read_data(path, producer)["graph"].get(METADATA_KEY) or {})


def read_graph(path: str | os.PathLike, *, producer: str | None = None) -> nx.Graph:
    """Read a graph written by :func:`write_graph` (without its ``metadata``: :func:`graph_metadata`).

    Raises
    ------
    MissingArtifactError, CorruptArtifactError
        No such file; not JSON, or not a datlan node-link graph.
    """
    data = _read_data(path, producer)
    try:
        for node in data["nodes"]:
            node["id"] = _tuples(node["id"])
        for edge in data["edges"]:
            edge["source"], edge["target"] = _tuples(edge["source"]), _tuples(edge["target"])
        graph = nx.node_link_graph(data, directed=data.get("directed", False),
                                   multigraph=data.get("multigraph", False), edges="edges")
    except (KeyError, TypeError, nx.NetworkXError) as exc:
        raise CorruptArtifactError(path, f"node-link data is malformed ({type(exc).__name__}: {exc})", producer) from exc
    graph.graph.pop(FORMAT_KEY, None)
    graph.graph.pop(METADATA_KEY, None)
    return graph
