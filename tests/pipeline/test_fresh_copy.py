"""The end-to-end tests' fresh copy: tracked files only, and numba's cache only where it is fresh.

A hand-made package named ``datlan`` with one cached kernel ``f`` (in ``kernel.py``) calling
``g`` from another file (``callee.py``), compiled in a source tree, then copied.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fresh_copy import copy_numba_cache, copy_tracked

FILES = {
    "datlan/__init__.py": "",
    "datlan/callee.py": "from numba import njit\n\n\n@njit\ndef g(x):\n    return x + 1\n",
    "datlan/kernel.py": ("from numba import njit\n\nfrom datlan.callee import g\n\n\n"
                         "@njit(cache=True)\ndef f(x):\n    return g(x)\n"),
}


def _call_f(tree: Path) -> tuple[int, bool]:
    """``f(1)`` computed in ``tree``, and whether numba loaded it from the cache."""
    env = dict(os.environ, NUMBA_DEBUG_CACHE="1")
    env.pop("PYTHONPATH", None)
    done = subprocess.run([sys.executable, "-c", "from datlan.kernel import f; print(f(1))"], cwd=tree, env=env,
                          capture_output=True, text=True, check=True)
    return int(done.stdout.strip().splitlines()[-1]), "data loaded" in done.stdout


@pytest.fixture(scope="module")
def compiled(tmp_path_factory) -> Path:
    """The source tree, its kernel compiled (so its cache written) once."""
    tree = tmp_path_factory.mktemp("source")
    for name, text in FILES.items():
        (tree / name).parent.mkdir(parents=True, exist_ok=True)
        (tree / name).write_text(text)
    (tree / "untracked.txt").write_text("not in git\n")
    subprocess.run(["git", "init", "-q"], cwd=tree, check=True)
    subprocess.run(["git", "add", *FILES], cwd=tree, check=True)
    assert _call_f(tree) == (2, False)
    return tree


@pytest.fixture
def source(compiled, tmp_path) -> Path:
    """A private copy of the compiled source tree (git index and cache included, times kept)."""
    return Path(shutil.copytree(compiled, tmp_path / "source", symlinks=True))


def test_copy_tracked_copies_only_what_git_tracks(source, tmp_path):
    copied = copy_tracked(source, tmp_path / "copy")
    assert sorted(map(str, copied)) == sorted(FILES)
    assert not (tmp_path / "copy" / "untracked.txt").exists()
    assert not (tmp_path / "copy" / "datlan" / "__pycache__").exists()
    for name in FILES:
        assert (tmp_path / "copy" / name).stat().st_mtime == (source / name).stat().st_mtime


def test_a_fresh_cache_is_copied_and_used(source, tmp_path):
    copy = tmp_path / "copy"
    copy_tracked(source, copy)
    copied = copy_numba_cache(source, copy)
    assert {p.suffix for p in copied} == {".nbi", ".nbc"}
    assert all(p.parent == Path("datlan/__pycache__") for p in copied)
    assert _call_f(copy) == (2, True)


def test_a_cache_older_than_a_callee_is_compiled_again(source, tmp_path):
    # numba checks the stamp of f's own file only: a cache made before g changed would give 2.
    callee = source / "datlan" / "callee.py"
    callee.write_text(FILES["datlan/callee.py"].replace("x + 1", "x + 2"))
    later = max(p.stat().st_mtime for p in (source / "datlan" / "__pycache__").iterdir()) + 10
    os.utime(callee, (later, later))
    copy = tmp_path / "copy"
    copy_tracked(source, copy)
    copied = copy_numba_cache(source, copy)
    assert {p.suffix for p in copied} == {".nbi"}  # the index alone: its entry has no data file
    assert _call_f(copy) == (3, False)


def test_a_cache_of_an_untracked_package_is_not_copied(source, tmp_path):
    extra = source / "datlan" / "extra"
    (extra / "__pycache__").mkdir(parents=True)
    (extra / "__pycache__" / "h-1.py311.nbi").write_bytes(b"index")
    copy = tmp_path / "copy"
    copy_tracked(source, copy)
    assert all(p.parts[1] != "extra" for p in copy_numba_cache(source, copy))
    assert not (copy / "datlan" / "extra").exists()
