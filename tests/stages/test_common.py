"""stages._common: reading upstream artifacts, writing a stage's output folder, progress, logs."""

from __future__ import annotations

import logging
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import types
from pathlib import Path

import numpy as np
import pytest

from datlan.config import ConfigError, PathsConfig, validate
from datlan.io import CorruptArtifactError, MissingArtifactError, read_table, write_table
from stages._common import (
    INTERRUPTED,
    OutputError,
    OutputSwap,
    Stage,
    available,
    check_profile,
    compose,
    output_target,
    preflight,
    progress,
    run_stage,
    tmp_root,
)

ROOT = Path(__file__).resolve().parents[2]


def _paths(**values) -> PathsConfig:
    return validate(PathsConfig, {**{name: f"data/{name}" for name in PathsConfig.roots()}, **values}, "paths")


def _stage(repo: Path | None = None, name: str = "demo", **cfg) -> Stage:
    """A stage whose configured roots are ``data/<root>`` under ``repo`` (a test's tmp_path)."""
    config = types.SimpleNamespace(paths=_paths(**cfg.pop("paths", {})), **cfg)
    return Stage(name=name, cfg=config, log=logging.getLogger("stages.demo"), repo=repo or ROOT)


def _clean(tmp: Path) -> bool:
    """No temporary, lock or old copy is left: the tmp folder is gone (removed when empty) or empty."""
    return not tmp.exists() or os.listdir(tmp) == []


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


METRICS = {"scenario": ["S1"], "agent": ["gsl"], "seed": [0], "metric": ["jumpstart"], "value": [1.5]}


def test_available_lists_conf_options():
    assert {f"S{i}" for i in range(1, 8)} <= set(available("scenario"))
    assert {"paper", "smoke", "default"} <= set(available("profile"))


def test_a_stage_runs_the_seeds_of_its_world_set():
    cap = ["profile=paper", "+profile.max_seeds={large: 3}"]
    seeds = {over: Stage("demo", compose([*cap, over]), logging.getLogger("stages.demo")).seeds
             for over in ("env=large_env2", "scenario=L1", "env=env2", "scenario=S1")}
    assert seeds == {"env=large_env2": (0, 1, 2), "scenario=L1": (0, 1, 2),
                     "env=env2": tuple(range(30)), "scenario=S1": tuple(range(30))}
    report = Stage("report", compose(cap), logging.getLogger("stages.demo"))
    assert report.seeds == tuple(range(30))
    assert report.for_scenario(report.scenario_config("L2")).seeds == (0, 1, 2)


def test_read_missing_file_names_file_and_producer(tmp_path):
    path = tmp_path / "explore" / "env1" / "transitions.parquet"
    with pytest.raises(MissingArtifactError) as err:
        _stage().read(read_table, path, "explore", schema="exploration_transitions")
    assert str(path) in str(err.value)
    assert "dvc repro explore" in str(err.value)


def test_read_corrupt_file_names_file_and_producer(tmp_path):
    path = tmp_path / "m.parquet"
    path.write_bytes(b"not a parquet file")
    with pytest.raises(CorruptArtifactError) as err:
        _stage().read(read_table, path, "compute_metrics", schema="metrics")
    assert str(path) in str(err.value) and "compute_metrics" in str(err.value)


def test_read_passes_through_good_file(tmp_path):
    write_table(tmp_path / "m.parquet", METRICS, "metrics")
    table = _stage().read(read_table, tmp_path / "m.parquet", "compute_metrics", schema="metrics")
    assert table.num_rows == 1


