"""Structured configs: the dataclasses that validate what Hydra composes from ``conf/``.

Every library module defines the frozen config dataclass of its own numbers (``SarsaConfig``
in :mod:`datlan.agents.sarsa`, ``DannConfig`` in :mod:`datlan.transfer.dann_config`, ...). This module
adds the few that belong to the experiment rather than to an algorithm (:class:`ProfileConfig`,
:class:`ScenarioConfig`, :class:`PathsConfig`), assembles them all into
:class:`ExperimentConfig`, and turns a composed plain mapping into that tree with
:func:`validate`:

- an unknown key fails, naming it, the closest allowed key and every allowed key;
- a value of the wrong type fails, naming the key, the expected type and the value;
- a value out of range fails with the message of the dataclass's own ``__post_init__`` check,
  prefixed by the key of the config it sits in.

:func:`check_override_keys` applies the unknown-key check to command-line overrides before
Hydra composes anything, so that ``dann.epoch=5`` is refused with the list of allowed keys
rather than Hydra's bare "not in struct".

Nothing here reads files: stages compose with Hydra and hand the result in.
"""

from __future__ import annotations

import dataclasses
import difflib
import enum
import types
import typing
from collections.abc import Collection, Mapping, Sequence
from typing import Annotated, Any, Literal, TypeVar

import functools
import importlib
import math
import re
import sys

from datlan.agents.gsl import GslConfig
from datlan.agents.sarsa import SarsaConfig
from datlan.agents.scl import SclConfig
from datlan.envs import CombatConfig, FourRoomConfig
from datlan.envs.layout import check_layout
from datlan.transfer.knn import KnnConfig

if typing.TYPE_CHECKING:
    from datlan.agents.datlan import DatlanConfig
    from datlan.metrics.config import MetricsConfig
    from datlan.report.config import ReportConfig
    from datlan.transfer.dann_config import DannConfig

#: Config classes whose modules pull in torch, scipy or matplotlib: imported only when a group
#: that uses them is validated, so that a stage pays only for the libraries it needs.
_LAZY_CLASSES = {
    "DatlanConfig": "datlan.agents.datlan",
    "DannConfig": "datlan.transfer.dann_config",
    "MetricsConfig": "datlan.metrics.config",
    "ReportConfig": "datlan.report.config",
}


class _LazyNames(dict):
    """Evaluation locals that import a :data:`_LAZY_CLASSES` class on first use."""

    def __missing__(self, name: str) -> Any:
        if name not in _LAZY_CLASSES:
            raise KeyError(name)
        return getattr(importlib.import_module(_LAZY_CLASSES[name]), name)


@functools.cache
def _field_hint(schema: type, name: str) -> Any:
    """The resolved annotation of field ``name`` of dataclass ``schema`` (only that field's)."""
    annotation = {f.name: f.type for f in dataclasses.fields(schema)}[name]
    if not isinstance(annotation, str):
        return annotation
    return eval(annotation, vars(sys.modules[schema.__module__]), _LazyNames())  # noqa: S307 (own annotations)

__all__ = [
    "ConfigError",
    "Tagged",
    "ProfileConfig",
    "WorkersConfig",
    "ScenarioConfig",
    "PathsConfig",
    "AgentsConfig",
    "ExperimentConfig",
    "EnvConfig",
    "ENV_KINDS",
    "validate_experiment",
    "select_groups",
    "ALWAYS_READ",
    "AGENT_NAMES",
    "BASELINE_AGENTS",
    "TRANSFER_AGENTS",
    "validate",
    "check_override_keys",
    "check_shadowed_overrides",
    "env_override_values",
    "SAFE_NAME",
    "SEED_LIMIT",
    "memory_estimate",
]

T = TypeVar("T")

#: Every agent the project compares (docs/method.md, Learners), in the order tables list them.
AGENT_NAMES: tuple[str, ...] = ("sarsa", "gsl", "scl", "datlan_mf", "datlan_tf")
#: Agents that learn a target without transfer: they depend on the target environment only.
BASELINE_AGENTS: tuple[str, ...] = ("sarsa", "gsl", "scl")
#: Agents that transfer skills from the scenario's source environment.
TRANSFER_AGENTS: tuple[str, ...] = ("datlan_mf", "datlan_tf")


class ConfigError(ValueError):
    """A composed config does not fit its structured config; the message names the key."""


#: Names that become folder names (environments, scenarios, agents, profiles): letters, digits,
#: ``_`` and ``-`` only, so that no name can be empty, hidden, or climb out of its folder
#: (``env.name=../../conf``; docs/artifacts.md, "Paths").
SAFE_NAME = re.compile(r"[A-Za-z0-9_-]+")

#: Root seeds are stored in int64 columns: ``first_seed + n_seeds - 1`` must fit.
SEED_LIMIT = 2**63 - 1

