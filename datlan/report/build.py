"""Everything the report stage writes, built in memory: texts by relative path, and figures.

The stage only writes: each ``Report.texts`` entry through ``datlan.io.write_text``, and each
figure of ``Report.figure_files()`` through ``datlan.io.figures.save_figure``, all under
``reports/``.

Shapes: ``N`` samples, ``H`` embedding width.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from datlan.metrics import (
    MetricsConfig,
    interaction_shares,
    learning_curve_bands,
    ratio_interval,
    summarize,
    t_interval,
    with_performance,
)
from datlan.plots import (
    RegionMap,
    RegionScatter,
    embedding_figure,
    interaction_shares_figure,
    iqm_figure,
    iqm_scores,
    learning_curves_figure,
    principal_components,
    region_maps_figure,
    region_scatter_figure,
    smoothed_bands,
)
from datlan.report.claims import HOLDS, UNKNOWN
from datlan.report.config import ReportConfig
from datlan.report.page import ClaimOutcome, claim_outcomes, describe_run, report_page
from datlan.rng import make_rng
from datlan.report.tables import (
    ComparisonTable,
    comparison_table,
    format_mean_std,
    format_number,
    latex_table,
    markdown_table,
    share_table,
)

__all__ = ["EmbeddingInput", "MethodScenario", "Report", "dvc_curves", "share_intervals", "headline_metrics",
           "room_accuracy_table", "build_report"]


@dataclass(frozen=True)
class EmbeddingInput:
    """The DANN's shared features of source and target samples.

    Attributes
    ----------
    features : array (N, H)
    domain : array (N,) of int
        0 source, 1 target.
    skill : array (N,) of int
        Source samples: their skill label; target samples: the DANN-assigned skill.
    """

    features: np.ndarray
    domain: np.ndarray
    skill: np.ndarray

    @classmethod
    def from_predictions(cls, predictions: pd.DataFrame, seed: int) -> EmbeddingInput:
        """From the ``dann_predictions`` table (columns ``seed, domain, embedding,
        predicted_skill``), one seed; skills are the DANN's predictions in both domains."""
        rows = predictions[predictions["seed"] == seed].sort_values(["domain", "index"], kind="stable")
        if rows.empty:
            raise ValueError(f"no DANN predictions for seed {seed}")
        return cls(
            features=np.stack(rows["embedding"].to_numpy()).astype(np.float64),
            domain=(rows["domain"] == "target").to_numpy().astype(np.int64),
            skill=rows["predicted_skill"].to_numpy(dtype=np.int64),
        )


@dataclass(frozen=True)
class MethodScenario:
    """What explains the method in one scenario: region maps and the DANN embedding."""

    scenario: str
    regions: Sequence[RegionMap | RegionScatter] = ()
    embedding: EmbeddingInput | None = None
    seed: int | None = None  # the seed the region maps and the embedding show


@dataclass(frozen=True)
class Report:
    """The report in memory.

    Attributes
    ----------
    texts : mapping
        Relative path under ``reports/`` -> file content (README.md, metrics.json, tables, curves).
    figures : mapping
        Relative path without extension -> Figure.
    formats : tuple of str
        Image formats each figure is saved in.
    dpi : int
    """

    texts: Mapping[str, str]
    figures: Mapping[str, Figure]
    formats: tuple[str, ...]
    dpi: int
    tables: Mapping[str, ComparisonTable] = field(default_factory=dict)

    def figure_files(self) -> Iterator[tuple[str, Figure, dict[str, Any]]]:
        """``(relative path, figure, {"format", "dpi"})`` for every file to write."""
        for stem, figure in self.figures.items():
            for fmt in self.formats:
                yield f"{stem}.{fmt}", figure, {"format": fmt, "dpi": self.dpi}