def test_output_replaces_folder_only_on_success(tmp_path):
    stage = _stage(tmp_path)
    target = tmp_path / "data" / "metrics" / "S1"
    with stage.output(target) as out:
        (out / "a.txt").write_text("first")
        (out / "stale.txt").write_text("old")
    assert sorted(p.name for p in target.iterdir()) == ["a.txt", "stale.txt"]

    with pytest.raises(RuntimeError):
        with stage.output(target) as out:
            (out / "a.txt").write_text("half")
            raise RuntimeError("killed halfway")
    assert (target / "a.txt").read_text() == "first"  # previous result untouched

    with stage.output(target) as out:
        (out / "a.txt").write_text("second")
    assert sorted(p.name for p in target.iterdir()) == ["a.txt"]  # no stale file survives
    assert (target / "a.txt").read_text() == "second"
    assert sorted(os.listdir(target.parent)) == ["S1"]  # no temporary folder left behind
    assert _clean(tmp_path / "data" / ".tmp")  # nor a temporary, a lock or an old copy


def test_output_of_a_failed_first_run_leaves_nothing(tmp_path):
    target = tmp_path / "data" / "metrics" / "S2"
    with pytest.raises(KeyboardInterrupt):
        with _stage(tmp_path).output(target):
            raise KeyboardInterrupt
    assert not target.exists() and os.listdir(target.parent) == [] and _clean(tmp_path / "data" / ".tmp")


def test_output_writes_into_the_ignored_tmp_folder(tmp_path):
    with _stage(tmp_path).output("data/explore/env1") as out:
        assert out.parent == tmp_path / "data" / ".tmp"
        assert (tmp_path / "data" / ".tmp" / out.name).is_dir()
    dvcignore = (ROOT / ".dvcignore").read_text().split()
    assert ".tmp/" in dvcignore and ".*.tmp" in dvcignore


# -- paths: no name or path may make the swap remove anything but the stage's own folder -------


@pytest.mark.parametrize("override", ["env.name=", "env.name=../../conf", "env.name=a/b", "env.name=.hidden",
                                      "env.name=env 1"])
def test_env_names_that_are_not_folder_names_are_refused(override):
    with pytest.raises(ConfigError, match=r"config key 'env.name' must be a name of letters, digits"):
        compose(["env=env1", "profile=smoke", override], reads=())


def test_scenario_and_profile_names_are_checked():
    with pytest.raises(ConfigError, match=r"config key 'scenario.name'"):
        compose(["scenario=S1", "scenario.name=../S1"], reads=())
    with pytest.raises(ConfigError, match=r"config key 'scenario.source.name'"):
        compose(["scenario=S1", "scenario.source.name=.."], reads=())
    with pytest.raises(ConfigError, match=r"config key 'profile.name'"):
        compose(["env=env1", "profile.name=a/b"], reads=())


@pytest.mark.parametrize("override", ["paths.explore=../x", "paths.explore=/tmp/x", "paths.explore=data/../../x"])
def test_paths_outside_the_repository_are_refused(override):
    with pytest.raises(ConfigError, match=r"config key 'paths.explore' must .*allow_outside_repo"):
        compose(["env=env1", "profile=smoke", override], reads=())


@pytest.mark.parametrize("path", ["data/explore", "data/explore/../skills", "data/explore/a/b", "conf/env1",
                                  "data/explore/..", "data/explore/.env1", "data/explore/env 1"])
def test_output_target_refuses_anything_but_root_slash_name(tmp_path, path):
    with pytest.raises(OutputError):
        output_target(path, _paths(), tmp_path)


def test_output_target_accepts_root_and_root_slash_name(tmp_path):
    assert output_target("data/explore/env1", _paths(), tmp_path) == tmp_path / "data" / "explore" / "env1"
    assert output_target("data/reports", _paths(), tmp_path) == tmp_path / "data" / "reports"


def test_a_stage_writes_only_its_own_output(tmp_path):
    stage = _stage(tmp_path, name="explore", env=types.SimpleNamespace(name="env1"), scenario=None)
    with pytest.raises(OutputError, match=r"stage explore writes .*explore/env1, not .*explore/env2"):
        with stage.output("data/explore/env2"):
            pass
    with pytest.raises(OutputError, match=r"not .*skills/env1"):
        with stage.output("data/skills/env1"):
            pass
    with stage.output("data/explore/env1") as out:
        (out / "a").write_text("1")


