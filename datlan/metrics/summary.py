"""The metrics of docs/method.md (Metrics) from the pipeline's long-format tables, per scenario, agent and seed.

Inputs (contract in ``docs/developing.md``):

- learning curves: one row per (scenario, agent, seed, episode) with columns
  ``scenario, env, agent, seed, episode, return, steps, interactions``; ``interactions`` is
  cumulative and includes exploration episodes and sample queries;
- greedy evaluation: one row per (scenario, agent, seed, start) with columns
  ``scenario, agent, seed, start, return, steps``.

Shapes: ``B`` seeds, ``E`` episodes. Within a (scenario, agent) every seed must have the same
episodes; they are sorted by ``episode`` and numbered 1..E by position.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
import pandas as pd

from datlan.metrics.config import MetricsConfig
from datlan.metrics.intervals import bootstrap_interval, t_interval
from datlan.metrics.learned import STEPS, SuccessTarget, learned_by_steps, learned_by_victory, victory_rate
from datlan.metrics.learning import (
    convergence_episode,
    final_level,
    interactions_to_convergence,
    total_interactions,
)
from datlan.metrics.transfer import asymptotic_performance, jumpstart, time_to_threshold, transfer_ratio
from datlan.rng import make_rng

__all__ = [
    "CURVE_COLUMNS",
    "EVALUATION_COLUMNS",
    "METRIC_COLUMNS",
    "CurveBatch",
    "curve_batch",
    "greedy_performance",
    "per_seed_metrics",
    "with_performance",
    "summarize",
    "interaction_shares",
    "learning_curve_bands",
    "metrics_json",
    "metrics_long",
    "metrics_wide",
]

CURVE_COLUMNS = ("scenario", "env", "agent", "seed", "episode", "return", "steps", "interactions")
EVALUATION_COLUMNS = ("scenario", "agent", "seed", "start", "return", "steps")
#: Metric columns of :func:`per_seed_metrics`, in order (all float64).
METRIC_COLUMNS = (
    "return",
    "steps",
    "final_return",
    "final_steps",
    "greedy_return",
    "greedy_steps",
    "learned",
    "learned_greedy",
    "victory_rate",
    "optimal_steps",
    "convergence_episode",
    "interactions",
    "total_interactions",
    "asymptotic_performance",
    "jumpstart",
    "transfer_ratio",
    "time_to_threshold",
)


class CurveBatch(NamedTuple):
    """The learning curves of one (scenario, agent) as arrays.

    Attributes
    ----------
    seeds : array (B,) of int
    returns, steps, interactions : array (B, E) of float
    success : array (B, E) of float, or None
        1.0 for an episode that ended in success (a Combat victory), 0.0 otherwise; None when the
        curves carry no ``success`` column.
    """

    seeds: np.ndarray
    returns: np.ndarray
    steps: np.ndarray
    interactions: np.ndarray
    success: np.ndarray | None = None


def _require(frame: pd.DataFrame, columns: tuple[str, ...], what: str) -> None:
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"{what} lacks columns {missing}; expected {list(columns)}")


def curve_batch(curves: pd.DataFrame, scenario: str, agent: str) -> CurveBatch:
    """Arrays of one (scenario, agent), seeds sorted, episodes sorted.

    Raises
    ------
    ValueError
        If the pair has no rows, or its seeds have different episode sets.
    """
    rows = curves[(curves["scenario"] == scenario) & (curves["agent"] == agent)]
    if rows.empty:
        raise ValueError(f"no learning curves for scenario {scenario!r}, agent {agent!r}")
    rows = rows.sort_values(["seed", "episode"], kind="stable")
    seeds = np.unique(rows["seed"].to_numpy())
    episodes = rows.groupby("seed", sort=True)["episode"].apply(tuple)
    if episodes.nunique() != 1:
        raise ValueError(f"seeds of {scenario}/{agent} have different episodes; every seed must run the same episodes")
    if len(set(episodes.iloc[0])) != len(episodes.iloc[0]):
        raise ValueError(f"{scenario}/{agent} has repeated episode numbers within a seed")
    shape = (seeds.size, len(episodes.iloc[0]))

    def column(name: str) -> np.ndarray:
        return rows[name].to_numpy(dtype=np.float64).reshape(shape)  # (B, E)

    success = column("success") if "success" in rows.columns else None
    return CurveBatch(seeds=seeds, returns=column("return"), steps=column("steps"), interactions=column("interactions"),
                      success=success)


def greedy_performance(evaluation: pd.DataFrame) -> pd.DataFrame:
    """Return and Steps of the greedy policy: mean over the fixed start states, per seed.

    Returns
    -------
    DataFrame
        Columns ``scenario, agent, seed, return, steps``, and ``success`` (the share of successful
        episodes) when the table has a ``success`` column.
    """
    _require(evaluation, EVALUATION_COLUMNS, "the evaluation table")
    values = ["return", "steps"] + (["success"] if "success" in evaluation.columns else [])
    frame = evaluation[["scenario", "agent", "seed", *values]].astype({v: np.float64 for v in values})
    grouped = frame.groupby(["scenario", "agent", "seed"], sort=True)[values].mean()
    return grouped.reset_index()


def per_seed_metrics(
    curves: pd.DataFrame,
    evaluation: pd.DataFrame,
    config: MetricsConfig,
    targets: Mapping[str, SuccessTarget] | None = None,
) -> pd.DataFrame:
    """Every metric of docs/method.md (Metrics) for every (scenario, agent, seed), and whether the run learned.

    ``final_return``/``final_steps`` are means over the last ``config.final_window`` learning
    episodes, ``greedy_return``/``greedy_steps`` over the greedy evaluation episodes; ``return``
    and ``steps`` are the ones ``config.performance`` names. ``learned`` (1.0 or 0.0) judges the
    final window against ``targets[env]`` (docs/metrics.md, "Learned runs"), ``learned_greedy``
    the greedy evaluation; both are NaN where the env has no target, or, for a victory target,
    where the table has no ``success`` column. ``convergence_episode`` and ``interactions``
    (to convergence) are NaN for every run that did not learn (or whose status is unknown).

    Transfer metrics (jumpstart, transfer ratio, time to threshold) are computed for
    ``config.transfer_agents`` against ``config.baseline_agent`` of the same scenario and are
    NaN for other agents or when the baseline is missing. ``time_to_threshold`` is NaN with
    ``threshold_reached`` False when a run never reaches the threshold.

    Parameters
    ----------
    targets : mapping of env name to SuccessTarget, optional
        What success is in each world (:class:`datlan.metrics.learned.SuccessTarget`).

    Returns
    -------
    DataFrame
        Columns ``scenario, env, agent, seed``, then :data:`METRIC_COLUMNS`, then
        ``threshold_reached`` (bool); rows sorted by scenario, agent, seed.
    """
    _require(curves, CURVE_COLUMNS, "the learning-curve table")
    targets = dict(targets or {})
    greedy = greedy_performance(evaluation).set_index(["scenario", "agent", "seed"])
    frames = []
    for scenario in sorted(curves["scenario"].unique()):
        in_scenario = curves[curves["scenario"] == scenario]
        agents = sorted(in_scenario["agent"].unique())
        batches = {agent: curve_batch(curves, scenario, agent) for agent in agents}
        baseline = batches.get(config.baseline_agent)
        for agent in agents:
            batch = batches[agent]
            config.check_run_length(batch.returns.shape[1], f"{scenario}/{agent}")
            n_seeds = batch.seeds.size
            env = in_scenario.loc[in_scenario["agent"] == agent, "env"].iloc[0]
            frame = pd.DataFrame({"scenario": scenario, "env": env, "agent": agent, "seed": batch.seeds.astype(np.int64)})
            keys = pd.MultiIndex.from_arrays([[scenario] * n_seeds, [agent] * n_seeds, batch.seeds])
            found = greedy.reindex(keys)
            frame["final_return"] = final_level(batch.returns, config.final_window)
            frame["final_steps"] = final_level(batch.steps, config.final_window)
            frame["greedy_return"] = found["return"].to_numpy(dtype=np.float64)
            frame["greedy_steps"] = found["steps"].to_numpy(dtype=np.float64)
            prefix = "final" if config.performance == "final_window" else "greedy"
            frame["return"] = frame[f"{prefix}_return"]
            frame["steps"] = frame[f"{prefix}_steps"]
            status = _learned(batch, found, targets.get(env), config)
            for name, values in status.items():
                frame[name] = values
            learned = frame["learned"].to_numpy() == 1.0
            episode = convergence_episode(
                batch.steps, config.convergence_window, config.convergence_tolerance, config.final_window
            )
            reached = interactions_to_convergence(
                batch.steps,
                batch.interactions,
                config.convergence_window,
                config.convergence_tolerance,
                config.final_window,
            )
            frame["convergence_episode"] = np.where(learned, episode, np.nan)
            frame["interactions"] = np.where(learned, reached, np.nan)
            frame["total_interactions"] = total_interactions(batch.interactions)
            frame["asymptotic_performance"] = asymptotic_performance(batch.returns, config.final_window)
            transfer = _transfer_metrics(batch, baseline, config) if agent in config.transfer_agents else None
            for name in ("jumpstart", "transfer_ratio", "time_to_threshold"):
                frame[name] = transfer[name] if transfer is not None else np.full(n_seeds, np.nan)
            frame["threshold_reached"] = transfer["reached"] if transfer is not None else np.zeros(n_seeds, bool)
            frames.append(frame)
    columns = ["scenario", "env", "agent", "seed", *METRIC_COLUMNS, "threshold_reached"]
    if not frames:
        return pd.DataFrame(columns=columns)
    return pd.concat(frames, ignore_index=True)[columns]


def with_performance(per_seed: pd.DataFrame, performance: str) -> pd.DataFrame:
    """A copy whose ``return`` and ``steps`` are the ``performance`` measure (``final_window`` or ``greedy``).

    :func:`per_seed_metrics` fills them from its config; the report applies its own
    ``metrics.performance`` with this, so that the tables' labels and numbers always agree.
    """
    prefixes = {"final_window": "final", "greedy": "greedy"}
    if performance not in prefixes:
        raise ValueError(f"performance must be one of {sorted(prefixes)}, got {performance!r}")
    out = per_seed.copy()
    out["return"] = out[f"{prefixes[performance]}_return"]
    out["steps"] = out[f"{prefixes[performance]}_steps"]
    return out


def _learned(
    batch: CurveBatch, greedy: pd.DataFrame, target: SuccessTarget | None, config: MetricsConfig
) -> dict[str, np.ndarray]:
    """``learned``, ``learned_greedy``, ``victory_rate``, ``optimal_steps`` of one (scenario, agent)."""
    n_seeds = batch.seeds.size
    nan = np.full(n_seeds, np.nan)
    out = {"learned": nan, "learned_greedy": nan, "victory_rate": nan, "optimal_steps": nan}
    if target is None:
        return out
    if target.kind == STEPS:
        final = learned_by_steps(batch.steps, target.optimal_steps, config.learned_factor, config.final_window)
        steps = greedy["steps"].to_numpy(dtype=np.float64)
        greedy_ok = np.where(np.isnan(steps), np.nan, steps <= config.learned_factor * target.optimal_eval_steps)
        return {**out, "learned": final.astype(np.float64), "learned_greedy": greedy_ok.astype(np.float64),
                "optimal_steps": np.full(n_seeds, target.optimal_steps)}
    if batch.success is not None:
        out["victory_rate"] = victory_rate(batch.success, config.final_window)
        out["learned"] = learned_by_victory(batch.success, config.victory_level, config.final_window).astype(np.float64)
    if "success" in greedy.columns:
        rate = greedy["success"].to_numpy(dtype=np.float64)
        out["learned_greedy"] = np.where(np.isnan(rate), np.nan, rate >= config.victory_level).astype(np.float64)
    return out


def _transfer_metrics(batch: CurveBatch, baseline: CurveBatch | None, config: MetricsConfig) -> dict | None:
    if baseline is None:
        return None
    if baseline.returns.shape[1] != batch.returns.shape[1]:
        raise ValueError(
            f"transfer metrics need equally long runs; TL agent has {batch.returns.shape[1]} episodes, "
            f"baseline {baseline.returns.shape[1]}"
        )
    tl_mean = batch.returns.mean(axis=0)  # (E,)
    base_mean = baseline.returns.mean(axis=0)  # (E,)
    floor = float(min(tl_mean.min(), base_mean.min()))
    threshold = float(asymptotic_performance(baseline.returns, config.final_window).mean())
    timing = time_to_threshold(batch.returns, threshold, config.threshold_window)
    return {
        "jumpstart": jumpstart(batch.returns, baseline.returns, config.jumpstart_first, config.jumpstart_last),
        "transfer_ratio": transfer_ratio(batch.returns, base_mean, floor=floor),
        "time_to_threshold": timing.episode,
        "reached": timing.reached,
    }


def summarize(per_seed: pd.DataFrame, config: MetricsConfig, seed: int = 0) -> pd.DataFrame:
    """Mean, std and interval over seeds of every metric.

    Parameters
    ----------
    per_seed : DataFrame
        Output of :func:`per_seed_metrics`.
    config : MetricsConfig
        ``interval`` chooses the t interval or the percentile bootstrap.
    seed : int
        Root seed of the bootstrap generators (one per scenario, agent and metric); unused
        by the t interval.

    Returns
    -------
    DataFrame
        Columns ``scenario, agent, metric, mean, std, low, high, n_seeds, n_valid``; ``n_valid``
        counts seeds with a value (converged, threshold reached). Rows with no valid seed have
        NaN statistics.
    """
    rows = []
    for (scenario, agent), group in per_seed.groupby(["scenario", "agent"], sort=True):
        for metric in METRIC_COLUMNS:
            values = group[metric].to_numpy(dtype=np.float64)  # (B,)
            if config.interval == "bootstrap":
                rng = make_rng(seed, "bootstrap", scenario, agent, metric)
                stat = bootstrap_interval(values, rng, config.confidence, config.bootstrap_resamples)
            else:
                stat = t_interval(values, config.confidence)
            rows.append(
                {
                    "scenario": scenario,
                    "agent": agent,
                    "metric": metric,
                    "mean": float(stat.mean),
                    "std": float(stat.std),
                    "low": float(stat.low),
                    "high": float(stat.high),
                    "n_seeds": int(values.size),
                    "n_valid": int(stat.n),
                }
            )
    columns = ["scenario", "agent", "metric", "mean", "std", "low", "high", "n_seeds", "n_valid"]
    return pd.DataFrame(rows, columns=columns)


def interaction_shares(summary: pd.DataFrame, config: MetricsConfig) -> pd.DataFrame:
    """Interactions to convergence as a percentage of the reference agent's (paper section 5: SARSA).

    Means are over the runs that learned (interactions to convergence exist only for them); the
    counts say how many did.

    Returns
    -------
    DataFrame
        Columns ``scenario, agent, share, n_learned, n_seeds, reference_learned,
        reference_seeds`` for every agent other than the reference in a scenario that has the
        reference; ``share = 100 * mean(agent) / mean(reference)`` (NaN when either has no
        learned run).
    """
    interactions = summary[summary["metric"] == "interactions"]
    columns = ["scenario", "agent", "share", "n_learned", "n_seeds", "reference_learned", "reference_seeds"]
    rows = []
    for scenario, group in interactions.groupby("scenario", sort=True):
        reference = group[group["agent"] == config.reference_agent]
        if reference.empty:
            continue
        ref = reference.iloc[0]
        for record in group.to_dict("records"):
            if record["agent"] != config.reference_agent:
                rows.append({
                    "scenario": scenario,
                    "agent": record["agent"],
                    "share": 100.0 * record["mean"] / float(ref["mean"]),
                    "n_learned": int(record["n_valid"]),
                    "n_seeds": int(record["n_seeds"]),
                    "reference_learned": int(ref["n_valid"]),
                    "reference_seeds": int(ref["n_seeds"]),
                })
    return pd.DataFrame(rows, columns=columns)


def learning_curve_bands(curves: pd.DataFrame, confidence: float) -> pd.DataFrame:
    """Per-episode mean and interval over seeds of return and steps (learning curves of docs/method.md, Metrics).

    Returns
    -------
    DataFrame
        Columns ``scenario, agent, episode`` (1-based position), ``return_mean, return_low,
        return_high, steps_mean, steps_low, steps_high``.
    """
    _require(curves, CURVE_COLUMNS, "the learning-curve table")
    frames = []
    for (scenario, agent), _ in curves.groupby(["scenario", "agent"], sort=True):
        batch = curve_batch(curves, scenario, agent)
        frame = pd.DataFrame(
            {"scenario": scenario, "agent": agent, "episode": np.arange(1, batch.returns.shape[1] + 1, dtype=np.int64)}
        )
        for name, values in (("return", batch.returns), ("steps", batch.steps)):
            stat = t_interval(values, confidence)
            frame[f"{name}_mean"] = stat.mean
            frame[f"{name}_low"] = stat.low
            frame[f"{name}_high"] = stat.high
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def metrics_json(summary: pd.DataFrame) -> dict:
    """Nested ``{scenario: {agent: {metric: {"mean", "std", "n_valid"}}}}`` for ``dvc metrics show``.

    NaN becomes ``None`` so that the result is valid JSON.

    >>> import pandas as pd
    >>> summary = pd.DataFrame({"scenario": ["S1"], "agent": ["datlan_tf"], "metric": ["jumpstart"],
    ...                         "mean": [2.5], "std": [float("nan")], "n_valid": [1]})
    >>> metrics_json(summary)
    {'S1': {'datlan_tf': {'jumpstart': {'mean': 2.5, 'std': None, 'n_valid': 1}}}}
    """

    def clean(x: float) -> float | None:
        return None if np.isnan(x) else float(x)

    result: dict = {}
    for row in summary.itertuples(index=False):
        entry = result.setdefault(row.scenario, {}).setdefault(row.agent, {})
        entry[row.metric] = {"mean": clean(row.mean), "std": clean(row.std), "n_valid": int(row.n_valid)}
    return result


def metrics_long(per_seed: pd.DataFrame) -> pd.DataFrame:
    """The per-seed metrics in the ``metrics`` table layout: one row per value.

    Returns
    -------
    DataFrame
        Columns ``scenario, agent, seed, metric, value``; ``threshold_reached`` is stored as a
        metric with value 1.0 or 0.0, NaN marks an undefined value.
    """
    value_columns = [*METRIC_COLUMNS, "threshold_reached"]
    frame = per_seed[["scenario", "agent", "seed", *value_columns]].copy()
    frame["threshold_reached"] = frame["threshold_reached"].astype(np.float64)
    long = frame.melt(id_vars=["scenario", "agent", "seed"], value_vars=value_columns, var_name="metric")
    long["value"] = long["value"].astype(np.float64)
    return long.sort_values(["scenario", "agent", "seed", "metric"], kind="stable").reset_index(drop=True)


def metrics_wide(long: pd.DataFrame) -> pd.DataFrame:
    """Inverse of :func:`metrics_long`: the :func:`per_seed_metrics` layout without ``env``.

    Rows whose ``seed`` is null (values over all seeds) are ignored.
    """
    rows = long[long["seed"].notna()]
    wide = rows.pivot(index=["scenario", "agent", "seed"], columns="metric", values="value").reset_index()
    wide["seed"] = wide["seed"].astype(np.int64)
    missing = [c for c in (*METRIC_COLUMNS, "threshold_reached") if c not in wide.columns]
    if missing:
        raise ValueError(f"the metrics table lacks metrics {missing}")
    wide["threshold_reached"] = wide["threshold_reached"].to_numpy() == 1.0
    wide.columns.name = None
    return wide[["scenario", "agent", "seed", *METRIC_COLUMNS, "threshold_reached"]]
