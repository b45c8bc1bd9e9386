"""Stage 8, compute_metrics: the Taylor & Stone metrics of every agent and seed of a scenario.

    python -m stages.compute_metrics scenario=S3

Reads
    ``curves.parquet`` and ``evaluation.parquet`` of ``<paths.target>/<scenario>/`` (DATL_AN)
    and of ``<paths.baselines>/<target env>/`` (SARSA, GSL, SCL: labelled with this scenario
    here, since the baseline runs are shared), ``outcomes.parquet`` of both (whether each learning
    episode ended in success), conf/metrics/, the scenario's target env (what
    success is there: in Four Room the optimal mean path by breadth-first search over the
    learning starts and over the evaluation starts, docs/metrics.md "Learned runs").
Writes ``<paths.metrics>/<scenario>/``
    ``metrics.parquet`` (schema ``metrics``): one row per (agent, seed, metric), docs/method.md, Metrics;
    ``curves.parquet`` and ``evaluation.parquet``: the inputs, labelled with the scenario, so
    that the report reads one folder per scenario.
"""

from __future__ import annotations

import pandas as pd

from datlan.envs import World, make_env
from datlan.io import read_frame, write_table
from datlan.metrics import STEPS, VICTORY, SuccessTarget, metrics_long, per_seed_metrics
from stages._common import CURVES, EVALUATION, METRICS, OUTCOMES, Stage, stage_main

__all__ = ["run", "main", "scenario_tables", "success_target", "with_success"]


def success_target(world: World) -> SuccessTarget:
    """What a successful final level is in ``world``: a short path (Four Room) or a victory (Combat).

    Learning episodes start uniformly over ``world.start_states``, greedy evaluation from
    ``world.eval_starts``, so each has its own optimal mean path.
    """
    if not world.discrete:
        return SuccessTarget(VICTORY)
    from datlan.envs.planning import optimal_mean_steps

    return SuccessTarget(
        STEPS,
        optimal_steps=optimal_mean_steps(world, world.start_states),
        optimal_eval_steps=optimal_mean_steps(world, world.eval_starts),
    )


def scenario_tables(stage: Stage) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Learning curves, evaluation episodes and episode outcomes of every agent of the scenario.

    Only the agents the scenario compares (``scenario.agents``) are kept.
    """
    scenario = stage.scenario
    target = scenario.target.name
    sources = [
        (f"{stage.cfg.paths.target}/{scenario.name}", "learn_target"),
        (f"{stage.cfg.paths.baselines}/{target}", "learn_baselines"),
    ]
    tables = []
    for name, schema in ((CURVES, "learning_curves"), (EVALUATION, "evaluation_episodes"),
                         (OUTCOMES, "episode_outcomes")):
        frames = [stage.read(read_frame, f"{folder}/{name}", producer, schema=schema) for folder, producer in sources]
        frame = pd.concat(frames, ignore_index=True)
        frame["scenario"] = scenario.name
        tables.append(frame[frame["agent"].isin(scenario.agents)].reset_index(drop=True))
    return tables[0], tables[1], tables[2]


def with_success(curves: pd.DataFrame, outcomes: pd.DataFrame) -> pd.DataFrame:
    """The curves with the outcomes' ``success`` column; every episode must have an outcome."""
    keys = ["scenario", "agent", "seed", "episode"]
    merged = curves.merge(outcomes[[*keys, "success"]], on=keys, how="left", validate="one_to_one")
    if merged["success"].isna().any():
        missing = merged.loc[merged["success"].isna(), ["agent", "seed"]].drop_duplicates().to_records(index=False)
        raise ValueError(f"episode outcomes are missing for (agent, seed) {missing.tolist()}; rerun the learning stages")
    return merged.astype({"success": bool})


def run(stage: Stage) -> None:
    curves, evaluation, outcomes = scenario_tables(stage)
    target = make_env(stage.scenario.target)
    per_seed = per_seed_metrics(with_success(curves, outcomes), evaluation, stage.cfg.metrics,
                                {target.name: success_target(target)})
    for row in per_seed.itertuples(index=False):
        stage.log_run(row.scenario, row.agent, row.seed, learned=float(row.learned),
                      interactions=float(row.interactions), total_interactions=float(row.total_interactions),
                      asymptotic_performance=float(row.asymptotic_performance), jumpstart=float(row.jumpstart))
    metadata = stage.metadata(scenario=stage.scenario.name)
    with stage.output(f"{stage.cfg.paths.metrics}/{stage.scenario.name}") as out:
        write_table(out / METRICS, metrics_long(per_seed), "metrics", metadata=metadata)
        write_table(out / CURVES, curves, "learning_curves", metadata=metadata)
        write_table(out / EVALUATION, evaluation, "evaluation_episodes", metadata=metadata)


main = stage_main("compute_metrics", run, needs="scenario", reads=("metrics",))

if __name__ == "__main__":
    main()