def test_a_root_that_leaves_the_repository_through_a_link_is_refused(tmp_path):
    outside = tmp_path / "outside"
    repo = tmp_path / "repo"
    outside.mkdir()
    (repo / "data").mkdir(parents=True)
    (repo / "data" / "explore").symlink_to(outside)
    with pytest.raises(OutputError, match=r"'paths.explore' resolves to .*outside the repository"):
        output_target("data/explore/env1", _paths(), repo)
    assert output_target("data/explore/env1", _paths(allow_outside_repo=True), repo) == outside / "env1"


@pytest.mark.parametrize("source", ["conf", "datlan", "stages", ".git", "docs"])
def test_a_root_over_a_source_folder_is_refused_even_when_outside_roots_are_allowed(tmp_path, source):
    with pytest.raises(OutputError, match=rf"overlaps the repository's source folder {source}/"):
        output_target(f"{source}/env1", _paths(explore=source, allow_outside_repo=True), tmp_path)
    with pytest.raises(OutputError, match="holds the repository"):
        output_target("../env1", _paths(explore="..", allow_outside_repo=True), tmp_path)


def test_output_target_refuses_a_symlinked_output(tmp_path):
    (tmp_path / "data" / "explore").mkdir(parents=True)
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "data" / "explore" / "env1").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(OutputError, match="symbolic link"):
        output_target("data/explore/env1", _paths(), tmp_path)


def test_swap_leaves_sibling_outputs_alone(tmp_path):
    stage = _stage(tmp_path)
    for name in ("env1", "env2"):
        with stage.output(f"data/explore/{name}") as out:
            (out / "f.txt").write_text(name)
    (tmp_path / "data" / "explore" / "keep.txt").write_text("not an output")
    with stage.output("data/explore/env1") as out:
        (out / "f.txt").write_text("again")
    assert _tree(tmp_path / "data" / "explore") == {"env1/f.txt": b"again", "env2/f.txt": b"env2",
                                                    "keep.txt": b"not an output"}


def _whole_root_with_beyond(tmp_path) -> tuple[Stage, Path]:
    """A stage, and its reports root holding a previous report and another stage's reports/beyond."""
    stage = _stage(tmp_path)
    with stage.output("data/reports") as out:
        (out / "README.md").write_text("old report")
        (out / "tables").mkdir()
        (out / "tables" / "t.csv").write_text("old")
    with stage.output("data/reports/beyond") as out:  # <root>/<name>: the beyond report's own swap
        (out / "README.md").write_text("beyond report")
        (out / "tables").mkdir()
        (out / "tables" / "b.csv").write_text("b")
    return stage, tmp_path / "data" / "reports"


def test_the_swap_of_a_whole_root_keeps_the_folder_another_stage_writes(tmp_path):
    stage, root = _whole_root_with_beyond(tmp_path)
    with stage.output("data/reports") as out:
        (out / "README.md").write_text("new report")
        (out / "metrics.json").write_text("{}")
    assert _tree(root) == {"README.md": b"new report", "metrics.json": b"{}",
                           "beyond/README.md": b"beyond report", "beyond/tables/b.csv": b"b"}
    assert _clean(tmp_path / "data" / ".tmp")
    with stage.output("data/reports") as out:  # without a reports/beyond, nothing is made up
        (out / "README.md").write_text("x")
    shutil.rmtree(root / "beyond")
    with stage.output("data/reports") as out:
        (out / "README.md").write_text("y")
    assert _tree(root) == {"README.md": b"y"}


def test_a_whole_root_stage_writing_the_foreign_folder_refuses_and_keeps_both(tmp_path):
    stage, root = _whole_root_with_beyond(tmp_path)
    before = _tree(root)
    with pytest.raises(OutputError, match=r"wrote .*reports/beyond, which another stage writes"):
        with stage.output("data/reports") as out:
            (out / "beyond").mkdir()
    assert _tree(root) == before and _clean(tmp_path / "data" / ".tmp")


