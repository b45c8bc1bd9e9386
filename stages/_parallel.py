"""The seeds of a stage in parallel worker processes, gathered in seed order.

    results = map_seeds(stage, learn_one, stage.seeds, env, skill_ids)

is ``[learn_one(stage, seed, env, skill_ids) for seed in stage.seeds]``, computed by
``stage.cfg.workers.n_workers`` processes (``conf/workers/``; default: the cores available).
Every seed of every stage draws from its own generators (``make_rng(seed, ...)``), so a seed's
result does not depend on which process computed it or in which order: the stage writes the
same bytes whatever the worker count (``tests/stages/test_parallel.py`` compares 1 and 2).

- **One worker** (or one item) runs the loop in the stage's own process, as before.
- **Start.** ``fork`` (the default) gives each worker the stage's imported modules, loaded
  numba kernels and the ``shared`` arguments without pickling them; ``spawn`` and
  ``forkserver`` import the stage again in each worker and pickle ``shared`` once per worker.
- **Threads.** Each worker runs torch with one thread (the DANN sets its own count anyway), so
  that two workers do not oversubscribe two cores.
- **Logs.** What a worker logs (the per-seed line of :meth:`Stage.log_run`) is sent back with
  its result and logged by the stage's process when that item's turn comes: the log lines
  appear in seed order, as in a serial run.
- **Failures.** An exception in a worker stops the stage with one :class:`SeedError` naming
  the stage and the item (seed) and carrying the worker's traceback; a worker that dies
  (killed, out of memory) fails the same way instead of hanging. A missing or stale upstream
  artifact (:class:`datlan.io.errors.ArtifactError`, which names the file and the stage that
  makes it) is raised as it is, as in a serial run.

``work`` must be a module-level function (spawn pickles it by name) and its result picklable.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import pickle
import sys
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any, TypeVar

from datlan.io.errors import ArtifactError

__all__ = ["SeedError", "cores_available", "n_workers", "map_seeds"]

T = TypeVar("T")
R = TypeVar("R")


class SeedError(RuntimeError):
    """One item (seed) of a stage failed in a worker process; the message names it."""


def cores_available() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def n_workers(requested: int | None, n_items: int) -> int:
    """The worker processes to start: ``requested`` (``None``: the cores available), at most one
    per item."""
    if requested is not None and requested < 1:
        raise ValueError(f"n_workers must be >= 1 or None (the cores available), got {requested}")
    return max(1, min(requested or cores_available(), n_items))


# What a worker process keeps between items (set by _start, in the worker only).
_WORK: dict[str, Any] = {}


class _Keep(logging.Handler):
    """Collects a worker's log records for the stage's process to log."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        record.msg, record.args = record.getMessage(), None  # plain text: it must pickle
        record.exc_info, record.exc_text = None, None
        self.records.append(record)


def _start(stage: Any, work: Callable, shared: tuple, level: int) -> None:
    """A worker's initializer: remember the work, log into a buffer, one torch thread."""
    root = logging.getLogger()
    for handler in list(root.handlers):  # inherited (fork) console and file handlers: the parent logs
        root.removeHandler(handler)
    keep = _Keep()
    root.addHandler(keep)
    root.setLevel(level)
    if "torch" in sys.modules:  # imported by the stage (train_dann); others never load it
        sys.modules["torch"].set_num_threads(1)
    _WORK.update(stage=stage, work=work, shared=shared, keep=keep)


def _call(item: Any) -> tuple[bool, Any, list[logging.LogRecord]]:
    """Run one item in a worker: ``(ok, result or traceback text, log records)``."""
    keep: _Keep = _WORK["keep"]
    keep.records = []
    try:
        return True, _WORK["work"](_WORK["stage"], item, *_WORK["shared"]), keep.records
    except BaseException as err:  # noqa: BLE001 - every failure goes back to the stage, named
        try:  # an artifact error (names the file and its stage) is re-raised as it is, if it travels
            sent = pickle.loads(pickle.dumps(err)) if isinstance(err, ArtifactError) else None
        except Exception:  # noqa: BLE001
            sent = None
        return False, (traceback.format_exc(), sent), keep.records


def _label(item: Any) -> str:
    if isinstance(item, tuple):
        return " ".join(f"seed {v}" if isinstance(v, int) else str(v) for v in item)
    return f"seed {item}" if isinstance(item, int) else str(item)


def map_seeds(stage: Any, work: Callable[..., R], items: Sequence[T], *shared: Any,
              what: str | None = None) -> list[R]:
    """``[work(stage, item, *shared) for item in items]``, on the stage's worker processes.

    Parameters
    ----------
    stage : stages._common.Stage
        Its ``cfg.workers`` says how many processes; its progress bar and logger are used.
    work : callable
        ``(stage, item, *shared) -> result``; a module-level function.
    items : sequence
        Seeds, or tuples holding one (``(agent, seed)``), in the order of the results.
    *shared
        Arguments every item needs (an environment, an upstream table).
    what : str, optional
        The progress bar's label (default: the stage's name only).

    Returns
    -------
    list
        The results, in the order of ``items``.

    Raises
    ------
    SeedError
        When an item fails in a worker, or a worker dies: names the stage and the item.
    """
    items = list(items)
    count = n_workers(stage.cfg.workers.n_workers, len(items))
    label = what or ""
    if count == 1:
        return [work(stage, item, *shared) for item in stage.progress(items, label, total=len(items))]
    context = multiprocessing.get_context(stage.cfg.workers.start_method)
    level = min(logging.getLogger().getEffectiveLevel(), stage.log.getEffectiveLevel())
    results: list[R] = []
    executor = ProcessPoolExecutor(count, mp_context=context, initializer=_start,
                                   initargs=(stage, work, shared, level))
    try:
        futures: list[Future] = [executor.submit(_call, item) for item in items]
        for item, future in zip(stage.progress(items, label, total=len(items)), futures):
            try:
                ok, value, records = future.result()
            except BrokenProcessPool as err:
                raise SeedError(f"{stage.name}: a worker process died while the stage ran {_label(item)} "
                                f"(killed, or out of memory?); rerun with workers.n_workers=1 to see it "
                                f"in the stage's own process") from err
            for record in records:
                logging.getLogger(record.name).handle(record)
            if not ok:
                text, error = value
                if error is not None:  # stage_main prints it as one line, as in a serial run
                    raise error
                raise SeedError(f"{stage.name}: {_label(item)} failed in a worker process:\n{text}")
            results.append(value)
    finally:
        executor.shutdown(wait=True, cancel_futures=True)
    return results

