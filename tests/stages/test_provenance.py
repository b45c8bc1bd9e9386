"""stages.provenance: config hash, code hash, versions in every artifact; the commit in logs only."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import shutil
import subprocess
import sys
from importlib import metadata as importlib_metadata
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from datlan.io import StaleArtifactError, read_frame, read_metadata, write_table
from datlan.io.schemas import DESCRIPTION_KEY, TABLE_SCHEMAS
from stages import provenance as prov
from stages._common import Stage, compose

ROOT = Path(__file__).resolve().parents[2]
TINY = ["profile=smoke", "profile.n_seeds=2"]
FIELDS = ("config_hash", "code_hash", "versions")


def _explore(*overrides: str) -> Stage:
    cfg = compose(["env=game1", *TINY, *overrides], reads=("agents.gsl",))
    return Stage(name="explore", cfg=cfg, log=logging.getLogger("stages.explore"))


# -- config hash ---------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class _Group:
    rate: float
    sizes: tuple[int, ...]
    name: str | None = None


@dataclasses.dataclass(frozen=True)
class _Config:
    profile: _Group
    paths: _Group
    dann: _Group | None = None
    workers: _Group | None = None


def test_the_config_hash_is_the_sha256_of_the_canonical_json_without_paths_and_workers():
    cfg = _Config(profile=_Group(0.1, (3, 4)), paths=_Group(2.5, ()), workers=_Group(1.0, (2,)))
    text = '{"dann":null,"profile":{"name":null,"rate":0.1,"sizes":[3,4]}}'  # sorted keys, floats by repr
    assert prov.config_hash(cfg) == hashlib.sha256(text.encode()).hexdigest()
    assert prov.config_hash(dataclasses.replace(cfg, paths=_Group(9.0, (1,)), workers=None)) == prov.config_hash(cfg)
    assert prov.config_hash(dataclasses.replace(cfg, profile=_Group(0.1 + 1e-16 * 2, (3, 4)))) != prov.config_hash(cfg)


def test_a_value_without_a_canonical_form_is_named():
    with pytest.raises(TypeError, match=r"config key 'profile.sizes\[0\]' holds a ndarray"):
        prov.config_hash(_Config(profile=_Group(0.1, (np.zeros(2),)), paths=_Group(0.0, ())))


def test_the_config_hash_ignores_paths_and_workers_and_follows_the_values_the_stage_reads():
    base = prov.config_hash(_explore().cfg)
    assert prov.config_hash(_explore("paths.explore=data/elsewhere", "paths.tmp=data/tmp_elsewhere",
                                     "workers.n_workers=2", "workers.start_method=spawn").cfg) == base
    assert prov.config_hash(_explore("agents.gsl.n_random_episodes=3").cfg) != base  # explore reads agents.gsl
    assert prov.config_hash(_explore("profile.n_episodes=31").cfg) != base
    assert prov.config_hash(_explore("dann.n_steps=61").cfg) == base  # dann is not read: None in the config
    assert _explore().cfg.dann is None


# -- code hash -----------------------------------------------------------------------------------

_TREE = {
    "stages/__init__.py": "",
    "stages/mystage.py": "from datlan.core import algo\n\nmain = stage_main('mystage', None, needs='none', reads=())\n",
    "datlan/__init__.py": "",
    "datlan/config.py": "ALWAYS_READ = ('profile', 'paths')\n_LAZY_CLASSES = {}\n",
    "datlan/core/__init__.py": "",
    "datlan/core/algo.py": "def f():\n    return 1\n",
    "datlan/other/__init__.py": "",
    "datlan/other/unused.py": "X = 1\n",
    "conf/config.yaml": "defaults:\n  - profile: default\n",
    "conf/profile/default.yaml": "n_seeds: 3\n",
    "conf/dann/default.yaml": "n_steps: 5\n",
}


def _tree(root: Path) -> Path:
    for name, text in _TREE.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    return root


def test_the_code_hash_covers_the_stage_module_its_imports_and_its_conf_files(tmp_path):
    root = _tree(tmp_path / "repo")
    assert prov.code_entries("mystage", root) == ["stages/mystage.py", "stages/__init__.py", "datlan/__init__.py",
                                                  "datlan/core", "conf/config.yaml", "conf/profile"]
    files = ["conf/config.yaml", "conf/profile/default.yaml", "datlan/__init__.py", "datlan/core/__init__.py",
             "datlan/core/algo.py", "stages/__init__.py", "stages/mystage.py"]
    assert prov.code_files(prov.code_entries("mystage", root), root) == files
    digest = hashlib.sha256()
    for name in files:  # path, NUL, sha256 of the bytes, in sorted path order
        digest.update(name.encode() + b"\0" + hashlib.sha256((root / name).read_bytes()).digest())
    assert prov.code_hash("mystage", root) == digest.hexdigest()


def test_the_code_hash_changes_with_a_dependency_only(tmp_path):
    root = _tree(tmp_path / "repo")
    base = prov.code_hash("mystage", root)
    (root / "datlan/other/unused.py").write_text("X = 2\n")  # a package the stage does not import
    (root / "conf/dann/default.yaml").write_text("n_steps: 6\n")  # a group it does not read
    (root / "datlan/core/__pycache__").mkdir()
    (root / "datlan/core/__pycache__/algo.cpython-311.pyc").write_bytes(b"\x00")  # byte code
    (root / "datlan/core/algo.nbi").write_bytes(b"\x01")  # numba's cache
    os.utime(root / "datlan/core/algo.py", ns=(1, 1))  # times are not content
    assert prov.code_hash("mystage", root) == base
    copy = shutil.copytree(root, tmp_path / "clone")  # another folder: a fresh clone
    assert prov.code_hash("mystage", copy) == base
    for name, text in (("datlan/core/algo.py", "def f():\n    return 2\n"), ("conf/profile/default.yaml", "n_seeds: 4\n"),
                       ("stages/mystage.py", _TREE["stages/mystage.py"] + "# edited\n")):
        (copy / name).write_text(text)
        assert prov.code_hash("mystage", copy) != base, name
        (copy / name).write_text(_TREE[name])
    (copy / "datlan/core/new.py").write_text("")  # a new module of an imported package
    assert prov.code_hash("mystage", copy) != base


def test_a_stage_without_a_module_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"stage 'demo' has no module stages/demo.py"):
        prov.code_entries("demo", _tree(tmp_path))


def test_the_in_process_cache_sees_an_edit(tmp_path):
    root = _tree(tmp_path / "repo")
    cfg = _explore().cfg
    first = prov.provenance("mystage", cfg, root)["code_hash"]
    assert prov.provenance("mystage", cfg, root)["code_hash"] == first == prov.code_hash("mystage", root)
    (root / "datlan/core/algo.py").write_text("def f():\n    return 22\n")
    assert prov.provenance("mystage", cfg, root)["code_hash"] == prov.code_hash("mystage", root) != first


# -- versions ------------------------------------------------------------------------------------


def test_versions_name_datlan_numpy_torch_numba_without_importing_torch():
    assert prov.versions() == {name: importlib_metadata.version(name) for name in ("datlan", "numpy", "torch", "numba")}
    code = "import sys; from stages.provenance import versions; versions(); print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    assert prov.versions(("datlan", "no-such-distribution"))["no-such-distribution"] == "not installed"


# -- every artifact kind carries it --------------------------------------------------------------


def _write_all(stage: Stage, out: Path) -> None:
    from datlan.io import McapWriter, save_model, write_graph
    import networkx as nx

    metadata = stage.metadata(env="game1")
    write_table(out / "m.parquet", {"scenario": ["S1"], "agent": ["gsl"], "seed": [0], "metric": ["jumpstart"],
                                    "value": [1.5]}, "metrics", metadata=metadata)
    save_model(out / "m.safetensors", {"w": np.ones(2)}, metadata=metadata)
    with McapWriter(out / "m.mcap", metadata=metadata):
        pass
    graph = nx.Graph()
    graph.add_edge(0, 1)
    write_graph(out / "g.json", graph, metadata=metadata)


def test_every_artifact_kind_records_the_provenance_and_reruns_are_byte_identical(tmp_path):
    from datlan.io import graph_metadata, model_info, read_graph
    from datlan.io.mcap import mcap_info

    stage = _explore()
    want = prov.provenance("explore", stage.cfg)
    assert set(want["versions"]) == {"datlan", "numpy", "torch", "numba"}
    assert len(want["config_hash"]) == len(want["code_hash"]) == 64
    assert want["code_hash"] == prov.code_hash("explore")
    first, second = tmp_path / "a", tmp_path / "b"
    _write_all(stage, first)
    _write_all(_explore(), second)
    found = {"m.parquet": read_metadata(first / "m.parquet"), "m.safetensors": model_info(first / "m.safetensors")["metadata"],
             "m.mcap": mcap_info(first / "m.mcap").metadata, "g.json": graph_metadata(first / "g.json")}
    for name, facts in found.items():
        assert {k: facts[k] for k in FIELDS} == want, name
        assert facts["profile"] == "smoke" and facts["seeds"] == [0, 1] and facts["env"] == "game1", name
        assert (first / name).read_bytes() == (second / name).read_bytes(), name
    assert "datlan_metadata" not in read_graph(first / "g.json").graph


def test_the_metrics_json_entry_holds_strings_beside_the_numbers():
    text = json.dumps({"S1": {"jumpstart": 1.5}, "claims": {"held": 2, "checked": 3}}, indent=2, sort_keys=True) + "\n"
    facts = {"config_hash": "c" * 64, "code_hash": "d" * 64, "versions": {"numpy": "2.0", "torch": "2.1"}}
    data = json.loads(prov.metrics_json(text, facts))
    assert data["S1"] == {"jumpstart": 1.5} and data["claims"] == {"held": 2, "checked": 3}
    assert data["provenance"] == {"config_hash": "c" * 64, "code_hash": "d" * 64, "numpy_version": "2.0",
                                  "torch_version": "2.1"}
    assert prov.metrics_json(text, facts).endswith("}\n")


def test_an_upstream_artifact_of_other_code_or_config_is_read_but_another_profile_is_refused(tmp_path):
    maker, user = _explore(), _explore("agents.gsl.n_random_episodes=3")
    path = tmp_path / "t.parquet"
    metrics = {"scenario": ["S1"], "agent": ["gsl"], "seed": [0], "metric": ["jumpstart"], "value": [1.5]}
    write_table(path, metrics, "metrics", metadata={**maker.metadata(env="game1"), "code_hash": "0" * 64})
    assert user.metadata()["config_hash"] != read_metadata(path)["config_hash"]
    assert len(user.read(read_frame, path, "explore", schema="metrics")) == 1  # other code hash, other config hash
    with pytest.raises(StaleArtifactError, match="seeds"):
        _explore("profile.n_seeds=3").read(read_frame, path, "explore", schema="metrics")


# -- parquet files describe their columns --------------------------------------------------------


@pytest.mark.parametrize("name", sorted(TABLE_SCHEMAS))
def test_every_column_of_every_table_schema_has_its_description_in_the_file(tmp_path, name):
    spec = TABLE_SCHEMAS[name]
    path = write_table(tmp_path / "t.parquet", {c: [] for c in spec.names}, name)
    schema = pq.read_schema(path)  # plain pyarrow: any reader sees them
    for column in spec.columns:
        doc = (schema.field(column.name).metadata or {}).get(DESCRIPTION_KEY, b"").decode()
        assert doc == column.doc, column.name
        assert doc.strip() and "\n" not in doc, f"{name}.{column.name}: a one-line description"


# -- the commit goes to the logs only ------------------------------------------------------------


def _git(root: Path, *args: str) -> str:
    return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=root, check=True,
                          capture_output=True, text=True).stdout.strip()


def test_the_commit_line_names_the_commit_and_the_dirty_flag(tmp_path):
    assert prov.commit_line(tmp_path) == "commit unknown (not a git checkout)"
    _git(tmp_path, "init", "-q")
    (tmp_path / "a.txt").write_text("a")
    _git(tmp_path, "add", "a.txt")
    _git(tmp_path, "commit", "-qm", "a")
    head = _git(tmp_path, "rev-parse", "HEAD")
    (tmp_path / "untracked.txt").write_text("u")  # untracked files are no code of the run
    assert prov.commit_line(tmp_path) == f"commit {head} (clean)"
    (tmp_path / "a.txt").write_text("b")
    assert prov.commit_line(tmp_path) == f"commit {head} (dirty: tracked files differ from the commit)"
    assert prov.git_state(tmp_path) == (head, True)


def test_a_stage_logs_the_commit_at_its_start_and_its_artifacts_do_not_record_it(tmp_path):
    args = ["env=game1", *TINY, "agents.gsl.n_random_episodes=2", f"paths.explore={tmp_path / 'explore'}",
            f"paths.tmp={tmp_path / 'tmp'}", "paths.allow_outside_repo=true", f"hydra.run.dir={tmp_path / 'run'}"]
    run = subprocess.run([sys.executable, "-m", "stages.explore", *args], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    log = (tmp_path / "run" / "explore.log").read_text()
    commit, _ = prov.git_state(ROOT)
    assert f"provenance: commit {commit} (" in log.splitlines()[0]
    facts = read_metadata(tmp_path / "explore" / "game1" / "transitions.parquet")
    assert set(FIELDS) <= set(facts)
    assert commit not in json.dumps(facts)
