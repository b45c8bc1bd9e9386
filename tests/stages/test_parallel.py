"""stages/_parallel.py: seeds in worker processes give the bytes of a serial run.

The chain of S5 (game1 -> game2) on the smoke profile runs with 1 and with 2 workers, in two
folders; every file of every stage's output must be byte-identical. The unit tests check the
order of results and log lines, and that a failing or dying worker stops the stage with an
error naming the seed.
"""

from __future__ import annotations

import hashlib
import logging
import os
import types
from pathlib import Path

import pytest

from datlan.config import WorkersConfig
from datlan.io import MissingArtifactError
from stages import (
    explore,
    export_samples,
    extract_skills,
    filter_knn,
    learn_baselines,
    learn_source,
    learn_target,
    train_dann,
)
from stages._common import Stage, compose, progress
from stages._parallel import SeedError, cores_available, map_seeds, n_workers

#: (module, reads, choice) in pipeline order for S5 = game1 -> game2: every stage that uses map_seeds.
CHAIN = [
    (explore, ("agents.gsl",), "env=game1"),
    (explore, ("agents.gsl",), "env=game2"),
    (extract_skills, ("agents.gsl",), "env=game1"),
    (extract_skills, ("agents.gsl",), "env=game2"),
    (learn_source, ("agents.gsl", "agents.datlan_mf"), "env=game1"),
    (export_samples, ("agents",), "scenario=S5"),
    (train_dann, ("dann",), "scenario=S5"),
    (filter_knn, ("knn",), "scenario=S5"),
    (learn_baselines, ("agents.sarsa", "agents.gsl", "agents.scl"), "env=game2"),
    (learn_target, ("agents", "dann", "knn"), "scenario=S5"),
]


def _digests(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def _run_chain(folder: Path, workers: int, monkeypatch) -> dict[str, str]:
    monkeypatch.chdir(folder)
    for module, reads, choice in CHAIN:
        name = module.__name__.rsplit(".", 1)[1]
        cfg = compose([choice, "profile=smoke", f"workers.n_workers={workers}"], reads=reads)
        assert cfg.workers.n_workers == workers
        module.run(Stage(name=name, cfg=cfg, log=logging.getLogger(f"stages.{name}")))
    return _digests(folder / "data")


@pytest.mark.slow
def test_one_and_two_workers_write_the_same_bytes(tmp_path, monkeypatch):
    assert compose(["profile=smoke"], reads=()).profile.n_seeds >= 2  # else 2 workers would not both work
    (tmp_path / "one").mkdir()
    (tmp_path / "two").mkdir()
    one = _run_chain(tmp_path / "one", 1, monkeypatch)
    two = _run_chain(tmp_path / "two", 2, monkeypatch)
    stages = {path.split("/")[0] for path in one}
    assert stages == {"explore", "skills", "source", "samples", "dann", "knn", "baselines", "target"}
    assert len(one) > 30
    assert two == one


# ------------------------------------------------------------------------------------------
# map_seeds on a stand-in stage
# ------------------------------------------------------------------------------------------


class _Toy:
    """What map_seeds uses of a Stage: name, cfg.workers, log, progress (picklable, for spawn)."""

    def __init__(self, n: int | None, method: str) -> None:
        self.name = "toy"
        self.cfg = types.SimpleNamespace(workers=WorkersConfig(n_workers=n, start_method=method))
        self.log = logging.getLogger("stages.toy")

    def progress(self, items, what, total=None):
        return progress(items, what, total)


def _toy(n: int | None, method: str = "fork") -> _Toy:
    return _Toy(n, method)


def square_and_log(stage, seed: int, offset: int) -> tuple[int, int]:
    stage.log.info("toy seed=%d", seed)
    return seed, seed * seed + offset


def fail_on_three(stage, seed: int) -> int:
    if seed == 3:
        raise ValueError("bad seed three")
    return seed


def missing_on_one(stage, seed: int) -> int:
    if seed == 1:
        raise MissingArtifactError(Path(f"data/x/seed_{seed}.safetensors"), "does not exist", "learn_source")
    return seed


def die_on_two(stage, seed: int) -> int:
    if seed == 2:
        os._exit(3)  # a worker killed from outside looks the same to the pool
    return seed


def worker_pid(stage, seed: int) -> int:
    return os.getpid()


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_results_and_log_lines_come_in_item_order(method, caplog):
    seeds = [5, 1, 4, 2, 3]
    expected = [(s, s * s + 7) for s in seeds]
    with caplog.at_level(logging.INFO, logger="stages.toy"):
        assert map_seeds(_toy(2, method), square_and_log, seeds, 7) == expected
    assert [r.getMessage() for r in caplog.records if r.name == "stages.toy"] == [f"toy seed={s}" for s in seeds]
    assert map_seeds(_toy(1), square_and_log, seeds, 7) == expected


def test_two_workers_are_other_processes_and_one_is_this_one():
    assert set(map_seeds(_toy(1), worker_pid, [0, 1, 2])) == {os.getpid()}
    pids = set(map_seeds(_toy(2), worker_pid, [0, 1, 2, 3]))
    assert os.getpid() not in pids and 1 <= len(pids) <= 2


def test_a_failing_seed_is_named():
    with pytest.raises(SeedError, match=r"toy: seed 3 failed in a worker process:(.|\n)*ValueError: bad seed three"):
        map_seeds(_toy(2), fail_on_three, [1, 2, 3, 4])


def test_a_missing_artifact_in_a_worker_is_raised_as_it_is():
    with pytest.raises(MissingArtifactError, match=r"seed_1.safetensors: does not exist.*'learn_source'"):
        map_seeds(_toy(2), missing_on_one, [0, 1, 2])


def test_a_dying_worker_fails_naming_a_seed_instead_of_hanging():
    with pytest.raises(SeedError, match=r"toy: a worker process died while the stage ran seed \d"):
        map_seeds(_toy(2), die_on_two, [0, 1, 2, 3])


def test_the_worker_count():
    assert n_workers(None, 100) == cores_available() >= 1
    assert n_workers(4, 3) == 3
    assert n_workers(2, 1) == 1
    assert n_workers(1, 30) == 1
    with pytest.raises(ValueError, match="n_workers must be >= 1 or None.*got 0"):
        n_workers(0, 3)


def test_the_worker_count_is_a_config_value_outside_the_artifacts(monkeypatch):
    assert compose(["profile=smoke"], reads=()).workers == WorkersConfig()
    monkeypatch.setenv("DATLAN_WORKERS", "3")
    assert compose(["profile=smoke"], reads=()).workers.n_workers == 3
    with pytest.raises(Exception, match="workers.n_workers.*must be >= 1"):
        compose(["profile=smoke", "workers.n_workers=0"], reads=())
    dvc = (Path(__file__).resolve().parents[2] / "dvc.yaml").read_text()
    assert "workers" not in dvc.replace("_parallel.py", "")  # neither a command's argument nor a dependency