#: Integers in a config must fit numpy's int64 (every count and seed ends up in one).
_INT_LIMIT = 2**63 - 1


def check_name(where: str, value: Any) -> None:
    """Refuse a name that would not be a safe folder name (see :data:`SAFE_NAME`)."""
    if not isinstance(value, str) or not SAFE_NAME.fullmatch(value):
        raise ConfigError(
            f"config key '{where}' must be a name of letters, digits, '_' and '-' (it becomes a folder "
            f"name), got {value!r}"
        )


#: The config dataclass of each world kind (``kind:`` in ``conf/env/``).
ENV_KINDS: Mapping[str, type] = types.MappingProxyType({"fourroom": FourRoomConfig, "combat": CombatConfig})

# --------------------------------------------------------------------------------------------
# The experiment's own configs
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class ProfileConfig:
    """How much of the experiment grid to run (``conf/profile/``).

    Parameters
    ----------
    name : str
        The profile's name, recorded with every artifact.
    n_seeds : int
        Independent runs per agent and scenario (paper: 30).
    first_seed : int
        Root seeds are ``first_seed, ..., first_seed + n_seeds - 1``.
    n_episodes : int
        Learning episodes per run, the random exploration episodes included (paper: 1000).
    replay_seeds : int
        The random exploration and the evaluation episodes of the first ``replay_seeds``
        seeds are logged to MCAP step by step; every seed's transitions, returns and steps
        are in the parquet tables.
    env_overrides : dict
        Per world kind (``fourroom``, ``combat``), values that replace the environment configs'
        own in every world of that kind (e.g. a shorter episode cap for a quick profile).
    max_seeds : dict
        Per world set (an environment's ``world_set``: ``main``, ``large``), the most seeds
        any stage runs in it: the first ``max_seeds[set]`` of :attr:`seeds`. A set it does
        not name runs every seed. The cost bound of the large set (docs/worlds.md).
    """

    name: str
    n_seeds: int
    first_seed: int
    n_episodes: int
    replay_seeds: int = 1
    env_overrides: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)
    max_seeds: dict[str, int] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        for world_set, cap in self.max_seeds.items():
            if not isinstance(cap, int) or isinstance(cap, bool) or cap < 1:
                raise ValueError(f"max_seeds.{world_set} must be a whole number >= 1, got {cap!r}")
        if self.replay_seeds < 0:
            raise ValueError(f"replay_seeds must be >= 0, got {self.replay_seeds}")
        for kind, values in self.env_overrides.items():
            if kind not in ENV_KINDS:
                raise ValueError(f"env_overrides has kind {kind!r}; choose from {list(ENV_KINDS)}")
            known = [f.name for f in dataclasses.fields(ENV_KINDS[kind]) if f.name != "name"]
            unknown = sorted(set(values) - set(known))
            if unknown:
                raise ValueError(f"env_overrides.{kind} keys {unknown} are not {kind} fields; choose from {known}")
        if self.n_seeds < 1:
            raise ValueError(f"n_seeds must be >= 1, got {self.n_seeds}")
        if self.first_seed < 0:
            raise ValueError(f"first_seed must be >= 0, got {self.first_seed}")
        if self.first_seed + self.n_seeds - 1 > SEED_LIMIT:
            raise ValueError(f"first_seed must be <= {SEED_LIMIT - self.n_seeds + 1} so that the last seed "
                             f"first_seed + n_seeds - 1 fits in int64, got {self.first_seed}")
        if self.n_episodes < 1:
            raise ValueError(f"n_episodes must be >= 1, got {self.n_episodes}")

    @property
    def seeds(self) -> tuple[int, ...]:
        """The root seeds of this profile, in order."""
        return tuple(range(self.first_seed, self.first_seed + self.n_seeds))

    def seeds_in(self, world_set: str) -> tuple[int, ...]:
        """The root seeds the worlds of ``world_set`` run: the first ``max_seeds[world_set]``.

        >>> ProfileConfig("p", n_seeds=30, first_seed=0, n_episodes=1, max_seeds={"large": 2}).seeds_in("large")
        (0, 1)
        """
        return self.seeds[: self.max_seeds.get(world_set, self.n_seeds)]


