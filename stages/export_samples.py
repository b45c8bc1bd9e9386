"""Stage 4, export_samples: the source and target samples x of a scenario (paper eq. 3-4, docs/method.md, DATL_AN).

    python -m stages.export_samples scenario=S3

Source samples are learn_source's (the states GSL visited while exploring, labelled with their
skill id). Target samples are built here exactly as a DATL_AN agent builds them at the end of
its random episodes: the explore stage's episodes (the same generator, checked), one sample per
distinct visited state, every action tried from it; the generator's next draw is the seed of
the agent's DANN, recorded for train_dann.

Reads
    ``<paths.source>/<source env>/knowledge_seed_<seed>.safetensors``,
    ``<paths.explore>/<target env>/transitions.parquet``, conf/agent/datlan_mf.yaml (samples).
Writes ``<paths.samples>/<scenario>/``
    ``samples.parquet`` (schema ``samples``; its metadata holds ``dann_seeds``, seed -> DANN seed).
"""

from __future__ import annotations

import numpy as np

from datlan.agents.datlan import SourceKnowledge
from datlan.agents.datlan import target_samples as datlan_target_samples
from datlan.envs import make_env
from datlan.io import load_model, read_frame, write_table
from datlan.rng import make_rng
from datlan.transfer.samples import Samples
from stages._common import EXPLORER, SAMPLES, TRANSITIONS, Stage, seed_file, stage_main
from stages._parallel import map_seeds

__all__ = ["run", "main", "samples_seed", "read_knowledge", "target_samples", "sample_rows"]


def read_knowledge(stage: Stage, seed: int) -> SourceKnowledge:
    """The source knowledge learn_source saved for seed ``seed`` of the scenario's source."""
    source = stage.scenario.source.name
    tensors, _ = stage.read(load_model, f"{stage.cfg.paths.source}/{source}/{seed_file('knowledge', seed)}",
                            "learn_source")
    return SourceKnowledge.from_arrays({k: v.numpy() for k, v in tensors.items()})


def target_samples(stage: Stage, env, seed: int, explored) -> tuple[Samples, int]:
    """The target samples of a DATL_AN agent's first episodes, and the seed of its DANN.

    :func:`datlan.agents.datlan.target_samples` with the agent's own generator; the random
    episodes must be explore's (``explored``, this seed's rows of its transitions).
    """
    tr, samples, dann_seed = datlan_target_samples(env, stage.cfg.agents.datlan_mf, make_rng(seed, EXPLORER, env.name))
    if not np.array_equal(tr.state, np.stack(explored["state"])):
        raise RuntimeError(f"{env.name} seed {seed}: the random episodes differ from what explore wrote for {env.name}")
    return samples, dann_seed


def sample_rows(domain: str, env_name: str, seed: int, samples: Samples, labels: np.ndarray | None) -> dict:
    """Columns of the ``samples`` table for one domain and seed."""
    n = len(samples)
    return {
        "domain": [domain] * n, "env": [env_name] * n, "seed": np.full(n, seed, dtype=np.int64),
        "index": np.arange(n, dtype=np.int64), "state": list(samples.states), "x": list(samples.x),
        "label": [None] * n if labels is None else labels.astype(np.int64).tolist(),
    }


def samples_seed(stage: Stage, seed: int, target, transitions) -> tuple[tuple[dict, dict], int]:
    """One seed's ``samples`` rows (source, then target) and DANN seed (a worker's item,
    :func:`stages._parallel.map_seeds`)."""
    scenario = stage.scenario
    knowledge = read_knowledge(stage, seed)
    samples, dann_seed = target_samples(stage, target, seed, transitions[transitions["seed"] == seed])
    parts = (sample_rows("source", scenario.source.name, seed, knowledge.samples, knowledge.labels),
             sample_rows("target", target.name, seed, samples, None))
    stage.log_run(scenario.name, "samples", seed, source=len(knowledge.labels), target=len(samples),
                  source_width=knowledge.samples.x.shape[1], target_width=samples.x.shape[1])
    return parts, dann_seed


def run(stage: Stage) -> None:
    scenario = stage.scenario
    target = make_env(scenario.target)
    transitions = stage.read(read_frame, f"{stage.cfg.paths.explore}/{target.name}/{TRANSITIONS}",
                             "explore", schema="exploration_transitions")
    columns: dict[str, list] = {}
    dann_seeds = {}
    for seed, (parts, dann_seed) in zip(stage.seeds, map_seeds(stage, samples_seed, stage.seeds, target, transitions,
                                                                what=scenario.name)):
        dann_seeds[str(seed)] = dann_seed
        for part in parts:
            for key, values in part.items():
                columns.setdefault(key, []).extend(values)
    with stage.output(f"{stage.cfg.paths.samples}/{scenario.name}") as out:
        write_table(out / SAMPLES, columns, "samples", metadata=stage.metadata(scenario=scenario.name, dann_seeds=dann_seeds))


main = stage_main("export_samples", run, needs="scenario", reads=("agents",))

if __name__ == "__main__":
    main()
