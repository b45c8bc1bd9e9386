"""Stage 7b, learn_target: DATL_AN-MF and DATL_AN-TF learn a scenario's target (docs/method.md, DATL_AN).

    python -m stages.learn_target scenario=S3

Each agent starts from the phases' artifacts (:meth:`datlan.agents.datlan.DatlanAgent.learn_from`):
learn_source's source knowledge, explore's random episodes of the target, export_samples'
target samples, and train_dann's skill ids with filter_knn's kept samples and mapping for its
seed (:class:`datlan.agents.datlan.TransferInputs`). It admits skills by its fitness (matching
for MF, trajectory for TF), sets the options by Algorithm 1, lets them gestate and learns the
rest of the episodes with its own learning generator ``make_rng(seed, agent, env, "learn")``.
The one-call library path, ``DatlanAgent.learn(env, n, PhaseRngs.of(seed, agent, env, scenario))``,
which trains its own DANN, gives the same result. The stage checks that filter_knn's rows are
train_dann's samples (one table's indices and skill ids against the other's).

Reads
    ``<paths.source>/<source env>/knowledge_seed_<seed>.safetensors`` (of every source of a
    multi-source scenario, pooled: docs/transfer.md, "Several sources"),
    ``<paths.explore>/<target env>/transitions.parquet``,
    ``<paths.samples>/<scenario>/samples.parquet`` (the DANN seeds in its metadata) and
    ``target_samples_seed_<seed>.safetensors``,
    ``<paths.dann>/<scenario>/predictions.parquet``, ``<paths.knn>/<scenario>/kept.parquet``,
    conf/agent/datlan_mf.yaml, datlan_tf.yaml.
Writes ``<paths.target>/<scenario>/``
    ``<agent>_seed_<seed>.safetensors`` (learned arrays and the transfer's results: fitness,
    admissible skills, transferred options), ``curves.parquet``, ``evaluation.parquet``,
    ``evaluation.mcap``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from datlan.agents.datlan import DatlanAgent, TransferInputs
from datlan.agents.runner import PhaseRngs
from datlan.config import TRANSFER_AGENTS
from datlan.envs import make_env
from datlan.io import read_frame, read_metadata, save_model
from datlan.transfer.mapping import InterTaskMapping
from stages._common import KEPT, PREDICTIONS, SAMPLES, Stage, record_summary, seed_file, stage_main
from stages._parallel import map_seeds
from stages._upstream import learn_record, read_source_knowledge, read_target_samples, read_transitions, transitions_of

__all__ = ["run", "main", "transfer_inputs", "learn_transfer"]


def transfer_inputs(predictions: pd.DataFrame, kept: pd.DataFrame, seed: int, dann_seed: int,
                    where: str) -> TransferInputs:
    """train_dann's skill ids and filter_knn's kept samples and mapping of seed ``seed``.

    The mapping's squared distances are filter_knn's ``distance`` column squared (the agent
    only records them).
    """
    labels = predictions[(predictions["seed"] == seed) & (predictions["domain"] == "target")].sort_values("index")
    rows = kept[kept["seed"] == seed].sort_values("index")
    target_labels = labels["predicted_skill"].to_numpy(dtype=np.int64, copy=True)  # (N_T,), saved with the agent
    index = rows["index"].to_numpy(dtype=np.int64)                        # (n_kept,)
    if not np.array_equal(labels["index"].to_numpy(), np.arange(len(labels))) or not np.isin(index, labels["index"]).all():
        raise RuntimeError(f"{where} seed {seed}: train_dann's and filter_knn's sample indices do not match")
    if not np.array_equal(rows["predicted_skill"].to_numpy(dtype=np.int64), target_labels[index]):
        raise RuntimeError(f"{where} seed {seed}: filter_knn's skill ids differ from train_dann's")
    mask = np.zeros(len(target_labels), dtype=bool)
    mask[index] = True
    mapping = InterTaskMapping(source_index=rows["source_index"].to_numpy(dtype=np.int64, copy=True),
                               sq_distance=rows["distance"].to_numpy(dtype=np.float64) ** 2,
                               action_map=np.stack(rows["action_map"].to_numpy()).astype(np.int64))  # (n_kept, A)
    return TransferInputs(int(dann_seed), target_labels, mask, mapping)


def learn_transfer(stage: Stage, run: tuple[str, int], env, transitions: pd.DataFrame, predictions: pd.DataFrame,
                   kept: pd.DataFrame, dann_seeds: dict) -> tuple:
    """``(learning record, learned arrays)`` of one ``(agent, seed)`` run (a worker's item,
    :func:`stages._parallel.map_seeds`)."""
    name, seed = run
    scenario = stage.scenario
    knowledge = read_source_knowledge(stage, seed)  # pooled over the sources of a multi-source scenario
    transfer = transfer_inputs(predictions, kept, seed, dann_seeds[str(seed)], scenario.name)
    agent = DatlanAgent(getattr(stage.cfg.agents, name), knowledge, name=name)
    curve = agent.learn_from(env, transitions_of(transitions, seed), read_target_samples(stage, scenario.name, seed),
                             transfer, stage.cfg.profile.n_episodes, PhaseRngs.of(seed, name, env.name).learn)
    record = learn_record(agent, env, seed, curve)
    t = agent.transfer_
    stage.log_run(scenario.name, name, seed, admissible=int(t.admissible.sum()),
                  options=len(t.source_option), **record_summary(record))
    return record, agent.arrays()


def run(stage: Stage) -> None:
    scenario = stage.scenario
    env = make_env(scenario.target)
    samples = f"{stage.cfg.paths.samples}/{scenario.name}/{SAMPLES}"
    dann_seeds = stage.read(read_metadata, samples, "export_samples")["dann_seeds"]
    transitions = read_transitions(stage, env.name)
    predictions = stage.read(read_frame, f"{stage.cfg.paths.dann}/{scenario.name}/{PREDICTIONS}",
                             "train_dann", schema="dann_predictions")
    kept = stage.read(read_frame, f"{stage.cfg.paths.knn}/{scenario.name}/{KEPT}",
                      "filter_knn", schema="kept_samples")
    agents = [a for a in TRANSFER_AGENTS if a in scenario.agents]
    runs = [(name, seed) for seed in stage.seeds for name in agents]
    learned = map_seeds(stage, learn_transfer, runs, env, transitions, predictions, kept, dann_seeds,
                        what=scenario.name)
    records = [record for record, _ in learned]
    models = {seed_file(name, seed): arrays for (name, seed), (_, arrays) in zip(runs, learned)}
    with stage.output(f"{stage.cfg.paths.target}/{scenario.name}") as out:
        for file, arrays in models.items():
            save_model(out / file, arrays, metadata=stage.metadata(scenario=scenario.name))
        stage.write_records(out, records, scenario.name, env=env.name)


main = stage_main("learn_target", run, needs="scenario", reads=("agents",))

if __name__ == "__main__":
    main()