def test_the_whole_root_swap_waits_for_no_one_while_the_foreign_folder_is_written(tmp_path):
    stage, root = _whole_root_with_beyond(tmp_path)
    before = _tree(root)
    with stage.output("data/reports/beyond") as beyond:  # the beyond report is mid-write
        (beyond / "README.md").write_text("newer beyond")
        with pytest.raises(OutputError, match=r"another run is writing .*reports/beyond"):
            with stage.output("data/reports") as out:
                (out / "README.md").write_text("new report")
        assert _tree(root) == before
    assert _tree(root)["beyond/README.md"] == b"newer beyond"


def test_a_failed_whole_root_swap_keeps_the_foreign_folder(tmp_path, monkeypatch):
    stage, root = _whole_root_with_beyond(tmp_path)
    before = _tree(root)
    real = os.replace

    def fail(src, dst):  # the first rename of the swap (the root aside) fails, after the copy
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        with stage.output("data/reports") as out:
            (out / "README.md").write_text("new report")
    monkeypatch.setattr(os, "replace", real)
    assert _tree(root) == before and _clean(tmp_path / "data" / ".tmp")


# -- temporaries, crash recovery, locks, interrupts ----------------------------------------------


def _swap(tmp_path, name="env1") -> OutputSwap:
    paths = _paths()
    return OutputSwap(output_target(f"data/explore/{name}", paths, tmp_path), tmp_root(paths, tmp_path))


def test_a_second_run_of_the_same_output_refuses(tmp_path):
    first = _swap(tmp_path)
    with first as out:
        (out / "a").write_text("1")
        with pytest.raises(OutputError, match=r"another run is writing .*env1 \(lock .* is held\)"):
            with _swap(tmp_path):
                pass
        with _swap(tmp_path, "env2") as other:  # another output is not blocked
            (other / "b").write_text("2")
    assert (tmp_path / "data" / "explore" / "env1" / "a").read_text() == "1"
    with _swap(tmp_path) as out:  # released
        (out / "a").write_text("3")
    assert _clean(tmp_path / "data" / ".tmp")


@pytest.mark.parametrize("point", ["written", "aside", "swapped"])
def test_a_kill_at_any_point_of_the_swap_is_recovered_on_the_next_start(tmp_path, point):
    """Simulate the state a SIGKILL leaves after each step, then start again."""
    swap = _swap(tmp_path)
    target = swap.target
    with _swap(tmp_path) as out:
        (out / "a").write_text("previous")
    swap.tmp.mkdir(exist_ok=True)
    new = swap.tmp / f"{swap.key}.new.x1y2"
    new.mkdir()
    (new / "a").write_text("half")
    if point in ("aside", "swapped"):
        os.replace(target, swap.old)  # step 1 done
    if point == "swapped":
        os.replace(new, target)       # step 2 done, the old copy not yet removed
    (target.parent / ".env1.abc123.tmp").mkdir()  # a leftover of the stages before this scheme
    with _swap(tmp_path) as out:
        assert sorted(os.listdir(swap.tmp)) == [f"{swap.key}.lock", out.name]  # leftovers gone before work
        assert (target / "a").read_text() == ("half" if point == "swapped" else "previous")
        (out / "a").write_text("next")
    assert _tree(target.parent) == {"env1/a": b"next"} and os.listdir(target.parent) == ["env1"]
    assert _clean(swap.tmp)


def test_a_failed_swap_keeps_the_previous_output(tmp_path, monkeypatch):
    with _swap(tmp_path) as out:
        (out / "a").write_text("previous")
    real = os.replace
    calls = []

    def fail_second(src, dst):
        calls.append(src)
        if len(calls) == 2:
            raise OSError(5, "Input/output error")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", fail_second)
    with pytest.raises(OSError):
        with _swap(tmp_path) as out:
            (out / "a").write_text("new")
    monkeypatch.undo()
    assert _tree(tmp_path / "data" / "explore") == {"env1/a": b"previous"}
    assert _clean(tmp_path / "data" / ".tmp")


