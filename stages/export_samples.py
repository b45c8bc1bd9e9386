"""Stage 4, export_samples: the source and target samples x of a scenario (paper eq. 3-4, docs/method.md, DATL_AN).

    python -m stages.export_samples scenario=S3

Source samples are learn_source's (the states GSL visited while exploring, labelled with their
skill id). Target samples are the DATL_AN agents' phase :func:`datlan.agents.datlan.target_samples`
on explore's random episodes of the target: one sample per distinct visited state, every action
tried from it, with the samples phase's generator ``make_rng(seed, "samples", target env)``. The
DANN's seed is the first draw of ``make_rng(seed, "dann", scenario)``, recorded for train_dann
(:class:`datlan.agents.runner.PhaseRngs`). Both are shared by DATL_AN-MF and -TF.

A multi-source scenario (``scenario.extra_sources``) pools its sources' knowledge into one
source domain (docs/transfer.md, "Several sources"): every row keeps its own source env, its
label is the pooled skill id, and the table's metadata holds ``pooled_sources`` (seed -> per
source its env, first sample index, first pooled skill id and skill count).

Reads
    ``<paths.source>/<source env>/knowledge_seed_<seed>.safetensors`` (of every source),
    ``<paths.explore>/<target env>/transitions.parquet``, conf/agent/datlan_mf.yaml (samples).
Writes ``<paths.samples>/<scenario>/``
    ``samples.parquet`` (schema ``samples``; its metadata holds ``dann_seeds``, seed -> DANN seed),
    ``target_samples_seed_<seed>.safetensors`` (the target :class:`datlan.transfer.samples.Samples`
    whole: states, every action's next state, reward and termination; what learn_target's agents
    start from).
"""

from __future__ import annotations

import numpy as np

from datlan.agents.datlan import draw_dann_seed, target_samples
from datlan.agents.runner import DANN, SAMPLES as SAMPLES_PHASE, phase_rng
from datlan.envs import make_env
from datlan.io import save_model, write_table
from datlan.transfer.samples import Samples
from stages._common import SAMPLES, Stage, seed_file, stage_main
from stages._parallel import map_seeds
from stages._upstream import read_source_knowledge, read_transitions, samples_arrays, transitions_of

__all__ = ["run", "main", "samples_seed", "sample_rows", "pooled_sources"]


def sample_rows(domain: str, env_name: str | list[str], seed: int, samples: Samples, labels: np.ndarray | None) -> dict:
    """Columns of the ``samples`` table for one domain and seed (``env_name``: the env of every
    row, or one env name per row for a pooled source domain)."""
    n = len(samples)
    return {
        "domain": [domain] * n, "env": [env_name] * n if isinstance(env_name, str) else list(env_name),
        "seed": np.full(n, seed, dtype=np.int64),
        "index": np.arange(n, dtype=np.int64), "state": list(samples.states), "x": list(samples.x),
        "label": [None] * n if labels is None else labels.astype(np.int64).tolist(),
    }


def samples_seed(stage: Stage, seed: int, target, transitions) -> tuple:
    """One seed's ``samples`` rows (source, then target), target samples and DANN seed (a
    worker's item, :func:`stages._parallel.map_seeds`)."""
    scenario = stage.scenario
    sources, pooling = scenario.source.name, None
    if scenario.extra_sources:  # a pooled source domain: each row's own source env, the offsets in the metadata
        knowledge, sources, pooling = pooled_sources(stage, seed)
    else:                       # the paper's scenarios: one source, exactly as before
        knowledge = read_source_knowledge(stage, seed)
    samples = target_samples(target, transitions_of(transitions, seed), stage.cfg.agents.datlan_mf,
                             phase_rng(seed, SAMPLES_PHASE, target.name))
    dann_seed = draw_dann_seed(phase_rng(seed, DANN, scenario.name))
    parts = (sample_rows("source", sources, seed, knowledge.samples, knowledge.labels),
             sample_rows("target", target.name, seed, samples, None))
    stage.log_run(scenario.name, "samples", seed, source=len(knowledge.labels), target=len(samples),
                  source_width=knowledge.samples.x.shape[1], target_width=samples.x.shape[1])
    return parts, samples_arrays(samples), dann_seed, pooling


def pooled_sources(stage: Stage, seed: int) -> tuple:
    """A multi-source scenario's seed ``seed``: ``(pooled knowledge, the source env of every
    pooled source sample, per source in pool order its env, first sample index, first pooled
    skill id and skill count)`` (:func:`datlan.agents.pooled.pool_knowledge`, the same pool as
    :func:`stages._upstream.read_source_knowledge`)."""
    from datlan.agents.pooled import pool_knowledge, region_offsets, sample_offsets
    from stages._upstream import read_knowledge

    names = [s.name for s in stage.scenario.sources]
    each = [read_knowledge(stage, name, seed) for name in names]
    rows = [name for name, k in zip(names, each) for _ in range(len(k.labels))]
    offsets = [{"env": name, "first_sample": int(first), "first_skill": int(skill), "n_skills": k.n_regions}
               for name, k, first, skill in zip(names, each, sample_offsets(each), region_offsets(each))]
    return pool_knowledge(each, names), rows, offsets


def run(stage: Stage) -> None:
    scenario = stage.scenario
    target = make_env(scenario.target)
    transitions = read_transitions(stage, target.name)
    columns: dict[str, list] = {}
    dann_seeds, arrays, pooled = {}, {}, {}
    for seed, (parts, samples, dann_seed, pooling) in zip(stage.seeds, map_seeds(
            stage, samples_seed, stage.seeds, target, transitions, what=scenario.name)):
        dann_seeds[str(seed)] = dann_seed
        arrays[seed] = samples
        if pooling is not None:
            pooled[str(seed)] = pooling
        for part in parts:
            for key, values in part.items():
                columns.setdefault(key, []).extend(values)
    with stage.output(f"{stage.cfg.paths.samples}/{scenario.name}") as out:
        facts = {"pooled_sources": pooled} if pooled else {}  # multi-source only: the paper's metadata is unchanged
        write_table(out / SAMPLES, columns, "samples",
                    metadata=stage.metadata(scenario=scenario.name, dann_seeds=dann_seeds, **facts))
        for seed, samples in arrays.items():
            save_model(out / seed_file("target_samples", seed), samples,
                       metadata=stage.metadata(scenario=scenario.name, seed=seed))


main = stage_main("export_samples", run, needs="scenario", reads=("agents",))

if __name__ == "__main__":
    main()
