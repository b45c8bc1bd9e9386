"""stages/params.py: params.yaml is the mirror of conf/ that DVC sees, and its edits are overrides.

The edits are made as ``dvc exp run -S`` makes them: one value changed in the file's text, every
other line (the header included) kept.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hydra import compose as hydra_compose
from hydra import initialize_config_dir

from datlan.config import ALWAYS_READ, ConfigError
from stages import params
from stages._common import CONF_DIR, compose, current_profile
from stages.deps import _stage_main_args

ROOT = Path(__file__).resolve().parents[2]


def _cfg(*overrides: str):
    """conf/config.yaml composed as a stage's Hydra app composes it (unresolved DictConfig)."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return hydra_compose(config_name="config", overrides=list(overrides))


def _generated(folder: Path, profile: str = "default") -> Path:
    path = folder / "params.yaml"
    assert params.write(profile, path) == (True, {})
    return path


def _edit(path: Path, key: str, old: str, new: str) -> None:
    """Change the line ``<indent>key: old`` under its group as ``dvc exp run -S`` would (once)."""
    text = path.read_text()
    pattern = re.compile(rf"^(\s+{re.escape(key)}: ){re.escape(old)}$", re.M)
    assert len(pattern.findall(text)) >= 1
    path.write_text(pattern.sub(rf"\g<1>{new}", text, count=1))


# -- the mirror ---------------------------------------------------------------------------------


def test_the_committed_params_yaml_is_the_mirror_of_conf_for_its_profile(tmp_path):
    profile = current_profile(ROOT / "params.yaml")
    assert params.check(profile, ROOT / "params.yaml") == [], "run `python -m stages.params --write`"
    # and it is the generated text itself (key order included), so that `make repro`, which
    # regenerates it, leaves the git tree clean
    copy = tmp_path / "params.yaml"
    copy.write_text((ROOT / "params.yaml").read_text(encoding="utf-8"), encoding="utf-8")
    changed, kept = params.write(profile, copy)
    assert (changed, kept) == (False, {}), "run `python -m stages.params --write` and commit params.yaml"


def test_the_mirror_holds_conf_files_values_and_what_the_profile_sets():
    default, smoke = params.mirror("default"), params.mirror("smoke")
    knn = yaml.safe_load((CONF_DIR / "knn/default.yaml").read_text())
    assert default["knn"] == knn == smoke["knn"]  # no profile touches knn
    gsl = yaml.safe_load((CONF_DIR / "agent/gsl.yaml").read_text())
    assert gsl.pop("defaults") == [{"engine@engine": "option"}, "_self_"]  # the engine block is composed
    gsl["engine"] = yaml.safe_load((CONF_DIR / "agent/engine/option.yaml").read_text())
    assert default["agents"]["gsl"] == gsl
    smoke_profile = yaml.safe_load((CONF_DIR / "profile/smoke.yaml").read_text())
    assert smoke["dann"]["n_steps"] == smoke_profile["dann"]["n_steps"] != default["dann"]["n_steps"]
    assert smoke["metrics"]["final_window"] == smoke_profile["metrics"]["final_window"]
    assert default["profile"] == "default" and set(default) == {"profile", *params.MIRRORED}
    assert "paper" not in default["report"] and "paths" not in default and "workers" not in default


def test_the_mirror_validates_as_the_stages_read_it():
    cfg = compose(["profile=smoke"], reads=("knn", "dann"))
    mirror = params.mirror("smoke")
    assert cfg.knn.k == mirror["knn"]["k"] and cfg.dann.n_steps == mirror["dann"]["n_steps"]


def test_write_twice_writes_once_and_check_passes(tmp_path):
    path = _generated(tmp_path)
    before = path.stat().st_mtime_ns
    assert params.write("default", path) == (False, {})
    assert path.stat().st_mtime_ns == before
    assert params.check("default", path) == []
    record = params.read_record(path.read_text())
    assert record.profile == "default" and record.sha == params.digest(params.mirror("default"))


def test_check_names_the_keys_that_differ(tmp_path):
    path = _generated(tmp_path)
    _edit(path, "k", "5", "7")
    assert params.check("default", path) == ["knn.k: 7 in params.yaml, 5 in conf/"]
    assert params.check("smoke", path)[0].startswith("dann.eval_every: 100 in params.yaml, 50 in conf/")


# -- edits become overrides -----------------------------------------------------------------------


def test_an_unedited_params_yaml_adds_no_override(tmp_path):
    _generated(tmp_path, "smoke")
    assert params.overrides_from_params(_cfg("profile=smoke"), (), "smoke", tmp_path) == []
    # a run of another profile (a hand run outside DVC's folders) takes nothing from it either
    assert params.overrides_from_params(_cfg("profile=default"), (), "default", tmp_path) == []


