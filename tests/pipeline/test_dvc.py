"""dvc.yaml: the DAG agrees with conf/, every stage runs an existing app, every dependency exists."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from stages._common import CONF_DIR, available, compose

ROOT = CONF_DIR.parent
DVC = yaml.safe_load((ROOT / "dvc.yaml").read_text())
VARS = {k: v for entry in DVC["vars"] if isinstance(entry, dict) for k, v in entry.items()}
PATHS = yaml.safe_load((ROOT / "conf/paths/default.yaml").read_text())["paths"]

#: The nine phases; phase 7 is two stages (README, "The pipeline").
PHASES = ["explore", "extract_skills", "learn_source", "export_samples", "train_dann", "filter_knn",
          "learn_baselines", "learn_target", "compute_metrics", "report"]


#: The items of each phase's multirun: the Hydra choice and the dvc.yaml list.
ITEMS = {"explore": ("env", "envs"), "extract_skills": ("env", "envs"), "learn_source": ("env", "sources"),
         "learn_baselines": ("env", "targets"), **{name: ("scenario", "scenarios") for name in (
             "export_samples", "train_dann", "filter_knn", "learn_target", "compute_metrics")}}


def _items(group: str) -> list[str]:
    return VARS["items"][group].split(",")


@pytest.fixture(scope="module")
def scenarios():
    """The main DAG's scenarios (``pipeline: main``); beyond/dvc.yaml runs the others (M1, ...)."""
    every = {name: compose([f"scenario={name}"]).scenario for name in available("scenario")}
    return {name: s for name, s in every.items() if s.pipeline == "main"}


def test_stages_are_the_phases_in_order():
    assert list(DVC["stages"]) == PHASES


def test_every_stage_runs_its_own_app():
    for name, body in DVC["stages"].items():
        assert body["cmd"].startswith(f"python -m stages.{name} "), name
        assert (ROOT / "stages" / f"{name}.py").is_file()
        assert f"stages/{name}.py" in body["deps"]
        assert "profile=${profile}" in body["cmd"]


def test_stages_depend_on_the_stage_modules_they_import():
    for name, body in DVC["stages"].items():
        source = (ROOT / "stages" / f"{name}.py").read_text()
        imported = set(re.findall(r"^from stages\.(\w+) import", source, re.M))
        imported |= {m for line in re.findall(r"^from stages import (.+)$", source, re.M) for m in line.split(", ")}
        for module in imported:
            assert f"stages/{module}.py" in body["deps"], f"{name} imports stages.{module}"


def test_each_phase_is_one_multirun_over_its_items():
    for name, stage in DVC["stages"].items():
        assert "foreach" not in stage, name
        if name not in ITEMS:
            assert " -m " not in stage["cmd"].removeprefix(f"python -m stages.{name}"), name
            continue
        choice, group = ITEMS[name]
        assert f" -m {choice}=${{items.{group}}} " in stage["cmd"], name
        assert stage["cmd"].endswith(" hydra/launcher=basic"), name  # one job after the other, seeds on the workers


def test_scenarios_match_conf(scenarios):
    assert _items("scenarios") == list(scenarios)


def test_environment_lists_match_scenarios(scenarios):
    sources = list(dict.fromkeys(s.source.name for s in scenarios.values()))
    targets = list(dict.fromkeys(s.target.name for s in scenarios.values()))
    assert sorted(_items("sources")) == sorted(sources)
    assert sorted(_items("targets")) == sorted(targets)
    assert _items("envs") == _items("sources") + _items("targets")
    for env in _items("envs"):
        assert (CONF_DIR / "env" / f"{env}.yaml").is_file(), env


def _expand(text: str) -> str:
    return re.sub(r"\$\{paths\.(\w+)\}", lambda m: PATHS[m.group(1)], text)


def _paths(entries) -> list[str]:
    return [next(iter(e)) if isinstance(e, dict) else e for e in entries]


def test_paths_are_the_stage_defaults():
    compose_paths = compose([]).paths
    assert PATHS == {k: getattr(compose_paths, k) for k in PATHS}


def test_every_dependency_exists_or_is_made_upstream():
    outputs = {}
    for name, body in DVC["stages"].items():
        for out in _paths(body.get("outs", [])) + _paths(body.get("metrics", [])):
            outputs[_expand(out)] = name
    for name, body in DVC["stages"].items():
        for dep in body["deps"]:
            path = _expand(dep)
            made = any(out == path or out.startswith(path + "/") for out in outputs)
            assert (ROOT / path).exists() or made, f"{name}: dependency {path} neither exists nor is an output"


def test_report_outputs_are_the_report_folders():
    report = compose([]).report
    outs = {Path(p).name for p in _paths(DVC["stages"]["report"]["outs"])}
    assert {report.figure_dir, report.table_dir, report.curve_dir, "README.md"} == outs


def test_the_committed_lock_records_exactly_the_stages_of_dvc_yaml():
    # DVC rewrites a stage's entry of dvc.lock when the stage runs and keeps every other entry,
    # so the stages of an older dvc.yaml (one per item, before one per phase) would stay in it
    # and be parsed by DVC at every stage.
    lock = yaml.safe_load((ROOT / "dvc.lock").read_text())
    assert sorted(lock["stages"]) == sorted(DVC["stages"])