_SLEEPER = textwrap.dedent("""
    import sys, time
    from stages._common import stage_main

    def run(stage):
        with stage.output(f"{stage.cfg.paths.explore}/env1") as out:
            (out / "a").write_text("x")
            print("ready", flush=True)
            time.sleep(60)

    stage_main("demo", run, needs="none", reads=())()
""")


def _ready(proc: subprocess.Popen) -> bool:
    """Read the child's stdout up to its ``ready`` line (the log lines before it, such as the
    commit line of docs/artifacts.md, "Provenance", are skipped); ``False`` if it ended first."""
    for line in proc.stdout:
        if line.strip() == "ready":
            return True
    return False


def _default_sigint() -> None:
    """In the child: SIGINT back to its default, so that Python installs KeyboardInterrupt even
    when the suite itself runs as a background job (a shell starts those with SIGINT ignored,
    and Python keeps an ignored SIGINT ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_sigint_and_sigterm_end_with_one_line_and_no_traceback(tmp_path, signum):
    args = [f"paths.tmp={tmp_path / 'tmp'}", f"paths.explore={tmp_path / 'out'}", "paths.allow_outside_repo=true",
            f"hydra.run.dir={tmp_path / 'run'}"]
    proc = subprocess.Popen([sys.executable, "-c", _SLEEPER, *args], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint)
    try:
        assert _ready(proc)
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130
    assert err.strip().splitlines()[-1] == INTERRUPTED and "Traceback" not in err
    assert not (tmp_path / "out" / "env1").exists() and _clean(tmp_path / "tmp")


def test_progress_is_silent_without_terminal(capsys):
    assert list(progress(range(3), "demo")) == [0, 1, 2]
    captured = capsys.readouterr()
    assert captured.err == "" and captured.out == ""


def test_log_run_is_one_line(caplog):
    with caplog.at_level(logging.INFO, logger="stages.demo"):
        _stage().log_run("S3", "gsl", 4, mean_return=912.25, steps=88)
    assert [r.getMessage() for r in caplog.records] == ["S3 gsl seed=4 mean_return=912.25 steps=88"]


# -- early checks: memory, a writable output folder, free space ---------------------------------


def _explore_stage(repo: Path, *overrides: str) -> Stage:
    cfg = compose(["env=env1", "profile=smoke", *overrides], reads=())
    return Stage(name="explore", cfg=cfg, log=logging.getLogger("stages.explore"), repo=repo)


@pytest.mark.parametrize(("override", "key"), [("env.max_steps=1000000000000", "env.max_steps"),
                                               ("profile.n_episodes=1000000000000", "profile.n_episodes")])
def test_preflight_refuses_arrays_larger_than_memory(tmp_path, override, key):
    with pytest.raises(OutputError, match=rf"config key '{key}' is too large: its arrays need [\d.]+ TiB, more than "
                                          r"this machine's 24.0 GiB"):
        preflight(_explore_stage(tmp_path, override.replace("env.max_steps", "profile.env_overrides.fourroom.max_steps")
                                 if key == "env.max_steps" else override), memory=24 * 2**30)


def test_preflight_refuses_a_folder_it_cannot_write(tmp_path, monkeypatch):
    stage = _explore_stage(tmp_path)
    preflight(stage)  # fine as it is, and creates nothing
    assert os.listdir(tmp_path) == []
    (tmp_path / "data" / "explore").mkdir(parents=True)
    real = __import__("tempfile").mkstemp

    def read_only(*args, dir=None, **kwargs):
        if Path(dir) == tmp_path / "data" / "explore":
            raise OSError(30, "Read-only file system")
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr("tempfile.mkstemp", read_only)
    with pytest.raises(OutputError, match=rf"cannot write the output folder {tmp_path}/data/explore \(Read-only file"):
        preflight(stage)


def test_preflight_refuses_when_free_space_is_short(tmp_path, monkeypatch):
    stage = _explore_stage(tmp_path)
    previous = tmp_path / "data" / "explore" / "env1"
    previous.mkdir(parents=True)
    (previous / "big").write_bytes(b"x" * 2**20)
    import shutil as _shutil

    usage = _shutil.disk_usage(tmp_path)
    monkeypatch.setattr(_shutil, "disk_usage", lambda p: usage._replace(free=10 * 2**20))
    with pytest.raises(OutputError, match=rf"not enough free space for {previous}: about 64.0 MiB needed, 10.0 MiB free"):
        preflight(stage)
    monkeypatch.setattr(_shutil, "disk_usage", lambda p: usage._replace(free=100 * 2**20))
    preflight(stage)
    with pytest.raises(OutputError, match=r"about 200.0 MiB needed"):  # twice the previous output, when larger
        (previous / "big").write_bytes(b"x" * 100 * 2**20)
        preflight(stage)


# -- provenance: upstream artifacts must come from the same profile, seeds and profile config ----


@pytest.mark.parametrize("other", [["profile=medium"], ["profile.n_seeds=3"], ["profile.n_episodes=31"],
                                   ["profile.first_seed=5"]])
def test_an_upstream_artifact_of_another_profile_is_refused(tmp_path, other):
    from datlan.io import StaleArtifactError, read_frame

    maker = _explore_stage(tmp_path)
    path = tmp_path / "t.parquet"
    write_table(path, METRICS, "metrics", metadata=maker.metadata(env="env1"))
    assert len(maker.read(read_frame, path, "explore", schema="metrics")) == 1  # same run: fine
    user = _explore_stage(tmp_path, *other)
    with pytest.raises(StaleArtifactError, match=r"t.parquet: was made with (profile|seeds|profile_hash) .*"
                                                 r"dvc repro explore"):
        user.read(read_frame, path, "explore", schema="metrics")


def test_provenance_is_checked_for_models_and_logs(tmp_path):
    from datlan.io import StaleArtifactError, load_model, save_model
    from datlan.io.mcap import McapWriter, read_mcap

    maker, user = _explore_stage(tmp_path), _explore_stage(tmp_path, "profile.n_seeds=1")
    save_model(tmp_path / "m.safetensors", {"w": __import__("numpy").ones(2)},
               metadata=maker.metadata())
    with McapWriter(tmp_path / "e.mcap", metadata=maker.metadata()):
        pass
    for reader, name in ((load_model, "m.safetensors"), (lambda p, producer: list(read_mcap(p, producer=producer)), "e.mcap")):
        maker.read(reader, tmp_path / name, "train_dann")
        with pytest.raises(StaleArtifactError, match="seeds"):
            user.read(reader, tmp_path / name, "train_dann")


# -- fault injection: SIGKILL at seeded points of a stage's writes, then a rerun ------------------

_KILLER = textwrap.dedent("""
    import os, shutil, signal, sys

    kill_at = int(sys.argv[1])  # 0: count the file-system steps of a clean run and print the count
    count = [0]

    def wrap(fn):
        def step(*args, **kwargs):
            count[0] += 1
            if count[0] == kill_at:
                os.kill(os.getpid(), signal.SIGKILL)
            return fn(*args, **kwargs)
        return step

    # Every step of the writes: the atomic files' fsync and rename, the swap's renames and removal.
    os.replace, os.rename, os.fsync, shutil.rmtree = map(wrap, (os.replace, os.rename, os.fsync, shutil.rmtree))
    from stages.explore import main

    sys.argv = ["explore", *sys.argv[2:]]
    try:
        main()
    finally:
        if kill_at == 0:
            print("steps", count[0])
