"""Inspection: kind detection, summaries with known numbers, PNG renders, and the CLI."""

import networkx as nx
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import torch

from datlan.inspect import main
from datlan.io.csvfile import write_csv
from datlan.io.errors import CorruptArtifactError, MissingArtifactError
from datlan.io.graphs import write_graph
from datlan.io.inspect import (
    detect_kind,
    directory_summary,
    graph_summary,
    mcap_summary,
    model_summary,
    parquet_summary,
    preview_learning_curves,
    render_png,
    summarize,
)
from datlan.io.jsonfile import write_json
from datlan.io.mcap import McapFormat, write_mcap
from datlan.io.models import save_model
from datlan.io.parquet import write_table


@pytest.fixture
def artifacts(tmp_path):
    """One small artifact of every kind, with numbers a reader can check by hand."""
    # learning curves: 2 agents x 2 seeds x episodes 1-3 (1-based, as the learning stages write
    # them), return = 1000 - steps
    rows = [("S1", "env2", agent, seed, e, 10 * e + seed + (0 if agent == "gsl" else 5))
            for agent in ("gsl", "sarsa") for seed in (0, 1) for e in range(1, 4)]
    curves = {"scenario": [r[0] for r in rows], "env": [r[1] for r in rows], "agent": [r[2] for r in rows],
              "seed": [r[3] for r in rows], "episode": [r[4] for r in rows],
              "return": [1000.0 - r[5] for r in rows], "steps": [r[5] for r in rows],
              "interactions": [r[5] for r in rows]}
    write_table(tmp_path / "curves.parquet", curves, "learning_curves", metadata={"profile": "smoke"})
    write_table(tmp_path / "samples.parquet", {
        "domain": ["source", "source", "target"], "env": ["env1"] * 3, "seed": [0, 0, 0], "index": [0, 1, 0],
        "state": [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]], "x": [[1.0], [2.0, 3.0], [4.0, 5.0, 6.0]],
        "label": [0, 1, None]}, "samples")
    write_mcap(tmp_path / "dann.mcap", [
        ("/dann/seed_0", "dann_epoch", {"seed": 0, "epoch": e, "progress": (e + 1) / 4, "grl_lambda": 0.1 * e,
                                        "learning_rate": 0.01, "skill_loss": 1.0 / (e + 1), "domain_loss": 0.69,
                                        "step": 10 * (e + 1), "validation_accuracy": None, "domain_accuracy": 0.5})
        for e in range(4)], metadata={"scenario": "S1"})
    g = nx.Graph(env="classic", coordinates="row_col")
    # two regions of two cells, joined by one edge of weight 3
    g.add_node(0, state=[0.0, 0.0], region=0)
    g.add_node(1, state=[0.0, 1.0], region=0)
    g.add_node(2, state=[0.0, 2.0], region=1)
    g.add_node(3, state=[1.0, 2.0], region=1)
    g.add_weighted_edges_from([(0, 1, 1.0), (1, 2, 3.0), (2, 3, 1.0)])
    write_graph(tmp_path / "regions.graph.json", g)
    save_model(tmp_path / "dann.safetensors", {"w": torch.zeros(3, 2), "b": torch.zeros(3)}, metadata={"width": 3})
    write_json(tmp_path / "metrics.json", {"S1": {"jumpstart": 1.5}})
    write_csv(tmp_path / "curve.csv", pd.DataFrame({"episode": [1, 2], "gsl": [0.5, 0.75]}))
    return tmp_path


@pytest.mark.parametrize("name, kind", [
    ("curves.parquet", "parquet"), ("dann.mcap", "mcap"), ("regions.graph.json", "graph"),
    ("dann.safetensors", "safetensors"), ("metrics.json", "json"), ("curve.csv", "csv"), (".", "directory"),
])
def test_detect_kind(artifacts, name, kind):
    assert detect_kind(artifacts / name) == kind


def test_detect_kind_from_content_not_name(artifacts):
    (artifacts / "curves.parquet").rename(artifacts / "renamed.bin")
    assert detect_kind(artifacts / "renamed.bin") == "parquet"
    with pytest.raises(MissingArtifactError):
        detect_kind(artifacts / "nope")


