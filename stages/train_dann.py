"""Stage 5, train_dann: the domain-adversarial network of a scenario, one per seed (docs/method.md, DATL_AN).

    python -m stages.train_dann scenario=S3

Reads
    ``<paths.samples>/<scenario>/samples.parquet`` (and the DANN seeds in its metadata), conf/dann/.
Writes ``<paths.dann>/<scenario>/``
    ``predictions.parquet`` (schema ``dann_predictions``: skill probabilities and embedding of
    every source and target sample), ``model_seed_<seed>.safetensors`` (weights and the config
    that rebuilds them), ``training.mcap`` (one ``dann_epoch`` message per checkpoint, on topic
    ``/dann/<scenario>/seed_<seed>``, one second per checkpoint).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from datlan.io import read_frame, read_metadata, save_model, write_table
from datlan.io.mcap import McapWriter, topic
from datlan.transfer.dann import DANN
from stages._common import PREDICTIONS, SAMPLES, TRAINING, Stage, domain_arrays, seed_file, stage_main
from stages._parallel import map_seeds

__all__ = ["run", "main", "train_seed", "prediction_rows", "checkpoint_messages"]


def prediction_rows(dann: DANN, scenario: str, seed: int, domain: str, x: np.ndarray, index: np.ndarray) -> dict:
    """Columns of ``dann_predictions`` for the samples ``x`` of one domain."""
    proba = dann.predict_proba(x, domain)  # (N, L)
    best = proba.argmax(axis=1)
    return {
        "scenario": [scenario] * len(x),
        "seed": np.full(len(x), seed, dtype=np.int64),
        "domain": [domain] * len(x),
        "index": index.astype(np.int64),
        "predicted_skill": dann.classes_[best].astype(np.int64),
        "confidence": proba[np.arange(len(x)), best],
        "probabilities": list(proba),
        "embedding": list(dann.embed(x, domain)),
    }


def checkpoint_messages(seed: int, history: dict[str, np.ndarray]) -> list[dict]:
    """``dann_epoch`` messages, one per checkpoint of :attr:`DANN.history_`."""
    return [{
        "seed": seed, "epoch": k, "step": int(history["step"][k]), "progress": history["progress"][k],
        "grl_lambda": history["lam"][k], "learning_rate": history["lr"][k],
        "skill_loss": history["label_loss"][k], "domain_loss": history["domain_loss"][k],
        "validation_accuracy": None if np.isnan(history["source_val_accuracy"][k]) else history["source_val_accuracy"][k],  # None: absent
        "domain_accuracy": history["domain_accuracy"][k],
    } for k in range(len(history["step"]))]


def train_seed(stage: Stage, seed: int, samples: pd.DataFrame, dann_seeds: dict) -> tuple:
    """One seed's DANN: ``(weights as numpy arrays, its config, checkpoint messages, prediction
    tables)`` (a worker's item, :func:`stages._parallel.map_seeds`; numpy, not tensors, travels
    back from a worker)."""
    name = stage.scenario.name
    source_x, source = domain_arrays(samples, seed, "source")
    target_x, target = domain_arrays(samples, seed, "target")
    # The seed a DATL_AN agent draws for its DANN after building its samples (export_samples).
    dann = DANN(stage.cfg.dann).fit(source_x, source["label"].to_numpy(dtype=np.int64), target_x,
                                    seed=dann_seeds[str(seed)])
    weights = {key: value.detach().cpu().numpy().copy() for key, value in dann.state_dict().items()}
    frames = [pd.DataFrame(prediction_rows(dann, name, seed, domain, x, rows["index"].to_numpy()))
              for domain, x, rows in (("source", source_x, source), ("target", target_x, target))]
    stage.log_run(name, "dann", seed, selected_step=dann.selected_step_,
                  domain_accuracy=dann.domain_accuracy(source_x, target_x))
    return weights, dann.config_dict(), checkpoint_messages(seed, dann.history_), frames


def run(stage: Stage) -> None:
    name = stage.scenario.name
    path, producer = f"{stage.cfg.paths.samples}/{name}/{SAMPLES}", "export_samples"
    samples = stage.read(read_frame, path, producer, schema="samples")
    dann_seeds = stage.read(read_metadata, path, producer)["dann_seeds"]
    metadata = stage.metadata(scenario=name)
    trained = map_seeds(stage, train_seed, stage.seeds, samples, dann_seeds, what=name)
    with stage.output(f"{stage.cfg.paths.dann}/{name}") as out:
        tables = []
        with McapWriter(out / TRAINING, metadata=metadata) as log:
            for seed, (weights, config, messages, frames) in zip(stage.seeds, trained):
                save_model(out / seed_file("model", seed), weights, metadata={**metadata, "seed": seed, **config})
                for k, message in enumerate(messages):
                    log.write(topic("dann", name, f"seed_{seed}"), "dann_epoch", message, index=k)
                tables.extend(frames)
        write_table(out / PREDICTIONS, pd.concat(tables, ignore_index=True), "dann_predictions", metadata=metadata)


main = stage_main("train_dann", run, needs="scenario", reads=("dann",))

if __name__ == "__main__":
    main()