""")


def _explore_args(tmp_path: Path) -> list[str]:
    return ["env=game1", "profile=smoke", "profile.n_seeds=2", "agents.gsl.n_random_episodes=3",
            f"paths.explore={tmp_path / 'explore'}", f"paths.tmp={tmp_path / 'tmp'}", "paths.allow_outside_repo=true",
            f"hydra.run.dir={tmp_path / 'run'}"]


def _run_killer(kill_at: int, args: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", _KILLER, str(kill_at), *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)


def _explain(clean: Path, faulty: Path) -> str:
    """What differs between two explore outputs (for a failure message)."""
    from datlan.io.parquet import read_metadata

    name = "game1/transitions.parquet"
    return f"{read_metadata(clean / 'explore' / name)} vs {read_metadata(faulty / 'explore' / name)}"


def _fault_injection(tmp_path: Path, n_points: int, seed: int) -> None:
    clean, faulty = tmp_path / "clean", tmp_path / "faulty"
    clean.mkdir(), faulty.mkdir()
    counted = _run_killer(0, _explore_args(clean))
    assert counted.returncode == 0, counted.stderr
    n_steps = int(counted.stdout.split()[-1])
    expected = _tree(clean / "explore")
    assert set(expected) == {"game1/transitions.parquet", "game1/trajectories.mcap"}
    points = sorted(np.random.default_rng(seed).choice(np.arange(1, n_steps + 1), size=min(n_points, n_steps),
                                                       replace=False).tolist())
    for point in points:
        killed = _run_killer(point, _explore_args(faulty))
        assert killed.returncode == -signal.SIGKILL, (point, killed.stderr[-2000:])
        if (faulty / "explore" / "game1").exists():  # a killed run leaves the previous output whole, or none
            assert _tree(faulty / "explore") == expected, point
        rerun = _run_killer(-1, _explore_args(faulty))  # what the next `dvc repro explore` runs
        assert rerun.returncode == 0, (point, rerun.stderr[-2000:])
        assert _tree(faulty / "explore") == expected, (point, _explain(clean, faulty))  # byte-identical to the clean run
        assert _clean(faulty / "tmp") and os.listdir(faulty / "explore") == ["game1"], point


def test_a_stage_killed_at_seeded_points_of_its_writes_recovers_on_rerun(tmp_path):
    _fault_injection(tmp_path, n_points=3, seed=13)


@pytest.mark.slow
@pytest.mark.skipif(not os.environ.get("DATLAN_LONG_FAULTS"), reason="long form: set DATLAN_LONG_FAULTS=1")
def test_a_stage_killed_at_every_step_of_its_writes_recovers_on_rerun(tmp_path):
    _fault_injection(tmp_path, n_points=10_000, seed=0)  # every step


def test_a_full_disk_during_the_write_names_the_output_file(tmp_path):
    stage = _stage(tmp_path)
    with pytest.raises(OutputError, match=r"writing .*data/metrics/S1/m.parquet failed: No space left on device; "
                                          r".* free in .*data/.tmp"):
        with stage.output("data/metrics/S1") as out:
            raise OSError(28, "No space left on device", str(out / "m.parquet"))
    assert not (tmp_path / "data" / "metrics" / "S1").exists() and _clean(tmp_path / "data" / ".tmp")


def test_a_second_run_of_a_stage_refuses_at_its_start(tmp_path):
    from stages._common import run_lock

    first, second = _explore_stage(tmp_path), _explore_stage(tmp_path)
    with run_lock(first):
        with pytest.raises(OutputError, match=r"another run is writing .*data/explore/env1 \(lock .*run.lock is held\)"):
            with run_lock(second):
                pass
        with first.output("data/explore/env1") as out:  # the run itself still writes its output
            (out / "a").write_text("1")
    with run_lock(second):
        pass
    assert _clean(tmp_path / "data" / ".tmp")


def test_under_stages_repro_a_stage_ends_silently_and_repro_prints_the_line(tmp_path):
    from stages._common import QUIET_INTERRUPT

    args = [f"paths.tmp={tmp_path / 'tmp'}", f"paths.explore={tmp_path / 'out'}", "paths.allow_outside_repo=true",
            f"hydra.run.dir={tmp_path / 'run'}"]
    proc = subprocess.Popen([sys.executable, "-c", _SLEEPER, *args], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ, **{QUIET_INTERRUPT: "1"}),
                            preexec_fn=_default_sigint)
    try:
        assert _ready(proc)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130 and INTERRUPTED not in err and "Traceback" not in err
    assert not (tmp_path / "out" / "env1").exists() and _clean(tmp_path / "tmp")


# -- a stage run by hand with another profile than params.yaml's --------------------------------


def _params(repo: Path, profile: str) -> None:
    (repo / "params.yaml").write_text(f"# a comment\nprofile: {profile}\n")


def test_another_profile_than_params_yaml_is_refused_naming_both_and_the_folder(tmp_path):
    _params(tmp_path, "default")
    with pytest.raises(OutputError) as err:
        check_profile(_explore_stage(tmp_path), "smoke")
    message = str(err.value)
    assert message.startswith("this run has profile 'smoke', but params.yaml names profile 'default': it would "
                              "overwrite data/explore/env1, which DVC tracks as the output of profile 'default'")
    assert "profile=default" in message and "python -m stages.repro --profile smoke" in message
    assert "paths.explore=" in message


def test_params_yaml_profile_no_params_yaml_or_an_outside_folder_pass(tmp_path):
    _params(tmp_path, "smoke")
    check_profile(_explore_stage(tmp_path), "smoke")  # what dvc repro runs
    (tmp_path / "params.yaml").unlink()
    check_profile(_explore_stage(tmp_path), "smoke")  # not a DVC checkout: nothing to protect
    _params(tmp_path, "default")
    outside = tmp_path.parent / f"{tmp_path.name}_elsewhere"
    check_profile(_explore_stage(tmp_path, f"paths.explore={outside}", "paths.allow_outside_repo=true"), "smoke")


def test_a_stage_run_by_hand_with_another_profile_exits_before_any_work(tmp_path):
    _params(tmp_path, "default")
    done = subprocess.run([sys.executable, "-m", "stages.explore", "env=game1", "profile=smoke",
                           f"hydra.run.dir={tmp_path / 'logs'}"], cwd=tmp_path, capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert done.returncode == 1
    assert ("Error: this run has profile 'smoke', but params.yaml names profile 'default': it would overwrite "
            "data/explore/game1") in done.stderr, done.stderr
    assert not (tmp_path / "data").exists()


# -- log lines and progress bars ----------------------------------------------------------------


def test_a_line_logged_during_a_stage_goes_above_its_progress_bar(tmp_path, monkeypatch):
    import io
    import re

    from tqdm import tqdm

    screen = io.StringIO()  # the terminal: the console handler (as Hydra's) and the bar write to it
    monkeypatch.setattr(sys, "stderr", screen)
    console = logging.StreamHandler(sys.stderr)
    root = logging.getLogger()
    root.addHandler(console)

    def run(stage):
        bar = tqdm(range(3), desc="explore seeds", file=screen, disable=False)
        for i in bar:
            if i == 1:
                stage.log.warning("env1 gsl seed=1 interactions=5")
        bar.close()

    try:
        run_stage(_explore_stage(tmp_path), run)
        restored = console in root.handlers  # the console handler is back after the run
    finally:
        root.removeHandler(console)
    assert restored
    pieces = re.split(r"[\r\n]", screen.getvalue())
    assert "env1 gsl seed=1 interactions=5" in pieces  # on a line of its own, the bar cleared first
    assert not any(p.endswith("interactions=5") and p != "env1 gsl seed=1 interactions=5" for p in pieces)
    assert any("explore seeds" in p and "<" in p for p in pieces)  # the bar shows elapsed<remaining (the ETA)
