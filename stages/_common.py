"""What every stage shares: compose and validate the config, seeds, progress, logs, artifacts.

A stage module defines ``run(stage: Stage) -> None`` and ends with
``main = stage_main("explore", run, needs="env", reads=("agents.gsl",))``. :func:`stage_main` returns the Hydra app:

1. command-line keys are checked against the structured config before Hydra composes
   (:func:`datlan.config.check_override_keys`), so a misspelt key fails with the allowed ones;
2. Hydra composes ``conf/config.yaml`` with the overrides (an unknown scenario fails there,
   listing the available ones);
3. the composed config is validated into :class:`datlan.config.ExperimentConfig` before any
   work starts;
4. a command-line value that the profile's ``env_overrides`` would replace is refused
   (:func:`datlan.config.check_shadowed_overrides`), and so is a profile other than the one
   ``params.yaml`` names when the output is a DVC-tracked folder (:func:`check_profile`);
5. ``run`` gets a :class:`Stage`: the validated config, the environment or scenario it works on,
   its seeds, a logger, and helpers to read upstream artifacts (a missing or corrupt file fails
   naming the file and the stage that makes it) and to write this stage's output folder as a
   whole (a stage killed halfway leaves no partial output).

Hydra's run and sweep folders are under the git-ignored ``logs/`` (``conf/config.yaml``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import functools
import inspect
import logging
import os
import shutil
import signal
import sys
import tempfile
from collections.abc import Callable, Collection, Iterable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, TypeVar

import hydra
import numpy as np
from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from datlan.config import (ConfigError, ExperimentConfig, check_override_keys, check_shadowed_overrides,
                           env_override_values, validate_experiment)
from datlan.io.errors import ArtifactError, CorruptArtifactError, MissingArtifactError, StaleArtifactError

if TYPE_CHECKING:
    import pandas as pd

    from datlan.agents.runner import LearningRecord

# Libraries only some stages need (the agents' runner, pandas, parquet, MCAP) are imported in
# the functions that use them: every stage imports this module, and each stage start pays the
# import time of everything imported here (docs/developing.md, "Suite time").

__all__ = [
    "CONF_DIR",
    "TRANSITIONS",
    "TRAJECTORIES",
    "SKILL_IDS",
    "SAMPLES",
    "PREDICTIONS",
    "TRAINING",
    "KEPT",
    "METRICS",
    "CURVES",
    "EVALUATION",
    "EVALUATION_LOG",
    "seed_file",
    "domain_arrays",
    "GROUPS",
    "Stage",
    "available",
    "check_profile",
    "compose",
    "current_profile",
    "progress",
    "run_stage",
    "stage_main",
    "to_experiment",
    "evaluation_table",
    "record_summary",
    "write_records",
]

T = TypeVar("T")

#: The Hydra config folder of this checkout.
CONF_DIR = Path(__file__).resolve().parents[1] / "conf"

#: Config groups a command line may choose (``scenario=S3``); other keys are plain values.
GROUPS = ("env", "scenario", "agent", "dann", "knn", "metrics", "report", "paths", "profile", "hydra")

Needs = Literal["env", "scenario", "none"]

# File names inside the stages' output folders, each named once, here (the folders are in
# conf/paths/); stage modules import them from here so that reading another stage's output does
# not import that stage's libraries.
TRANSITIONS = "transitions.parquet"   # explore: every random transition
TRAJECTORIES = "trajectories.mcap"    # explore: one message per random step
SKILL_IDS = "skill_ids.parquet"       # extract_skills: the region of every graph node
SAMPLES = "samples.parquet"           # export_samples: source and target samples x
PREDICTIONS = "predictions.parquet"   # train_dann: skill probabilities and embeddings
TRAINING = "training.mcap"            # train_dann: one message per checkpoint
KEPT = "kept.parquet"                 # filter_knn: kept target samples and the mapping
METRICS = "metrics.parquet"           # compute_metrics: the metrics of docs/method.md per agent and seed
CURVES = "curves.parquet"             # learning stages: one row per agent, seed and episode
EVALUATION = "evaluation.parquet"     # learning stages: one row per greedy evaluation episode
EVALUATION_LOG = "evaluation.mcap"    # learning stages: replayable evaluation trajectories, one message per step
OUTCOMES = "outcomes.parquet"         # learning stages: whether each learning episode ended in success


def seed_file(stem: str, seed: int, suffix: str = "safetensors") -> str:
    """The per-seed file ``<stem>_seed_<seed>.<suffix>`` (graphs, models, source knowledge)."""
    return f"{stem}_seed_{seed}.{suffix}"


def domain_arrays(samples: pd.DataFrame, seed: int, domain: str) -> tuple[np.ndarray, pd.DataFrame]:
    """The sample vectors ``(N, width)`` of one seed and domain of a ``samples`` table, in index
    order, and their rows."""
    rows = samples[(samples["seed"] == seed) & (samples["domain"] == domain)].sort_values("index")
    return np.stack(rows["x"].to_numpy()), rows


def available(group: str) -> list[str]:
    """The options of config group ``group``: its YAML files in ``conf/<group>/``, without the
    ``*_base`` files that only hold values shared by the others."""
    return sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml") if not p.stem.endswith("_base"))


def to_experiment(cfg: DictConfig, reads: Collection[str] | None = None,
                  overrides: Sequence[str] = ()) -> ExperimentConfig:
    """Validate a composed Hydra config (without its ``hydra`` node) into the structured tree.

    ``reads``: the groups to validate (:func:`datlan.config.validate_experiment`); all by default.
    ``overrides``: the command line it was composed with; a ``key=value`` that the profile's
    ``env_overrides`` would replace is refused (:func:`datlan.config.check_shadowed_overrides`).
    """
    data = _plain(cfg)
    check_shadowed_overrides(data, _value_keys(overrides))
    # The profile's env_overrides go into ``cfg`` itself: the config a stage records in
    # .hydra/config.yaml (:func:`record_config`) is the one it validates and uses.
    for key, value in env_override_values(data).items():
        OmegaConf.update(cfg, key, value, merge=False)
    return validate_experiment(_plain(cfg), reads)


def _plain(cfg: DictConfig) -> dict[str, Any]:
    """``cfg`` resolved into plain values, without Hydra's own node."""
    data = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
    data.pop("hydra", None)
    return data