@dataclasses.dataclass(frozen=True)
class ScenarioConfig:
    """One transfer scenario (``conf/scenario/S*.yaml``; docs/method.md, Scenarios).

    Parameters
    ----------
    name : str
        ``S1`` ... ``S7``.
    kind : {"homogeneous", "heterogeneous", "continuous"}
        The paper's grouping (Table 1 for the first two, Table 2 for the last).
    agents : tuple of str
        The agents this scenario's tables and figures compare, a subset of
        :data:`AGENT_NAMES`.
    source, target : environment config
        The source and target environments, composed from ``conf/env/``. ``source`` is the
        first (for a single-source scenario, the only) source.
    extra_sources : mapping of str to environment config
        The further sources of a multi-source scenario (docs/transfer.md, "Several sources"),
        by environment name, in the order their knowledge is pooled after ``source``; composed
        from ``conf/env/`` by defaults such as ``/env@extra_sources.game3: game3``. Empty (the
        paper's scenarios): one source.
    pipeline : {"main", "beyond"}
        ``main``: a scenario of the main DAG (dvc.yaml's ``items.scenarios``) and its report;
        ``beyond``: run only by the beyond-the-paper pipeline (beyond/dvc.yaml), which the main
        report leaves out.
    """

    name: str
    kind: str
    agents: tuple[str, ...]
    source: EnvConfig
    target: EnvConfig
    extra_sources: dict[str, EnvConfig] = dataclasses.field(default_factory=dict)
    pipeline: str = "main"

    @property
    def sources(self) -> tuple[Any, ...]:
        """Every source environment config, ``source`` first, then ``extra_sources`` in order."""
        return (self.source, *self.extra_sources.values())

    def __post_init__(self) -> None:
        object.__setattr__(self, "agents", tuple(self.agents))  # a list from a config
        _check_choice("kind", self.kind, SCENARIO_KINDS)
        _check_choice("pipeline", self.pipeline, PIPELINES)
        unknown = [a for a in self.agents if a not in AGENT_NAMES]
        if unknown:
            raise ValueError(f"agents {unknown} are not defined; choose from {list(AGENT_NAMES)}")
        if not self.agents:
            raise ValueError(f"agents must name at least one of {list(AGENT_NAMES)}")
        every = [("source", self.source), *((f"extra_sources.{k}", v) for k, v in self.extra_sources.items())]
        for where, src in every:
            if src.world_set != self.target.world_set:
                raise ValueError(f"a scenario's worlds must share one world set, so that both run the same seeds "
                                 f"(profile.max_seeds): {where} {src.name} is in {src.world_set!r}, "
                                 f"target {self.target.name} in {self.target.world_set!r}; give them one world_set")
        if self.extra_sources:  # a multi-source scenario (docs/transfer.md, "Several sources")
            self._check_sources()

    def _check_sources(self) -> None:
        for key, extra in self.extra_sources.items():
            if key != extra.name:
                raise ValueError(f"extra_sources.{key} holds environment {extra.name!r}; key each extra source by "
                                 f"its own name (/env@extra_sources.{extra.name}: {extra.name})")
        names = [s.name for s in self.sources]
        if self.source.name in self.extra_sources:
            raise ValueError(f"the sources of scenario {self.name} must be distinct, got {names} ({self.source.name} "
                             "twice); name each source environment once")
        if self.target.name in names:
            raise ValueError(f"scenario {self.name}: target {self.target.name} is also one of its sources {names}; "
                             "a multi-source scenario transfers into another environment")
        shape = _world_shape(self.source)
        for key, src in self.extra_sources.items():
            if _world_shape(src) != shape:
                raise ValueError(f"scenario {self.name}: extra_sources.{key} {src.name} has {_shape_text(src)}, the "
                                 f"first source {self.source.name} {_shape_text(self.source)}; the pooled source "
                                 "domain is one matrix of samples, so every source must have the same state "
                                 "variables and actions (pool Four Room worlds of one agent kind, or combat games "
                                 "with as many enemies)")


#: ``ScenarioConfig.kind``: the paper's grouping (Table 1: the first two; Table 2: the last).
SCENARIO_KINDS: tuple[str, ...] = ("homogeneous", "heterogeneous", "continuous")
#: ``ScenarioConfig.pipeline``: the main DAG (dvc.yaml) or the beyond-the-paper one (beyond/dvc.yaml).
PIPELINES: tuple[str, ...] = ("main", "beyond")
#: ``WorkersConfig.start_method``: the :mod:`multiprocessing` start methods.
START_METHODS: tuple[str, ...] = ("fork", "spawn", "forkserver")


def _check_choice(key: str, value: Any, allowed: Sequence[str]) -> None:
    """Refuse a ``value`` of field ``key`` that is not one of ``allowed``, naming both."""
    if value not in allowed:
        raise ValueError(f"{key} must be one of {', '.join(map(repr, allowed))}; got {value!r}")


def _world_shape(world: Any) -> tuple[int, int]:
    """``(state dimension, action count)`` of a world config, from the world it builds."""
    from datlan.envs import make_env

    env = make_env(world)
    return int(env.state_dim), int(env.n_actions)


def _shape_text(world: Any) -> str:
    d, a = _world_shape(world)
    return f"{d} state variables and {a} actions"


