"""The two worlds of the paper: Four Room (docs/method.md, Four Room) and Combat (docs/method.md, Combat).

Python side
-----------
:func:`make_env` builds a world from its config mapping (``conf/env/<name>.yaml``: ``kind:
fourroom`` or ``kind: combat`` plus the fields of :class:`FourRoomConfig` or
:class:`CombatConfig`). Every world is a :class:`World` with

- ``reset(rng) -> state``, ``step(state, action, rng, noise=True) -> (next_state, reward,
  done)`` (plain numpy; ``done`` is termination, the episode cap ``max_steps`` is a truncation
  the learner applies), ``outcome(state, action, rng, noise=True)`` (the same from any valid
  state, no side effects: sample export);
- ``n_actions``, ``action_names``, ``state_dim``, ``state_names``, ``state_low``,
  ``state_high`` (d,), ``feature_mask`` (d,) bool (constant dims dropped, docs/method.md, Combat),
  ``scale(states) -> [0, 1]^d'`` of the masked dims;
- ``start_states`` (K, d) (reset draws one uniformly), ``eval_starts`` (the fixed greedy
  evaluation starts), ``explore_max_steps`` (the cap of a random episode);
- ``discrete``; discrete worlds (Four Room) add ``n_states``, ``state_index(state)``,
  ``index_state(i)`` and ``all_states()``.

Numba side (the contract the SARSA, GSL, SCL and DATL_AN kernels use)
--------------------------------------------------------------------
``world.params`` is an :class:`EnvParams` named tuple with the same field types for every
world, so one compiled kernel serves both. All functions are ``@njit(cache=True)``:

- ``env_reset(params, rng, out_state)``: a uniform start state (one ``rng.integers`` draw,
  none when there is a single start);
- ``env_step(params, state, action, rng, noise, out_next_state) -> (reward, done)``;
- ``env_scale(params, state, out_x)``: the masked, ``[0, 1]``-scaled input, ``out_x`` (d',);
- ``env_state_index(params, state)``: Four Room state index (-1 for Combat), the row of a
  precomputed ``(n_states, F)`` feature table;
- ``env_outcomes(params, states, rng, noise, out_next, out_r, out_done)``: every action from
  every state (sample export).

``rng`` is a ``numpy.random.Generator`` passed into numba; the plain ``World.step`` draws the
same calls in the same order, so fast and plain runs agree step for step.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from datlan.envs.combat import Combat, CombatConfig
from datlan.envs.core import (
    COMBAT,
    FOURROOM,
    EnvParams,
    env_outcomes,
    env_reset,
    env_scale,
    env_state_index,
    env_step,
)
from datlan.envs.fourroom import FourRoom, FourRoomConfig
from datlan.envs.layout import Layout, parse_layout, shortest_path_lengths
from datlan.envs.world import World

__all__ = [
    "World",
    "FourRoom",
    "FourRoomConfig",
    "Combat",
    "CombatConfig",
    "EnvParams",
    "FOURROOM",
    "COMBAT",
    "env_step",
    "env_reset",
    "env_scale",
    "env_state_index",
    "env_outcomes",
    "Layout",
    "parse_layout",
    "shortest_path_lengths",
    "make_env",
    "env_config",
]

_KINDS = {"fourroom": (FourRoomConfig, FourRoom), "combat": (CombatConfig, Combat)}


def _plain(value: Any) -> Any:
    """Lists (also OmegaConf ListConfig) to tuples, recursively, so configs stay hashable."""
    if isinstance(value, str):
        return value
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if hasattr(value, "__iter__"):
        return tuple(_plain(v) for v in value)
    return value


def env_config(cfg: Mapping) -> FourRoomConfig | CombatConfig:
    """The validated config dataclass of an environment config mapping.

    ``cfg`` needs ``kind`` (``fourroom`` or ``combat``); every other key must be a field of
    that kind's config. Raises ``ValueError`` naming an unknown kind or key.
    """
    values = _plain(dict(cfg))
    kind = values.pop("kind", None)
    if kind not in _KINDS:
        raise ValueError(f"env kind must be one of {sorted(_KINDS)}, got {kind!r} (conf/env/)")
    config_cls = _KINDS[kind][0]
    fields = set(config_cls.__dataclass_fields__)
    unknown = sorted(set(values) - fields)
    if unknown:
        raise ValueError(f"unknown {kind} env keys {unknown}; valid keys: {sorted(fields)}")
    return config_cls(**values)


def make_env(cfg: Mapping | FourRoomConfig | CombatConfig) -> World:
    """Build a world from a config mapping (``conf/env/*.yaml``) or a config dataclass."""
    config = cfg if isinstance(cfg, (FourRoomConfig, CombatConfig)) else env_config(cfg)
    world_cls = FourRoom if isinstance(config, FourRoomConfig) else Combat
    return world_cls(config)