def record_config(cfg: DictConfig, hydra_cfg: Any) -> None:
    """Rewrite the job's ``.hydra/config.yaml`` with ``cfg`` as the stage uses it.

    Hydra saves the config it composed before the app starts; the profile's env overrides and
    params.yaml's edits are applied after that (:func:`to_experiment`), so the saved file is
    replaced by the final config, written as Hydra writes it (``OmegaConf.to_yaml``, UTF-8).
    """
    if hydra_cfg.output_subdir is None:  # hydra.output_subdir=null: Hydra saved nothing
        return
    saved = Path(hydra_cfg.runtime.output_dir) / hydra_cfg.output_subdir / "config.yaml"
    saved.write_text(OmegaConf.to_yaml(cfg), encoding="utf-8")


def compose(overrides: Sequence[str] = (), reads: Collection[str] | None = None) -> ExperimentConfig:
    """Compose ``conf/config.yaml`` with ``overrides`` and validate it, as a stage would.

    For tests, notebooks, ``stages.repro`` (which validates every scenario before any work) and
    stages that need another scenario's config (report); inside a running Hydra app it reuses
    the app's config search path.
    """
    _check_keys(overrides)
    if GlobalHydra.instance().is_initialized():
        return to_experiment(hydra_compose(config_name="config", overrides=list(overrides)), reads, overrides)
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = hydra_compose(config_name="config", overrides=list(overrides))
    return to_experiment(cfg, reads, overrides)


def _value_keys(overrides: Sequence[str]) -> list[str]:
    """The dotted keys of the plain ``key=value`` overrides (not group choices, additions,
    deletions or Hydra's own settings)."""
    parsed = OverridesParser.create().parse_overrides([o for o in overrides if "=" in o])
    keys = []
    for o in parsed:
        key = o.key_or_group
        top = key.split(".")[0].split("/")[0]
        if o.is_add() or o.is_delete() or top == "hydra" or (top in GROUPS and ("." not in key or "/" in key)):
            continue  # Hydra's own settings and group choices are Hydra's to check; added keys fail in validate()
        keys.append(key)
    return keys


def _check_keys(overrides: Sequence[str]) -> None:
    """Refuse unknown plain keys in ``key=value`` overrides before Hydra composes."""
    check_override_keys(ExperimentConfig, _value_keys(overrides))


def progress(iterable: Iterable[T], desc: str, total: int | None = None) -> Iterable[T]:
    """``iterable`` with a progress bar on a terminal, silent otherwise (logs, DVC, CI).

    The bar shows ``desc``, the items done of ``total``, the elapsed time and the ETA; log lines
    of a stage go above it (:func:`run_stage`)."""
    return tqdm(iterable, desc=desc, total=total, disable=None, leave=False)


