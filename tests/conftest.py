"""Suite-wide pytest hooks."""

from __future__ import annotations

#: Test modules that start before all others. The smoke DAG end to end is the longest file by
#: far; `make test` runs pytest-xdist with `--dist loadfile --no-loadscope-reorder`, so it is the
#: first file handed out and one worker runs it while the other works through everything else
#: (by default xdist hands out files with many tests first, and this four-test file started
#: last, at about 390 s of a 951 s suite).
FIRST = ("tests/pipeline/test_repro.py",)


def pytest_collection_modifyitems(session, config, items):
    """Move the tests of :data:`FIRST` to the front, keeping every other test's order."""
    root = config.rootpath
    items.sort(key=lambda item: item.path.relative_to(root).as_posix() not in FIRST)