def test_parquet_summary_numbers(artifacts):
    s = parquet_summary(artifacts / "curves.parquet", head=2)
    assert (s["schema"], s["version"], s["check"], s["rows"]) == ("learning_curves", 1, "ok", 12)
    assert s["metadata"] == {"profile": "smoke"}
    steps = next(c for c in s["columns"] if c["name"] == "steps")
    # steps = 10 e + seed (+5 for sarsa), e = 1..3: min 10, max 36, mean 20 + 0.5 + 2.5
    assert (steps["min"], steps["max"], steps["mean"]) == (10, 36, 23.0)
    agent = next(c for c in s["columns"] if c["name"] == "agent")
    assert agent["distinct"] == 2 and agent["top"] == {"gsl": 6, "sarsa": 6}
    assert len(s["head"]) == 2 and s["head"][0]["steps"] == 10


def test_parquet_summary_of_lists_and_nulls(artifacts):
    s = parquet_summary(artifacts / "samples.parquet")
    x = next(c for c in s["columns"] if c["name"] == "x")
    assert (x["length_min"], x["length_max"], x["min"], x["max"], x["mean"]) == (1, 3, 1.0, 6.0, 3.5)
    label = next(c for c in s["columns"] if c["name"] == "label")
    assert label["nulls"] == 1


def test_parquet_summary_of_a_foreign_or_stale_file(tmp_path):
    pq.write_table(pa.table({"a": [1, 2], "flag": [True, False]}), tmp_path / "f.parquet")
    s = parquet_summary(tmp_path / "f.parquet")
    assert s["schema"] is None and s["check"] == "no datlan schema in the metadata"
    assert next(c for c in s["columns"] if c["name"] == "flag")["true"] == 1
    table = pa.table({"a": [1]}).replace_schema_metadata({b"datlan.schema": b"metrics", b"datlan.schema_version": b"1"})
    pq.write_table(table, tmp_path / "g.parquet")  # claims a datlan schema, has no checksum: reported corrupt
    with pytest.raises(CorruptArtifactError, match="corrupt: no datlan_sha256 checksum field"):
        parquet_summary(tmp_path / "g.parquet")


def test_mcap_summary(artifacts):
    s = mcap_summary(artifacts / "dann.mcap")
    assert s["topics"] == {"/dann/seed_0": {"schema": "dann_epoch", "messages": 4}}
    assert (s["messages"], s["start_time"], s["end_time"]) == (4, 0, 3 * McapFormat().tick_ns)
    assert s["metadata"] == {"scenario": "S1"}
    assert s["sample"]["index"] == 0 and s["sample"]["data"]["skill_loss"] == 1.0


def test_graph_summary_regions(artifacts):
    s = graph_summary(artifacts / "regions.graph.json")
    assert (s["nodes"], s["edges"], s["components"]) == (4, 3, 1)
    assert s["degree"] == {"min": 1, "max": 2, "mean": 1.5}
    assert s["regions"] == {"count": 2, "sizes": {0: 2, 1: 2}, "adjacent": [{"regions": [0, 1], "weight": 3.0}]}


def test_graph_without_regions(tmp_path):
    write_graph(tmp_path / "g.json", nx.path_graph(3))
    s = graph_summary(tmp_path / "g.json")
    assert s["regions"] is None and s["edges"] == 2
    assert s["metadata"] == {} and "metadata" not in summarize(tmp_path / "g.json")
    write_graph(tmp_path / "m.json", nx.path_graph(3), metadata={"code_hash": "ab"})
    assert graph_summary(tmp_path / "m.json")["metadata"] == {"code_hash": "ab"}
    assert 'metadata {"code_hash": "ab"}' in summarize(tmp_path / "m.json")


def test_model_summary(artifacts):
    s = model_summary(artifacts / "dann.safetensors")
    assert s["n_parameters"] == 9 and s["tensors"]["w"]["shape"] == [3, 2]


def test_directory_summary_flags_unreadable_files(artifacts):
    (artifacts / "broken.parquet").write_bytes(b"PAR1 not really")
    files = {f["file"]: f["what"] for f in directory_summary(artifacts)["files"]}
    assert files["curves.parquet"] == "parquet  learning_curves v1, 12 rows"
    assert files["regions.graph.json"] == "graph    4 nodes, 3 edges, 2 regions"
    assert files["broken.parquet"].startswith("UNREADABLE")


