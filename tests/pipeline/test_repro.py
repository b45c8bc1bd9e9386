"""The smoke profile end to end: `dvc repro` in a fresh copy of the repository.

One module-scoped run of the DAG (``python -m stages.repro --profile smoke``, what
``make repro PROFILE=smoke`` runs) in a temporary git repository made of the tracked files,
with the large set cut to L1 (:data:`LARGE_KEPT`): L2-L4 run S2-S4's stages and commands on
other worlds, so they add 24 multirun jobs and nothing the DAG does not already check
(tests/pipeline/test_dvc.py checks every scenario's wiring; L1 keeps the seed cap of the large
set, ``profile.max_seeds``, in the run, and a report over scenarios of different seed counts);
then: every declared output exists, a second ``dvc repro`` has nothing to do, rerunning a
stage by hand gives byte-identical files, and a two-scenario joblib multirun writes the same
artifacts at the same paths.

This file is most of the suite's time (docs/developing.md, "Suite time"): the checks after
the DAG use its cheapest stages that still make each point.
"""

from __future__ import annotations

import hashlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from fresh_copy import copy_numba_cache, copy_tracked

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]

#: The large-set worlds and scenario the end-to-end DAG keeps (the module docstring).
LARGE_KEPT = {"large_env1", "large_env2", "L1"}


def _cut_large_set(repo: Path) -> None:
    """Drop the large set's scenarios and worlds but :data:`LARGE_KEPT` from the copy's DAG."""
    dvc_file = repo / "dvc.yaml"
    dvc = yaml.safe_load(dvc_file.read_text())
    items = next(entry["items"] for entry in dvc["vars"] if isinstance(entry, dict) and "items" in entry)
    for group, text in items.items():
        items[group] = ",".join(k for k in text.split(",") if not (k.startswith(("large_", "L")) and k not in LARGE_KEPT))
    dvc_file.write_text(yaml.safe_dump(dvc, sort_keys=False))
    for path in (repo / "conf" / "scenario").glob("L*.yaml"):
        if path.stem not in LARGE_KEPT:
            path.unlink()


def _run(args: list[str], cwd: Path, check: bool = True) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    env.pop("PYTHONPATH", None)
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True)
    if check and done.returncode != 0:
        raise AssertionError(f"{' '.join(args)} failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-6000:]}")
    return done


def _digests(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def repo(tmp_path_factory) -> Path:
    """A fresh git repository of the tracked files, with the smoke DAG reproduced in it."""
    repo = tmp_path_factory.mktemp("datlan")
    copy_tracked(ROOT, repo)
    _cut_large_set(repo)
    copy_numba_cache(ROOT, repo)  # git-ignored and .dvcignore'd: neither git nor DVC sees it
    _run(["git", "init", "-q"], repo)
    _run(["git", "add", "-A"], repo)
    _run(["git", "-c", "user.name=test", "-c", "user.email=test@example.com", "commit", "-q", "-m", "copy"], repo)
    _run([sys.executable, "-m", "stages.repro", "--profile", "smoke"], repo)
    return repo


def _declared_outputs(repo: Path) -> list[Path]:
    listed = _run([sys.executable, "-m", "dvc", "stage", "list", "--name-only"], repo).stdout.split()
    outs = []
    lock = yaml.safe_load((repo / "dvc.lock").read_text())["stages"]
    for name in listed:
        outs += [repo / o["path"] for o in lock[name].get("outs", [])]
    return outs


def test_every_stage_made_its_outputs(repo):
    outs = _declared_outputs(repo)
    missing = [str(p.relative_to(repo)) for p in outs if not p.exists()]
    assert not missing
    assert (repo / "reports" / "README.md").read_text().strip()
    assert (repo / "reports" / "metrics.json").is_file()
    # every job of every phase's multirun wrote its item's folder, and nothing else
    dvc = yaml.safe_load((repo / "dvc.yaml").read_text())
    items = next(e["items"] for e in dvc["vars"] if isinstance(e, dict) and "items" in e)
    paths = yaml.safe_load((repo / "conf/paths/default.yaml").read_text())["paths"]
    checked = 0
    for body in dvc["stages"].values():
        for group in re.findall(r"=\$\{items\.(\w+)\}", body["cmd"]):
            (out,) = body["outs"]
            root = repo / paths[out.removeprefix("${paths.").removesuffix("}")]
            assert sorted(p.name for p in root.iterdir()) == sorted(items[group].split(",")), root
            checked += 1
    assert checked == len(dvc["stages"]) - 1  # all but the report


def test_the_large_set_runs_the_seeds_its_cap_allows(repo):
    import pandas as pd

    seeds = {name: sorted(pd.read_parquet(repo / "data" / "metrics" / name / "metrics.parquet")["seed"].unique())
             for name in ("S1", "L1")}
    assert seeds == {"S1": [0, 1], "L1": [0]}  # conf/profile/smoke.yaml: 2 seeds, max_seeds.large 1


def test_second_repro_has_nothing_to_do(repo):
    done = _run([sys.executable, "-m", "dvc", "repro"], repo)
    assert "Running stage" not in done.stdout
    assert not (repo / "data" / "beyond").exists()  # plain dvc repro runs ./dvc.yaml, never beyond/dvc.yaml
    assert "up to date" in _run([sys.executable, "-m", "dvc", "status", "dvc.yaml"], repo).stdout


def test_stage_rerun_is_byte_identical(repo):
    # Between them, these two write every artifact format (parquet, MCAP, node-link JSON,
    # safetensors); the multirun below reruns train_dann (torch); tests/stages runs every
    # stage of the chain twice in process.
    for command, folder in ((["stages.explore", "env=game1"], "data/explore/game1"),
                            (["stages.extract_skills", "env=game1"], "data/skills/game1")):
        before = _digests(repo / folder)
        _run([sys.executable, "-m", *command, "profile=smoke"], repo)
        assert _digests(repo / folder) == before, folder
    assert "up to date" in _run([sys.executable, "-m", "dvc", "status", "dvc.yaml"], repo).stdout


def test_two_scenario_multirun_writes_the_same_artifacts(repo):
    folders = [repo / "data/dann/S1", repo / "data/dann/S5"]
    before = [_digests(f) for f in folders]
    _run([sys.executable, "-m", "stages.train_dann", "-m", "scenario=S1,S5", "profile=smoke"], repo)
    assert [_digests(f) for f in folders] == before
    sweeps = sorted((repo / "logs" / "multirun" / "train_dann").iterdir())  # time-stamped: the last is this one
    jobs = sorted(p.name for p in sweeps[-1].iterdir() if p.is_dir())
    assert jobs == ["0_profile=smoke,scenario=S1", "1_profile=smoke,scenario=S5"]
    assert "up to date" in _run([sys.executable, "-m", "dvc", "status", "dvc.yaml"], repo).stdout
