"""What a stage start costs: the libraries each stage imports, and Hydra composing once.

Every DVC stage is a fresh ``python -m stages.NAME`` process (a multirun over its phase's
items), so import time is paid once per stage and config composition once per item
(docs/developing.md, "Suite time"). These tests keep the heavy libraries where they are needed: matplotlib only where a
figure is drawn, torch only where the DANN runs, networkx only where a graph is built.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys

import pytest
import yaml

import datlan.io
from datlan.config import ExperimentConfig
from stages._common import CONF_DIR, compose

ROOT = CONF_DIR.parent
HEAVY = ("matplotlib", "networkx", "torch", "scipy.stats", "mcap", "safetensors")


def _imported_in_steps(*steps: tuple[str, ...]) -> list[set[str]]:
    """The :data:`HEAVY` libraries loaded after each step of imports, in one fresh interpreter.

    Each step's set includes the earlier steps' imports (``sys.modules`` only grows).
    """
    code = ("import importlib, json, sys\nseen = []\n"
            f"for step in {[list(s) for s in steps]!r}:\n"
            "    for m in step: importlib.import_module(m)\n"
            f"    seen.append([h for h in {list(HEAVY)!r} if h in sys.modules])\n"
            "print(json.dumps(seen))")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    return [set(s) for s in json.loads(done.stdout)]


def test_datlan_io_imports_no_format_library_until_used():
    assert _imported_in_steps(("datlan.io",)) == [set()]


def test_every_datlan_io_name_resolves_to_its_module():
    for name in datlan.io.__all__:
        value = getattr(datlan.io, name)
        assert value.__module__.startswith("datlan.io."), name
    assert set(datlan.io.__all__) <= set(dir(datlan.io))
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        datlan.io.no_such_name  # noqa: B018


def test_each_stage_imports_only_the_libraries_it_uses():
    light, metrics, learning, dann = _imported_in_steps(
        ("stages.explore", "stages.filter_knn", "stages.repro"),
        ("stages.compute_metrics",),
        tuple(f"stages.{s}" for s in ("extract_skills", "learn_source", "export_samples",
                                      "learn_baselines", "learn_target")),
        ("stages.train_dann",),
    )
    assert light <= {"mcap"}, light  # explore writes its trajectories as MCAP
    assert metrics - light <= {"scipy.stats"}, metrics  # datlan.metrics: the intervals
    assert "torch" not in learning, learning  # learn_target reads the DANN's results, train_dann trains it
    assert "torch" in dann
    assert "matplotlib" not in dann, dann  # only the report stage draws


def _stage(module: str, *args: str, cwd=ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", f"stages.{module}", *args], cwd=cwd, capture_output=True, text=True)


def test_cfg_job_prints_the_config_the_overrides_compose():
    done = _stage("train_dann", "scenario=S3", "dann.n_steps=7", "--cfg", "job")
    assert done.returncode == 0, done.stderr
    cfg = yaml.safe_load(done.stdout)
    assert cfg["scenario"]["source"]["name"] == compose(["scenario=S3"]).scenario.source.name
    assert cfg["dann"]["n_steps"] == 7


def test_multirun_flag_after_the_overrides_runs_every_job(tmp_path):
    out = tmp_path / "explore"
    done = _stage("explore", "env=game1,game2", "profile=smoke", f"paths.explore={out}", f"paths.tmp={tmp_path / 'tmp'}",
                  "paths.allow_outside_repo=true", f"hydra.sweep.dir={tmp_path / 'logs'}", "-m")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in out.iterdir()) == ["game1", "game2"]


def test_shell_completion_is_not_taken_for_an_override():
    done = _stage("train_dann", "-sc", "install=bash")
    assert done.returncode == 0, done.stderr
    assert "complete" in done.stdout


def _stage_modules() -> list[str]:
    """The stage apps: the modules of stages/ that build one with ``stage_main(...)``."""
    return sorted(p.stem for p in (ROOT / "stages").glob("*.py")
                  if not p.stem.startswith("_") and "\nmain = stage_main(" in p.read_text())


def test_every_dvc_stage_is_a_stage_app():
    # README, "The pipeline": nine phases, phase 7 in two stages; beyond_report is beyond/dvc.yaml's (docs/ablations.md)
    main_dag = [m for m in _stage_modules() if m != "beyond_report"]
    assert len(main_dag) == 10 and "beyond_report" in _stage_modules(), _stage_modules()


@pytest.mark.parametrize("module", _stage_modules())
def test_help_opens_with_the_stage_description(module):
    doc = ast.get_docstring(ast.parse((ROOT / "stages" / f"{module}.py").read_text()))
    first = " ".join(doc.split("\n\n")[0].split())
    assert first.startswith("Stage ") and f", {module}: " in first, first
    done = _stage(module, "--help")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(first + "\n"), done.stdout[:300]
    assert "== Configuration groups ==" in done.stdout and "scenario: " in done.stdout  # Hydra's help follows


def test_saved_config_is_the_config_the_stage_used(tmp_path):
    """``.hydra/config.yaml`` holds the profile's env overrides (smoke caps Four Room episodes at 500
    steps, conf/profile/smoke.yaml), so validating it as it stands gives the stage's config."""
    from omegaconf import OmegaConf

    from datlan.config import validate
    from stages._common import to_experiment

    args = ["env=env1", "profile=smoke", f"paths.explore={tmp_path / 'explore'}", f"paths.tmp={tmp_path / 'tmp'}",
            "paths.allow_outside_repo=true"]
    done = _stage("explore", *args, f"hydra.run.dir={tmp_path / 'run'}")
    assert done.returncode == 0, done.stderr
    saved = OmegaConf.load(tmp_path / "run" / ".hydra" / "config.yaml")
    used = compose(args)
    assert saved.env.max_steps == used.env.max_steps == 500
    assert saved.env.explore_max_steps == used.env.explore_max_steps == 300
    plain = OmegaConf.to_container(saved, resolve=True)
    assert validate(ExperimentConfig, plain) == used  # no step left to apply: the saved values are final
    assert to_experiment(saved) == used