@dataclasses.dataclass(frozen=True)
class WorkersConfig:
    """How many processes run the seeds of a stage (``conf/workers/``; stages/_parallel.py).

    Never part of an artifact or of a stage's DVC command: artifacts are byte-identical
    whatever the worker count, so changing it reruns nothing.

    Parameters
    ----------
    n_workers : int or None
        Worker processes per stage; ``None``: the cores this process may run on.
    start_method : {"fork", "spawn", "forkserver"}
        How workers start (:mod:`multiprocessing`); ``fork`` inherits the loaded modules.
    """

    n_workers: int | None = None
    start_method: str = "fork"

    def __post_init__(self) -> None:
        _check_choice("start_method", self.start_method, START_METHODS)
        if self.n_workers is not None and self.n_workers < 1:
            raise ValueError(f"n_workers must be >= 1 or null (the cores available), got {self.n_workers}")


@dataclasses.dataclass(frozen=True)
class PathsConfig:
    """Output folders of the stages, relative to the repository root (``conf/paths/``).

    Each of the ten roots holds one stage's outputs (``<root>/<env or scenario>``; ``reports``
    is the report stage's output as a whole). Roots must be relative, without ``..``, and must
    not lie inside one another, so that a stage's swap can only ever replace its own folder.
    ``tmp`` holds the stages' temporaries and locks (listed in ``.dvcignore``). With
    ``allow_outside_repo: true`` the roots may be absolute or climb out with ``..`` (for a
    scratch disk); the stages still check that no root is a source folder of the repository.
    """

    explore: str
    skills: str
    source: str
    samples: str
    dann: str
    knn: str
    target: str
    baselines: str
    metrics: str
    reports: str
    tmp: str = "data/.tmp"
    allow_outside_repo: bool = False
    min_free_mb: int = 64

    def __post_init__(self) -> None:
        for name in (*self.roots(), "tmp"):
            value = getattr(self, name)
            if not value or not value.strip():
                raise ValueError(f"{name} must be a folder path, got {value!r}")
            parts = value.replace("\\", "/").split("/")
            if not self.allow_outside_repo:
                if value.startswith("/"):
                    raise ValueError(f"{name} must be a relative path inside the repository, got {value!r}; "
                                     "set paths.allow_outside_repo=true to write elsewhere")
                if ".." in parts:
                    raise ValueError(f"{name} must stay inside the repository (no '..'), got {value!r}; "
                                     "set paths.allow_outside_repo=true to write elsewhere")
            if any(p in (".", "") for p in parts[1:-1]) or parts[0] == ".":
                raise ValueError(f"{name} must be a plain folder path (no '.' or empty segments), got {value!r}")
        if self.min_free_mb < 0:
            raise ValueError(f"min_free_mb must be >= 0, got {self.min_free_mb}")
        norm = {n: tuple(p for p in getattr(self, n).strip("/").split("/") if p) for n in (*self.roots(), "tmp")}
        for a, pa in norm.items():
            for b, pb in norm.items():
                if a < b and (pa[: len(pb)] == pb or pb[: len(pa)] == pa):
                    raise ValueError(f"{a} and {b} must be separate folders, neither inside the other, "
                                     f"got {getattr(self, a)!r} and {getattr(self, b)!r}")

    @classmethod
    def roots(cls) -> tuple[str, ...]:
        """The names of the ten output roots (every field but ``tmp`` and the settings)."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.type in (str, "str") and f.name != "tmp")


@dataclasses.dataclass(frozen=True, eq=False)  # hashed by identity: typing hashes annotations
class Tagged:
    """Annotation metadata of a union told apart by a key: ``Annotated[A | B, Tagged(...)]``.

    The mapping holds ``key`` (e.g. ``kind: fourroom``), which selects the dataclass and is
    not passed on to it.
    """

    key: str
    choices: Mapping[str, type]


#: The config of any world (``conf/env/``): ``kind`` says which.
EnvConfig = Annotated[FourRoomConfig | CombatConfig, Tagged("kind", ENV_KINDS)]


def _agent(name: str, schema: type) -> Any:
    """The annotation of an agent's config: ``conf/agent/<name>.yaml`` says ``name: <name>``."""
    return Annotated[schema, Tagged("name", {name: schema})]


@dataclasses.dataclass(frozen=True)
class AgentsConfig:
    """The configs of the five agents (``conf/agent/``), one field per agent of docs/method.md, Learners.

    An agent left out of a stage's ``reads`` (see :func:`validate_experiment`) is ``None``.
    """

    sarsa: _agent("sarsa", SarsaConfig) | None = None
    gsl: _agent("gsl", GslConfig) | None = None
    scl: _agent("scl", SclConfig) | None = None
    datlan_mf: _agent("datlan_mf", DatlanConfig) | None = None
    datlan_tf: _agent("datlan_tf", DatlanConfig) | None = None

    def __post_init__(self) -> None:
        if None in (self.gsl, self.datlan_mf, self.datlan_tf):
            return
        # The explore stage's episodes are the first episodes of GSL and of both DATL_AN agents,
        # and the per-scenario samples serve both DATL_AN agents.
        counts = {a: getattr(self, a).n_random_episodes for a in ("gsl", "datlan_mf", "datlan_tf")}
        if len(set(counts.values())) != 1:
            raise ValueError(f"n_random_episodes must be equal for gsl, datlan_mf and datlan_tf, got {counts}")
        if self.datlan_mf.samples != self.datlan_tf.samples:
            raise ValueError("samples must be equal for datlan_mf and datlan_tf: both use the scenario's samples, got "
                             f"{self.datlan_mf.samples} and {self.datlan_tf.samples}")