@dataclasses.dataclass
class Stage:
    """The context a stage's ``run`` works in.

    Attributes
    ----------
    name : str
        The stage (``explore``); also the DVC stage that makes this stage's outputs.
    cfg : ExperimentConfig
        The validated config.
    log : logging.Logger
    """

    name: str
    cfg: ExperimentConfig
    log: logging.Logger
    overrides: tuple[str, ...] = ()
    #: The folder the configured paths are relative to: where the stage runs (DVC runs stages in
    #: the repository root), as for the paths it reads.
    repo: Path = dataclasses.field(default_factory=Path.cwd)

    @property
    def seeds(self) -> tuple[int, ...]:
        """The root seeds this stage runs: the profile's, capped for the world set of its
        environment or scenario (``profile.max_seeds``; a scenario's worlds share one set)."""
        world = getattr(self.cfg, "env", None) or getattr(getattr(self.cfg, "scenario", None), "source", None)
        return self.cfg.profile.seeds if world is None else self.cfg.profile.seeds_in(world.world_set)

    def for_scenario(self, scenario: Any) -> "Stage":
        """This stage seen from ``scenario`` (a :class:`ScenarioConfig`): its seeds and the
        provenance checks of what it reads are the scenario's (the report reads every one)."""
        return dataclasses.replace(self, cfg=dataclasses.replace(self.cfg, scenario=scenario))

    @property
    def env(self) -> Any:
        """The environment config of a per-environment stage (``env=env1``)."""
        return self.cfg.env

    @property
    def scenario(self) -> Any:
        """The scenario config of a per-scenario stage (``scenario=S3``)."""
        return self.cfg.scenario

    def scenario_config(self, name: str) -> Any:
        """Scenario ``name``'s config under this run's other overrides (profile, values)."""
        keep = [o for o in self.overrides if o.split("=", 1)[0].lstrip("+~") not in ("scenario", "env")]
        return compose([*keep, f"scenario={name}"], reads=()).scenario

    def metadata(self, **facts: Any) -> dict[str, Any]:
        """What every artifact of this stage records about its run: profile, seeds, a hash of the
        whole profile config (:func:`profile_hash`), the provenance (``config_hash``, ``code_hash``,
        ``versions``: :func:`stages.provenance.provenance`, docs/artifacts.md, "Provenance"),
        ``facts``."""
        return {**self._run_facts, **facts}

    @functools.cached_property
    def _run_facts(self) -> dict[str, Any]:
        """:meth:`metadata` without the facts, computed once per stage run: the code and config do
        not change while it runs, and a learning stage saves a model per (agent, seed)."""
        from stages.provenance import provenance

        return {"stage": self.name, "profile": self.cfg.profile.name, "seeds": list(self.seeds),
                "profile_hash": profile_hash(self.cfg.profile), **provenance(self.name, self.cfg)}

    def check_provenance(self, path: Path, producer: str) -> None:
        """Refuse an upstream artifact made under another profile, other seeds or another profile
        config than this run's (when the artifact records them), naming the stage to rerun."""
        profile = getattr(getattr(self, "cfg", None), "profile", None)
        if profile is None:
            return
        facts = artifact_metadata(path, producer)
        mine = {"profile": profile.name, "seeds": list(self.seeds), "profile_hash": profile_hash(profile)}
        for key, value in mine.items():
            if key in facts and facts[key] != value:
                raise StaleArtifactError(path, f"was made with {key} {facts[key]!r}, this run has {value!r} (an older "
                                               "run, or another profile)", producer)

    def write_records(self, out: Path, records: Sequence[LearningRecord], scenario: str | None, **facts: Any) -> None:
        """:func:`write_records` with this run's metadata and replay seeds."""
        replay = self.seeds[: self.cfg.profile.replay_seeds]
        write_records(out, records, scenario, self.metadata(**facts), replay)

    def progress(self, iterable: Iterable[T], what: str, total: int | None = None) -> Iterable[T]:
        """:func:`progress` labelled with this stage."""
        return progress(iterable, f"{self.name} {what}", total)

    def log_run(self, where: str, agent: str, seed: int, **numbers: float) -> None:
        """The one log line of a (scenario or environment, agent, seed)."""
        shown = " ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in numbers.items())
        self.log.info("%s %s seed=%d %s", where, agent, seed, shown)

    def read(self, reader: Callable[..., T], path: str | os.PathLike, producer: str, **kwargs: Any) -> T:
        """``reader(path, ..., producer=producer)``: a missing or corrupt file fails naming
        the file and the DVC stage that makes it.

        Parameters
        ----------
        reader : callable
            A :mod:`datlan.io` reader (they all take ``producer=``).
        path : path
            The upstream artifact.
        producer : str
            The DVC stage that writes it (``explore``).
        **kwargs
            Passed to ``reader``.
        """
        path = Path(path)
        if not path.exists():
            raise MissingArtifactError(path, "does not exist", producer)
        try:
            out = reader(path, **kwargs, producer=producer)
        except ArtifactError:
            raise
        except (OSError, ValueError, EOFError) as err:  # a decoder failing its own way
            raise CorruptArtifactError(path, f"cannot be read ({type(err).__name__}: {err})", producer) from err
        self.check_provenance(path, producer)
        return out

    @contextlib.contextmanager
    def output(self, path: str | os.PathLike) -> Iterator[Path]:
        """A fresh folder to write this stage's outputs into; it becomes ``path`` on success.

        ``path`` must be ``<root>/<name>`` of one of the configured roots (``paths.*``), or a
        root itself (the report), with a safe ``name`` (:func:`output_target`). The files are
        written into a temporary folder under ``paths.tmp`` (ignored by DVC), under a per-output
        lock: a second run of the same output refuses with a message. When the block ends
        without error the previous output is renamed aside, the new folder renamed in, and the
        old one removed (:class:`OutputSwap`); a stage failed, interrupted or killed at any point
        leaves ``path`` with its previous content (or absent), and the next run removes the
        leftovers and finishes an interrupted swap before it starts.
        """
        target = output_target(path, self.cfg.paths, self.repo)
        expected = stage_output(self)
        if expected is not None and target != expected:
            raise OutputError(f"stage {self.name} writes {expected}, not {target}")
        tmp = tmp_root(self.cfg.paths, self.repo)
        keep = next((FOREIGN_ENTRIES.get(key, ()) for key in WHOLE_ROOTS if target == root_path(
            getattr(self.cfg.paths, key), self.repo, key, self.cfg.paths.allow_outside_repo)), ())
        try:
            with OutputSwap(target, tmp, self.name, keep=keep) as new:
                yield new
        except OSError as err:
            if err.errno not in (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM):
                raise
            shown = str(err.filename or "")
            if "new." in shown:  # name the output file, not the hidden temporary
                shown = str(target / Path(shown).name)
            free = _size(shutil.disk_usage(tmp).free) if tmp.exists() else "unknown"
            raise OutputError(f"writing {shown or target} failed: {err.strerror}; {free} free in {tmp}. "
                              "Free some space or make the folder writable, then rerun") from None

