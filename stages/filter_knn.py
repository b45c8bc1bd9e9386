"""Stage 6, filter_knn: the KNN filter and the inter-task mapping M of a scenario (docs/method.md, DATL_AN).

    python -m stages.filter_knn scenario=S3

In the DANN feature space, a target sample is kept when its nearest target neighbours agree
with its predicted skill; each kept sample maps to its nearest source sample of the same skill,
and each target action to the source action with the most similar effect. These are the library
calls a DATL_AN agent makes after its DANN (:func:`datlan.agents.datlan.transfer_inputs`);
learn_target gives the agents these kept samples and this mapping instead of recomputing them.

Reads
    ``<paths.samples>/<scenario>/samples.parquet``, ``<paths.dann>/<scenario>/predictions.parquet``,
    conf/knn/.
Writes ``<paths.knn>/<scenario>/``
    ``kept.parquet`` (schema ``kept_samples``: kept target samples, their source sample and
    action map).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from datlan.envs import make_env
from datlan.io import read_frame, write_table
from datlan.transfer.knn import keep_mask
from datlan.transfer.mapping import inter_task_mapping
from stages._common import KEPT, PREDICTIONS, SAMPLES, Stage, domain_arrays, stage_main
from stages._parallel import map_seeds

__all__ = ["run", "main", "filter_seed", "effects"]


def effects(x: np.ndarray, env) -> np.ndarray:
    """The per-action effects ``(s'_a - s, r_a)`` ``(N, A, d + 1)`` inside sample vectors ``x``.

    ``x = <s, then per action s'_a - s, r_a[, Q_a]>`` (:class:`datlan.transfer.samples.Samples`).
    """
    d, n_actions = env.state_dim, env.n_actions
    per_action = x[:, d:].reshape(len(x), n_actions, -1)  # (N, A, d + 1 [+ 1])
    return per_action[:, :, : d + 1]


def filter_seed(stage: Stage, seed: int, samples: pd.DataFrame, predictions: pd.DataFrame) -> pd.DataFrame:
    """One seed's ``kept_samples`` rows (a worker's item, :func:`stages._parallel.map_seeds`)."""
    scenario = stage.scenario
    source_env, target_env = make_env(scenario.source), make_env(scenario.target)
    source_x, source = domain_arrays(samples, seed, "source")
    target_x, _ = domain_arrays(samples, seed, "target")
    mine = predictions[predictions["seed"] == seed]
    src = mine[mine["domain"] == "source"].sort_values("index")
    tgt = mine[mine["domain"] == "target"].sort_values("index")
    z_source, z_target = np.stack(src["embedding"]), np.stack(tgt["embedding"])
    labels = tgt["predicted_skill"].to_numpy(dtype=np.int64)
    kept = keep_mask(z_target, labels, stage.cfg.knn)
    mapping = inter_task_mapping(z_target[kept], z_source, effects(target_x, target_env)[kept],
                                 effects(source_x, source_env), labels[kept],
                                 source["label"].to_numpy(dtype=np.int64))
    stage.log_run(scenario.name, "knn", seed, kept=int(kept.sum()), target=len(kept),
                  skills=len(np.unique(labels[kept])))
    return pd.DataFrame({
        "scenario": scenario.name, "seed": np.full(kept.sum(), seed, dtype=np.int64),
        "index": tgt["index"].to_numpy()[kept].astype(np.int64), "predicted_skill": labels[kept],
        "source_index": mapping.source_index, "distance": np.sqrt(mapping.sq_distance),
        "action_map": list(mapping.action_map.astype(np.int64)),
    })


def run(stage: Stage) -> None:
    scenario = stage.scenario
    samples = stage.read(read_frame, f"{stage.cfg.paths.samples}/{scenario.name}/{SAMPLES}",
                         "export_samples", schema="samples")
    predictions = stage.read(read_frame, f"{stage.cfg.paths.dann}/{scenario.name}/{PREDICTIONS}",
                             "train_dann", schema="dann_predictions")
    frames = map_seeds(stage, filter_seed, stage.seeds, samples, predictions, what=scenario.name)
    with stage.output(f"{stage.cfg.paths.knn}/{scenario.name}") as out:
        write_table(out / KEPT, pd.concat(frames, ignore_index=True), "kept_samples",
                    metadata=stage.metadata(scenario=scenario.name))


main = stage_main("filter_knn", run, needs="scenario", reads=("knn",))

if __name__ == "__main__":
    main()
