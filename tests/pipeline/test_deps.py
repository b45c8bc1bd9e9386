"""stages/deps.py: dvc.yaml's deps are the computed ones, and they make DVC rerun the right stages."""

from __future__ import annotations

import ast
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

from datlan.config import ALWAYS_READ
from stages import deps
from tests.pipeline.fresh_copy import copy_tracked

ROOT = deps.ROOT
DVC_BIN = Path(sys.executable).with_name("dvc")


def _write_package(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(textwrap.dedent(text))


def _tiny_repo(tmp_path: Path) -> Path:
    """A hand-made repository: one stage, a lazy io package, a config with a lazy class."""
    _write_package(tmp_path, {
        "stages/__init__.py": "",
        "stages/_common.py": "from datlan.config import ALWAYS_READ\ndef stage_main(*a, **k): pass\n",
        "stages/repro.py": "from stages._common import stage_main\n",  # never imported by stages.one
        "stages/other.py": "X = 1\n",
        "stages/one.py": """
            from typing import TYPE_CHECKING
            from stages._common import stage_main
            if TYPE_CHECKING:
                from datlan.unused import Nothing
            def run(stage):
                from . import other
                from datlan.io import read_thing
            main = stage_main("one", run, needs="env", reads=("agents.b",))
            """,
        "datlan/__init__.py": "",
        "datlan/unused.py": "",
        "datlan/config.py": """
            from __future__ import annotations
            ALWAYS_READ = ("profile", "paths", "env", "scenario", "workers")
            _LAZY_CLASSES = {"BConfig": "datlan.agents.b", "CConfig": "datlan.agents.c"}
            class AgentsConfig:
                b: BConfig | None = None
                c: CConfig | None = None
            class ExperimentConfig:
                agents: AgentsConfig | None = None
            """,
        "datlan/agents/__init__.py": "",
        "datlan/agents/b.py": "import datlan.envs.grid\n",
        "datlan/agents/c.py": "",
        "datlan/envs/__init__.py": "",
        "datlan/envs/grid.py": "",
        "datlan/io/__init__.py": """
            _LAZY = {**dict.fromkeys(("read_thing", "write_thing"), "things"), "other": "others"}
            def __getattr__(name): ...
            """,
        "datlan/io/things.py": "from .errors import E\n",
        "datlan/io/errors.py": "E = 1\n",
        "datlan/io/others.py": "",
        "conf/config.yaml": """
            defaults:
              - env: null
              - agent@agents.b: b
              - agent@agents.c: c
              - report: default
              - profile: default
              - override hydra/launcher: local
              - _self_
            """,
        "conf/agent/b.yaml": "x: 1\n",
        "conf/agent/c.yaml": "x: 2\n",
        "conf/report/default.yaml": "defaults:\n  - paper: p\n  - _self_\n",
        "conf/report/paper/p.yaml": "n: 1\n",
        "conf/profile/default.yaml": "profile: {}\n",
        "conf/env/a.yaml": "defaults:\n  - fam_base\n  - _self_\n",
        "conf/env/fam_base.yaml": "k: 1\n",
    })
    return tmp_path


def test_tiny_repository_known_deps(tmp_path):
    root = _tiny_repo(tmp_path)
    got = deps.stage_deps("stages.one", root)
    # Imports inside functions and relative ones count, the lazy io name loads its submodule,
    # the lazy config class of the group read (agents.b, not agents.c) is followed, and a
    # TYPE_CHECKING import is not; a datlan package reached is listed as its folder, whole
    # (datlan/agents for b.py alone, datlan/io without others.py).
    assert got.python == ("stages/one.py", "stages/__init__.py", "stages/_common.py", "stages/other.py",
                          "datlan/__init__.py", "datlan/agents", "datlan/config.py", "datlan/envs", "datlan/io")
    assert got.conf == ("conf/config.yaml", "conf/profile", "conf/agent/b.yaml", *deps.ITEM_CONF["env"])


def test_tiny_repository_whole_groups_collapse(tmp_path):
    root = _tiny_repo(tmp_path)
    text = (root / "stages/one.py").read_text().replace('reads=("agents.b",)', 'reads=("agents", "report")')
    (root / "stages/one.py").write_text(text)
    got = deps.stage_deps("stages.one", root)
    assert "datlan/agents" in got.python  # both lazy classes now: every module of the package
    # every agent file and the report's own defaults (paper/p.yaml): whole folders
    assert got.conf == ("conf/config.yaml", "conf/profile", "conf/agent", "conf/env", "conf/report")


def test_tiny_repository_paths_read(tmp_path):
    """A stage reads the ``paths`` keys of its own code and of the ``stages/`` helpers it calls,
    directly or through another helper; a helper of the same module it never calls does not
    count, nor does a key named in a docstring."""
    root = _tiny_repo(tmp_path)
    _write_package(root, {
        "stages/_helpers.py": """
            def read_a(stage):
                return stage.cfg.paths.alpha
            def read_b(stage):
                return _inner(stage)
            def _inner(stage):
                return f"{stage.cfg.paths.beta}/x"
            def never_called(stage):
                return stage.cfg.paths.gamma
            """,
        "stages/two.py": """
            \"\"\"Reads ``stage.cfg.paths.delta`` (only in this docstring).\"\"\"
            from stages._helpers import read_a
            def run(stage):
                from stages._helpers import read_b
                read_a(stage), read_b(stage)
                return stage.cfg.paths.epsilon
            """,
    })
    assert deps.paths_read("stages.two", root) == {"alpha", "beta", "epsilon"}


def test_upstream_data_are_the_outputs_a_stage_reads_in_pipeline_order():
    computed = deps.computed()
    upstream = {name: [d for d in entries if d.startswith("${paths.")] for name, entries in computed.items()}
    assert upstream["explore"] == []
    # export_samples reads the source knowledge (options included) and the target's exploration,
    # never the skills folder; learn_target reads the exported samples, the DANN and the KNN too
    assert upstream["export_samples"] == ["${paths.explore}", "${paths.source}"]
    assert upstream["learn_target"] == ["${paths.explore}", "${paths.source}", "${paths.samples}",
                                        "${paths.dann}", "${paths.knn}"]
    assert upstream["compute_metrics"] == ["${paths.baselines}", "${paths.target}"]


def test_static_imports_cover_what_a_stage_loads():
    """The computed modules include every stages/ and datlan/ module that importing the stage
    and validating its config really loads."""
    for module, overrides in (("stages.explore", ["env=env1"]), ("stages.learn_target", ["scenario=S1"])):
        path = ROOT / Path(*module.split(".")).with_suffix(".py")
        _, reads = deps._stage_main_args(path)
        code = (f"import sys, {module}; from stages._common import compose; compose({overrides!r}, reads={reads!r}); "
                "print('\\n'.join(m for m in sys.modules if m.split('.')[0] in ('stages', 'datlan')))")
        loaded = set(subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                                    check=True).stdout.split())
        assert module in loaded and "datlan.config" in loaded
        missing = loaded - deps.module_deps(module, ROOT, {"datlan.config": deps._lazy_config_modules(
            set(reads) | set(ALWAYS_READ), ROOT)})
        assert not missing, f"{module} loads {sorted(missing)}, which the static analysis missed"