# --------------------------------------------------------------------------------------------
# Output paths, temporaries, locks and the swap (docs/artifacts.md, "Paths, temporaries and locks")
# --------------------------------------------------------------------------------------------

#: The repository root: configured paths are relative to it.
REPO = CONF_DIR.parent

#: Folders of the repository that no output root may be, hold, or lie in.
SOURCE_FOLDERS = (".git", ".dvc", "conf", "datlan", "stages", "tests", "docs", "bench", ".venv")

#: The line a stage (or ``stages.repro``) ends with on SIGINT or SIGTERM.
INTERRUPTED = "interrupted; rerun dvc repro to resume"
#: Set by ``stages.repro`` for the stages it runs: they end silently, and it prints the one line.
QUIET_INTERRUPT = "DATLAN_QUIET_INTERRUPT"


#: Roots that are one stage's output as a whole (the report); the others hold one folder per item.
WHOLE_ROOTS = ("reports",)

#: Folders inside a whole root that another stage writes, by root: the swap of the root carries
#: each over unchanged instead of deleting it (``reports/beyond``, the beyond pipeline's report,
#: docs/ablations.md). The stage that owns the root must not write them itself.
FOREIGN_ENTRIES = {"reports": ("beyond",)}


class OutputError(ConfigError):
    """An output path, a lock or the disk does not allow the stage to write; names the path."""


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def root_path(value: str, repo: Path, key: str, allow_outside: bool) -> Path:
    """The configured folder ``value`` (``paths.<key>``) resolved; it must lie in ``repo`` unless
    ``allow_outside``, and never be, hold or lie in a source folder of the repository."""
    root = (repo / value).resolve()
    repo = repo.resolve()
    if not allow_outside and (root == repo or not _inside(root, repo)):
        raise OutputError(f"config key 'paths.{key}' resolves to {root}, outside the repository {repo} "
                          "(a symbolic link?); use a folder inside it, or set paths.allow_outside_repo=true")
    if root == repo or _inside(repo, root):
        raise OutputError(f"config key 'paths.{key}' resolves to {root}, which holds the repository; "
                          "choose a folder of its own")
    if repo != REPO.resolve() and _inside(repo, REPO.resolve()):
        raise OutputError(f"the stages run in {repo}, inside the repository {REPO}: run them from its root")
    for name in SOURCE_FOLDERS:
        if any(_inside(root, base / name) or _inside(base / name, root) for base in (repo, REPO.resolve())):
            raise OutputError(f"config key 'paths.{key}' resolves to {root}, which overlaps the repository's "
                              f"source folder {name}/; choose another folder (e.g. data/{key})")
    return root


def tmp_root(paths: Any, repo: Path = REPO) -> Path:
    """``paths.tmp`` resolved and checked like a root."""
    return root_path(paths.tmp, repo, "tmp", paths.allow_outside_repo)


def output_target(path: str | os.PathLike, paths: Any, repo: Path = REPO) -> Path:
    """The resolved output folder ``path``, checked: ``<root>/<name>`` of a configured root with a
    safe name (:data:`datlan.config.SAFE_NAME`), or a root itself, and not a symbolic link.

    Raises
    ------
    OutputError
        Naming the path and the rule it breaks.
    """
    from datlan.config import SAFE_NAME

    roots = {root_path(getattr(paths, k), repo, k, paths.allow_outside_repo): k for k in paths.roots()}
    raw = Path(path)
    raw = raw if raw.is_absolute() else repo / raw
    if raw.name in ("", ".", ".."):
        raise OutputError(f"output folder {str(path)!r} has no name of its own; a name (env, scenario) is empty or '..'")
    target = raw.parent.resolve() / raw.name
    if target.is_symlink():
        raise OutputError(f"output folder {target} is a symbolic link; remove it (a stage replaces only real folders)")
    if target in roots:
        if roots[target] in WHOLE_ROOTS:
            return target
        raise OutputError(f"output folder {target} is the root paths.{roots[target]} itself; a stage writes "
                          f"<root>/<name> (is a name empty?)")
    if target.parent not in roots:
        raise OutputError(f"output folder {target} is not directly inside a configured root "
                          f"(paths.{', paths.'.join(paths.roots())}); a name must not contain '/' or '..'")
    if not SAFE_NAME.fullmatch(target.name):
        raise OutputError(f"output folder {target}: name {target.name!r} must be letters, digits, '_' and '-'")
    return target


def _key(target: Path) -> str:
    """The file-name stem of ``target``'s temporaries and lock: its name and a digest of its path."""
    import hashlib

    return f"{target.name}.{hashlib.blake2b(str(target).encode(), digest_size=6).hexdigest()}"


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _take_lock(tmp: Path, lock_path: Path, target: Path) -> int:
    """An exclusive ``flock`` on ``lock_path`` (created in ``tmp``), or :class:`OutputError` at once."""
    import fcntl

    while True:
        tmp.mkdir(parents=True, exist_ok=True)
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        except FileNotFoundError:  # another run removed the empty tmp folder just now
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise OutputError(f"another run is writing {target} (lock {lock_path} is held); "
                              f"wait for it to finish, or end it, then rerun") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(lock_path).st_ino
        except FileNotFoundError:  # the holder removed it as we opened it: take a fresh one
            same = False
        if same:
            return fd
        os.close(fd)