@pytest.mark.parametrize("name, expected", [
    ("curves.parquet", ["schema   learning_curves v1  (check: ok)", "rows     12", "min 10  max 36  mean 23"]),
    ("samples.parquet", ["length 1..3; values min 1  max 6  mean 3.5"]),
    ("dann.mcap", ["/dann/seed_0  dann_epoch  4", "first message: /dann/seed_0 #0", "validation_accuracy: None"]),
    ("regions.graph.json", ["4 nodes, 3 edges", "regions  2", "0 - 1: 3"]),
    ("dann.safetensors", ["tensors  2, 9 parameters", "w     F32    (3, 2)"]),
    ("metrics.json", ["top      dict of 1", "S1: {1 keys}"]),
    ("curve.csv", ["rows     2", "episode  gsl"]),
    (".", ["curves.parquet", "dann.mcap"]),
])
def test_summarize_text(artifacts, name, expected):
    text = summarize(artifacts / name)
    for fragment in expected:
        assert fragment in text, (fragment, text)


def test_summarize_refuses_corrupt_and_unknown(artifacts):
    path = artifacts / "dann.mcap"
    path.write_bytes(path.read_bytes()[:-30])
    with pytest.raises(CorruptArtifactError):
        summarize(path)
    (artifacts / "notes.txt").write_text("hello")
    with pytest.raises(CorruptArtifactError, match="not a recognised artifact"):
        summarize(artifacts / "notes.txt")


@pytest.mark.parametrize("name", ["curves.parquet", "regions.graph.json"])
def test_render_png(artifacts, tmp_path, name):
    out = render_png(artifacts / name, tmp_path / "out" / "view.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # deterministic, like every other artifact
    again = render_png(artifacts / name, tmp_path / "out" / "again.png")
    assert out.read_bytes() == again.read_bytes()


def test_learning_curve_preview_plots_the_table_episodes(artifacts):
    # x is the episode column as stored (1-based), y the mean return over the seeds
    table = pq.read_table(artifacts / "curves.parquet")
    figure = preview_learning_curves(table)
    lines = {line.get_label(): line for line in figure.axes[0].get_lines()}
    assert sorted(lines) == ["gsl (2 seeds)", "sarsa (2 seeds)"]
    gsl = lines["gsl (2 seeds)"]
    assert gsl.get_xdata().tolist() == [1, 2, 3]
    # return = 1000 - (10 e + seed): mean over seeds 0 and 1 is 1000 - 10 e - 0.5
    assert gsl.get_ydata().tolist() == [989.5, 979.5, 969.5]


def test_render_png_refuses_other_kinds(artifacts, tmp_path):
    with pytest.raises(ValueError, match="not a safetensors file"):
        render_png(artifacts / "dann.safetensors", tmp_path / "x.png")
    with pytest.raises(ValueError, match="needs a .png"):
        render_png(artifacts / "curves.parquet", tmp_path / "x.svg")
    with pytest.raises(Exception, match="holds schema 'samples', expected 'learning_curves'"):
        render_png(artifacts / "samples.parquet", tmp_path / "x.png")


def test_graph_without_coordinates_renders_with_a_layout(tmp_path):
    g = nx.cycle_graph(5)
    nx.set_node_attributes(g, {n: n % 2 for n in g}, "region")
    write_graph(tmp_path / "g.json", g)
    assert render_png(tmp_path / "g.json", tmp_path / "g.png").stat().st_size > 0


def test_cli(artifacts, tmp_path, capsys):
    assert main([str(artifacts / "curves.parquet"), "--head", "1", "--png", str(tmp_path / "c.png")]) == 0
    out = capsys.readouterr().out
    assert "head (1 rows)" in out and f"wrote {tmp_path / 'c.png'}" in out
    assert (tmp_path / "c.png").is_file()
    assert main([str(artifacts / "missing.parquet")]) == 2
    assert "missing.parquet: no such file or directory" in capsys.readouterr().err


def test_cli_as_a_module(artifacts):
    import subprocess
    import sys
    result = subprocess.run([sys.executable, "-m", "datlan.inspect", str(artifacts / "regions.graph.json")],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    assert "regions  2" in result.stdout


def test_summaries_of_empty_artifacts(tmp_path):
    from datlan.io.mcap import McapWriter
    from datlan.io.schemas import table_schema
    write_table(tmp_path / "e.parquet", {c: [] for c in table_schema("metrics").names}, "metrics")
    assert "rows     0" in summarize(tmp_path / "e.parquet") and "no values" in summarize(tmp_path / "e.parquet")
    with McapWriter(tmp_path / "e.mcap"):
        pass
    assert mcap_summary(tmp_path / "e.mcap")["sample"] is None
    assert "messages 0" in summarize(tmp_path / "e.mcap")