def test_dvc_yaml_is_up_to_date():
    problems = deps.check()
    assert not problems, "run `python -m stages.deps --write`:\n" + "\n".join(problems)


def _doctored(tmp_path: Path) -> Path:
    """A copy of the stage code, conf/ and dvc.yaml with two wrong deps in dvc.yaml."""
    for folder in ("stages", "datlan", "conf"):
        shutil.copytree(ROOT / folder, tmp_path / folder, ignore=shutil.ignore_patterns("__pycache__"))
    text = (ROOT / "dvc.yaml").read_text()
    explore = text.index("  explore:")
    text = text[:explore] + text[explore:].replace("      - conf/agent/gsl.yaml\n", "      - conf/dann\n", 1)
    (tmp_path / "dvc.yaml").write_text(text)
    return tmp_path


def test_check_names_what_is_missing_and_extra(tmp_path):
    root = _doctored(tmp_path)
    assert deps.check(root) == ["explore: missing conf/agent/gsl.yaml; extra conf/dann"]


def test_write_fixes_only_the_deps_lists(tmp_path):
    root = _doctored(tmp_path)
    assert deps.write(root) == ["explore: missing conf/agent/gsl.yaml; extra conf/dann"]
    assert deps.check(root) == []
    assert (root / "dvc.yaml").read_text() == (ROOT / "dvc.yaml").read_text()  # comments and layout kept