def dvc_curves(bands: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Small wide CSV tables for ``dvc plots show``: per scenario and quantity, one column per agent.

    Returns
    -------
    dict
        ``"<quantity>_<scenario>"`` -> DataFrame with columns ``episode`` and one per agent
        (the mean over seeds of return or steps).
    """
    out = {}
    for scenario, rows in bands.groupby("scenario", sort=True):
        for quantity in ("return", "steps"):
            wide = rows.pivot(index="episode", columns="agent", values=f"{quantity}_mean").reset_index()
            wide.columns.name = None
            out[f"{quantity}_{scenario}"] = wide
    return out


def share_intervals(shares: pd.DataFrame, per_seed: pd.DataFrame, reference: str, confidence: float,
                    n_resamples: int, seed: int = 0) -> pd.DataFrame:
    """``shares`` with columns ``share_low, share_high``: a percentile bootstrap interval (percent).

    The share is ``100 * mean(agent) / mean(reference)`` of the interactions to convergence of the
    runs that learned; the two agents' runs are resampled independently
    (:func:`datlan.metrics.ratio_interval`, ``make_rng(seed, "share", scenario, agent)``).
    """
    out = shares.copy()
    low, high = [], []
    for record in shares.to_dict("records"):
        rows = per_seed[per_seed["scenario"] == record["scenario"]]
        ours = rows.loc[rows["agent"] == record["agent"], "interactions"].to_numpy(dtype=np.float64)
        theirs = rows.loc[rows["agent"] == reference, "interactions"].to_numpy(dtype=np.float64)
        _, a, b = ratio_interval(ours, theirs, make_rng(seed, "share", record["scenario"], record["agent"]),
                                 confidence, n_resamples)
        low.append(100.0 * a)
        high.append(100.0 * b)
    out["share_low"] = np.array(low, dtype=np.float64)
    out["share_high"] = np.array(high, dtype=np.float64)
    return out


def _number(x: float) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)


def headline_metrics(
    summary: pd.DataFrame, shares: pd.DataFrame, outcomes: Sequence[ClaimOutcome], config: ReportConfig
) -> dict:
    """The curated ``metrics.json``: a few readable numbers per scenario (``dvc metrics show``).

    Per scenario of the run: ``interactions_pct_of_sarsa.<agent>`` (the share of the reference
    agent's interactions to convergence, percent, learned runs) for ``headline.share_agents``,
    ``learned_share.<agent>`` (share of seeds that learned, 0-1) for ``headline.learned_agents``,
    ``jumpstart`` of ``headline.transfer_agent`` and ``claims_held`` (claim checks of that
    scenario that held), for the scenarios of ``headline.scenarios`` (empty: all). A top-level
    ``claims`` gives the totals held and checked over those scenarios (checkable on this run's
    data). Undefined values are ``null``.
    """
    spec = config.headline
    share = shares.set_index(["scenario", "agent"])["share"] if not shares.empty else pd.Series(dtype=float)
    means = summary.set_index(["scenario", "agent", "metric"])["mean"]
    result: dict = {}
    listed = [s for s in sorted(summary["scenario"].unique()) if not spec.scenarios or s in spec.scenarios]
    for scenario in listed:
        entry: dict = {
            "interactions_pct_of_sarsa": {a: _number(share.get((scenario, a), np.nan)) for a in spec.share_agents},
            "learned_share": {a: _number(means.get((scenario, a, "learned"), np.nan)) for a in spec.learned_agents},
            "jumpstart": _number(means.get((scenario, spec.transfer_agent, "jumpstart"), np.nan)),
        }
        mine = [o for o in outcomes if o.scenario == scenario]
        entry["claims_held"] = sum(o.ours == HOLDS for o in mine)
        result[scenario] = entry
    checked = [o for o in outcomes if o.scenario in result]
    result["claims"] = {"held": sum(o.ours == HOLDS for o in checked),
                        "checked": sum(o.ours != UNKNOWN for o in checked)}
    return result


def _learned_count(learned: int, seeds: int) -> str:
    return f"{learned}/{seeds}" if seeds else "—"


def _share_display(
    frame: pd.DataFrame, agents: Sequence[str], config: ReportConfig, reference: str
) -> tuple[list[str], list[list[str]]]:
    header = ["Scenario", f"{config.label(reference)} learned"]
    for agent in agents:
        header += [f"{config.label(agent)} (ours, %)", f"{config.label(agent)} learned",
                   f"{config.label(agent)} (paper, %)"]
    rows = []
    for record in frame.to_dict("records"):
        row = [record["scenario"], _learned_count(record["reference_learned"], record["reference_seeds"])]
        for agent in agents:
            row += [format_number(record[f"{agent}_share"]),
                    _learned_count(record[f"{agent}_learned"], record[f"{agent}_seeds"]),
                    format_number(record[f"{agent}_paper_share"])]
        rows.append(row)
    return header, rows


def room_accuracy_table(frame: pd.DataFrame) -> tuple[pd.DataFrame, list[str], list[list[str]]]:
    """Per scenario: room accuracy of the kept and of all target samples, mean ± std over seeds.

    Parameters
    ----------
    frame : DataFrame
        :func:`datlan.metrics.scenario_room_accuracy` rows of every Four Room scenario.

    Returns
    -------
    (summary, header, rows)
        ``summary`` has columns ``scenario, kept_mean, kept_std, kept_n, all_mean, all_std, all_n,
        n_seeds, kept_samples`` (mean kept samples per seed); header and rows are formatted (%).
    """
    records = []
    for scenario, group in frame.groupby("scenario", sort=True):
        record: dict = {"scenario": scenario}
        for name in ("kept", "all"):
            stat = t_interval(group[name].to_numpy(dtype=np.float64), 0.95)
            record.update({f"{name}_mean": float(stat.mean), f"{name}_std": float(stat.std), f"{name}_n": int(stat.n)})
        record["n_seeds"] = int(len(group))
        record["kept_samples"] = float(group["n_kept"].mean())
        record["all_samples"] = float(group["n_all"].mean())
        records.append(record)
    summary = pd.DataFrame.from_records(records, columns=[
        "scenario", "kept_mean", "kept_std", "kept_n", "all_mean", "all_std", "all_n", "n_seeds", "kept_samples",
        "all_samples"])
    header = ["Scenario", "Kept samples (KNN filter on), %", "All target samples (filter off), %", "Seeds",
              "Samples per seed (kept / all)"]
    rows = []
    for r in summary.to_dict("records"):

        def pct(name: str) -> str:
            text = format_mean_std(100 * r[f"{name}_mean"], 100 * r[f"{name}_std"])
            return text if r[f"{name}_n"] == r["n_seeds"] else f"{text} ({r[f'{name}_n']}/{r['n_seeds']})"

        rows.append([r["scenario"], pct("kept"), pct("all"), str(r["n_seeds"]),
                     f"{format_number(r['kept_samples'])} / {format_number(r['all_samples'])}"])
    return summary, header, rows


def _accuracy_title(frame: pd.DataFrame | None, scenario: str, seed: int | None) -> str:
    if frame is None or seed is None:
        return ""
    row = frame[(frame["scenario"] == scenario) & (frame["seed"] == seed)]
    if row.empty:
        return ""
    kept, every = float(row["kept"].iloc[0]), float(row["all"].iloc[0])
    shown = "—" if np.isnan(kept) else f"{100 * kept:.0f}%"
    return f"; room accuracy, seed {seed}: kept {shown}, all {100 * every:.0f}%"


def build_report(
    curves: pd.DataFrame,
    per_seed: pd.DataFrame,
    metrics_config: MetricsConfig,
    config: ReportConfig,
    method: Sequence[MethodScenario] = (),
    metrics_doc: str = "../docs/metrics.md",
    room_accuracy: pd.DataFrame | None = None,
) -> Report:
    """Tables 1-3, the sample-efficiency table, every figure, the CSV curves and the report page.

    Parameters
    ----------
    curves : DataFrame
        Learning curves (long format, ``docs/developing.md``).
    per_seed : DataFrame
        :func:`datlan.metrics.per_seed_metrics` output (or :func:`datlan.metrics.metrics_wide`
        of the stored metrics table).
    metrics_config : MetricsConfig
        Interval level and agent roles.
    config : ReportConfig
    method : sequence of MethodScenario
        Region maps and embeddings per scenario; scenarios without them get no method figures.
    metrics_doc : str
        Link from the page to the metric definitions.
    room_accuracy : DataFrame, optional
        :func:`datlan.metrics.scenario_room_accuracy` rows (Four Room scenarios): the room-accuracy
        table, and each regions figure's title gives its seed's values.

    Returns
    -------
    Report
    """
    per_seed = with_performance(per_seed, metrics_config.performance)
    summary = summarize(per_seed, metrics_config)
    bands = learning_curve_bands(curves, metrics_config.confidence)
    figure_settings = config.figures
    shares = share_intervals(interaction_shares(summary, metrics_config), per_seed, metrics_config.reference_agent,
                             metrics_config.confidence, figure_settings.bootstrap_resamples,
                             figure_settings.bootstrap_seed)
    tables = {key: comparison_table(key, summary, per_seed, config, metrics_config.performance) for key in config.tables}
    size, dpi = figure_settings.panel_size, figure_settings.dpi

    texts: dict[str, str] = {}
    table_files: dict[str, list[str]] = {}
    for key, table in tables.items():
        stem = f"{config.table_dir}/{key}"
        texts[f"{stem}.md"] = table.to_markdown()
        texts[f"{stem}.csv"] = table.to_csv()
        texts[f"{stem}.tex"] = table.to_latex()
        table_files[key] = [f"{stem}.csv", f"{stem}.tex"]

    share_scenarios = tuple(config.paper.interaction_shares)
    share_agents = tuple(dict.fromkeys(a for s in config.paper.interaction_shares.values() for a in s))
    share_frame = share_table(shares, config, share_scenarios, share_agents)
    share_header, share_rows = _share_display(share_frame, share_agents, config, metrics_config.reference_agent)
    stem = f"{config.table_dir}/interaction_shares"
    texts[f"{stem}.md"] = markdown_table(share_header, share_rows)
    texts[f"{stem}.csv"] = share_frame.to_csv(index=False, lineterminator="\n")
    texts[f"{stem}.tex"] = latex_table(share_header, share_rows, "Interactions as a share of SARSA's", "tab:shares")
    table_files["interaction_shares"] = [f"{stem}.csv", f"{stem}.tex"]

    accuracy_rows = None
    if room_accuracy is not None and not room_accuracy.empty:
        accuracy, accuracy_header, accuracy_rows = room_accuracy_table(room_accuracy)
        stem = f"{config.table_dir}/room_accuracy"
        texts[f"{stem}.md"] = markdown_table(accuracy_header, accuracy_rows)
        texts[f"{stem}.csv"] = accuracy.to_csv(index=False, lineterminator="\n")
        texts[f"{stem}.tex"] = latex_table(accuracy_header, accuracy_rows,
                                           "DANN room accuracy: target samples assigned to the skill of their room",
                                           "tab:room_accuracy")
        table_files["room_accuracy"] = [f"{stem}.csv", f"{stem}.tex"]
        accuracy_rows = (accuracy_header, accuracy_rows)

    for name, frame in dvc_curves(bands).items():
        texts[f"{config.curve_dir}/{name}.csv"] = frame.to_csv(index=False, lineterminator="\n")
    headline = headline_metrics(summary, shares, claim_outcomes(list(tables.values())), config)
    texts["metrics.json"] = json.dumps(headline, indent=2, sort_keys=True, allow_nan=False) + "\n"

    figures: dict[str, Figure] = {}
    captions: dict[str, str] = {}
    window = figure_settings.smoothing_window
    smoothed = smoothed_bands(curves, window, metrics_config.confidence, figure_settings.bootstrap_min_seeds,
                              figure_settings.bootstrap_resamples, figure_settings.bootstrap_seed)
    for key, spec, caption in (
        ("figure4", figure_settings.figure4, "Figure 4: learning curves, Four Room"),
        ("figure5", figure_settings.figure5, "Figure 5: learning curves, combat"),
    ):
        shown = smoothed[smoothed["scenario"].isin(spec.scenarios) & smoothed["agent"].isin(spec.agents)]
        seeds = sorted(set(shown["n_seeds"].astype(int))) if not shown.empty else []
        kinds = sorted(set(shown["interval"])) if not shown.empty else []
        band = " / ".join({"t": "t interval", "bootstrap": "bootstrap"}[k] for k in kinds) or "no"
        figures[key] = learning_curves_figure(
            smoothed, spec.scenarios, spec.agents, config.label, config.color, size, dpi, figure_settings.y_scale,
            title=(f"{caption}: {window}-episode moving average, mean over {'/'.join(map(str, seeds)) or 0} seeds, "
                   f"{metrics_config.confidence:.0%} {band} bands"),
        )
        captions[key] = caption
    groups = {
        "Four Room": iqm_scores(per_seed, figure_settings.aggregate_metric, figure_settings.figure4.scenarios,
                                figure_settings.figure4.agents),
        "combat": iqm_scores(per_seed, figure_settings.aggregate_metric, figure_settings.figure5.scenarios,
                             figure_settings.figure5.agents),
    }
    iqm_agents = tuple(dict.fromkeys((*figure_settings.figure5.agents, *figure_settings.figure4.agents)))
    figures["aggregate_iqm"] = iqm_figure(
        groups, iqm_agents, config.label, config.color, metrics_config.confidence,
        figure_settings.bootstrap_resamples, size, dpi, seed=figure_settings.bootstrap_seed,
        x_label=f"IQM of {figure_settings.aggregate_metric}, min-max per scenario",
        title=f"Interquartile mean over all runs, {metrics_config.confidence:.0%} stratified bootstrap intervals",
    )
    captions["aggregate_iqm"] = "Aggregate: interquartile mean over scenarios and seeds (stratified bootstrap)"
    figures["interaction_shares"] = interaction_shares_figure(
        shares, config.paper.interaction_shares, share_scenarios, share_agents, config.label, config.color, size, dpi
    )
    captions["interaction_shares"] = (f"Interactions relative to SARSA, this run (bars, {metrics_config.confidence:.0%} "
                                      "bootstrap error bars) and the paper (marks)")
    for item in method:
        if item.regions:
            key = f"regions_{item.scenario}"
            title = f"{item.scenario}: accessible regions{_accuracy_title(room_accuracy, item.scenario, item.seed)}"
            if all(isinstance(p, RegionScatter) for p in item.regions):
                figures[key] = region_scatter_figure(item.regions, figure_settings.region_hp_panels, size, dpi,
                                                     title=f"{title}: skill at the agent's (x, y), by agent HP")
            else:
                figures[key] = region_maps_figure(item.regions, size, dpi, title=title)
            captions[key] = f"{item.scenario}: source regions and target cells by DANN-assigned skill"
        if item.embedding is not None:
            key = f"embedding_{item.scenario}"
            projection = principal_components(item.embedding.features, 2)
            figures[key] = embedding_figure(projection, item.embedding.domain, item.embedding.skill, size, dpi,
                                            title=f"{item.scenario}: DANN embedding (PCA)")
            captions[key] = f"{item.scenario}: DANN embedding by domain and by skill"

    link_format = "png" if "png" in figure_settings.formats else figure_settings.formats[0]
    page = report_page(
        run=describe_run(curves),
        tables=list(tables.values()),
        share_rows=(share_header, share_rows),
        figures={captions[k]: f"{config.figure_dir}/{k}.{link_format}" for k in figures},
        table_files=table_files,
        metrics_doc=metrics_doc,
        significance_level=config.significance_level,
        room_accuracy=accuracy_rows,
    )
    texts["README.md"] = page
    return Report(
        texts=texts,
        figures={f"{config.figure_dir}/{k}": f for k, f in figures.items()},
        formats=figure_settings.formats,
        dpi=dpi,
        tables=tables,
    )