def _drop_lock(tmp: Path, lock_path: Path, fd: int) -> None:
    with contextlib.suppress(FileNotFoundError):
        os.unlink(lock_path)
    os.close(fd)
    with contextlib.suppress(OSError):  # only when empty: no other run's lock or temporary
        os.rmdir(tmp)


@contextlib.contextmanager
def run_lock(stage: Stage) -> Iterator[None]:
    """Hold ``<key>.run.lock`` of the stage's output for the whole run, so that a second run of the
    same stage and item refuses at its start, before computing anything."""
    target = stage_output(stage)
    if target is None:
        yield
        return
    tmp = tmp_root(stage.cfg.paths, stage.repo)
    lock_path = tmp / f"{_key(target)}.run.lock"
    # The folders above tmp that this run creates (data/ on a fresh checkout): a run that fails
    # before writing anything removes them again, so it leaves the tree as it found it.
    created = [folder for folder in tmp.parents if not folder.exists()]
    fd = _take_lock(tmp, lock_path, target)
    try:
        yield
    finally:
        _drop_lock(tmp, lock_path, fd)
        for folder in created:  # innermost first; only while empty
            with contextlib.suppress(OSError):
                folder.rmdir()


class OutputSwap:
    """Write a new version of the output folder ``target`` and swap it in (a context manager).

    Layout under ``tmp`` (one key per output: its name and a digest of its path):

    - ``<key>.lock``: held with ``flock`` while the run writes; a second run refuses at once;
    - ``<key>.new.<random>``: the folder the run writes (entered as the ``with`` value);
    - ``<key>.old``: the previous output, renamed aside during the swap.

    The swap is three steps: rename ``target`` to ``<key>.old``, rename the new folder to
    ``target``, remove ``<key>.old``. On entry (under the lock) leftovers of a killed run are
    cleaned: a ``<key>.old`` with no ``target`` is renamed back (a crash between the first two
    steps), any other ``<key>.old`` and every ``<key>.new.*`` removed, and the hidden siblings
    ``.<name>.*.tmp`` that earlier versions of the stages left next to ``target`` removed. Only
    ``target`` and these names are ever removed.

    ``keep``: names of folders inside ``target`` that another stage writes
    (:data:`FOREIGN_ENTRIES`). Before the swap each one present is copied into the new folder,
    under its own output's lock, so that a kill at any point leaves it in ``target`` (a move
    would lose it to a kill between the move and the swap); the run must not write it itself.
    """

    def __init__(self, target: Path, tmp: Path, stage: str = "stage", keep: tuple[str, ...] = ()):
        self.target, self.tmp, self.stage, self.keep = target, tmp, stage, tuple(keep)
        self.key = _key(target)
        self.lock_path = tmp / f"{self.key}.lock"
        self.old = tmp / f"{self.key}.old"
        self._fd: int | None = None
        self.new: Path | None = None

    def _lock(self) -> None:
        self._fd = _take_lock(self.tmp, self.lock_path, self.target)

    def _unlock(self) -> None:
        if self._fd is not None:
            _drop_lock(self.tmp, self.lock_path, self._fd)
            self._fd = None

    def recover(self) -> None:
        """Finish or undo what a killed run left (call under the lock)."""
        if self.old.exists():
            if not self.target.exists():
                os.replace(self.old, self.target)  # killed between the two renames: keep the previous output
            else:
                shutil.rmtree(self.old)
        for stale in self.tmp.glob(f"{glob_escape(self.key)}.new.*"):
            shutil.rmtree(stale, ignore_errors=True)
        for stale in self.target.parent.glob(f".{glob_escape(self.target.name)}.*.tmp"):
            if stale.is_dir() and not stale.is_symlink():
                shutil.rmtree(stale, ignore_errors=True)

    def __enter__(self) -> Path:
        try:
            self.tmp.mkdir(parents=True, exist_ok=True)
            self.target.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise OutputError(f"cannot create {err.filename or self.tmp}: {err.strerror}; "
                              "make the data folder writable") from None
        self._lock()
        try:
            self.recover()
            self.new = Path(tempfile.mkdtemp(dir=self.tmp, prefix=f"{self.key}.new."))
        except BaseException:
            self._unlock()
            raise
        return self.new

    def __exit__(self, kind, value, tb) -> None:
        try:
            if kind is None:
                self._swap()
        except BaseException:
            self._undo()
            raise
        else:
            if kind is not None:
                self._undo()
        finally:
            self._unlock()

    def _swap(self) -> None:
        os.chmod(self.new, 0o755)
        held = []
        try:
            for name in self.keep:  # another stage's folder inside target: carried over, locked
                sub = self.target / name
                if (self.new / name).exists():
                    raise OutputError(f"stage {self.stage} wrote {sub}, which another stage writes "
                                      f"(FOREIGN_ENTRIES in stages/_common.py); write it elsewhere")
                if sub.is_dir() and not sub.is_symlink():
                    lock = self.tmp / f"{_key(sub)}.lock"
                    held.append((lock, _take_lock(self.tmp, lock, sub)))
                    shutil.copytree(sub, self.new / name, symlinks=True)
            self._replace()
        finally:
            for lock, fd in reversed(held):
                _drop_lock(self.tmp, lock, fd)

    def _replace(self) -> None:
        try:
            if self.target.exists():
                if self.target.is_symlink() or not self.target.is_dir():
                    raise OutputError(f"{self.target} is not a folder; move it away (a stage replaces only its own folder)")
                os.replace(self.target, self.old)
            os.replace(self.new, self.target)
        except OSError as err:
            if err.errno == errno.EXDEV:
                raise OutputError(f"paths.tmp ({self.tmp}) and {self.target} are on different file systems; "
                                  "set paths.tmp to a folder on the same one") from None
            raise
        _fsync_dir(self.target.parent)
        if self.old.exists():
            shutil.rmtree(self.old)

    def _undo(self) -> None:
        if self.new is not None:
            shutil.rmtree(self.new, ignore_errors=True)
        if self.old.exists() and not self.target.exists():
            os.replace(self.old, self.target)


