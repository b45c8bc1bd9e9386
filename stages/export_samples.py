"""Stage 4, export_samples: the source and target samples x of a scenario (paper eq. 3-4, docs/method.md, DATL_AN).

    python -m stages.export_samples scenario=S3

Source samples are learn_source's (the states GSL visited while exploring, labelled with their
skill id). Target samples are the DATL_AN agents' phase :func:`datlan.agents.datlan.target_samples`
on explore's random episodes of the target: one sample per distinct visited state, every action
tried from it, with the samples phase's generator ``make_rng(seed, "samples", target env)``. The
DANN's seed is the first draw of ``make_rng(seed, "dann", scenario)``, recorded for train_dann
(:class:`datlan.agents.runner.PhaseRngs`). Both are shared by DATL_AN-MF and -TF.

Reads
    ``<paths.source>/<source env>/knowledge_seed_<seed>.safetensors``,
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
from stages._upstream import read_knowledge, read_transitions, samples_arrays, transitions_of

__all__ = ["run", "main", "samples_seed", "sample_rows"]


def sample_rows(domain: str, env_name: str, seed: int, samples: Samples, labels: np.ndarray | None) -> dict:
    """Columns of the ``samples`` table for one domain and seed."""
    n = len(samples)
    return {
        "domain": [domain] * n, "env": [env_name] * n, "seed": np.full(n, seed, dtype=np.int64),
        "index": np.arange(n, dtype=np.int64), "state": list(samples.states), "x": list(samples.x),
        "label": [None] * n if labels is None else labels.astype(np.int64).tolist(),
    }


def samples_seed(stage: Stage, seed: int, target, transitions) -> tuple:
    """One seed's ``samples`` rows (source, then target), target samples and DANN seed (a
    worker's item, :func:`stages._parallel.map_seeds`)."""
    scenario = stage.scenario
    knowledge = read_knowledge(stage, scenario.source.name, seed)
    samples = target_samples(target, transitions_of(transitions, seed), stage.cfg.agents.datlan_mf,
                             phase_rng(seed, SAMPLES_PHASE, target.name))
    dann_seed = draw_dann_seed(phase_rng(seed, DANN, scenario.name))
    parts = (sample_rows("source", scenario.source.name, seed, knowledge.samples, knowledge.labels),
             sample_rows("target", target.name, seed, samples, None))
    stage.log_run(scenario.name, "samples", seed, source=len(knowledge.labels), target=len(samples),
                  source_width=knowledge.samples.x.shape[1], target_width=samples.x.shape[1])
    return parts, samples_arrays(samples), dann_seed


def run(stage: Stage) -> None:
    scenario = stage.scenario
    target = make_env(scenario.target)
    transitions = read_transitions(stage, target.name)
    columns: dict[str, list] = {}
    dann_seeds, arrays = {}, {}
    for seed, (parts, samples, dann_seed) in zip(stage.seeds, map_seeds(stage, samples_seed, stage.seeds, target,
                                                                         transitions, what=scenario.name)):
        dann_seeds[str(seed)] = dann_seed
        arrays[seed] = samples
        for part in parts:
            for key, values in part.items():
                columns.setdefault(key, []).extend(values)
    with stage.output(f"{stage.cfg.paths.samples}/{scenario.name}") as out:
        write_table(out / SAMPLES, columns, "samples", metadata=stage.metadata(scenario=scenario.name, dann_seeds=dann_seeds))
        for seed, samples in arrays.items():
            save_model(out / seed_file("target_samples", seed), samples,
                       metadata=stage.metadata(scenario=scenario.name, seed=seed))


main = stage_main("export_samples", run, needs="scenario", reads=("agents",))

if __name__ == "__main__":
    main()
