"""Beyond the paper: which parts of DATL_AN matter (ablations) and transfer from several sources.

Pure: frames and arrays in, frames, text and matplotlib figures out; the ``beyond_report`` stage
reads the runs and writes ``reports/beyond/`` (docs/ablations.md).

Ablations. Each variant is DATL_AN-MF with one part changed (conf/beyond/ablations.yaml); it is
compared with full DATL_AN-MF of the same scenario on the same seeds, the runs paired by seed
number (a variant reruns the phases from the one it changes on, with the same upstream
artifacts and generators, so seed ``k`` of both shares its exploration, source knowledge and
samples). Per (scenario, variant), :func:`ablation_table` gives

- interactions to learn (docs/metrics.md, "Learned runs"): the learned-in k/n of both, the mean
  over the learned runs with a t interval, and the ratio variant / full MF of those means with a
  bootstrap interval over the paired seeds (:func:`paired_ratio_interval`). Significance: the two-sided
  censored rank test of the project's claims (:func:`datlan.metrics.censored_rank_test`, Gehan's
  test with every run that did not learn ranked last): interactions exist only for learned runs,
  so a test on the learned runs alone would drop exactly the runs a harmful change produces, and a
  paired t-test cannot take a run without a value. The test does not use the pairing (it is
  conservative when the paired runs are alike);
- jumpstart and transfer ratio of the variant against full MF (:func:`datlan.metrics.jumpstart`,
  :func:`datlan.metrics.transfer_ratio`, episodes and floor as docs/method.md, Metrics): their
  means equal the mean of the per-seed paired differences (variant seed ``k`` minus full MF seed
  ``k``), whose t interval is the interval shown; a change is significant when that interval
  excludes 0, the paired t-test at the same level. Both are defined for every run.

The level is ``1 - metrics.confidence`` for every test, so a mark and an interval agree.

Multi-source. :func:`multi_source_table` puts the multi-source scenarios beside the
single-source ones of the same target, from compute_metrics' per-seed metrics and curves:
learned k/n, interactions (and as a share of SARSA's), jumpstart and transfer ratio against
SARSA; :func:`best_single_source` picks the best single source by the censored comparison.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from datlan.metrics import (
    MetricsConfig,
    censor,
    censored_rank_test,
    censored_superiority,
    curve_batch,
    early_performance,
    jumpstart,
    ratio_interval,
    t_interval,
    transfer_ratio,
)
from datlan.plots.style import new_figure
from datlan.report.tables import format_number, markdown_table
from datlan.rng import make_rng

__all__ = [
    "Variant",
    "MultiSourceSpec",
    "BeyondReportConfig",
    "BeyondReport",
    "variants_from_mapping",
    "paired_ratio_interval",
    "paired_comparison",
    "ABLATION_COLUMNS",
    "MULTI_COLUMNS",
    "ablation_table",
    "ablation_markdown",
    "ablation_account",
    "ablation_figure",
    "multi_source_table",
    "best_single_source",
    "multi_source_account",
    "multi_markdown",
    "headline_metrics",
    "build_beyond_report",
    "MORE",
    "FEWER",
    "HIGHER",
    "LOWER",
]

#: Significance marks: interactions to learn significantly more / fewer than full MF's.
MORE, FEWER = "more", "fewer"
#: Jumpstart or transfer ratio significantly above / below full MF's.
HIGHER, LOWER = "higher", "lower"
_ARROWS = {MORE: "↑", FEWER: "↓", HIGHER: "↑", LOWER: "↓", "": ""}
_MISSING = "—"


@dataclass(frozen=True)
class Variant:
    """One ablation of conf/beyond/ablations.yaml.

    Attributes
    ----------
    name : str
        Its folder name (``data/beyond/<name>``) and label.
    title : str
        One line: what is changed.
    overrides : tuple of str
        The Hydra overrides against the paper profile.
    first_phase : str or None
        The first phase it reruns; None for a variant that is an agent of the main grid.
    """

    name: str
    title: str
    overrides: tuple[str, ...] = ()
    first_phase: str | None = None


def _where(source: str, key: str) -> str:
    return f"{source}: key '{key}'"


def variants_from_mapping(data: Mapping, source: str = "conf/beyond/ablations.yaml") -> tuple[Variant, ...]:
    """The ``variants`` list of the ablation file, checked; unknown keys of an entry are left to its owner.

    >>> variants_from_mapping({"variants": [{"name": "knn_off", "title": "KNN filter off",
    ...                                      "overrides": ["knn.rule=none"], "first_phase": "filter_knn"}]})
    (Variant(name='knn_off', title='KNN filter off', overrides=('knn.rule=none',), first_phase='filter_knn'),)
    """
    if not isinstance(data, Mapping) or not isinstance(data.get("variants"), Sequence) or isinstance(
            data.get("variants"), str):
        raise ValueError(f"{source} must hold a list 'variants' of entries with name, title, overrides, first_phase")
    out = []
    for i, entry in enumerate(data["variants"]):
        where = f"variants[{i}]"
        if not isinstance(entry, Mapping):
            raise ValueError(f"{_where(source, where)} must be a mapping with name, title, overrides, first_phase")
        for key in ("name", "title"):
            if not isinstance(entry.get(key), str) or not entry.get(key):
                raise ValueError(f"{_where(source, f'{where}.{key}')} must be a non-empty string, "
                                 f"got {entry.get(key)!r}")
        overrides = entry.get("overrides") or ()
        if isinstance(overrides, str) or not all(isinstance(o, str) for o in overrides):
            raise ValueError(f"{_where(source, f'{where}.overrides')} must be a list of strings, got {overrides!r}")
        phase = entry.get("first_phase")
        if phase is not None and not isinstance(phase, str):
            raise ValueError(f"{_where(source, f'{where}.first_phase')} must be a phase name or null, got {phase!r}")
        out.append(Variant(entry["name"], entry["title"], tuple(overrides), phase))
    names = [v.name for v in out]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"{source}: variant names {repeated} appear more than once; name each variant once")
    return tuple(out)


@dataclass(frozen=True)
class MultiSourceSpec:
    """The multi-source comparison: scenarios into one target (conf/beyond/report.yaml, ``multi_source``).

    Attributes
    ----------
    target : str
        The target environment every listed scenario shares.
    pooled : tuple of str
        Multi-source scenarios.
    single : tuple of str
        Single-source scenarios of the same target, the comparisons.
    in_main_grid : tuple of str
        Those of ``single`` whose metrics are the main grid's (``paths.metrics``), not the beyond
        pipeline's.
    agent, baseline : str
        The transferring agent shown, and the agent jumpstart and transfer ratio are measured against.
    """

    target: str
    pooled: tuple[str, ...]
    single: tuple[str, ...]
    in_main_grid: tuple[str, ...] = ()
    agent: str = "datlan_mf"
    baseline: str = "sarsa"

    @property
    def scenarios(self) -> tuple[str, ...]:
        return (*self.pooled, *self.single)


@dataclass(frozen=True)
class BeyondReportConfig:
    """Settings of the beyond report (conf/beyond/report.yaml).

    Attributes
    ----------
    groups : mapping of str to tuple of str
        Scenario groups, in order: the ablation table's scenarios and the figure's columns.
    reference : str
        The main grid's agent every variant is compared with (full DATL_AN-MF).
    main_agents : mapping of str to str
        Variants that are an agent of the main grid (``tf_fitness: datlan_tf``).
    multi_source : MultiSourceSpec
    bootstrap_resamples : int
        Resamples of the interactions ratio's interval.
    seed : int
        Root seed of those resamples (``make_rng(seed, "beyond", scenario, variant)``).
    dpi : int
    panel_size : (float, float)
        Inches per figure panel.
    paths : mapping of str to str
        ``output``: the report's folder, relative to the repository.
    """

    groups: Mapping[str, tuple[str, ...]]
    multi_source: MultiSourceSpec
    reference: str = "datlan_mf"
    main_agents: Mapping[str, str] = None  # type: ignore[assignment]
    bootstrap_resamples: int = 10_000
    seed: int = 0
    dpi: int = 120
    panel_size: tuple[float, float] = (4.2, 3.6)
    paths: Mapping[str, str] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        object.__setattr__(self, "main_agents", dict(self.main_agents or {}))
        paths = {"output": "reports/beyond"}
        unknown = sorted(set(self.paths or {}) - set(paths))
        if unknown:
            raise ValueError(f"unknown paths {unknown}; allowed are {sorted(paths)}")
        object.__setattr__(self, "paths", {**paths, **dict(self.paths or {})})
        if not self.groups or any(not s for s in self.groups.values()):
            raise ValueError("groups must name at least one group, each with at least one scenario")
        if self.bootstrap_resamples < 1:
            raise ValueError(f"bootstrap_resamples must be >= 1, got {self.bootstrap_resamples}")
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed}")

    @property
    def scenarios(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(s for group in self.groups.values() for s in group))

    @classmethod
    def from_mapping(cls, data: Mapping, source: str = "conf/beyond/report.yaml") -> BeyondReportConfig:
        """Build from the loaded YAML; a missing, unknown or mistyped key fails naming it."""
        known = {"groups", "multi_source", "reference", "main_agents", "bootstrap_resamples", "seed", "dpi",
                 "panel_size", "paths"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"{source}: unknown keys {unknown}; allowed keys are {sorted(known)}")
        for key in ("groups", "multi_source"):
            if not isinstance(data.get(key), Mapping):
                raise ValueError(f"{_where(source, key)} must be a mapping, got {data.get(key)!r}")
        groups = {}
        for name, scenarios in data["groups"].items():
            if isinstance(scenarios, str) or not isinstance(scenarios, Sequence) or not scenarios:
                raise ValueError(f"{_where(source, f'groups.{name}')} must be a non-empty list of scenarios")
            groups[str(name)] = tuple(str(s) for s in scenarios)
        multi = dict(data["multi_source"])
        allowed = {"target", "pooled", "single", "in_main_grid", "agent", "baseline"}
        if set(multi) - allowed or not {"target", "pooled", "single"} <= set(multi):
            raise ValueError(f"{_where(source, 'multi_source')} needs target, pooled, single (optional in_main_grid, "
                             f"agent, baseline), got {sorted(multi)}")
        spec = MultiSourceSpec(target=str(multi["target"]), pooled=tuple(multi["pooled"]),
                               single=tuple(multi["single"]), in_main_grid=tuple(multi.get("in_main_grid") or ()),
                               agent=str(multi.get("agent", "datlan_mf")), baseline=str(multi.get("baseline", "sarsa")))
        stray = [s for s in spec.in_main_grid if s not in spec.single]
        if stray:
            raise ValueError(f"{_where(source, 'multi_source.in_main_grid')}: {stray} are not in multi_source.single")
        values = {k: data[k] for k in ("reference", "bootstrap_resamples", "seed", "dpi", "paths") if k in data}
        if "panel_size" in data:
            values["panel_size"] = tuple(float(v) for v in data["panel_size"])
        try:
            return cls(groups=groups, multi_source=spec, main_agents=dict(data.get("main_agents") or {}), **values)
        except ValueError as err:
            raise ValueError(f"{source}: {err}") from None


# --------------------------------------------------------------------------------------------
# Ablation table
# --------------------------------------------------------------------------------------------

def _interval(values: np.ndarray, confidence: float) -> tuple[float, float, float]:
    stat = t_interval(np.asarray(values, dtype=np.float64), confidence)
    return float(stat.mean), float(stat.low), float(stat.high)


def _paired_mark(mean: float, low: float, high: float) -> str:
    """HIGHER / LOWER when the paired interval excludes 0, else ``""``."""
    if math.isnan(low) or math.isnan(high):
        return ""
    if low > 0.0:
        return HIGHER
    if high < 0.0:
        return LOWER
    return ""


def paired_ratio_interval(numerator: np.ndarray, denominator: np.ndarray, rng: np.random.Generator,
                          confidence: float, n_resamples: int) -> tuple[float, float, float]:
    """``nanmean(numerator) / nanmean(denominator)`` with a percentile bootstrap over paired entries.

    Entry ``k`` of both is seed ``k``'s run (NaN: no value, a run that did not learn). Each resample
    draws seeds with replacement and keeps the pairs together, so that a numerator equal to the
    denominator gives exactly 1 in every resample (:func:`datlan.metrics.ratio_interval` resamples two
    independent samples instead).

    Returns
    -------
    (ratio, low, high)
        NaN when either has no value; ``low``/``high`` NaN when either has fewer than two.

    >>> paired_ratio_interval(np.array([2.0, 4.0, 6.0]), np.array([1.0, 2.0, 3.0]), np.random.default_rng(0), 0.9, 50)
    (2.0, 2.0, 2.0)
    """
    a, b = np.asarray(numerator, dtype=np.float64), np.asarray(denominator, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"paired values need one shape (B,), got {a.shape} and {b.shape}")
    if not np.isfinite(a).any() or not np.isfinite(b).any():
        return math.nan, math.nan, math.nan
    ratio = float(np.nanmean(a) / np.nanmean(b))
    if np.isfinite(a).sum() < 2 or np.isfinite(b).sum() < 2:
        return ratio, math.nan, math.nan
    index = rng.integers(0, a.size, size=(n_resamples, a.size))  # (R, B): the same seeds for both
    top, bottom = a[index], b[index]
    with np.errstate(invalid="ignore", divide="ignore"):
        counts_top, counts_bottom = np.isfinite(top).sum(axis=1), np.isfinite(bottom).sum(axis=1)
        ratios = (np.nansum(top, axis=1) / counts_top) / (np.nansum(bottom, axis=1) / counts_bottom)  # (R,)
    ratios = ratios[(counts_top > 0) & (counts_bottom > 0)]
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(ratios, [alpha, 1.0 - alpha])
    return ratio, float(low), float(high)


def paired_comparison(
    reference_returns: np.ndarray,
    variant_returns: np.ndarray,
    reference_interactions: np.ndarray,
    variant_interactions: np.ndarray,
    reference_learned: np.ndarray,
    variant_learned: np.ndarray,
    config: MetricsConfig,
    rng: np.random.Generator,
) -> dict[str, float | int | str]:
    """A variant against the reference on the same seeds (row ``k`` of each array is seed ``k``'s run).

    Parameters
    ----------
    reference_returns, variant_returns : array (B, E)
        Return curves.
    reference_interactions, variant_interactions : array (B,)
        Interactions to convergence (NaN where the run did not learn).
    reference_learned, variant_learned : array (B,)
        1.0 learned, 0.0 not, NaN unknown.
    config : MetricsConfig
        Jumpstart episodes, the confidence level (tests at ``1 - confidence``), bootstrap resamples.
    rng : numpy.random.Generator
        For the interactions ratio's bootstrap.

    Returns
    -------
    dict
        ``n_seeds``, ``learned_reference``, ``learned_variant``, ``known_reference``, ``known_variant``,
        ``interactions_reference``, ``interactions`` (+ ``_low``, ``_high``), ``interactions_ratio``
        (+ ``_low``, ``_high``), ``superiority`` (P(variant needs fewer) + ties / 2), ``p_interactions``
        (two-sided), ``interactions_mark``; ``jumpstart``, ``transfer_ratio`` (each + ``_low``, ``_high``,
        ``_mark``).
    """
    ref_r, var_r = np.asarray(reference_returns, np.float64), np.asarray(variant_returns, np.float64)
    if ref_r.shape != var_r.shape or ref_r.ndim != 2:
        raise ValueError(f"paired runs need return curves of one shape (B, E), got {ref_r.shape} and {var_r.shape}")
    level = 1.0 - config.confidence
    out: dict[str, float | int | str] = {"n_seeds": int(ref_r.shape[0])}
    ref_l, var_l = np.asarray(reference_learned, np.float64), np.asarray(variant_learned, np.float64)
    ref_i, var_i = np.asarray(reference_interactions, np.float64), np.asarray(variant_interactions, np.float64)
    out["learned_reference"], out["known_reference"] = int((ref_l == 1.0).sum()), int((~np.isnan(ref_l)).sum())
    out["learned_variant"], out["known_variant"] = int((var_l == 1.0).sum()), int((~np.isnan(var_l)).sum())
    ref_ok = np.where(ref_l == 1.0, ref_i, np.nan)
    var_ok = np.where(var_l == 1.0, var_i, np.nan)
    out["interactions_reference"] = float(np.nanmean(ref_ok)) if np.isfinite(ref_ok).any() else math.nan
    mean, low, high = _interval(var_ok, config.confidence)
    out.update(interactions=mean, interactions_low=low, interactions_high=high)
    ratio, r_low, r_high = paired_ratio_interval(var_ok, ref_ok, rng, config.confidence, config.bootstrap_resamples)
    out.update(interactions_ratio=ratio, interactions_ratio_low=r_low, interactions_ratio_high=r_high)
    a, b = censor(var_i, var_l), censor(ref_i, ref_l)
    superiority = censored_superiority(a, b)
    p_less, p_greater = censored_rank_test(a, b, "less"), censored_rank_test(a, b, "greater")
    p = math.nan if math.isnan(p_less) else min(1.0, 2.0 * min(p_less, p_greater))
    out.update(superiority=superiority, p_interactions=p)
    out["interactions_mark"] = "" if math.isnan(p) or p >= level else (FEWER if superiority > 0.5 else MORE)

    first, last = config.jumpstart_first, config.jumpstart_last
    # the mean paired difference is jumpstart(var_r, ref_r).mean() (the baseline's mean early return), without
    # its rounding: an identical variant gives exactly 0
    paired = early_performance(var_r, first, last) - early_performance(ref_r, first, last)  # (B,)
    point, low, high = _interval(paired, config.confidence)
    out.update(jumpstart=point, jumpstart_low=low, jumpstart_high=high, jumpstart_mark=_paired_mark(point, low, high))

    ref_mean, var_mean = ref_r.mean(axis=0), var_r.mean(axis=0)  # (E,)
    floor = float(min(ref_mean.min(), var_mean.min()))
    point = float(transfer_ratio(var_mean, ref_mean, floor=floor))
    paired = transfer_ratio(var_r, ref_mean, floor=floor) - transfer_ratio(ref_r, ref_mean, floor=floor)  # (B,)
    _, low, high = _interval(paired, config.confidence)
    out.update(transfer_ratio=point, transfer_ratio_low=low, transfer_ratio_high=high,
               transfer_ratio_mark=_paired_mark(point, low, high))
    return out


#: Columns of :func:`ablation_table`, in order.
ABLATION_COLUMNS = (
    "group", "scenario", "variant", "title", "n_seeds", "learned_reference", "known_reference", "learned_variant",
    "known_variant", "interactions_reference", "interactions", "interactions_low", "interactions_high",
    "interactions_ratio", "interactions_ratio_low", "interactions_ratio_high", "superiority", "p_interactions",
    "interactions_mark", "jumpstart", "jumpstart_low", "jumpstart_high", "jumpstart_mark", "transfer_ratio",
    "transfer_ratio_low", "transfer_ratio_high", "transfer_ratio_mark",
)


def _learned_columns(per_seed: pd.DataFrame, scenario: str, agent: str, seeds: np.ndarray) -> tuple[np.ndarray, ...]:
    rows = per_seed[(per_seed["scenario"] == scenario) & (per_seed["agent"] == agent)].set_index("seed")
    rows = rows.reindex(seeds)
    return rows["interactions"].to_numpy(np.float64), rows["learned"].to_numpy(np.float64)


def ablation_table(
    curves: pd.DataFrame,
    per_seed: pd.DataFrame,
    variants: Sequence[Variant],
    groups: Mapping[str, Sequence[str]],
    reference: str,
    config: MetricsConfig,
    seed: int = 0,
) -> pd.DataFrame:
    """Every variant against ``reference`` in every scenario of ``groups`` (:func:`paired_comparison`).

    Parameters
    ----------
    curves : DataFrame
        Learning curves (``scenario, agent, seed, episode, return, ...``) whose ``agent`` is the
        reference's name or a variant's name.
    per_seed : DataFrame
        :func:`datlan.metrics.per_seed_metrics` of the same curves (``learned``, ``interactions``).
    variants : sequence of Variant
    groups : mapping
        Group name -> its scenarios, in order.
    reference : str
    config : MetricsConfig
        ``bootstrap_resamples`` sets the ratio's resamples (``make_rng(seed, "beyond", scenario, variant)``).

    Raises
    ------
    ValueError
        If a variant's seeds are not the reference's (runs pair by seed number).

    Returns
    -------
    DataFrame
        :data:`ABLATION_COLUMNS`, one row per (scenario, variant), in the order of ``groups`` and ``variants``.
    """
    rows = []
    for group, scenarios in groups.items():
        for scenario in scenarios:
            ref = curve_batch(curves, scenario, reference)
            ref_i, ref_l = _learned_columns(per_seed, scenario, reference, ref.seeds)
            for variant in variants:
                var = curve_batch(curves, scenario, variant.name)
                if not np.array_equal(var.seeds, ref.seeds):
                    raise ValueError(f"{scenario}: variant {variant.name} ran seeds {var.seeds.tolist()}, the "
                                     f"reference {reference} seeds {ref.seeds.tolist()}; runs pair by seed: rerun "
                                     "the variant with the reference's profile")
                var_i, var_l = _learned_columns(per_seed, scenario, variant.name, var.seeds)
                rng = make_rng(seed, "beyond", scenario, variant.name)
                row = paired_comparison(ref.returns, var.returns, ref_i, var_i, ref_l, var_l, config, rng)
                rows.append({"group": group, "scenario": scenario, "variant": variant.name, "title": variant.title,
                             **row})
    return pd.DataFrame(rows, columns=list(ABLATION_COLUMNS))


def _fmt_interval(mean: float, low: float, high: float, unit: str = "") -> str:
    if math.isnan(mean):
        return _MISSING
    if math.isnan(low):
        return f"{format_number(mean)}{unit}"
    return f"{format_number(mean)}{unit} [{format_number(low)}, {format_number(high)}]"


def _fmt_ratio(ratio: float, low: float, high: float) -> str:
    if math.isnan(ratio):
        return _MISSING
    return f"{ratio:.2f}" if math.isnan(low) else f"{ratio:.2f} [{low:.2f}, {high:.2f}]"


def ablation_markdown(table: pd.DataFrame) -> str:
    """The ablation table as markdown: one row per (scenario, variant); arrows mark significant changes."""
    header = ["Scenario", "Variant", "Learned (variant / full MF)", "Interactions to learn", "× full MF's",
              "p", "Jumpstart vs full MF", "Transfer ratio vs full MF (%)"]
    rows = []
    for r in table.to_dict("records"):
        p = _MISSING if math.isnan(r["p_interactions"]) else f"{r['p_interactions']:.3g}"
        rows.append([
            r["scenario"], r["variant"],
            f"{r['learned_variant']}/{r['known_variant']} / {r['learned_reference']}/{r['known_reference']}",
            _fmt_interval(r["interactions"], r["interactions_low"], r["interactions_high"]),
            f"{_fmt_ratio(r['interactions_ratio'], r['interactions_ratio_low'], r['interactions_ratio_high'])} "
            f"{_ARROWS[r['interactions_mark']]}".strip(),
            p,
            f"{_fmt_interval(r['jumpstart'], r['jumpstart_low'], r['jumpstart_high'])} "
            f"{_ARROWS[r['jumpstart_mark']]}".strip(),
            f"{_fmt_interval(r['transfer_ratio'], r['transfer_ratio_low'], r['transfer_ratio_high'])} "
            f"{_ARROWS[r['transfer_ratio_mark']]}".strip(),
        ])
    return markdown_table(header, rows)


# --------------------------------------------------------------------------------------------
# The generated account
# --------------------------------------------------------------------------------------------

def _names(scenarios: Sequence[str]) -> str:
    """``A``, ``A and B``, ``A, B and C``.

    >>> _names(["S1"]), _names(["S1", "S3"]), _names(["S1", "S3", "L2"])
    ('S1', 'S1 and S3', 'S1, S3 and L2')
    """
    scenarios = list(scenarios)
    if len(scenarios) <= 1:
        return "".join(scenarios)
    return f"{', '.join(scenarios[:-1])} and {scenarios[-1]}"


_PHRASES = {
    ("interactions_mark", MORE): "more interactions to learn",
    ("interactions_mark", FEWER): "fewer interactions to learn",
    ("jumpstart_mark", HIGHER): "a higher jumpstart",
    ("jumpstart_mark", LOWER): "a lower jumpstart",
    ("transfer_ratio_mark", HIGHER): "a higher transfer ratio",
    ("transfer_ratio_mark", LOWER): "a lower transfer ratio",
}


def _significantly(phrase: str) -> str:
    """``more ...`` -> ``significantly more ...``, ``a lower ...`` -> ``a significantly lower ...``."""
    return f"a significantly {phrase[2:]}" if phrase.startswith("a ") else f"significantly {phrase}"


def _marked(rows: pd.DataFrame) -> pd.Series:
    return (rows["interactions_mark"] != "") | (rows["jumpstart_mark"] != "") | (rows["transfer_ratio_mark"] != "")


def ablation_account(table: pd.DataFrame, variants: Sequence[Variant], reference_label: str = "full DATL_AN-MF"
                     ) -> list[str]:
    """Sentences, chosen from the table's marks, on which variant changed what where.

    One sentence per variant (what changed significantly, in which scenarios, and how many
    scenarios showed no significant change), then a closing sentence ranking the variants by the
    scenarios where their interactions to learn changed significantly.
    """
    lines = []
    counts = {}
    for variant in variants:
        rows = table[table["variant"] == variant.name]
        if rows.empty:
            continue
        found: dict[tuple[str, ...], list[str]] = {}  # scenarios -> the changes seen in exactly those
        for (column, mark), phrase in _PHRASES.items():
            where = tuple(rows.loc[rows[column] == mark, "scenario"])
            if where:
                found.setdefault(where, []).append(phrase)
        every = len(rows)
        parts = [f"{_significantly(_names(phrases))} in {'every scenario' if len(where) == every else _names(where)}"
                 for where, phrases in found.items()]
        quiet = rows.loc[~_marked(rows), "scenario"].tolist()
        counts[variant.name] = int((rows["interactions_mark"] != "").sum())
        # a title with parentheses of its own is not put in parentheses
        head = f"`{variant.name}`, {variant.title}" if "(" in variant.title else f"`{variant.name}` ({variant.title})"
        if not parts:
            lines.append(f"{head}: no significant change against {reference_label} in any of its {len(rows)} "
                         "scenarios.")
            continue
        tail = f"; no significant change in {_names(quiet)}" if quiet else ""
        lines.append(f"{head}: {'; '.join(parts)}{tail}.")
    moved = sorted(((n, name) for name, n in counts.items() if n), key=lambda t: (-t[0], t[1]))
    if moved:
        n_scen = table["scenario"].nunique()
        listed = ", ".join(f"`{name}` ({n} of {n_scen})" for n, name in moved)
        lines.append(f"Interactions to learn changed significantly most often with {listed}.")
    still = [name for name, n in counts.items() if n == 0]
    if still:
        lines.append(f"Interactions to learn never changed significantly with {_names([f'`{s}`' for s in still])}.")
    return lines


# --------------------------------------------------------------------------------------------
# The figure
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Panel:
    """One row of :func:`ablation_figure`: a statistic of the ablation table, its neutral value
    and the test that fills its markers (each panel's markers by its own statistic's test, so
    that a filled marker always sits on the side of the neutral line its test found)."""

    label: str
    value: Callable[[pd.Series], float]
    interval: Callable[[pd.Series], tuple[float, float]] | None
    filled: Callable[[pd.Series], bool]
    neutral: float
    log: bool
    limits: tuple[float, float] | None = None


def _outside(low: float, high: float, neutral: float) -> bool:
    return bool(np.isfinite(low) and np.isfinite(high) and (low > neutral or high < neutral))


_PANELS = (
    # the censored rank test's own effect: where it is significant, the marker is on its side
    _Panel("P(variant run needs more interactions)\n(a run that never learned needs the most)",
           lambda r: 1.0 - float(r["superiority"]), None, lambda r: r["interactions_mark"] != "", 0.5, False,
           (0.0, 1.0)),
    _Panel("interactions to learn, variant / full MF\n(means over the learned runs)",
           lambda r: float(r["interactions_ratio"]),
           lambda r: (float(r["interactions_ratio_low"]), float(r["interactions_ratio_high"])),
           lambda r: _outside(float(r["interactions_ratio_low"]), float(r["interactions_ratio_high"]), 1.0), 1.0,
           True),
    _Panel("transfer ratio vs full MF (%)", lambda r: float(r["transfer_ratio"]),
           lambda r: (float(r["transfer_ratio_low"]), float(r["transfer_ratio_high"])),
           lambda r: r["transfer_ratio_mark"] != "", 0.0, False),
)


def ablation_figure(table: pd.DataFrame, variants: Sequence[Variant], panel_size: tuple[float, float], dpi: int,
                    confidence: float) -> Figure:
    """Per scenario group (columns), one marker per variant and scenario, in three rows:

    1. the probability that a run of the variant needs more interactions to learn than a run of
       full MF (``1 - superiority``, a run that never learned needing the most), filled where the
       censored rank test of the table's arrows is significant;
    2. the ratio of the mean interactions to learn over the learned runs, variant / full MF (log
       scale), with its paired bootstrap interval, filled where that interval excludes 1; a variant
       none of whose runs learned (where some of full MF's did) has no ratio: a triangle at the
       panel's right edge marks it;
    3. the transfer ratio against full MF with its paired t interval, filled where it excludes 0.

    Rows 1 and 2 can disagree: row 2 drops the runs that never learned, and a few long runs move
    a mean but not the ranks (docs/ablations.md)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    groups = list(dict.fromkeys(table["group"]))
    figure, axes = new_figure(len(_PANELS), len(groups), panel_size, dpi)
    names = [v.name for v in variants]
    for col, group in enumerate(groups):
        rows = table[table["group"] == group]
        scenarios = list(dict.fromkeys(rows["scenario"]))
        colors = {s: f"C{i}" for i, s in enumerate(scenarios)}
        offsets = np.linspace(0.3, -0.3, len(scenarios)) if len(scenarios) > 1 else np.zeros(1)
        for row_i, panel in enumerate(_PANELS):
            ax = axes[row_i, col]
            ax.axvline(panel.neutral, color="0.4", linewidth=0.8, linestyle="--")
            edge = ax.get_yaxis_transform()  # x in axes coordinates, y in data
            drawn = points = 0  # markers; markers at a data x (the triangles sit at the panel's edge)
            for s_i, scenario in enumerate(scenarios):
                in_s = rows[rows["scenario"] == scenario].set_index("variant")
                for v_i, name in enumerate(names):
                    if name not in in_s.index:
                        continue
                    r = in_s.loc[name]
                    y = len(names) - 1 - v_i + offsets[s_i]
                    face = colors[scenario] if panel.filled(r) else "white"
                    x = panel.value(r)
                    if math.isnan(x) or (panel.log and x <= 0):
                        if panel.log and r["learned_variant"] == 0 and r["learned_reference"] > 0:
                            ax.plot([0.97], [y], marker=">", markersize=5, color=colors[scenario],
                                    markerfacecolor=face, linestyle="none", transform=edge)
                            drawn += 1
                        continue
                    drawn += 1
                    points += 1
                    if panel.interval is not None:
                        low, high = panel.interval(r)
                        if np.isfinite(low) and np.isfinite(high) and (not panel.log or low > 0):
                            ax.plot([low, high], [y, y], color=colors[scenario], linewidth=1.0)
                    ax.plot([x], [y], marker="o", markersize=4.5, color=colors[scenario], markerfacecolor=face,
                            linestyle="none")
            if panel.limits is not None:
                ax.set_xlim(*panel.limits)
            if panel.log:
                ax.set_xscale("log")
                if not points:
                    ax.set_xlim(0.5, 2.0)
                low, high = ax.get_xlim()
                subs = (1.0, 2.0, 5.0) if high / low > 8.0 else (1.0, 1.5, 2.0, 3.0, 5.0, 7.0)
                ax.xaxis.set_major_locator(LogLocator(base=10, subs=subs))
                ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
                ax.xaxis.set_minor_formatter(NullFormatter())
            if not drawn:
                ax.text(0.5, 0.5, "no variant and full MF runs\nboth learned: nothing to compare" if panel.log
                        else "no data", transform=ax.transAxes, ha="center", va="center", fontsize="small",
                        color="0.3")
            ax.set_yticks(range(len(names)), names[::-1], fontsize="small")
            ax.set_ylim(-0.6, len(names) - 0.4)
            ax.set_xlabel(panel.label, fontsize="small")
            if row_i == 0:
                ax.set_title(f"{group} ({', '.join(scenarios)})", fontsize="medium")
        handles = [axes[-1, col].plot([], [], marker="o", color=colors[s], linestyle="none", label=s)[0]
                   for s in scenarios]
        axes[-1, col].legend(handles=handles, fontsize="x-small", loc="upper center", bbox_to_anchor=(0.5, -0.2),
                             ncol=len(scenarios), frameon=False)
    figure.suptitle(f"Ablations against full DATL_AN-MF on the same seeds ({confidence:.0%} intervals; filled = "
                    "significant by the row's own test; ▶ at the right edge: no run of the variant learned)",
                    fontsize="medium")
    return figure


# --------------------------------------------------------------------------------------------
# Multi-source
# --------------------------------------------------------------------------------------------

#: Columns of :func:`multi_source_table`, in order.
MULTI_COLUMNS = (
    "scenario", "kind", "sources", "n_seeds", "learned", "known", "interactions", "interactions_low",
    "interactions_high", "pct_of_baseline", "pct_low", "pct_high", "baseline_learned", "baseline_known",
    "jumpstart", "jumpstart_low", "jumpstart_high", "transfer_ratio", "transfer_ratio_low", "transfer_ratio_high",
)


def multi_source_table(curves: pd.DataFrame, per_seed: pd.DataFrame, spec: MultiSourceSpec,
                       sources: Mapping[str, Sequence[str]], config: MetricsConfig, seed: int = 0) -> pd.DataFrame:
    """The agent of ``spec`` in every multi- and single-source scenario of ``spec``, against ``spec.baseline``.

    Parameters
    ----------
    curves, per_seed : DataFrame
        compute_metrics' curves and per-seed metrics (:func:`datlan.metrics.metrics_wide`) of the scenarios.
    sources : mapping
        Scenario -> its source environments.

    Returns
    -------
    DataFrame
        :data:`MULTI_COLUMNS`; jumpstart and transfer ratio as :func:`datlan.metrics.per_seed_metrics`
        computes them against a baseline (its mean curve; the floor of both mean curves), with t intervals
        over the agent's seeds; ``pct_of_baseline`` = 100 x mean interactions over the learned runs of the agent
        / of the baseline, bootstrap interval (``make_rng(seed, "beyond", "multi", scenario)``).
    """
    rows = []
    for kind, names in (("pooled", spec.pooled), ("single", spec.single)):
        for scenario in names:
            agent = curve_batch(curves, scenario, spec.agent)
            base = curve_batch(curves, scenario, spec.baseline)
            a_i, a_l = _learned_columns(per_seed, scenario, spec.agent, agent.seeds)
            b_i, b_l = _learned_columns(per_seed, scenario, spec.baseline, base.seeds)
            a_ok, b_ok = np.where(a_l == 1.0, a_i, np.nan), np.where(b_l == 1.0, b_i, np.nan)
            mean, low, high = _interval(a_ok, config.confidence)
            pct = ratio_interval(a_ok, b_ok, make_rng(seed, "beyond", "multi", scenario), config.confidence,
                                 config.bootstrap_resamples)
            js = jumpstart(agent.returns, base.returns, config.jumpstart_first, config.jumpstart_last)
            a_mean, b_mean = agent.returns.mean(axis=0), base.returns.mean(axis=0)
            tr = transfer_ratio(agent.returns, b_mean, floor=float(min(a_mean.min(), b_mean.min())))
            js_i, tr_i = _interval(js, config.confidence), _interval(tr, config.confidence)
            rows.append({
                "scenario": scenario, "kind": kind, "sources": " + ".join(sources.get(scenario, ())),
                "n_seeds": int(agent.seeds.size), "learned": int((a_l == 1.0).sum()),
                "known": int((~np.isnan(a_l)).sum()), "interactions": mean, "interactions_low": low,
                "interactions_high": high, "pct_of_baseline": 100.0 * pct[0], "pct_low": 100.0 * pct[1],
                "pct_high": 100.0 * pct[2], "baseline_learned": int((b_l == 1.0).sum()),
                "baseline_known": int((~np.isnan(b_l)).sum()), "jumpstart": js_i[0], "jumpstart_low": js_i[1],
                "jumpstart_high": js_i[2], "transfer_ratio": tr_i[0], "transfer_ratio_low": tr_i[1],
                "transfer_ratio_high": tr_i[2],
            })
    return pd.DataFrame(rows, columns=list(MULTI_COLUMNS))


def _censored_runs(per_seed: pd.DataFrame, scenario: str, agent: str) -> np.ndarray:
    rows = per_seed[(per_seed["scenario"] == scenario) & (per_seed["agent"] == agent)]
    return censor(rows["interactions"].to_numpy(np.float64), rows["learned"].to_numpy(np.float64))


def best_single_source(per_seed: pd.DataFrame, spec: MultiSourceSpec) -> str:
    """The single-source scenario whose agent needs the fewest interactions to learn.

    Ranked by the mean over the other single sources of :func:`datlan.metrics.censored_superiority`
    (every run, a run that did not learn counted as needing more than any that did), ties broken by
    more learned runs, then the lower mean over the learned runs, then the name.
    """
    runs = {s: _censored_runs(per_seed, s, spec.agent) for s in spec.single}

    def key(s: str) -> tuple[float, float, float, str]:
        others = [censored_superiority(runs[s], runs[o]) for o in spec.single if o != s]
        score = float(np.mean(others)) if others else 0.5
        finite = runs[s][np.isfinite(runs[s])]
        return (-score, -float(finite.size), float(finite.mean()) if finite.size else math.inf, s)

    return min(spec.single, key=key)


def multi_source_account(table: pd.DataFrame, per_seed: pd.DataFrame, spec: MultiSourceSpec, level: float,
                         label: Callable[[str], str] = str) -> list[str]:
    # ``label``: an agent's display name (conf/report's agents, DATL_AN-MF)
    """Sentences: the best single source, and each multi-source scenario against it (two-sided censored test)."""
    best = best_single_source(per_seed, spec)
    by = table.set_index("scenario")
    b = by.loc[best]
    interactions = _fmt_interval(b["interactions"], b["interactions_low"], b["interactions_high"])
    lines = [f"The best single source into {spec.target} is {best} ({b['sources']}): {label(spec.agent)} learned in "
             f"{b['learned']}/{b['known']} runs, interactions to learn {interactions}."]
    ref = _censored_runs(per_seed, best, spec.agent)
    for scenario in spec.pooled:
        runs = _censored_runs(per_seed, scenario, spec.agent)
        superiority = censored_superiority(runs, ref)
        p_less, p_greater = censored_rank_test(runs, ref, "less"), censored_rank_test(runs, ref, "greater")
        p = math.nan if math.isnan(p_less) else min(1.0, 2.0 * min(p_less, p_greater))
        r = by.loc[scenario]
        head = (f"{scenario} ({r['sources']}): learned in {r['learned']}/{r['known']} runs, interactions to learn "
                f"{_fmt_interval(r['interactions'], r['interactions_low'], r['interactions_high'])}")
        if math.isnan(p):
            verdict = f"too few runs to compare with {best}"
        elif p < level:
            verdict = (f"significantly {'fewer' if superiority > 0.5 else 'more'} interactions to learn than {best} "
                       f"(censored rank test, p = {p:.3g})")
        else:
            verdict = f"no significant difference in interactions to learn from {best} (p = {p:.3g})"
        lines.append(f"{head}; {verdict}.")
    return lines


def multi_markdown(table: pd.DataFrame, baseline_label: str) -> str:
    header = ["Scenario", "Sources", "Learned", "Interactions to learn", f"% of {baseline_label}'s",
              f"Jumpstart vs {baseline_label}", f"Transfer ratio vs {baseline_label} (%)"]
    rows = []
    for r in table.to_dict("records"):
        rows.append([r["scenario"], r["sources"], f"{r['learned']}/{r['known']}",
                     _fmt_interval(r["interactions"], r["interactions_low"], r["interactions_high"]),
                     _fmt_interval(r["pct_of_baseline"], r["pct_low"], r["pct_high"]),
                     _fmt_interval(r["jumpstart"], r["jumpstart_low"], r["jumpstart_high"]),
                     _fmt_interval(r["transfer_ratio"], r["transfer_ratio_low"], r["transfer_ratio_high"])])
    return markdown_table(header, rows)


# --------------------------------------------------------------------------------------------
# The whole report
# --------------------------------------------------------------------------------------------

@dataclass
class BeyondReport:
    """The beyond report in memory: ``texts`` by relative path, ``figures`` by relative path (PNG)."""

    texts: dict[str, str]
    figures: dict[str, Figure]
    dpi: int


def _clean(x: float) -> float | None:
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)


def headline_metrics(ablations: pd.DataFrame, multi: pd.DataFrame | None, best: str | None) -> dict:
    """``{"ablations": {variant: {scenario: {...}}}, "multi_source": {scenario: {...}}}`` for ``dvc exp show``."""
    out: dict = {"ablations": {}}
    for r in ablations.to_dict("records"):
        out["ablations"].setdefault(r["variant"], {})[r["scenario"]] = {
            "interactions_ratio": _clean(r["interactions_ratio"]),
            "learned_share": _clean(r["learned_variant"] / r["known_variant"] if r["known_variant"] else math.nan),
            "jumpstart": _clean(r["jumpstart"]),
            "transfer_ratio": _clean(r["transfer_ratio"]),
        }
    if multi is not None:
        out["multi_source"] = {r["scenario"]: {
            "interactions_pct_of_baseline": _clean(r["pct_of_baseline"]),
            "learned_share": _clean(r["learned"] / r["known"] if r["known"] else math.nan),
            "jumpstart": _clean(r["jumpstart"]),
            "transfer_ratio": _clean(r["transfer_ratio"]),
        } for r in multi.to_dict("records")}
        out["multi_source_best_single"] = best
    return out


def build_beyond_report(
    ablation_curves: pd.DataFrame,
    ablation_per_seed: pd.DataFrame,
    variants: Sequence[Variant],
    config: BeyondReportConfig,
    metrics: MetricsConfig,
    multi_curves: pd.DataFrame | None = None,
    multi_per_seed: pd.DataFrame | None = None,
    sources: Mapping[str, Sequence[str]] | None = None,
    run_line: str = "",
    label: Callable[[str], str] = str,
) -> BeyondReport:
    """The page, the tables (CSV, markdown), the figure and metrics.json of the beyond report.

    ``metrics.bootstrap_resamples`` is replaced by ``config.bootstrap_resamples``; the multi-source part is
    left out when ``multi_curves`` is None. ``label`` gives an agent's display name (conf/report's agents).
    """
    import dataclasses

    metrics = dataclasses.replace(metrics, bootstrap_resamples=config.bootstrap_resamples)
    level = 1.0 - metrics.confidence
    table = ablation_table(ablation_curves, ablation_per_seed, variants, config.groups, config.reference, metrics,
                           config.seed)
    texts = {"tables/ablations.csv": table.to_csv(index=False, lineterminator="\n"),
             "tables/ablations.md": ablation_markdown(table)}
    account = ablation_account(table, variants)
    figures = {"figures/ablations.png": ablation_figure(table, variants, config.panel_size, config.dpi,
                                                        metrics.confidence)}
    multi = best = None
    multi_lines: list[str] = []
    if multi_curves is not None:
        spec = config.multi_source
        multi = multi_source_table(multi_curves, multi_per_seed, spec, sources or {}, metrics, config.seed)
        best = best_single_source(multi_per_seed, spec)
        multi_lines = multi_source_account(multi, multi_per_seed, spec, level, label)
        texts["tables/multi_source.csv"] = multi.to_csv(index=False, lineterminator="\n")
        texts["tables/multi_source.md"] = multi_markdown(multi, label(spec.baseline))
    texts["metrics.json"] = json.dumps(headline_metrics(table, multi, best), indent=2, sort_keys=True,
                                       allow_nan=False) + "\n"
    texts["README.md"] = _page(table, variants, account, multi, multi_lines, config, metrics, run_line, label)
    return BeyondReport(texts=texts, figures=figures, dpi=config.dpi)


def _page(table, variants, account, multi, multi_lines, config, metrics, run_line, label) -> str:
    pct = f"{metrics.confidence:.0%}"
    level = f"{1.0 - metrics.confidence:.2g}"
    lines = ["# Beyond the paper: ablations and multi-source transfer", ""]
    if run_line:
        lines += [run_line, ""]
    lines += [
        "Generated by `python -m stages.beyond_report` (docs/ablations.md); every number below is computed "
        "from this run.", "",
        "## Ablations", "",
        f"Each variant is {label(config.reference)} with one part changed, compared with full "
        f"{label(config.reference)} (`{config.reference}` of the main grid) on the same seeds, paired by seed "
        "number.", "",
        "| Variant | What changes | Overrides | Reruns from |", "|---|---|---|---|",
    ]
    for v in variants:
        overrides = " ".join(f"`{o}`" for o in v.overrides) or "none"
        agent = config.main_agents.get(v.name, "?")
        phase = v.first_phase or f"no rerun: {label(agent)} (`{agent}`) of the main grid"
        lines.append(f"| `{v.name}` | {v.title} | {overrides} | {phase} |")
    lines += [
        "",
        f"Interactions to learn: the mean over the runs that learned (docs/metrics.md, \"Learned runs\") with a "
        f"{pct} t interval, and its ratio to full MF's with a {pct} bootstrap interval over the paired seeds; ↑/↓ "
        "marks a significant "
        f"change by the two-sided censored rank test at level {level} (Gehan's test, a run that did not learn "
        "ranked last: the test the report's claims use, and the one that keeps the runs a harmful change "
        "leaves unlearned; it ignores the pairing, which makes it conservative). Jumpstart and transfer ratio "
        f"(docs/method.md, Metrics) of the variant against full MF: {pct} t intervals of the per-seed paired "
        "differences; ↑/↓ when the interval excludes 0 (a paired t-test). Learned: runs that learned / runs "
        "whose status is known, variant then full MF.", "",
        "### What matters where", "",
        *[f"- {line}" for line in account], "",
        "![Ablations](figures/ablations.png)", "",
        "### The table", "",
        ablation_markdown(table), "",
        "CSV: [tables/ablations.csv](tables/ablations.csv).", "",
    ]
    if multi is not None:
        spec = config.multi_source
        lines += [
            "## Multi-source transfer", "",
            f"{label(spec.agent)} into {spec.target} from several sources pooled into one source domain "
            "(docs/transfer.md), beside the single sources into the same target. Jumpstart and transfer ratio "
            f"against {label(spec.baseline)} (docs/method.md, Metrics, with {label(spec.baseline)} as the baseline), "
            f"{pct} t intervals over seeds; % of {label(spec.baseline)}'s: mean interactions over the learned runs, "
            f"{pct} bootstrap interval. The best single source: the one whose runs need fewer interactions than the "
            "other single sources' runs (mean censored superiority); each pooled scenario is compared with it by the "
            f"two-sided censored rank test at level {level}.", "",
            *[f"- {line}" for line in multi_lines], "",
            multi_markdown(multi, label(spec.baseline)), "",
            "CSV: [tables/multi_source.csv](tables/multi_source.csv).", "",
        ]
    return "\n".join(lines).rstrip("\n") + "\n"