def test_a_params_yaml_that_names_only_the_profile_adds_none(tmp_path):
    (tmp_path / "params.yaml").write_text("profile: smoke\n")
    assert params.overrides_from_params(_cfg("profile=smoke"), (), "smoke", tmp_path) == []
    assert params.overrides_from_params(_cfg("profile=smoke"), (), "smoke", tmp_path / "none") == []


def test_an_edited_value_becomes_exactly_one_override_and_reaches_the_config(tmp_path):
    path = _generated(tmp_path)
    _edit(path, "k", "5", "7")
    cfg = _cfg("profile=default")
    edits = params.overrides_from_params(cfg, (), "default", tmp_path)
    assert edits == ["knn.k=7"]
    params.apply_overrides(cfg, edits)
    from stages._common import to_experiment

    assert to_experiment(cfg, ("knn",), edits).knn.k == 7
    assert compose(edits, reads=("knn",)).knn.k == 7  # the string composes the same (report's scenario_config)


def test_a_value_the_profile_sets_is_edited_as_the_new_value(tmp_path):
    path = _generated(tmp_path, "smoke")
    _edit(path, "n_steps", "300", "500")  # smoke sets dann.n_steps=300 over conf/dann's 2000
    assert params.overrides_from_params(_cfg("profile=smoke"), (), "smoke", tmp_path) == ["dann.n_steps=500"]


@pytest.mark.parametrize("key, value", [("knn.rule", "unanimity"), ("dann.feature_widths", [16, 8]),
                                        ("dann.mu_0", 0.001), ("dann.adversarial", False),
                                        ("agents.gsl.connectivity.max_nodes", 100), ("report.y", None),
                                        ("report.figures.y_scale", "it's"), ("dann.weight_decay", 1e-10)])
def test_an_override_string_parses_back_to_its_value(key, value):
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_override(params.format_override(key, value))
    assert parsed.key_or_group == key and parsed.value() == value and type(parsed.value()) is type(value)


def test_the_command_line_beats_params_yaml(tmp_path):
    path = _generated(tmp_path)
    _edit(path, "k", "5", "7")
    _edit(path, "leafsize", "16", "32")
    cli = ("scenario=S3", "knn.k=9")
    assert params.overrides_from_params(_cfg("profile=default", *cli), cli, "default", tmp_path) == ["knn.leafsize=32"]
    # a group file chosen on the command line owns its keys too
    assert params.overrides_from_params(_cfg("profile=default"), ("knn=default",), "default", tmp_path) == []


def test_a_stage_takes_only_the_edits_of_the_groups_it_reads(tmp_path):
    path = _generated(tmp_path)
    _edit(path, "k", "5", "7")
    _edit(path, "n_steps", "2000", "500")
    cfg = _cfg("profile=default")
    assert params.overrides_from_params(cfg, (), "default", tmp_path, reads=("knn",)) == ["knn.k=7"]
    assert params.overrides_from_params(cfg, (), "default", tmp_path, reads=("metrics",)) == []
    assert params.overrides_from_params(cfg, (), "default", tmp_path) == ["dann.n_steps=500", "knn.k=7"]


def test_a_key_conf_does_not_have_is_refused_naming_it(tmp_path):
    path = _generated(tmp_path)
    path.write_text(path.read_text().replace("  k: 5\n", "  k: 5\n  kk: 3\n"))
    with pytest.raises(ConfigError, match=r"params.yaml: unknown config key 'knn.kk' \(did you mean 'k'\?\)"):
        params.overrides_from_params(_cfg("profile=default"), (), "default", tmp_path)
    path.write_text(path.read_text().replace("  kk: 3\n", "") + "extra: 1\n")
    with pytest.raises(ConfigError, match="top-level key 'extra' is not a config group it mirrors"):
        params.overrides_from_params(_cfg("profile=default"), (), "default", tmp_path)


def test_a_mirror_conf_has_left_behind_is_refused_naming_the_keys(tmp_path):
    # generated when conf/knn/default.yaml had k: 4 (its record is that file's digest)
    old = params.mirror("default")
    old["knn"]["k"] = 4
    (tmp_path / "params.yaml").write_text(params.render(old, "default", params.digest(old)))
    with pytest.raises(ConfigError, match=r"out of date with conf/ \(knn.k: 4 there, 5 in conf/\).*"
                                          r"python -m stages.params --write"):
        params.overrides_from_params(_cfg("profile=default"), (), "default", tmp_path)
    # ... and so is an edit of it: the edits cannot be told from conf/'s change
    _edit(tmp_path / "params.yaml", "leafsize", "16", "32")
    with pytest.raises(ConfigError, match=r"was edited \(knn.k, knn.leafsize\) and conf/ changed since"):
        params.overrides_from_params(_cfg("profile=default"), (), "default", tmp_path)
    with pytest.raises(ConfigError, match="--reset"):
        params.write("default", tmp_path / "params.yaml")
    assert params.write("default", tmp_path / "params.yaml", reset=True) == (True, {})