def glob_escape(text: str) -> str:
    """``text`` with glob's special characters escaped."""
    import glob

    return glob.escape(text)


def profile_hash(profile: Any) -> str:
    """A short hash of the whole profile config (seeds, episodes, env overrides): two runs whose
    profiles differ in any value record different hashes in their artifacts."""
    import hashlib
    import json

    text = json.dumps(dataclasses.asdict(profile), sort_keys=True, separators=(",", ":"))
    return hashlib.blake2b(text.encode(), digest_size=8).hexdigest()


def artifact_metadata(path: Path, producer: str | None = None) -> dict[str, Any]:
    """The metadata a :mod:`datlan.io` writer stored in ``path`` (``{}`` for kinds without it)."""
    suffix = Path(path).suffix
    if suffix == ".parquet":
        from datlan.io.parquet import read_metadata

        return read_metadata(path, producer=producer)
    if suffix == ".safetensors":
        from datlan.io.models import model_info

        return model_info(path, producer=producer)["metadata"]
    if suffix == ".mcap":
        from datlan.io.mcap import mcap_info

        return mcap_info(path, producer=producer).metadata
    return {}


def record_summary(record: LearningRecord) -> dict[str, float]:
    """The numbers of a run's log line: greedy return and steps, interactions of learning."""
    numbers = {"interactions": int(record.interactions[-1]) if record.interactions.size else 0}
    if record.evaluation is not None:
        numbers["eval_return"] = float(record.evaluation.returns.mean())
        numbers["eval_steps"] = float(record.evaluation.steps.mean())
    return numbers


def evaluation_table(records: Sequence[LearningRecord], scenario: str | None) -> dict[str, list]:
    """Rows of ``evaluation_episodes``: one per (agent, seed, evaluation start)."""
    rows: dict[str, list] = {k: [] for k in ("scenario", "env", "agent", "seed", "start", "return", "steps")}
    for rec in records:
        for start, (ret, steps) in enumerate(zip(rec.evaluation.returns, rec.evaluation.steps)):
            for key, value in zip(rows, (scenario, rec.env, rec.agent, rec.seed, start, float(ret), int(steps))):
                rows[key].append(value)
    return rows


def write_records(out: Path, records: Sequence[LearningRecord], scenario: str | None, metadata: dict,
                  replay_seeds: Collection[int]) -> None:
    """A learning stage's outputs: learning curves and greedy evaluations (table and replay log).

    Parameters
    ----------
    out : Path
        The stage's output folder (from :meth:`Stage.output`).
    records : sequence of LearningRecord
        Every (agent, seed) run, evaluated.
    scenario : str or None
        ``None`` for runs shared by scenarios (source learning, baselines).
    metadata : dict
        Stored with every file (profile, env, seeds).
    replay_seeds : collection of int
        Seeds whose evaluation trajectories go to the MCAP replay log: one ``evaluation_step``
        message per step on topic ``/evaluation/<scenario>/<agent>/seed_<seed>``, or
        ``/evaluation/<env>/<agent>/seed_<seed>`` when ``scenario`` is None; the episodes
        (evaluation starts) one after the other, one second per step.
    """
    from datlan.agents.runner import learning_table, outcome_table
    from datlan.io import McapWriter, write_table
    from datlan.io.mcap import topic, trajectory_columns

    write_table(out / CURVES, learning_table(records, scenario), "learning_curves", metadata=metadata)
    write_table(out / EVALUATION, evaluation_table(records, scenario), "evaluation_episodes", metadata=metadata)
    write_table(out / OUTCOMES, outcome_table(records, scenario), "episode_outcomes", metadata=metadata)
    with McapWriter(out / EVALUATION_LOG, metadata=metadata) as log:
        for rec in (r for r in records if r.seed in replay_seeds):
            channel = topic("evaluation", scenario or rec.env, rec.agent, f"seed_{rec.seed}")
            run = {"scenario": scenario, "env": rec.env, "agent": rec.agent, "seed": rec.seed}
            for start, trajectory in enumerate(rec.evaluation.trajectories):
                steps = trajectory_columns(trajectory.states, trajectory.actions, trajectory.rewards, trajectory.done)
                log.write_rows(channel, "evaluation_step", steps, constant=run | {"start": start})


def _require(needs: Needs, cfg: ExperimentConfig, stage: str) -> None:
    if needs == "env" and cfg.env is None:
        raise ConfigError(
            f"stage {stage} works on one environment: add env=NAME, one of "
            f"{', '.join(available('env'))} (conf/env/)"
        )
    if needs == "scenario" and cfg.scenario is None:
        raise ConfigError(
            f"stage {stage} works on one scenario: add scenario=NAME, one of "
            f"{', '.join(available('scenario'))} (conf/scenario/)"
        )


