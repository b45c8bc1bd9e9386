"""Provenance of the artifacts: what config, code and library versions made them.

Every artifact a stage writes records, through :meth:`stages._common.Stage.metadata`
(docs/artifacts.md, "Provenance"):

- ``config_hash``: the SHA-256 of the canonical JSON of the validated config the stage used
  (:func:`config_hash`): the :class:`~datlan.config.ExperimentConfig` with the groups the stage
  does not read left ``None``, without ``paths`` and ``workers`` (no artifact depends on them:
  :data:`stages.deps.NOT_DEPS`);
- ``code_hash``: the SHA-256 of the stage's code and conf dependencies, the entries
  :func:`stages.deps.stage_deps` computes for dvc.yaml (the stage module, the ``stages/``
  modules and ``datlan/`` package folders it imports, its conf files), hashed by content
  (:func:`code_hash`);
- ``versions``: the installed versions of datlan, numpy, torch and numba (:func:`versions`).

None of them depends on the time, the folder, the worker count or the git commit, so a rerun of
the same code and config writes the same bytes. The commit and whether the working tree has
uncommitted changes go to the stage's log instead (:func:`commit_line`, logged at the start of
every stage by :class:`LogCommit`, a Hydra callback of conf/config.yaml) and to the summary of
``python -m stages.repro``.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import hashlib
import json
import logging
import math
import os
import subprocess
from collections.abc import Iterable, Mapping
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

from stages.deps import NOT_DEPS, ROOT, stage_deps

__all__ = ["PACKAGES", "SKIPPED_DIRS", "SKIPPED", "canonical", "canonical_config", "config_hash", "code_entries", "code_files",
           "hash_files", "code_hash", "versions", "provenance",
           "git_state", "commit_line", "LogCommit", "metrics_json"]

#: The distributions whose versions every artifact records (the ones whose numerics it depends on).
PACKAGES = ("datlan", "numpy", "torch", "numba")

#: File names inside a code folder that are not code: as in .dvcignore (byte code, numba's cache,
#: the stages' temporaries), so that the hash is DVC's view of the folder.
SKIPPED_DIRS = ("__pycache__", ".tmp")
SKIPPED = (".pyc", ".nbi", ".nbc")

# --------------------------------------------------------------------------------------------
# Config hash
# --------------------------------------------------------------------------------------------

def canonical(value: Any, where: str = "cfg") -> Any:
    """``value`` (a config dataclass tree) as plain JSON types: dataclasses and mappings become
    objects, tuples lists, enums their value; a type with no JSON form fails naming its key."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: canonical(getattr(value, f.name), f"{where}.{f.name}") for f in dataclasses.fields(value)}
    if isinstance(value, enum.Enum):
        return canonical(value.value, where)
    if isinstance(value, Mapping):
        return {str(k): canonical(v, f"{where}.{k}") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [canonical(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        # json writes floats with repr (shortest round-trip form); NaN and infinities as strings,
        # since they are no JSON numbers
        return value if math.isfinite(value) else repr(value)
    raise TypeError(f"config key {where!r} holds a {type(value).__name__} ({value!r}), which has no canonical "
                    "JSON form for the config hash; use numbers, strings, lists or config dataclasses")


def canonical_config(cfg: Any) -> dict[str, Any]:
    """The validated config as hashed: every group but ``paths`` and ``workers``."""
    return {f.name: canonical(getattr(cfg, f.name), f.name) for f in dataclasses.fields(cfg) if f.name not in NOT_DEPS}


def config_hash(cfg: Any) -> str:
    """SHA-256 (hex) of the canonical JSON (sorted keys, no spaces) of the config ``cfg`` (an
    :class:`~datlan.config.ExperimentConfig`) without ``paths`` and ``workers``.

    Two runs record the same hash exactly when every value the stage validated is the same:
    a stage that does not read ``dann`` has ``dann=None`` in its config, so editing conf/dann
    changes only the hashes of the stages that read it.
    """
    text = json.dumps(canonical_config(cfg), sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                      allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


# --------------------------------------------------------------------------------------------
# Code hash
# --------------------------------------------------------------------------------------------

def code_entries(stage: str, root: Path = ROOT) -> list[str]:
    """The code and conf entries of stage ``stage`` (``explore``): what
    :func:`stages.deps.stage_deps` lists for its dvc.yaml stage, and DVC hashes (the stage module,
    the ``stages/`` modules and ``datlan/`` package folders it imports, its conf files)."""
    if not (root / "stages" / f"{stage}.py").is_file():
        raise ValueError(f"stage {stage!r} has no module stages/{stage}.py under {root}: the code hash covers a "
                         "stage's module and what it imports; name the stage as its module is named")
    return list(stage_deps(f"stages.{stage}", root).entries)


def _skipped(name: str) -> bool:
    """A file or folder name that .dvcignore leaves out: byte code, numba's cache, temporaries."""
    return name in SKIPPED_DIRS or name.endswith(SKIPPED) or (name.startswith(".") and name.endswith(".tmp"))


def _walk(folder: Path, root: Path) -> Iterable[str]:
    """The files under ``folder`` (relative to ``root``, posix), without skipped names."""
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames[:] = [d for d in dirnames if not _skipped(d)]
        base = Path(dirpath).relative_to(root).as_posix()
        yield from (f"{base}/{f}" for f in filenames if not _skipped(f))


def code_files(entries: Iterable[str], root: Path = ROOT) -> list[str]:
    """The files of ``entries`` (files, or folders hashed file by file), relative to ``root``,
    sorted, without byte code, numba's cache and temporaries (.dvcignore's patterns)."""
    files: set[str] = set()
    for entry in entries:
        path = root / entry
        if path.is_file():
            files.add(Path(entry).as_posix())
        elif path.is_dir():
            files.update(_walk(path, root))
        else:
            raise FileNotFoundError(f"code dependency {entry} does not exist under {root}; "
                                    "run python -m stages.deps to see the stage's dependencies")
    return sorted(files)


def hash_files(files: Iterable[str], root: Path = ROOT) -> str:
    """SHA-256 (hex) over ``files`` in the given order: each file's relative path, a NUL byte and
    the SHA-256 of its bytes. Contents and names only, never times, so a fresh clone agrees."""
    digest = hashlib.sha256()
    for name in files:
        digest.update(name.encode("utf-8") + b"\0" + hashlib.sha256((root / name).read_bytes()).digest())
    return digest.hexdigest()


def code_hash(stage: str, root: Path = ROOT) -> str:
    """The content hash of stage ``stage``'s code and conf dependencies (:func:`code_entries`,
    :func:`code_files`, :func:`hash_files`); the upstream data folders are not part of it."""
    return hash_files(code_files(code_entries(stage, root), root), root)


# --------------------------------------------------------------------------------------------
# Versions
# --------------------------------------------------------------------------------------------

@functools.cache
def versions(packages: tuple[str, ...] = PACKAGES) -> dict[str, str]:
    """The installed version of each of ``packages`` (from its distribution's metadata, without
    importing it); ``"not installed"`` for a missing one."""
    out = {}
    for name in packages:
        try:
            out[name] = importlib_metadata.version(name)
        except importlib_metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


# --------------------------------------------------------------------------------------------
# What an artifact records
# --------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=64)
def _cached_code_hash(stage: str, root: str, stamp: tuple) -> str:
    return code_hash(stage, Path(root))


def _stamp(root: Path) -> tuple:
    """What changes when a code or conf file changes: (path, size, mtime) of every file under
    stages/, datlan/ and conf/. Keys the in-process cache only; the hash itself reads contents."""
    out = []
    for top in ("stages", "datlan", "conf"):
        for name in sorted(_walk(root / top, root)):
            st = os.stat(root / name)
            out.append((name, st.st_size, st.st_mtime_ns))
    return tuple(out)


def provenance(stage: str, cfg: Any, root: Path = ROOT) -> dict[str, Any]:
    """``{"config_hash", "code_hash", "versions"}`` of stage ``stage`` run with config ``cfg``.

    The code hash is computed once per process while no file under stages/, datlan/ and conf/
    changes (size and modification time): a stage writes many artifacts, and a Hydra multirun
    runs many items in one process. Nothing is cached on disk.
    """
    code = _cached_code_hash(stage, str(root), _stamp(root))
    return {"config_hash": config_hash(cfg), "code_hash": code, "versions": dict(versions())}


def metrics_json(text: str, facts: Mapping[str, Any]) -> str:
    """``reports/metrics.json`` text with a ``provenance`` entry of strings (``dvc metrics show``
    lists it beside the numbers): the config and code hash and one ``<package>_version`` each."""
    data = json.loads(text)
    data["provenance"] = {"config_hash": str(facts["config_hash"]), "code_hash": str(facts["code_hash"]),
                          **{f"{name}_version": str(v) for name, v in facts["versions"].items()}}
    return json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n"


# --------------------------------------------------------------------------------------------
# The commit: logs only
# --------------------------------------------------------------------------------------------

#: Bound at import: a test that stands in for ``subprocess.Popen`` (a fake ``dvc repro``) must not
#: catch these git calls.
_POPEN = subprocess.Popen


def _git(args: list[str], root: Path) -> str | None:
    """``git ARGS``'s output in ``root``, or ``None`` if git fails or is missing."""
    try:
        with _POPEN(["git", *args], cwd=root, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True) as child:
            out, _ = child.communicate(timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    return out if child.returncode == 0 else None


def git_state(root: Path | None = None) -> tuple[str | None, bool | None]:
    """``(commit, dirty)`` of the git checkout at ``root`` (the current folder by default): HEAD's
    hash, and whether a tracked file differs from it; ``(None, None)`` outside a git checkout
    (or without git)."""
    root = Path.cwd() if root is None else root
    head = _git(["rev-parse", "HEAD"], root)
    if head is None:
        return None, None
    status = _git(["status", "--porcelain", "--untracked-files=no"], root)
    return head.strip(), None if status is None else bool(status.strip())


def commit_line(root: Path | None = None) -> str:
    """The one line of a log that says which commit ran: ``commit 1a2b... (dirty: tracked files
    changed)``, ``commit 1a2b... (clean)``, or ``commit unknown (not a git checkout)``."""
    commit, dirty = git_state(root)
    if commit is None:
        return "commit unknown (not a git checkout)"
    flag = "unknown" if dirty is None else ("dirty: tracked files differ from the commit" if dirty else "clean")
    return f"commit {commit} ({flag})"


try:
    from hydra.experimental.callback import Callback as _Callback
except ImportError:  # pragma: no cover - Hydra is a dependency of the stages
    _Callback = object


class LogCommit(_Callback):
    """Hydra callback (conf/config.yaml, ``hydra.callbacks``): at the start of every job, after
    Hydra has set up the job's log, log :func:`commit_line` to ``logs/.../<stage>.log``."""

    def on_job_start(self, config: Any, **kwargs: Any) -> None:
        name = config.hydra.job.name if "hydra" in config else "stage"
        logging.getLogger(f"stages.{name}").info("provenance: %s", commit_line())