def test_a_profile_line_changed_by_hand_keeps_the_edits_on_the_new_profile(tmp_path):
    path = _generated(tmp_path)  # the default profile's mirror
    _edit(path, "k", "5", "7")
    # as `dvc exp run -S profile=smoke` leaves it
    path.write_text(path.read_text().replace("\nprofile: default\n", "\nprofile: smoke\n"))
    assert params.overrides_from_params(_cfg("profile=smoke"), (), "smoke", tmp_path) == ["knn.k=7"]


def test_write_keeps_the_edits_and_reset_drops_them(tmp_path):
    path = _generated(tmp_path)
    _edit(path, "k", "5", "7")
    changed, kept = params.write("smoke", path)  # make repro PROFILE=smoke after an experiment
    assert changed and kept == {"knn.k": 7}
    assert params.check("smoke", path) == ["knn.k: 7 in params.yaml, 5 in conf/"]
    assert params.overrides_from_params(_cfg("profile=smoke"), (), "smoke", tmp_path) == ["knn.k=7"]
    assert params.write("smoke", path, reset=True) == (True, {})
    assert params.check("smoke", path) == []


def test_regenerate_leaves_a_profile_only_params_yaml_to_set_profile(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("# a comment\nprofile: smoke\n")
    assert params.regenerate("smoke", path) == []
    assert path.read_text() == "# a comment\nprofile: smoke\n"
    _generated(tmp_path)
    assert params.regenerate("default", path) == []
    assert params.regenerate("smoke", path) == ["params.yaml: regenerated the mirror of conf/ for profile smoke"]


def test_the_command_line_tool_checks_and_writes(tmp_path):
    run = [sys.executable, "-m", "stages.params"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    (tmp_path / "params.yaml").write_text("profile: smoke\n")
    done = subprocess.run([*run, "--check"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 1 and "dann.n_steps: missing (conf/ has 300)" in done.stdout
    done = subprocess.run([*run, "--write"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout == "params.yaml: written for profile smoke\n"
    done = subprocess.run([*run, "--check"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout


# -- a stage applies the edits --------------------------------------------------------------------


def _explore(folder: Path, *overrides: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "stages.explore", "env=game1", "profile=smoke",
                           f"hydra.run.dir={folder / 'logs'}", *overrides], cwd=folder, capture_output=True,
                          text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))


def _episodes(folder: Path) -> set[int]:
    import pyarrow.parquet as pq

    table = pq.read_table(folder / "data/explore/game1/transitions.parquet", columns=["seed", "episode"])
    return {len(set(e for s, e in zip(table["seed"].to_pylist(), table["episode"].to_pylist()) if s == seed))
            for seed in set(table["seed"].to_pylist())}


def test_a_stage_runs_the_edited_value_and_the_command_line_still_wins(tmp_path):
    path = _generated(tmp_path, "smoke")
    text = path.read_text()
    gsl = text.index("\n  gsl:\n")
    path.write_text(text[:gsl] + text[gsl:].replace("n_random_episodes: 10", "n_random_episodes: 3", 1))
    done = _explore(tmp_path)
    assert done.returncode == 0, done.stderr
    assert "params.yaml edits, applied as overrides: agents.gsl.n_random_episodes=3" in done.stdout + done.stderr
    assert _episodes(tmp_path) == {3}  # explore runs GSL's random episodes
    done = _explore(tmp_path, "agents.gsl.n_random_episodes=4")
    assert done.returncode == 0, done.stderr
    assert _episodes(tmp_path) == {4}


# -- dvc.yaml ------------------------------------------------------------------------------------


def _mirrored(group: str) -> bool:
    return group.split(".")[0] in params.MIRRORED


def test_each_dvc_stage_declares_as_params_exactly_the_groups_it_reads():
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    for name, stage in stages.items():
        body = stage.get("do", stage)
        module = re.search(r"python -m (stages\.\w+)", body["cmd"]).group(1)
        _, reads = _stage_main_args(ROOT / Path(*module.split(".")).with_suffix(".py"))
        want = ["profile", *sorted(g for g in {*reads, *ALWAYS_READ} if _mirrored(g))]
        assert body.get("params") == want, name