def stage_description(run: Callable[..., Any]) -> str:
    """The first paragraph of the docstring of ``run``'s module (``Stage 4, export_samples: ...``),
    as ``--help`` prints it: ``$`` doubled for the help template's ``string.Template``."""
    doc = inspect.getdoc(sys.modules[run.__module__]) or ""
    return " ".join(doc.split("\n\n", 1)[0].split()).replace("$", "$$")


def stage_main(name: str, run: Callable[[Stage], None], needs: Needs, reads: Sequence[str]) -> Callable[[], None]:
    """The Hydra app of stage ``name``: ``python -m stages.NAME [overrides] [-m]``.

    Parameters
    ----------
    name : str
        Stage name; Hydra's job name, so its logs go to ``logs/runs/NAME/...``.
    run : callable
        The stage's work, given a :class:`Stage`.
    needs : {"env", "scenario", "none"}
        Which choice the stage cannot do without; missing, it fails before any work.
    reads : sequence of str
        Config groups the stage reads besides profile, paths, env and scenario (``dann``,
        ``agents.gsl``): they are validated before any work; the others are left out (``None``)
        and their libraries are not imported. ``make repro`` validates every group up front.

    Returns
    -------
    callable
        Call it under ``if __name__ == "__main__"``.
    """

    # `--help` opens with the stage's description (conf/hydra/help/stage.yaml reads `${stage_help:}`)
    OmegaConf.register_new_resolver("stage_help", functools.partial(stage_description, run), replace=True)

    @hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
    def task(cfg: DictConfig) -> None:
        hydra_cfg = HydraConfig.get()
        overrides = tuple(hydra_cfg.overrides.task)
        try:
            # params.yaml's edits (`dvc exp run -S knn.k=7`) as overrides before the command line's (stages/params.py)
            from stages.params import apply_overrides, overrides_from_params
            edited = overrides_from_params(cfg, overrides, hydra_cfg.runtime.choices.get("profile"), reads=reads)
            if edited:
                apply_overrides(cfg, edited)
                logging.getLogger(f"stages.{name}").info("params.yaml edits, applied as overrides: %s",
                                                         " ".join(edited))
            overrides = (*edited, *overrides)
            experiment = to_experiment(cfg, reads, overrides)
            record_config(cfg, hydra_cfg)
            _require(needs, experiment, name)
        except ConfigError as err:  # a config mistake needs its message, not a traceback
            raise SystemExit(f"Error: {err}") from None
        stage = Stage(name=name, cfg=experiment, log=logging.getLogger(f"stages.{name}"), overrides=overrides)
        try:
            check_profile(stage, hydra_cfg.runtime.choices.get("profile"))
            run_stage(stage, run)
        except (ArtifactError, ConfigError) as err:  # names the file or key; no traceback needed
            raise SystemExit(f"Error: {err}") from None

    def main() -> None:
        args = sys.argv[1:]
        completion = any(a in ("-sc", "--shell-completion") for a in args)  # its `install=bash` is no override
        try:
            if not completion:
                _check_keys([a for a in args if not a.startswith("-")])
        except ConfigError as err:
            sys.exit(f"Error: {err}")
        if not completion and not any(a.startswith("hydra.job.name=") for a in args):
            # Right after the last override: Hydra's argument parser takes the overrides as one
            # run of positional arguments, so a name split from them by `-m` or `--cfg job` is refused.
            last = max((i for i, a in enumerate(args) if "=" in a and not a.startswith("-")), default=len(args) - 1)
            sys.argv.insert(last + 2, f"hydra.job.name={name}")
        previous = signal.signal(signal.SIGTERM, _raise_interrupt)
        try:
            task()
        except KeyboardInterrupt:  # SIGINT or SIGTERM: the output folder is left as it was
            if not os.environ.get(QUIET_INTERRUPT):  # under stages.repro, which prints the line itself
                print(INTERRUPTED, file=sys.stderr)
            sys.exit(130)
        finally:
            signal.signal(signal.SIGTERM, previous)

    return main


def run_stage(stage: Stage, run: Callable[[Stage], None]) -> None:
    """``run(stage)`` after :func:`preflight`, under the stage's :func:`run_lock`, with the log's
    console lines written through tqdm (``logging_redirect_tqdm``): a line logged while a
    progress bar is drawn appears above the bar instead of breaking it. The bars
    (:func:`progress`) show the count, the elapsed time and the ETA of the stage's items."""
    from tqdm.contrib.logging import logging_redirect_tqdm

    preflight(stage)
    with run_lock(stage), logging_redirect_tqdm():
        run(stage)


def _raise_interrupt(signum: int, frame: Any) -> None:
    """SIGTERM handler: unwind like SIGINT, so that temporaries are removed and locks released."""
    raise KeyboardInterrupt


#: The ``paths`` root each stage writes under (its output is ``<root>/<env or scenario>``, the
#: report's the root itself).
STAGE_ROOTS = {
    "explore": "explore", "extract_skills": "skills", "learn_source": "source", "export_samples": "samples",
    "train_dann": "dann", "filter_knn": "knn", "learn_target": "target", "learn_baselines": "baselines",
    "compute_metrics": "metrics", "report": "reports",
}


