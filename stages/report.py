"""Stage 9, report: the paper's tables and figures beside this run's numbers.

    python -m stages.report

Reads, for every scenario of conf/scenario/ of the main DAG (``pipeline: main``; the beyond
pipeline's scenarios are left out)
    ``<paths.metrics>/<scenario>/`` (metrics, curves, evaluations),
    ``<paths.skills>/<source env>/skill_ids.parquet`` (source regions),
    ``<paths.samples>/<scenario>/samples.parquet`` and ``<paths.dann>/<scenario>/predictions.parquet``
    (target cells by DANN skill and the embedding), ``<paths.knn>/<scenario>/kept.parquet`` (the
    room accuracy of the kept samples, Four Room scenarios), conf/report/, conf/metrics/.
Writes ``<paths.reports>/`` (replaced as a whole)
    ``README.md`` (the report page), ``metrics.json`` (``dvc metrics show``), ``tables/``
    (markdown, CSV, LaTeX), ``plots/`` (CSV curves for ``dvc plots show``), ``figures/``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from datlan.envs import make_env
from datlan.io import read_frame, write_text
from datlan.io.figures import save_figure
from datlan.metrics import metrics_wide, scenario_room_accuracy
from datlan.plots import RegionMap, RegionScatter
from datlan.report import EmbeddingInput, MethodScenario, build_report
from stages._common import CURVES, KEPT, METRICS, PREDICTIONS, SAMPLES, SKILL_IDS, Stage, available, stage_main

__all__ = ["run", "main", "method_inputs", "room_accuracy"]


def _regions(title: str, env_cfg, states: np.ndarray, labels: np.ndarray) -> RegionMap | RegionScatter:
    env = make_env(env_cfg)
    if env.discrete:
        return RegionMap.from_states(title, env.layout.walls, states, labels, tuple(env.layout.goal))
    bounds = ((float(env.state_low[0]), float(env.state_high[0])), (float(env.state_low[1]), float(env.state_high[1])))
    return RegionScatter.from_states(title, states, labels, bounds=bounds)


def method_inputs(stage: Stage, scenario) -> MethodScenario:
    """Source regions, target cells by DANN skill and the DANN embedding of the first seed."""
    seed = stage.seeds[0]
    source, target, name = scenario.source.name, scenario.target.name, scenario.name
    skills = stage.read(read_frame, f"{stage.cfg.paths.skills}/{source}/{SKILL_IDS}",
                        "extract_skills", schema="skill_ids")
    skills = skills[skills["seed"] == seed]
    samples = stage.read(read_frame, f"{stage.cfg.paths.samples}/{name}/{SAMPLES}",
                         "export_samples", schema="samples")
    predictions = stage.read(read_frame, f"{stage.cfg.paths.dann}/{name}/{PREDICTIONS}",
                             "train_dann", schema="dann_predictions")
    in_target = predictions[(predictions["seed"] == seed) & (predictions["domain"] == "target")]
    cells = in_target.merge(samples[samples["domain"] == "target"], on=["seed", "index"])
    regions = (
        _regions(f"{source}: accessible regions", scenario.source, np.stack(skills["state"]), skills["skill_id"].to_numpy()),
        _regions(f"{target}: DANN skill", scenario.target, np.stack(cells["state"]), cells["predicted_skill"].to_numpy()),
    )
    return MethodScenario(name, regions, EmbeddingInput.from_predictions(predictions, seed), seed=seed)


def room_accuracy(stage: Stage, scenario) -> pd.DataFrame | None:
    """Per seed, the share of target samples (kept, all) whose DANN skill lies in their room; Four Room only."""
    source, target = make_env(scenario.source), make_env(scenario.target)
    if not (source.discrete and target.discrete):
        return None
    from datlan.envs.rooms import room_labels

    name = scenario.name
    samples = stage.read(read_frame, f"{stage.cfg.paths.samples}/{name}/{SAMPLES}",
                         "export_samples", schema="samples")
    predictions = stage.read(read_frame, f"{stage.cfg.paths.dann}/{name}/{PREDICTIONS}",
                             "train_dann", schema="dann_predictions")
    kept = stage.read(read_frame, f"{stage.cfg.paths.knn}/{name}/{KEPT}", "filter_knn", schema="kept_samples")
    return scenario_room_accuracy(name, room_labels(source.layout), room_labels(target.layout), samples, predictions,
                                  kept)


def run(stage: Stage) -> None:
    curves, metrics, method, accuracy = [], [], [], []
    for name in available("scenario"):
        scenario = stage.scenario_config(name)
        if scenario.pipeline != "main":  # the beyond pipeline's scenarios (M1, ...) have their own report
            continue
        scenario_stage = stage.for_scenario(scenario)  # its seeds: the scenario's world set may run fewer
        folder, producer = f"{stage.cfg.paths.metrics}/{name}", "compute_metrics"
        metrics.append(scenario_stage.read(read_frame, f"{folder}/{METRICS}", producer, schema="metrics"))
        curves.append(scenario_stage.read(read_frame, f"{folder}/{CURVES}", producer, schema="learning_curves"))
        method.append(method_inputs(scenario_stage, scenario))
        rooms = room_accuracy(scenario_stage, scenario)
        if rooms is not None:
            accuracy.append(rooms)
            for row in rooms.itertuples(index=False):
                stage.log_run(name, "dann", row.seed, room_accuracy_kept=float(row.kept), room_accuracy_all=float(row.all))
    per_seed = metrics_wide(pd.concat(metrics, ignore_index=True))
    report = build_report(pd.concat(curves, ignore_index=True), per_seed, stage.cfg.metrics, stage.cfg.report, method,
                          room_accuracy=pd.concat(accuracy, ignore_index=True) if accuracy else None)
    stage.log.info("report: %d scenarios, %d tables, %d figures", len(method), len(report.tables), len(report.figures))
    with stage.output(stage.cfg.paths.reports) as out:
        for relative, text in report.texts.items():
            if relative == "metrics.json":  # its "provenance" entry: docs/artifacts.md, "Provenance"
                from stages.provenance import metrics_json

                text = metrics_json(text, stage.metadata())
            write_text(out / relative, text)
        for relative, figure, kwargs in report.figure_files():
            save_figure(figure, out / relative, dpi=kwargs.get("dpi"))


main = stage_main("report", run, needs="none", reads=("metrics", "report"))

if __name__ == "__main__":
    main()
