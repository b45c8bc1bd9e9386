"""A fresh copy of the repository for the end-to-end tests: its tracked files, and numba's cache.

The copy is what a new clone holds (``git ls-files``), so a file that exists only in the
working tree cannot make the end-to-end run pass. :func:`copy_numba_cache` adds the kernels
already compiled in the working tree, without which the copy would compile each of them
again (docs/developing.md, "Suite time").
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

__all__ = ["copy_tracked", "copy_numba_cache"]


def copy_tracked(source: Path, dest: Path) -> list[Path]:
    """Copy the files git tracks in ``source`` (their working-tree content) into ``dest``.

    Modification times are kept (:func:`shutil.copy2`). Returns the copied paths, relative.
    """
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=source, capture_output=True, check=True).stdout
    copied = []
    for name in filter(None, listed.decode().split("\0")):
        path = source / name
        if path.is_file():  # a tracked file deleted in the working tree is not copied
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, dest / name)
            copied.append(Path(name))
    return copied


def copy_numba_cache(source: Path, dest: Path) -> list[Path]:
    """Give ``dest`` the kernels numba compiled in ``source``: its on-disk cache of ``datlan/``.

    A fresh copy would otherwise compile every kernel again (about 130 s of CPU on the smoke
    DAG). Reusing them is sound because numba uses a cache entry only when the SHA-256 of the
    kernel's own source file equals the one in the entry's index (the copy's files are byte
    copies of ``source``'s), and recompiles otherwise. What numba does not check is a
    kernel's callees in other files: an entry compiled before some ``datlan/`` file last
    changed may hold an older callee, so only the data files (``*.nbc``) written after every
    source file are copied; an index entry whose data file is missing is simply compiled
    again (``numba.core.caching.IndexDataCacheFile.load``).

    Returns
    -------
    list of Path
        The copied files, relative to ``source``.
    """
    package = source / "datlan"
    newest_source = max(p.stat().st_mtime for p in package.rglob("*.py"))
    copied = []
    for path in sorted(package.rglob("__pycache__/*.nb[ic]")):
        if path.suffix == ".nbc" and path.stat().st_mtime <= newest_source:
            continue
        target = dest / path.relative_to(source)
        if target.parent.parent.is_dir():  # the module's package is tracked (copied)
            target.parent.mkdir(exist_ok=True)
            shutil.copy2(path, target)
            copied.append(path.relative_to(source))
    return copied