def test_command_exit_codes(tmp_path):
    def command(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "stages.deps", *args], cwd=ROOT, capture_output=True, text=True)

    good = command("--check")
    assert good.returncode == 0, good.stdout + good.stderr
    assert "up to date" in good.stdout
    root = _doctored(tmp_path)
    bad = command("--root", str(root))
    assert bad.returncode == 1
    assert "explore: missing conf/agent/gsl.yaml; extra conf/dann" in bad.stdout
    fixed = command("--write", "--root", str(root))
    assert fixed.returncode == 0 and "rewrote explore:" in fixed.stdout
    assert command("--check", "--root", str(root)).returncode == 0


def _covers(entries: list[str], file: str) -> bool:
    return any(file == e or file.startswith(e + "/") for e in entries)


@pytest.mark.slow
@pytest.mark.skipif(not DVC_BIN.exists(), reason="dvc is not installed in this venv")
def test_dvc_status_flags_exactly_the_stages_that_import_an_edited_module(tmp_path):
    """In a copy, a dvc.lock is written for placeholder outputs (``dvc commit``, no stage runs);
    appending a comment to one datlan module then makes ``dvc status`` flag exactly the stages
    whose computed deps hold it (one DVC stage per phase: ten stages)."""
    copy = tmp_path / "repo"
    copy.mkdir()
    copy_tracked(ROOT, copy)
    dvc = yaml.safe_load((ROOT / "dvc.yaml").read_text())
    paths = yaml.safe_load((copy / "conf/paths/default.yaml").read_text())["paths"]
    for name, stage in dvc["stages"].items():
        for out in stage["outs"]:
            out = out if isinstance(out, str) else next(iter(out))
            if out.startswith("${paths.reports}"):
                continue  # git tracks reports/: the copy has it
            folder = copy / paths[out.split("}")[0].removeprefix("${paths.")]
            folder.mkdir(parents=True, exist_ok=True)
            (folder / "placeholder.txt").write_text(name)
    env = {**os.environ, "DVC_NO_ANALYTICS": "1", "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t",
           "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t"}

    def run(*cmd: str) -> str:
        return subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True, check=True).stdout

    run("git", "init", "-q")
    run("git", "add", "-A")
    run("git", "commit", "-qm", "copy")
    run(str(DVC_BIN), "commit", "--force", "--quiet", "dvc.yaml")  # the main DAG (beyond/dvc.yaml is another)
    assert json.loads(run(str(DVC_BIN), "status", "--json", "dvc.yaml")) == {}

    edited = "datlan/metrics/learned.py"  # in a package only compute_metrics and report reach
    computed = deps.computed(copy)  # the copy's deps lists are the committed ones
    assert deps.check(copy) == []
    expected = {name for name, entries in computed.items() if _covers(entries, edited)}
    every = set(dvc["stages"])
    assert expected and expected < every  # the edit must tell some stages from others
    with open(copy / edited, "a") as f:
        f.write("# an edit that changes no behaviour\n")
    assert ast.parse((copy / edited).read_text())
    assert set(json.loads(run(str(DVC_BIN), "status", "--json", "dvc.yaml"))) == expected
