"""Worlds built from the project's own configs, composed by Hydra as the stages compose them."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from datlan.envs import make_env

CONF = Path(__file__).resolve().parents[2] / "conf"
FOURROOM_NAMES = ("classic", "env1", "env2", "env3", "env4", "env5",
                  "large_env1", "large_env2", "large_env3", "large_env4", "large_env5")
COMBAT_NAMES = ("game1", "game2", "game3", "game4", "game5", "game6")


@lru_cache(maxsize=None)
def env_mapping(name: str, *overrides: str) -> dict:
    """``conf/env/<name>.yaml`` composed with its defaults, plus ``key=value`` overrides."""
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(overrides=[f"+env={name}"] + [f"env.{o}" for o in overrides])
    return OmegaConf.to_container(cfg.env, resolve=True)


def world(name: str, *overrides: str):
    return make_env(env_mapping(name, *overrides))


@pytest.fixture(params=FOURROOM_NAMES + COMBAT_NAMES)
def any_world(request):
    return world(request.param)
