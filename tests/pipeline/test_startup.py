"""What a stage start costs: the libraries each stage imports, and Hydra composing once.

Every DVC stage is a fresh ``python -m stages.NAME`` process, so import time and config
composition are paid once per stage instance (76 on the smoke DAG; docs/developing.md, "Suite
time"). These tests keep the heavy libraries where they are needed: matplotlib only where a
figure is drawn, torch only where the DANN runs, networkx only where a graph is built.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra._internal.hydra import Hydra

import datlan.io
from stages._common import CONF_DIR, _sets_hydra_mode, _without_mode_probe, available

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


def test_conf_never_sets_hydra_mode():
    # The premise of _without_mode_probe: Hydra's probe would find no mode in conf/.
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        choices = [[f"profile={p}"] for p in available("profile")]
        choices += [[f"hydra/launcher={launcher}"] for launcher in available("hydra/launcher")]
        for overrides in choices:
            assert hydra_compose("config", overrides, return_hydra_config=True).hydra.mode is None, overrides


@pytest.mark.parametrize(("args", "sets"), [
    (["scenario=S1"], False),
    (["-m", "scenario=S1,S2", "hydra.job.name=x"], False),
    (["scenario=S1", "hydra.mode=MULTIRUN"], True),
    (["+hydra.mode=RUN"], True),
    (["hydra.mode_extra=1"], False),
])
def test_a_command_line_setting_hydra_mode_is_recognised(args, sets):
    assert _sets_hydra_mode(args) is sets


def test_mode_probe_is_skipped_only_without_hydra_mode_and_restored():
    probe = Hydra.get_mode
    with _without_mode_probe(["scenario=S1"]):
        assert Hydra.get_mode is not probe
        assert Hydra.get_mode(None, "config", ["scenario=S1"]) is None
    assert Hydra.get_mode is probe
    with _without_mode_probe(["hydra.mode=MULTIRUN"]):
        assert Hydra.get_mode is probe
    with pytest.raises(RuntimeError), _without_mode_probe([]):
        raise RuntimeError("a failing app")
    assert Hydra.get_mode is probe
