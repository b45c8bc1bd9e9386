"""What every stage shares: compose and validate the config, seeds, progress, logs, artifacts.

A stage module defines ``run(stage: Stage) -> None`` and ends with
``main = stage_main("explore", run, needs="env", reads=("agents.gsl",))``. :func:`stage_main` returns the Hydra app:

1. command-line keys are checked against the structured config before Hydra composes
   (:func:`datlan.config.check_override_keys`), so a misspelt key fails with the allowed ones;
2. Hydra composes ``conf/config.yaml`` with the overrides (an unknown scenario fails there,
   listing the available ones);
3. the composed config is validated into :class:`datlan.config.ExperimentConfig` before any
   work starts;
4. ``run`` gets a :class:`Stage`: the validated config, the environment or scenario it works on,
   its seeds, a logger, and helpers to read upstream artifacts (a missing or corrupt file fails
   naming the file and the stage that makes it) and to write this stage's output folder as a
   whole (a stage killed halfway leaves no partial output).

Hydra's run and sweep folders are under the git-ignored ``logs/`` (``conf/config.yaml``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import shutil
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

from datlan.config import ConfigError, ExperimentConfig, check_override_keys, validate_experiment
from datlan.io.errors import ArtifactError, CorruptArtifactError, MissingArtifactError
from datlan.rng import make_rng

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
    "EXPLORER",
    "learn_record",
    "GROUPS",
    "Stage",
    "available",
    "compose",
    "progress",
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

#: Generator name of the random exploration episodes, shared by every agent that starts with them
#: (GSL, DATL_AN-MF, DATL_AN-TF): with ``make_rng(seed, EXPLORER, env)`` they all see the explore
#: stage's episodes (common random numbers), so the per-scenario transfer stages (samples, DANN,
#: KNN) serve both DATL_AN agents, and GSL and DATL_AN differ only by the transfer.
EXPLORER = "explore"

# File names inside the stages' output folders, each named once, here (the folders are in
# conf/paths/); stage modules import them from here so that reading another stage's output does
# not import that stage's libraries.
TRANSITIONS = "transitions.parquet"   # explore: every random transition
TRAJECTORIES = "trajectories.mcap"    # explore: one message per random episode
SKILL_IDS = "skill_ids.parquet"       # extract_skills: the region of every graph node
SAMPLES = "samples.parquet"           # export_samples: source and target samples x
PREDICTIONS = "predictions.parquet"   # train_dann: skill probabilities and embeddings
TRAINING = "training.mcap"            # train_dann: one message per checkpoint
KEPT = "kept.parquet"                 # filter_knn: kept target samples and the mapping
METRICS = "metrics.parquet"           # compute_metrics: SPEC 8 per agent and seed
CURVES = "curves.parquet"             # learning stages: one row per agent, seed and episode
EVALUATION = "evaluation.parquet"     # learning stages: one row per greedy evaluation episode
EVALUATION_LOG = "evaluation.mcap"    # learning stages: replayable evaluation trajectories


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


def to_experiment(cfg: DictConfig, reads: Collection[str] | None = None) -> ExperimentConfig:
    """Validate a composed Hydra config (without its ``hydra`` node) into the structured tree.

    ``reads``: the groups to validate (:func:`datlan.config.validate_experiment`); all by default.
    """
    data = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
    data.pop("hydra", None)
    return validate_experiment(data, reads)


def compose(overrides: Sequence[str] = (), reads: Collection[str] | None = None) -> ExperimentConfig:
    """Compose ``conf/config.yaml`` with ``overrides`` and validate it, as a stage would.

    For tests, notebooks, ``stages.repro`` (which validates every scenario before any work) and
    stages that need another scenario's config (report); inside a running Hydra app it reuses
    the app's config search path.
    """
    _check_keys(overrides)
    if GlobalHydra.instance().is_initialized():
        return to_experiment(hydra_compose(config_name="config", overrides=list(overrides)), reads)
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = hydra_compose(config_name="config", overrides=list(overrides))
    return to_experiment(cfg, reads)


def _check_keys(overrides: Sequence[str]) -> None:
    """Refuse unknown plain keys in ``key=value`` overrides before Hydra composes."""
    parsed = OverridesParser.create().parse_overrides([o for o in overrides if "=" in o])
    keys = []
    for o in parsed:
        key = o.key_or_group
        top = key.split(".")[0].split("/")[0]
        if o.is_add() or o.is_delete() or top == "hydra" or (top in GROUPS and ("." not in key or "/" in key)):
            continue  # Hydra's own settings and group choices are Hydra's to check; added keys fail in validate()
        keys.append(key)
    check_override_keys(ExperimentConfig, keys)


def progress(iterable: Iterable[T], desc: str, total: int | None = None) -> Iterable[T]:
    """``iterable`` with a progress bar on a terminal, silent otherwise (logs, DVC, CI)."""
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

    @property
    def seeds(self) -> tuple[int, ...]:
        """The root seeds of the profile."""
        return self.cfg.profile.seeds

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
        """What every artifact of this stage records about its run: profile, seeds, ``facts``."""
        return {"stage": self.name, "profile": self.cfg.profile.name, "seeds": list(self.seeds), **facts}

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
            The DVC stage that writes it (``explore@env1``).
        **kwargs
            Passed to ``reader``.
        """
        path = Path(path)
        if not path.exists():
            raise MissingArtifactError(path, "does not exist", producer)
        try:
            return reader(path, **kwargs, producer=producer)
        except ArtifactError:
            raise
        except (OSError, ValueError, EOFError) as err:  # a decoder failing its own way
            raise CorruptArtifactError(path, f"cannot be read ({type(err).__name__}: {err})", producer) from err

    @contextlib.contextmanager
    def output(self, path: str | os.PathLike) -> Iterator[Path]:
        """A fresh folder to write this stage's outputs into; it becomes ``path`` on success.

        The files are written (through :mod:`datlan.io`) into a hidden sibling folder, which
        replaces ``path`` only when the block ends without error; if the stage fails or is
        killed, ``path`` keeps its previous content (or stays absent) and no stale file from an
        earlier run survives a rerun.
        """
        final = Path(path)
        final.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=final.parent, prefix=f".{final.name}.", suffix=".tmp"))
        try:
            yield tmp
            os.chmod(tmp, 0o755)
            old = None
            if final.exists():
                old = final.with_name(f".{final.name}.old.tmp")
                shutil.rmtree(old, ignore_errors=True)
                os.replace(final, old)
            os.replace(tmp, final)
            if old is not None:
                shutil.rmtree(old)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise


