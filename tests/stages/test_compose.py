"""Composing conf/: every scenario under every profile; every bad input named before any work."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from datlan.config import ConfigError
from stages._common import CONF_DIR, _check_keys, available, compose

PROFILES = available("profile")
SCENARIOS = available("scenario")


@pytest.mark.parametrize("profile", PROFILES)
def test_every_scenario_composes_under_every_profile(profile):
    for scenario in SCENARIOS:
        cfg = compose([f"scenario={scenario}", f"profile={profile}"])
        assert cfg.scenario.name == scenario
        assert cfg.scenario.source.name != cfg.scenario.target.name
        assert len(cfg.profile.seeds) == cfg.profile.n_seeds
        assert set(cfg.scenario.agents) >= {"sarsa", "gsl", "datlan_mf"}


def test_every_environment_composes():
    for env in available("env"):
        assert compose([f"env={env}"]).env.name == env


def test_paper_profile_is_the_papers_grid():
    cfg = compose(["profile=paper"])
    assert (cfg.profile.n_seeds, cfg.profile.n_episodes) == (30, 1000)


def test_profile_env_overrides_reach_every_world():
    smoke = compose(["scenario=S1", "profile=smoke"])
    paper = compose(["scenario=S1", "profile=paper"])
    caps = smoke.profile.env_overrides["fourroom"]
    for side in ("source", "target"):
        assert getattr(smoke.scenario, side).max_steps == caps["max_steps"]
        assert getattr(paper.scenario, side).max_steps != caps["max_steps"]
    assert compose(["env=env3", "profile=smoke"]).env.max_steps == caps["max_steps"]


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["scenario=S1", "dann.n_step=5"], "unknown config key 'dann.n_step' (did you mean 'n_steps'?); allowed keys under 'dann'"),
        (["scenario=S1", "profil=smoke"], "unknown config key 'profil' (did you mean 'profile'?)"),
        (["scenario=S1", "scenario.source.max_step=5"], "unknown config key 'scenario.source.max_step' (did you mean 'max_steps'?)"),
    ],
)
def test_misspelt_command_line_key_is_refused_before_composing(overrides, message):
    with pytest.raises(ConfigError) as err:
        _check_keys(overrides)
    assert message in str(err.value)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["scenario=S1", "profile.n_seeds=ten"], "config key 'profile.n_seeds' must be int, got 'ten' (str)"),
        (["scenario=S1", "dann.adversarial=3"], "config key 'dann.adversarial' must be bool, got 3 (int)"),
        (["scenario=S1", "profile.n_seeds=0"], "config key 'profile.n_seeds' must be >= 1, got 0"),
        (["scenario=S1", "knn.k=0"], "config key 'knn.k' must be >= 1, got 0"),
        (["env=env1", "profile=paper", "env.max_steps=-1"], "config key 'env.max_steps' must be >= 1, got -1"),
        (["env=env1", "profile=medium", "profile.env_overrides.fourroom.max_steps=-1"], "config key 'env.max_steps' must be >= 1, got -1"),
        (["scenario=S1", "+dann.epochs=3"], "unknown config key 'dann.epochs'"),
        (["scenario=S1", "agents.gsl.n_random_episodes=5"], "n_random_episodes must be equal for gsl, datlan_mf and datlan_tf"),
    ],
)
def test_wrong_type_or_range_is_refused_naming_the_key(overrides, message):
    with pytest.raises(ConfigError) as err:
        compose(overrides)
    assert message in str(err.value)


def test_unknown_scenario_lists_the_scenarios():
    from hydra.errors import MissingConfigException

    with pytest.raises(MissingConfigException) as err:
        compose(["scenario=S9"])
    assert "scenario/S9" in str(err.value)
    assert err.value.options == SCENARIOS


def test_a_stage_validates_only_the_groups_it_reads():
    cfg = compose(["env=env1", "knn.k=0"], reads=("agents.gsl",))
    assert cfg.knn is None and cfg.dann is None and cfg.agents.sarsa is None
    assert cfg.agents.gsl.n_random_episodes >= 1
    with pytest.raises(ConfigError, match="'knn.k' must be >= 1"):
        compose(["env=env1", "knn.k=0"], reads=("knn",))


def test_repro_checks_every_group_before_any_work():
    from stages.repro import check_configs

    check_configs("smoke")


def test_hydra_settings_pass_the_key_check():
    _check_keys(["scenario=S1", "hydra.run.dir=logs/x", "hydra/launcher=slurm", "+profile.extra=1"])


def test_stage_exits_with_the_message_before_any_work(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(CONF_DIR.parent))
    logs = f"hydra.run.dir={tmp_path / 'logs'}"
    for stage, args, message in (
        ("train_dann", ["scenario=S3", "dann.n_step=5"], "Error: unknown config key 'dann.n_step'"),
        ("filter_knn", ["scenario=S3", "knn.k=0", logs], "Error: config key 'knn.k' must be >= 1, got 0"),
        ("train_dann", ["scenario=S3", logs],
         "Error: data/samples/S3/samples.parquet: does not exist; it is made by stage 'export_samples'"),
        ("explore", ["env=env1", "profile=smoke", "env.max_steps=-5", logs],  # smoke caps fourroom.max_steps
         "Error: config key 'env.max_steps' is shadowed by the profile"),
    ):
        done = subprocess.run([sys.executable, "-m", f"stages.{stage}", *args], cwd=tmp_path, env=env,
                              capture_output=True, text=True)
        assert done.returncode == 1
        assert message in done.stderr, done.stderr
    assert not (tmp_path / "data").exists()


# -- an override the profile would replace is an error, not ignored --------------------------


@pytest.mark.parametrize(("overrides", "key", "wins"), [
    (["env=env1", "profile=smoke", "env.max_steps=700"], "env.max_steps", "profile.env_overrides.fourroom.max_steps=500"),
    (["scenario=S1", "profile=smoke", "scenario.target.n_eval_starts=3"], "scenario.target.n_eval_starts",
     "profile.env_overrides.fourroom.n_eval_starts=8"),
    (["scenario=S5", "profile=smoke", "scenario.source.n_eval_episodes=4"], "scenario.source.n_eval_episodes",
     "profile.env_overrides.combat.n_eval_episodes=3"),
])
def test_an_override_the_profile_shadows_is_refused_naming_the_key_to_use(overrides, key, wins):
    with pytest.raises(ConfigError) as err:
        compose(overrides)
    kind_field = wins.split("=")[0]
    assert str(err.value) == (
        f"config key '{key}' is shadowed by the profile: profile 'smoke' sets {wins}, which replaces "
        f"{key.split('.')[-1]} in every {kind_field.split('.')[2]} world, so {key} would be ignored; "
        f"override {kind_field}=... instead (or choose a profile without it)")


def test_overrides_the_profile_does_not_shadow_take_effect():
    assert compose(["env=env1", "profile=paper", "env.max_steps=700"]).env.max_steps == 700  # paper: no overrides
    assert compose(["env=game1", "profile=smoke", "env.max_steps=70"]).env.max_steps == 70  # smoke caps no combat max_steps
    fixed = compose(["env=env1", "profile=smoke", "profile.env_overrides.fourroom.max_steps=700"])
    assert fixed.env.max_steps == 700  # what the error message says to do
