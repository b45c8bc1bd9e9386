"""Summaries of any artifact, as data and as text, and quick PNG renders.

``python -m datlan.inspect PATH`` prints :func:`summarize`; ``--png OUT`` also writes
:func:`render_png`. The functions here return dicts, strings and figures and never print.

Kinds, detected from the file's first bytes (then its suffix): parquet, MCAP, safetensors,
node-link graph JSON, other JSON, CSV, and directories (a DVC output folder).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
from matplotlib import colormaps
from matplotlib.figure import Figure

from datlan.io.csvfile import read_csv
from datlan.io.errors import ArtifactError, CorruptArtifactError, MissingArtifactError
from datlan.io.figures import save_figure
from datlan.io.graphs import FORMAT_KEY, graph_metadata, read_graph
from datlan.io.jsonfile import read_json
from datlan.io.mcap import mcap_info, read_mcap
from datlan.io.models import model_info
from datlan.io.parquet import METADATA_KEY, SCHEMA_KEY, VERSION_KEY, read_table
from datlan.io.schemas import TABLE_SCHEMAS

__all__ = [
    "CURVE_CONFIDENCE",
    "detect_kind",
    "parquet_summary",
    "mcap_summary",
    "graph_summary",
    "model_summary",
    "json_summary",
    "csv_summary",
    "directory_summary",
    "summarize",
    "preview_learning_curves",
    "preview_region_graph",
    "render_png",
]

#: Interval drawn around mean learning curves (docs/method.md, Metrics: mean and 95% interval over seeds).
CURVE_CONFIDENCE = 0.95
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_SHOW_VALUES = 4  # list items printed before an ellipsis
_TOP_VALUES = 5  # most frequent strings listed per column


def detect_kind(path: str | os.PathLike) -> str:
    """One of ``parquet, mcap, safetensors, graph, json, csv, directory, unknown``.

    Raises
    ------
    MissingArtifactError
        No such path.
    """
    path = Path(path)
    if path.is_dir():
        return "directory"
    if not path.is_file():
        raise MissingArtifactError(path, "no such file or directory")
    with open(path, "rb") as f:
        start = f.read(16)
    if start[:4] == b"PAR1":
        return "parquet"
    if start[:8] == _MCAP_MAGIC:
        return "mcap"
    if len(start) > 8 and start[8:9] == b"{" and int.from_bytes(start[:8], "little") < path.stat().st_size:
        return "safetensors"
    if start.lstrip()[:1] in (b"{", b"["):
        try:
            data = json.loads(path.read_bytes())
        except ValueError:
            return "unknown"
        if isinstance(data, dict) and isinstance(data.get("graph"), dict) and FORMAT_KEY in data["graph"]:
            return "graph"
        return "json"
    suffix = path.suffix.lower()
    return {".parquet": "parquet", ".mcap": "mcap", ".safetensors": "safetensors", ".csv": "csv"}.get(suffix, "unknown")


# --- values as short text ---------------------------------------------------------------

def _short(value: Any) -> str:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list):
        head = ", ".join(_short(v) for v in value[:_SHOW_VALUES])
        return f"[{head}{', ...' if len(value) > _SHOW_VALUES else ''}]" + (f" ({len(value)})" if len(value) > _SHOW_VALUES else "")
    if isinstance(value, float):
        return f"{value:.6g}"
    return repr(value) if isinstance(value, str) else str(value)


def _array_text(value: Any) -> str:
    if not isinstance(value, np.ndarray):
        return _short(value)
    flat = value.ravel()
    values = ", ".join(_short(v) for v in flat[:_SHOW_VALUES].tolist())
    more = f", ... ({flat.size} values)" if flat.size > _SHOW_VALUES else ""
    return f"{value.dtype}{list(value.shape)} [{values}{more}]"


def _type_name(t: pa.DataType) -> str:
    if pa.types.is_list(t) or pa.types.is_large_list(t) or pa.types.is_fixed_size_list(t):
        return f"list<{_type_name(t.value_type)}>"
    return str(t)


def _table_text(rows: list[list[str]], header: list[str]) -> str:
    widths = [max(len(str(x)) for x in column) for column in zip(header, *rows)]
    lines = ["  ".join(str(x).ljust(w) for x, w in zip(line, widths)).rstrip() for line in [header] + rows]
    return "\n".join(lines)


# --- parquet ----------------------------------------------------------------------------

def _column_stats(array: pa.ChunkedArray) -> dict[str, Any]:
    stats: dict[str, Any] = {"nulls": array.null_count}
    t = array.type
    if pa.types.is_list(t) or pa.types.is_large_list(t):
        lengths = pc.list_value_length(array)
        stats["length_min"] = pc.min(lengths).as_py()
        stats["length_max"] = pc.max(lengths).as_py()
        array = pc.list_flatten(array)
        t = array.type
    if pa.types.is_integer(t) or pa.types.is_floating(t):
        stats["min"] = pc.min(array).as_py()
        stats["max"] = pc.max(array).as_py()
        stats["mean"] = pc.mean(array).as_py()
    elif pa.types.is_boolean(t):
        stats["true"] = pc.sum(array).as_py() or 0
    elif pa.types.is_string(t) or pa.types.is_large_string(t):
        counts = pc.value_counts(array).to_pylist()
        counts.sort(key=lambda c: (-c["counts"], str(c["values"])))
        stats["distinct"] = len(counts)
        stats["top"] = {c["values"]: c["counts"] for c in counts[:_TOP_VALUES]}
    return stats


def parquet_summary(path: str | os.PathLike, *, head: int = 5) -> dict[str, Any]:
    """Schema, row count, head rows and column statistics of a parquet file.

    The file is read as is (any parquet file works); ``check`` says whether it passes
    :func:`datlan.io.read_table` against the schema named in its metadata.
    """
    path = Path(path)
    from datlan.io.parquet import _open

    _open(path, None)  # a datlan file with a bad checksum is reported as corrupt, not summarised
    try:
        pf = pq.ParquetFile(path)
        table = pf.read()
    except (pa.ArrowException, OSError) as exc:
        raise CorruptArtifactError(path, f"not a readable parquet file ({exc})") from exc
    meta = pf.schema_arrow.metadata or {}
    name = meta.get(SCHEMA_KEY, b"").decode() or None
    version = int(meta[VERSION_KEY]) if VERSION_KEY in meta else None
    registered = TABLE_SCHEMAS.get(name) if name else None
    if registered is None:
        check = f"no registered schema {name!r}" if name else "no datlan schema in the metadata"
    else:
        try:
            read_table(path, registered, columns=[registered.names[0]])
            check = "ok"
        except ArtifactError as exc:
            check = exc.problem
    columns = []
    for field in table.schema:
        doc = ""
        if registered is not None and field.name in registered.names:
            doc = registered.column(field.name).doc
        columns.append({"name": field.name, "type": _type_name(field.type), "doc": doc, **_column_stats(table.column(field.name))})
    return {
        "kind": "parquet",
        "path": str(path),
        "schema": name,
        "version": version,
        "check": check,
        "rows": table.num_rows,
        "row_groups": pf.num_row_groups,
        "created_by": pf.metadata.created_by,
        "metadata": json.loads(meta[METADATA_KEY]) if METADATA_KEY in meta else {},
        "columns": columns,
        "head": table.slice(0, head).to_pylist(),
    }


def _parquet_text(s: dict[str, Any]) -> str:
    lines = [f"parquet  {s['path']}",
             f"schema   {s['schema']} v{s['version']}  (check: {s['check']})",
             f"rows     {s['rows']}  in {s['row_groups']} row group(s)"]
    if s["metadata"]:
        lines.append(f"metadata {json.dumps(s['metadata'], sort_keys=True)}")
    lines += ["", "columns"]
    rows = []
    for c in s["columns"]:
        if "distinct" in c:
            stat = f"{c['distinct']} distinct: " + ", ".join(f"{v}={n}" for v, n in c["top"].items())
        elif "true" in c:
            stat = f"true {c['true']} of {s['rows'] - c['nulls']}"
        elif c.get("min") is not None:
            stat = f"min {_short(c['min'])}  max {_short(c['max'])}  mean {_short(c['mean'])}"
        else:
            stat = "no values" if "min" in c else ""
        if c.get("length_min") is not None:
            stat = f"length {c['length_min']}..{c['length_max']}; values " + stat
        rows.append([c["name"], c["type"], str(c["nulls"]), stat, c["doc"]])
    lines.append(_table_text(rows, ["name", "type", "nulls", "statistics", "meaning"]))
    if s["head"]:
        lines += ["", f"head ({len(s['head'])} rows)"]
        names = [c["name"] for c in s["columns"]]
        lines.append(_table_text([[_short(r[n]) for n in names] for r in s["head"]], names))
    return "\n".join(lines)


# --- MCAP -------------------------------------------------------------------------------

def mcap_summary(path: str | os.PathLike) -> dict[str, Any]:
    """Topics, message counts, time range, metadata and the first decoded message of an MCAP log."""
    info = mcap_info(path)
    sample = next(iter(read_mcap(path)), None)
    return {
        "kind": "mcap",
        "path": str(path),
        "library": info.library,
        "profile": info.profile,
        "messages": info.message_count,
        "chunks": info.chunk_count,
        "compression": info.compression,
        "start_time": info.start_time,
        "end_time": info.end_time,
        "topics": info.topics,
        "metadata": info.metadata,
        "sample": None if sample is None else {"topic": sample.topic, "schema": sample.schema,
                                               "index": sample.index, "data": sample.data},
    }


def _mcap_text(s: dict[str, Any]) -> str:
    lines = [f"mcap     {s['path']}",
             f"writer   {s['library']!r}, profile {s['profile']!r}, {s['chunks']} chunk(s) {s['compression']}",
             f"messages {s['messages']}, log time {s['start_time']} .. {s['end_time']} ns (synthetic)"]
    if s["metadata"]:
        lines.append(f"metadata {json.dumps(s['metadata'], sort_keys=True)}")
    lines += ["", "topics"]
    lines.append(_table_text([[t, str(v["schema"]), str(v["messages"])] for t, v in s["topics"].items()],
                             ["topic", "schema", "messages"]))
    if s["sample"]:
        sample = s["sample"]
        lines += ["", f"first message: {sample['topic']} #{sample['index']} ({sample['schema']})"]
        lines += [f"  {k}: {_array_text(v)}" for k, v in sample["data"].items()]
    return "\n".join(lines)


# --- graphs, models, JSON, CSV ----------------------------------------------------------

def graph_summary(path: str | os.PathLike) -> dict[str, Any]:
    """Size, attributes and (when nodes carry ``region``) the regions of a node-link graph."""
    graph = read_graph(path)
    degrees = np.array([d for _, d in graph.degree()], dtype=np.int64)  # (N,)
    node_keys = sorted({k for _, data in graph.nodes(data=True) for k in data})
    edge_keys = sorted({k for *_, data in graph.edges(data=True) for k in data})
    components = nx.number_weakly_connected_components(graph) if graph.is_directed() else nx.number_connected_components(graph)
    summary: dict[str, Any] = {
        "kind": "graph",
        "path": str(path),
        "directed": graph.is_directed(),
        "nodes": graph.number_of_nodes(),
        "edges": graph.number_of_edges(),
        "components": components if graph.number_of_nodes() else 0,
        "degree": {"min": int(degrees.min()), "max": int(degrees.max()), "mean": float(degrees.mean())} if degrees.size else {},
        "graph": dict(graph.graph),
        "metadata": graph_metadata(path),
        "node_attributes": node_keys,
        "edge_attributes": edge_keys,
        "regions": None,
    }
    if "region" in node_keys:
        region = nx.get_node_attributes(graph, "region")
        sizes: dict[Any, int] = {}
        for node in graph.nodes:
            sizes[region.get(node)] = sizes.get(region.get(node), 0) + 1
        links: dict[tuple, float] = {}
        for u, v, w in graph.edges(data="weight", default=1.0):
            a, b = region.get(u), region.get(v)
            if a != b:
                key = tuple(sorted((a, b), key=str))
                links[key] = links.get(key, 0.0) + float(w)
        summary["regions"] = {
            "count": len(sizes),
            "sizes": dict(sorted(sizes.items(), key=lambda kv: str(kv[0]))),
            "adjacent": [{"regions": list(k), "weight": w} for k, w in sorted(links.items(), key=lambda kv: str(kv[0]))],
        }
    return summary


def _graph_text(s: dict[str, Any]) -> str:
    degree = s["degree"]
    lines = [f"graph    {s['path']}",
             f"size     {s['nodes']} nodes, {s['edges']} edges, {'directed' if s['directed'] else 'undirected'}, {s['components']} component(s)"]
    if degree:
        lines.append(f"degree   min {degree['min']}  max {degree['max']}  mean {degree['mean']:.3g}")
    lines.append(f"attrs    graph {json.dumps(s['graph'], sort_keys=True)}; nodes {s['node_attributes']}; edges {s['edge_attributes']}")
    if s.get("metadata"):
        lines.append(f"metadata {json.dumps(s['metadata'], sort_keys=True)}")
    regions = s["regions"]
    if regions:
        lines += ["", f"regions  {regions['count']}"]
        lines.append(_table_text([[str(r), str(n)] for r, n in regions["sizes"].items()], ["region", "nodes"]))
        if regions["adjacent"]:
            lines += ["", "adjacent regions (summed edge weight)"]
            lines += [f"  {a['regions'][0]} - {a['regions'][1]}: {a['weight']:.6g}" for a in regions["adjacent"]]
    return "\n".join(lines)


def model_summary(path: str | os.PathLike) -> dict[str, Any]:
    """Tensor names, dtypes, shapes, parameter count and metadata of a safetensors file."""
    return {"kind": "safetensors", "path": str(path), **model_info(path)}


def _model_text(s: dict[str, Any]) -> str:
    lines = [f"safetensors {s['path']}", f"tensors  {len(s['tensors'])}, {s['n_parameters']} parameters"]
    if s["metadata"]:
        lines.append(f"metadata {json.dumps(s['metadata'], sort_keys=True)}")
    lines.append("")
    lines.append(_table_text([[n, t["dtype"], str(tuple(t["shape"]))] for n, t in s["tensors"].items()], ["name", "dtype", "shape"]))
    return "\n".join(lines)


def json_summary(path: str | os.PathLike) -> dict[str, Any]:
    """Top-level structure of a JSON file."""
    data = read_json(path)
    entries = data if isinstance(data, dict) else {str(i): v for i, v in enumerate(data)} if isinstance(data, list) else {}
    return {"kind": "json", "path": str(path), "type": type(data).__name__, "length": len(entries) if entries else None,
            "entries": {k: _short(v) if not isinstance(v, dict) else f"{{{len(v)} keys}}" for k, v in list(entries.items())[:20]}}


def _json_text(s: dict[str, Any]) -> str:
    lines = [f"json     {s['path']}", f"top      {s['type']}" + (f" of {s['length']}" if s["length"] is not None else "")]
    lines += [f"  {k}: {v}" for k, v in s["entries"].items()]
    return "\n".join(lines)


def csv_summary(path: str | os.PathLike, *, head: int = 5) -> dict[str, Any]:
    """Columns, row count and head of a CSV file."""
    frame = read_csv(path)
    return {"kind": "csv", "path": str(path), "rows": len(frame), "columns": list(map(str, frame.columns)),
            "head": frame.head(head).to_dict(orient="records")}


def _csv_text(s: dict[str, Any]) -> str:
    lines = [f"csv      {s['path']}", f"rows     {s['rows']}", ""]
    lines.append(_table_text([[_short(r[c]) for c in s["columns"]] for r in s["head"]], s["columns"]))
    return "\n".join(lines)


def _one_line(path: Path) -> str:
    try:
        kind = detect_kind(path)
        if kind == "parquet":
            s = parquet_summary(path, head=0)
            return f"parquet  {s['schema']} v{s['version']}, {s['rows']} rows"
        if kind == "mcap":
            info = mcap_info(path)
            return f"mcap     {len(info.topics)} topics, {info.message_count} messages"
        if kind == "graph":
            s = graph_summary(path)
            regions = f", {s['regions']['count']} regions" if s["regions"] else ""
            return f"graph    {s['nodes']} nodes, {s['edges']} edges{regions}"
        if kind == "safetensors":
            s = model_info(path)
            return f"model    {len(s['tensors'])} tensors, {s['n_parameters']} parameters"
        return kind
    except ArtifactError as exc:
        return f"UNREADABLE: {exc.problem}"


def directory_summary(path: str | os.PathLike) -> dict[str, Any]:
    """Every file under a folder (a DVC output), with its size and a one-line description."""
    root = Path(path)
    files = sorted(p for p in root.rglob("*") if p.is_file() and not p.name.startswith("."))
    return {"kind": "directory", "path": str(root),
            "files": [{"file": str(p.relative_to(root)), "bytes": p.stat().st_size, "what": _one_line(p)} for p in files]}


def _directory_text(s: dict[str, Any]) -> str:
    lines = [f"folder   {s['path']}  ({len(s['files'])} files)", ""]
    lines.append(_table_text([[f["file"], str(f["bytes"]), f["what"]] for f in s["files"]], ["file", "bytes", "content"]))
    return "\n".join(lines)


_TEXT: dict[str, tuple[Callable[..., dict[str, Any]], Callable[[dict[str, Any]], str]]] = {
    "parquet": (parquet_summary, _parquet_text),
    "mcap": (lambda p, head: mcap_summary(p), _mcap_text),
    "graph": (lambda p, head: graph_summary(p), _graph_text),
    "safetensors": (lambda p, head: model_summary(p), _model_text),
    "json": (lambda p, head: json_summary(p), _json_text),
    "csv": (csv_summary, _csv_text),
    "directory": (lambda p, head: directory_summary(p), _directory_text),
}


def summarize(path: str | os.PathLike, *, head: int = 5) -> str:
    """A human-readable summary of any artifact (see the module docstring for the kinds).

    Raises
    ------
    MissingArtifactError, CorruptArtifactError
        The path does not exist, or its kind is not recognised or it cannot be decoded.
    """
    kind = detect_kind(path)
    if kind not in _TEXT:
        raise CorruptArtifactError(path, "not a recognised artifact (parquet, MCAP, safetensors, graph JSON, JSON, CSV)")
    summarise, text = _TEXT[kind]
    return text(summarise(Path(path), head=head))


# --- renders ----------------------------------------------------------------------------

def preview_learning_curves(table: pa.Table, *, confidence: float = CURVE_CONFIDENCE) -> Figure:
    """Mean return per episode with its interval over seeds; one panel per (scenario, env), one line per agent.

    Parameters
    ----------
    table : pyarrow.Table
        A ``learning_curves`` table.
    confidence : float
        Of the Student t band over seeds.
    """
    from datlan.metrics.intervals import t_interval

    frame = table.select(["scenario", "env", "agent", "seed", "episode", "return"]).to_pandas()
    frame["scenario"] = frame["scenario"].fillna("-")
    panels = sorted(frame.groupby(["scenario", "env"]).groups)
    figure = Figure(figsize=(5.0, 3.0 * len(panels)), layout="constrained")
    axes = figure.subplots(len(panels), 1, squeeze=False)[:, 0]
    for ax, (scenario, env) in zip(axes, panels):
        panel = frame[(frame["scenario"] == scenario) & (frame["env"] == env)]
        for agent, rows in sorted(panel.groupby("agent")):
            returns = rows.pivot(index="seed", columns="episode", values="return")  # (B, E)
            band = t_interval(returns.to_numpy(dtype=np.float64), confidence)
            episodes = returns.columns.to_numpy()  # the table's own episode numbers (from 1)
            ax.plot(episodes, band.mean, label=f"{agent} ({returns.shape[0]} seeds)")
            ax.fill_between(episodes, band.low, band.high, alpha=0.25, linewidth=0)
        ax.set_title(f"{scenario} {env}")
        ax.set_xlabel("episode")
        ax.set_ylabel("return")
        ax.legend(fontsize="small")
    return figure


def _positions(graph: nx.Graph) -> dict[Any, tuple[float, float]]:
    positions = {}
    for node, data in graph.nodes(data=True):
        point = data.get("pos", data.get("state"))
        if point is None or len(point) < 2:
            return nx.spring_layout(graph, seed=0)
        positions[node] = (float(point[0]), float(point[1]))
    return positions


def preview_region_graph(graph: nx.Graph) -> Figure:
    """Nodes at their ``pos``/``state`` coordinates coloured by ``region``, edges in grey.

    Region ``k`` (an integer) gets colour ``k`` of the ``tab20`` palette, as in
    :mod:`datlan.plots`. With ``graph.graph["coordinates"] == "row_col"`` the first two
    coordinates are drawn as a grid seen from above (column right, row down).
    """
    row_col = graph.graph.get("coordinates") == "row_col"
    positions = {n: (y, x) if row_col else (x, y) for n, (x, y) in _positions(graph).items()}
    figure = Figure(figsize=(5.0, 5.0), layout="constrained")
    ax = figure.subplots()
    for u, v in graph.edges():
        (x0, y0), (x1, y1) = positions[u], positions[v]
        ax.plot([x0, x1], [y0, y1], color="0.8", linewidth=0.5, zorder=1)
    regions = [graph.nodes[n].get("region") for n in graph.nodes]
    labels = sorted(set(regions), key=str)
    palette = colormaps["tab20"]
    for k, label in enumerate(labels):
        nodes = [n for n, r in zip(graph.nodes, regions) if r == label]
        xy = np.array([positions[n] for n in nodes])  # (n, 2)
        colour = palette((label if isinstance(label, int) else k) % palette.N)
        ax.scatter(xy[:, 0], xy[:, 1], s=12, color=colour, label=f"region {label}", zorder=2)
    if row_col:
        ax.invert_yaxis()
        ax.set_xlabel("col")
        ax.set_ylabel("row")
    ax.set_aspect("equal")
    ax.set_title(f"{graph.number_of_nodes()} nodes, {len(labels)} regions")
    if len(labels) <= palette.N:
        ax.legend(fontsize="small", loc="best")
    return figure


def render_png(path: str | os.PathLike, out: str | os.PathLike, *, dpi: float | None = None) -> Path:
    """Render a learning-curve parquet or a graph JSON (regions) to a PNG file.

    Raises
    ------
    ValueError
        The artifact is of another kind.
    """
    kind = detect_kind(path)
    if kind == "parquet":
        table = read_table(path, "learning_curves")
        figure = preview_learning_curves(table)
    elif kind == "graph":
        figure = preview_region_graph(read_graph(path))
    else:
        raise ValueError(f"{path}: can render a learning_curves parquet or a graph JSON, not a {kind} file")
    out = Path(out)
    if out.suffix.lower() != ".png":
        raise ValueError(f"--png needs a .png file name, got {out}")
    (written,) = save_figure(figure, out, dpi=dpi)
    return written