def learn_record(agent: Any, env: Any, seed: int, n_episodes: int) -> LearningRecord:
    """``agent`` learns ``env`` with the shared exploration generator, then is evaluated.

    As :func:`datlan.agents.runner.run_seeds`, except that learning draws from
    ``make_rng(seed, EXPLORER, env.name)`` (see :data:`EXPLORER`); evaluation keeps the
    runner's ``make_rng(seed, agent.name, env.name, "eval")``.
    """
    from datlan.agents.runner import LearningRecord

    curve = agent.learn(env, n_episodes, make_rng(seed, EXPLORER, env.name))
    evaluation = agent.evaluate(env, make_rng(seed, agent.name, env.name, "eval"))
    return LearningRecord(agent.name, env.name, int(seed), curve, evaluation)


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
        Seeds whose evaluation trajectories go to the MCAP replay log.
    """
    from datlan.agents.runner import learning_table
    from datlan.io import McapWriter, write_table

    write_table(out / CURVES, learning_table(records, scenario), "learning_curves", metadata=metadata)
    write_table(out / EVALUATION, evaluation_table(records, scenario), "evaluation_episodes", metadata=metadata)
    with McapWriter(out / EVALUATION_LOG, metadata=metadata) as log:
        for rec in (r for r in records if r.seed in replay_seeds):
            for start, trajectory in enumerate(rec.evaluation.trajectories):
                log.write(f"/evaluation/{rec.agent}/seed_{rec.seed}", "evaluation_episode", {
                    "scenario": scenario, "env": rec.env, "agent": rec.agent, "seed": rec.seed, "start": start,
                    "states": trajectory.states, "actions": trajectory.actions, "rewards": trajectory.rewards,
                    "return": trajectory.ret, "steps": trajectory.steps,
                }, index=start)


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

    @hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
    def task(cfg: DictConfig) -> None:
        try:
            experiment = to_experiment(cfg, reads)
            _require(needs, experiment, name)
        except ConfigError as err:  # a config mistake needs its message, not a traceback
            raise SystemExit(f"Error: {err}") from None
        overrides = tuple(HydraConfig.get().overrides.task)
        try:
            run(Stage(name=name, cfg=experiment, log=logging.getLogger(f"stages.{name}"), overrides=overrides))
        except ArtifactError as err:  # names the file and the stage that makes it; no traceback needed
            raise SystemExit(f"Error: {err}") from None

    def main() -> None:
        args = sys.argv[1:]
        try:
            _check_keys([a for a in args if not a.startswith("-")])
        except ConfigError as err:
            sys.exit(f"Error: {err}")
        if not any(a.startswith("hydra.job.name=") for a in args):
            sys.argv.append(f"hydra.job.name={name}")
        with _without_mode_probe(args):
            task()

    return main


def _sets_hydra_mode(args: Sequence[str]) -> bool:
    """Whether a command line sets ``hydra.mode`` (``hydra.mode=MULTIRUN``, ``+hydra.mode=...``)."""
    return any(a.split("=", 1)[0].lstrip("+~") == "hydra.mode" for a in args if "=" in a)


@contextlib.contextmanager
def _without_mode_probe(args: Sequence[str]) -> Iterator[None]:
    """Skip Hydra's mode probe, a whole extra composition of ``conf/`` (~0.5 s per stage start).

    Before running the app, Hydra 1.3 composes the config once only to read ``hydra.mode``
    (``Hydra.get_mode``), then composes it again for the run. ``conf/`` never sets
    ``hydra.mode`` (``tests/pipeline/test_startup.py`` checks), so the probe can only find it on
    the command line; without it there, the probe's answer is ``None``, and Hydra picks the mode
    from ``-m``/``--multirun`` as it would anyway. With ``hydra.mode=...`` on the command line,
    or a Hydra without this method, nothing is changed.
    """
    from hydra._internal.hydra import Hydra

    probe = getattr(Hydra, "get_mode", None)
    if probe is None or _sets_hydra_mode(args):
        yield
        return
    Hydra.get_mode = lambda self, config_name, overrides: None
    try:
        yield
    finally:
        Hydra.get_mode = probe