def _tree_size(folder: Path) -> int:
    total = 0
    for dirpath, _, files in os.walk(folder):
        for f in files:
            with contextlib.suppress(OSError):
                total += os.lstat(os.path.join(dirpath, f)).st_size
    return total


def _size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    raise AssertionError


def stage_output(stage: Stage) -> Path | None:
    """The output folder ``stage`` will write (``None`` for a stage this module does not know)."""
    root = STAGE_ROOTS.get(stage.name)
    if root is None or getattr(stage.cfg, "paths", None) is None:
        return None
    base = getattr(stage.cfg.paths, root)
    if root == "reports":
        return output_target(base, stage.cfg.paths, stage.repo)
    item = getattr(stage.cfg, "env", None) or getattr(stage.cfg, "scenario", None)
    if item is None:
        return None
    return output_target(f"{base}/{item.name}", stage.cfg.paths, stage.repo)


#: DVC's params file in the folder a stage runs in: the profile whose outputs the DVC-tracked
#: folders hold (``profile=${profile}`` in dvc.yaml's commands).
PARAMS_FILE = "params.yaml"


def current_profile(params_file: Path = Path(PARAMS_FILE)) -> str | None:
    """The profile ``params_file`` names, or ``None`` if it names none (or does not exist)."""
    if not params_file.exists():
        return None
    for line in params_file.read_text(encoding="utf-8").splitlines():
        key, sep, value = line.partition(":")
        if sep and key.strip() == "profile" and not line.startswith((" ", "#")):
            return value.split("#", 1)[0].strip() or None
    return None


def check_profile(stage: Stage, profile: str | None) -> None:
    """Refuse to write a DVC-tracked output under another profile than ``params.yaml``'s.

    ``dvc repro`` runs every stage with the profile ``params.yaml`` names, and ``stages.repro
    --profile X`` rewrites that file first, so both pass. A stage run by hand with
    ``profile=X`` would silently replace the folder DVC recorded for the other profile; it
    stops instead, naming both profiles and the folder. Outputs outside the repository
    (``paths.*`` pointed elsewhere) and folders without ``params.yaml`` are not DVC's: no check.

    Parameters
    ----------
    stage : Stage
        The stage about to run; ``stage.repo`` is where it runs.
    profile : str or None
        The profile chosen for this run (the config group choice, ``default``, ``smoke``).

    Raises
    ------
    OutputError
        Naming this run's profile, ``params.yaml``'s, the output folder and the ways out.
    """
    target = stage_output(stage)
    repo = Path(stage.repo).resolve()
    if profile is None or target is None or not _inside(target, repo):
        return
    named = current_profile(repo / PARAMS_FILE)
    if named is None or named == profile:
        return
    shown = target.relative_to(repo)
    raise OutputError(f"this run has profile {profile!r}, but {PARAMS_FILE} names profile {named!r}: it would "
                      f"overwrite {shown}, which DVC tracks as the output of profile {named!r}. Run it with "
                      f"profile={named}, or run the pipeline on {profile!r} with `python -m stages.repro --profile "
                      f"{profile}` (it rewrites {PARAMS_FILE}), or write elsewhere "
                      f"(paths.{STAGE_ROOTS[stage.name]}=/some/folder paths.tmp=/some/folder/.tmp "
                      f"paths.allow_outside_repo=true)")


def preflight(stage: Stage, memory: int | None = None) -> None:
    """Checks before any work (docs/artifacts.md, "Early checks").

    - the arrays the config sizes fit in the machine's memory (``datlan.config.memory_estimate``);
    - the output folder is a valid ``<root>/<name>`` (:func:`output_target`);
    - its parent and ``paths.tmp`` can be written (a file is created and removed in each);
    - the free space there covers an estimate of the output: twice the size of the previous output
      (old and new both exist during the swap), at least ``paths.min_free_mb``.

    Raises
    ------
    OutputError
        Naming the key or the folder, and the size needed.
    """
    from datlan.config import memory_estimate

    if memory is None:
        with contextlib.suppress(ValueError, OSError, AttributeError):
            memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    if memory:
        for key, need in memory_estimate(stage.cfg).items():
            if need > memory:
                value = key.split(".")[-1]
                raise OutputError(f"config key '{key}' is too large: its arrays need {_size(need)}, more than this "
                                  f"machine's {_size(memory)} of memory; lower {value}")
    target = stage_output(stage)
    if target is None:
        return
    tmp = tmp_root(stage.cfg.paths, stage.repo)
    for folder in (target.parent, tmp):
        while not folder.exists() and folder != folder.parent:  # creates nothing: probes the first existing folder
            folder = folder.parent
        try:
            fd, probe = tempfile.mkstemp(dir=folder, prefix=".write-probe.", suffix=".tmp")
            os.close(fd)
            os.unlink(probe)
        except OSError as err:
            raise OutputError(f"cannot write the output folder {folder} ({err.strerror}); make it writable "
                              "or point paths.* elsewhere") from None
    need = max(stage.cfg.paths.min_free_mb * 2**20, 2 * _tree_size(target) if target.is_dir() else 0)
    existing = tmp
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    free = shutil.disk_usage(existing).free
    if free < need:
        raise OutputError(f"not enough free space for {target}: about {_size(need)} needed, {_size(free)} free in "
                          f"{tmp}; free some space (paths.min_free_mb={stage.cfg.paths.min_free_mb} is the minimum)")