@dataclasses.dataclass(frozen=True)
class ExperimentConfig:
    """Everything a stage may read: the whole composed ``conf/config.yaml``.

    ``env`` is set for the per-environment stages (``env=env1``), ``scenario`` for the
    per-scenario ones (``scenario=S3``); either may be ``None``. Groups a stage does not read
    are ``None`` too (see :func:`validate_experiment`).
    """

    profile: ProfileConfig
    paths: PathsConfig
    agents: AgentsConfig | None = None
    dann: DannConfig | None = None
    knn: KnnConfig | None = None
    metrics: MetricsConfig | None = None
    report: ReportConfig | None = None
    env: EnvConfig | None = None
    scenario: ScenarioConfig | None = None
    workers: WorkersConfig = WorkersConfig()

    def __post_init__(self) -> None:
        check_name("profile.name", self.profile.name)
        worlds = [("env", self.env)]
        if self.scenario is not None:
            check_name("scenario.name", self.scenario.name)
            worlds += [("scenario.source", self.scenario.source), ("scenario.target", self.scenario.target)]
            worlds += [(f"scenario.extra_sources.{k}", v) for k, v in self.scenario.extra_sources.items()]
        for where, world in worlds:
            if world is None:
                continue
            check_name(f"{where}.name", world.name)
            if isinstance(world, FourRoomConfig):
                try:
                    check_layout(world.layout)
                except ValueError as err:
                    raise ConfigError(f"config key '{where}.layout': {err}") from None
        if self.agents is not None:
            for f in dataclasses.fields(self.agents):
                agent = getattr(self.agents, f.name)
                if agent is not None and hasattr(agent, "name"):
                    check_name(f"agents.{f.name}.name", agent.name)


def memory_estimate(cfg: ExperimentConfig) -> dict[str, int]:
    """Bytes the largest arrays of a run need, per config key that sizes them.

    - an episode's buffers: ``max_steps`` (and ``explore_max_steps``) x the per-step record
      (state, next state, action, reward, done, about 16 float64s), per environment;
    - the learning records: ``profile.n_episodes`` x ``profile.n_seeds`` x 5 agents x about 8
      numbers of 8 bytes.

    A stage compares these with the machine's memory before it starts (``stages._common``), so
    that ``env.max_steps=1000000000000`` is refused naming the key and the size, not deep inside
    numpy.
    """
    per_step = 16 * 8
    out = {"profile.n_episodes": cfg.profile.n_episodes * cfg.profile.n_seeds * len(AGENT_NAMES) * 8 * 8}
    worlds = [("env", cfg.env)]
    if cfg.scenario is not None:
        worlds += [("scenario.source", cfg.scenario.source), ("scenario.target", cfg.scenario.target)]
    for where, world in worlds:
        for key in ("max_steps", "explore_max_steps"):
            value = getattr(world, key, None) if world is not None else None
            if isinstance(value, int):
                out[f"{where}.{key}"] = value * per_step
    return out


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


def _join(where: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{where}[{key}]"
    return f"{where}.{key}" if where else key


def _type_name(tp: Any) -> str:
    if isinstance(tp, type):
        return tp.__name__
    return str(tp).replace("typing.", "")


def _unknown_key_error(where: str, key: str, allowed: Sequence[str]) -> ConfigError:
    close = difflib.get_close_matches(key, allowed, n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    scope = f"under '{where}'" if where else "at the top level"
    return ConfigError(
        f"unknown config key '{_join(where, key)}'{hint}; allowed keys {scope}: {', '.join(allowed)}"
    )


def _is_union(tp: Any) -> bool:
    return typing.get_origin(tp) in (typing.Union, types.UnionType)


#: Configs whose YAML is not their fields' layout, parsed by their own ``from_mapping``:
#: ``report`` (conf/report/paper/ gives a paper cell as a number or ``{mean, std}``). Every other
#: config, ``metrics`` included, is built field by field here (unknown keys, types, ranges).
_LAYOUT_PARSED = frozenset({"ReportConfig"})


def _convert(tp: Any, value: Any, where: str) -> Any:
    """``value`` checked against and converted to the annotation ``tp``."""
    if tp is Any:
        return value
    if typing.get_origin(tp) is Annotated:
        tags = [m for m in tp.__metadata__ if isinstance(m, Tagged)]
        if not tags or value is None:
            return _convert(typing.get_args(tp)[0], value, where)
        return _convert_tagged(tags[0], value, where)
    if _is_union(tp):
        members = typing.get_args(tp)
        if value is None:
            if type(None) in members:
                return None
            raise ConfigError(f"config key '{where}' must not be null")
        errors = []
        for member in (m for m in members if m is not type(None)):
            try:
                return _convert(member, value, where)
            except ConfigError as err:
                errors.append(err)
        # Several structured alternatives (e.g. Four Room or Combat): report the closest.
        raise min(errors, key=lambda e: str(e).count("unknown config key"))
    if value is None:
        raise ConfigError(f"config key '{where}' must be {_type_name(tp)}, got null")
    origin = typing.get_origin(tp)
    if origin is Literal:
        allowed = typing.get_args(tp)
        if value not in allowed:
            raise ConfigError(
                f"config key '{where}' must be one of {', '.join(map(repr, allowed))}; got {value!r}"
            )
        return value
    if origin in (tuple, list, Sequence):
        if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
            raise ConfigError(f"config key '{where}' must be a list, got {value!r}")
        args = typing.get_args(tp)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(args) != len(value):
                raise ConfigError(
                    f"config key '{where}' must be a list of {len(args)} items, got {len(value)}"
                )
            items = [_convert(a, v, _join(where, i)) for i, (a, v) in enumerate(zip(args, value))]
        else:
            item_tp = args[0] if args else Any
            items = [_convert(item_tp, v, _join(where, i)) for i, v in enumerate(value)]
        return list(items) if origin is list else tuple(items)
    if origin in (dict, Mapping):
        if not isinstance(value, Mapping):
            raise ConfigError(f"config key '{where}' must be a mapping, got {value!r}")
        key_tp, val_tp = typing.get_args(tp) or (Any, Any)
        return {
            _convert(key_tp, k, where): _convert(val_tp, v, _join(where, str(k)))
            for k, v in value.items()
        }
    if dataclasses.is_dataclass(tp):
        if tp.__name__ in _LAYOUT_PARSED:  # a YAML layout of its own: its parser checks it
            if not isinstance(value, Mapping):
                raise ConfigError(f"config key '{where}' must be a mapping, got {value!r}")
            try:
                return tp.from_mapping(value)
            except (ValueError, TypeError, KeyError) as err:
                raise ConfigError(f"invalid config '{where}': {err}") from err
        return validate(tp, value, where)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        try:
            return tp(value)
        except ValueError:
            allowed = ", ".join(repr(m.value) for m in tp)
            raise ConfigError(f"config key '{where}' must be one of {allowed}; got {value!r}") from None
    if tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if isinstance(value, int) and abs(value) > _INT_LIMIT:
                raise ConfigError(f"config key '{where}' must be a float of moderate size, got {value}")
            if not math.isfinite(value):
                raise ConfigError(f"config key '{where}' must be a finite number, got {value}")
            return float(value)
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            if abs(value) > _INT_LIMIT:
                raise ConfigError(f"config key '{where}' must fit in int64 (|value| <= {_INT_LIMIT}), got {value}")
            return value
    elif tp is bool or tp is str:
        if isinstance(value, tp):
            return value
    elif isinstance(tp, type) and isinstance(value, tp):
        return value
    raise ConfigError(
        f"config key '{where}' must be {_type_name(tp)}, got {value!r} ({type(value).__name__})"
    )


def _convert_tagged(tag: Tagged, value: Any, where: str) -> Any:
    if not isinstance(value, Mapping):
        raise ConfigError(f"config key '{where}' must be a mapping, got {value!r}")
    kind = value.get(tag.key)
    if kind not in tag.choices:
        raise ConfigError(
            f"config key '{_join(where, tag.key)}' must be one of "
            f"{', '.join(map(repr, tag.choices))}; got {kind!r}"
        )
    schema = tag.choices[kind]
    rest = {k: v for k, v in value.items() if k != tag.key}
    try:
        return validate(schema, rest, where)
    except ConfigError as err:
        if "allowed keys" in str(err):  # the tag is allowed too
            raise ConfigError(f"{err}, {tag.key}") from None
        raise


def validate(schema: type[T], data: Mapping[str, Any], where: str = "") -> T:
    """Build the frozen dataclass ``schema`` from ``data``, checking every key and value.

    Parameters
    ----------
    schema : dataclass type
        The structured config, possibly nesting other dataclasses.
    data : Mapping
        Plain values, e.g. ``OmegaConf.to_container(cfg, resolve=True)``.
    where : str
        Dotted key of ``data`` inside the whole config, used in messages.

    Returns
    -------
    instance of ``schema``

    Raises
    ------
    ConfigError
        On an unknown or missing key, a wrong type, or a value the dataclass refuses.

    Examples
    --------
    >>> validate(ProfileConfig, {"name": "x", "n_seeds": 2, "first_seed": 0, "n_episodes": 5}).seeds
    (0, 1)
    >>> validate(ProfileConfig, {"name": "x", "n_seed": 2}, "profile")
    Traceback (most recent call last):
    ...
    datlan.config.ConfigError: unknown config key 'profile.n_seed' (did you mean 'n_seeds'?); ...
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"config key '{where}' must be a mapping, got {data!r}")
    fields = {f.name: f for f in dataclasses.fields(schema) if f.init}
    for key in data:
        if key not in fields:
            raise _unknown_key_error(where, str(key), list(fields))
    kwargs = {}
    for name, f in fields.items():
        key = _join(where, name)
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"config key '{key}' is missing")
            continue
        kwargs[name] = _convert(_field_hint(schema, name), data[name], key)
    try:
        return schema(**kwargs)
    except ConfigError:
        raise
    except (ValueError, TypeError) as err:
        message = str(err)
        # Library checks say "n_seeds must be >= 1, got 0": put the full key in front.
        first = message.split(" ", 1)[0]
        if first in fields:
            raise ConfigError(f"config key '{_join(where, first)}'{message[len(first):]}") from err
        raise ConfigError(f"invalid config '{where or schema.__name__}': {message}") from err


#: Groups every stage reads: what to run (profile), where (paths), on what (env, scenario).
ALWAYS_READ = ("profile", "paths", "env", "scenario", "workers")


def select_groups(data: Mapping[str, Any], reads: Collection[str]) -> dict[str, Any]:
    """The part of a composed config that a stage reads.

    ``reads`` names top-level groups (``dann``) or single entries of one (``agents.gsl``);
    :data:`ALWAYS_READ` groups are always kept. Keys that are not groups at all (misspelt top-
    level keys) are kept, so that validation still refuses them.
    """
    whole = {r for r in reads if "." not in r} | set(ALWAYS_READ)
    parts: dict[str, set[str]] = {}
    for r in reads:
        if "." in r:
            top, sub = r.split(".", 1)
            parts.setdefault(top, set()).add(sub)
    known = {f.name for f in dataclasses.fields(ExperimentConfig)}
    out = {}
    for key, value in data.items():
        if key in whole or key not in known:
            out[key] = value
        elif key in parts and isinstance(value, Mapping):
            out[key] = {k: v for k, v in value.items() if k in parts[key] or k not in _group_fields(key)}
    return out


def _group_fields(key: str) -> set[str]:
    return {f.name for f in dataclasses.fields(_field_types(_field_hint(ExperimentConfig, key))[0])}


def validate_experiment(data: Mapping[str, Any], reads: Collection[str] | None = None) -> ExperimentConfig:
    """:func:`validate` the composed config, after applying the profile's env overrides.

    Parameters
    ----------
    data : Mapping
        The composed config as plain values.
    reads : collection of str, optional
        Validate only these groups (see :func:`select_groups`); the others are ``None`` in the
        result, and their libraries are not imported. All groups by default.

    ``profile.env_overrides[kind]`` replaces the named values in every environment node of that
    kind (``env``, ``scenario.source``, ``scenario.target``); the profile's own validation then
    refuses kinds and fields that do not exist.
    """
    data = dict(data) if reads is None else select_groups(data, reads)
    profile = data.get("profile")
    overrides = profile.get("env_overrides") if isinstance(profile, Mapping) else None
    if isinstance(overrides, Mapping) and overrides:
        def apply(node: Any) -> Any:
            if not isinstance(node, Mapping) or not isinstance(overrides.get(node.get("kind")), Mapping):
                return node
            return {**node, **overrides[node["kind"]]}

        data["env"] = apply(data.get("env"))
        if isinstance(data.get("scenario"), Mapping):
            scenario = dict(data["scenario"])
            for side in ("source", "target"):
                scenario[side] = apply(scenario.get(side))
            if isinstance(scenario.get("extra_sources"), Mapping):  # a multi-source scenario's further sources
                scenario["extra_sources"] = {k: apply(v) for k, v in scenario["extra_sources"].items()}
            data["scenario"] = scenario
    return validate(ExperimentConfig, data)


def env_override_values(data: Mapping[str, Any]) -> dict[str, Any]:
    """The values ``profile.env_overrides`` sets, by dotted key of the environment node they replace.

    Per world kind, every named field of every environment node of that kind (``env``,
    ``scenario.source``, ``scenario.target``) that the node has: the edits that
    :func:`validate_experiment` applies, as keys a composed config can be updated with (so that
    the config a stage records is the one it uses). Fields a node lacks are left out (the
    profile's validation names them).

    >>> data = {"profile": {"env_overrides": {"fourroom": {"max_steps": 500}}},
    ...         "env": {"kind": "fourroom", "max_steps": 10000}, "scenario": None}
    >>> env_override_values(data)
    {'env.max_steps': 500}
    """
    profile = data.get("profile")
    overrides = profile.get("env_overrides") if isinstance(profile, Mapping) else None
    if not isinstance(overrides, Mapping):
        return {}
    nodes = [("env", data.get("env"))]
    if isinstance(data.get("scenario"), Mapping):
        nodes += [(f"scenario.{side}", data["scenario"].get(side)) for side in ("source", "target")]
        extra = data["scenario"].get("extra_sources")
        if isinstance(extra, Mapping):
            nodes += [(f"scenario.extra_sources.{k}", v) for k, v in extra.items()]
    out = {}
    for where, node in nodes:
        values = overrides.get(node.get("kind")) if isinstance(node, Mapping) else None
        if isinstance(values, Mapping):
            out.update({f"{where}.{k}": v for k, v in values.items() if k in node})
    return out


def check_shadowed_overrides(data: Mapping[str, Any], keys: Sequence[str]) -> None:
    """Refuse command-line keys whose value the profile's ``env_overrides`` would replace.

    ``profile.env_overrides[kind]`` wins over an environment's own values
    (:func:`validate_experiment`), so ``env.max_steps=...`` under a profile that caps
    ``fourroom.max_steps`` would be silently ignored; this makes it an error instead.

    Parameters
    ----------
    data : Mapping
        The composed config as plain values, before :func:`validate_experiment`.
    keys : sequence of str
        Dotted keys of the command line's ``key=value`` overrides (``env.max_steps``,
        ``scenario.source.n_eval_starts``); other keys are ignored.

    Raises
    ------
    ConfigError
        Naming the key, the profile value that wins, and the key to override instead.
    """
    profile = data.get("profile")
    overrides = profile.get("env_overrides") if isinstance(profile, Mapping) else None
    if not isinstance(overrides, Mapping) or not overrides:
        return
    for key in keys:
        parts = key.split(".")
        if parts[0] == "env" and len(parts) == 2:
            node = data.get("env")
        elif parts[0] == "scenario" and len(parts) == 3 and parts[1] in ("source", "target"):
            node = data["scenario"].get(parts[1]) if isinstance(data.get("scenario"), Mapping) else None
        else:
            continue
        if not isinstance(node, Mapping):
            continue
        kind, field = node.get("kind"), parts[-1]
        values = overrides.get(kind)
        if isinstance(values, Mapping) and field in values:
            wins = f"profile.env_overrides.{kind}.{field}"
            raise ConfigError(f"config key '{key}' is shadowed by the profile: profile {profile.get('name')!r} sets "
                              f"{wins}={values[field]!r}, which replaces {field} in every {kind} world, so {key} "
                              f"would be ignored; override {wins}=... instead (or choose a profile without it)")


def _field_types(tp: Any) -> list[type]:
    """The dataclasses an annotation may hold (several for a union, none for a leaf)."""
    if typing.get_origin(tp) is Annotated:
        tags = [m for m in tp.__metadata__ if isinstance(m, Tagged)]
        inner = _field_types(typing.get_args(tp)[0])
        return inner + [_tag_holder(t.key) for t in tags]
    if _is_union(tp):
        return [d for m in typing.get_args(tp) for d in _field_types(m)]
    return [tp] if dataclasses.is_dataclass(tp) else []


def _tag_holder(key: str) -> type:
    """A one-field dataclass standing for a union's tag key in override checks."""
    return dataclasses.make_dataclass("Tag", [(key, str)], frozen=True)


def check_override_keys(schema: type, keys: Sequence[str]) -> None:
    """Refuse dotted override keys that are not fields of ``schema``'s tree.

    Parameters
    ----------
    schema : dataclass type
        The root structured config.
    keys : sequence of str
        Dotted keys of ``key=value`` command-line overrides (group choices such as
        ``scenario=S3`` are the caller's to skip). A path that reaches a leaf or an
        untyped (``Any``) field is accepted.

    Raises
    ------
    ConfigError
        Naming the first unknown key, the closest allowed key and every allowed one.
    """
    for dotted in keys:
        candidates: list[type] = [schema]
        where = ""
        for part in dotted.split("."):
            if not candidates:
                break
            allowed: list[str] = []
            nxt: list[type] = []
            found = False
            for dc in candidates:
                names = [f.name for f in dataclasses.fields(dc) if f.init]
                allowed += [n for n in names if n not in allowed]
                if part in names:
                    found = True
                    nxt += _field_types(_field_hint(dc, part))
            if not found:
                raise _unknown_key_error(where, part, allowed)
            where = _join(where, part)
            candidates = nxt
