"""Taylor & Stone (2009) metrics on arrays, as docs/method.md (Metrics) defines them.

Glossary (paper section 5, Tables 1-3):

- ``convergence_episode``, ``interactions_to_convergence``: the tables' "# Interactions".
- ``jumpstart``, ``asymptotic_performance``, ``transfer_ratio``, ``time_to_threshold``: Table 3.
- ``per_seed_metrics``, ``summarize``: every metric of docs/method.md (Metrics) from the pipeline's tables.
- ``SuccessTarget``, ``learned_by_steps``, ``learned_by_victory``: whether a run learned;
  ``censor``, ``censored_superiority``, ``censored_rank_test``: interactions where some runs
  did not (docs/metrics.md, "Learned runs").
- ``scenario_room_accuracy``: does the DANN assign target cells to the source skill of their room
  (docs/metrics.md, "DANN room accuracy").
- ``iqm``, ``stratified_bootstrap_iqm``, ``bootstrap_curve_band``, ``ratio_interval``: the figures'
  aggregates and intervals (interquartile mean over runs, bootstrap bands, a share's interval).
"""

from datlan.metrics.aggregate import bootstrap_curve_band, iqm, ratio_interval, stratified_bootstrap_iqm
from datlan.metrics.config import PERFORMANCE_MEASURES, MetricsConfig
from datlan.metrics.intervals import SeedSummary, bootstrap_interval, t_interval
from datlan.metrics.learned import (
    STEPS,
    VICTORY,
    SuccessTarget,
    censor,
    censored_rank_test,
    censored_superiority,
    learned_by_steps,
    learned_by_victory,
    victory_rate,
)
from datlan.metrics.learning import (
    convergence_episode,
    final_level,
    interactions_to_convergence,
    moving_average,
    total_interactions,
)
from datlan.metrics.skills import ROOM_ACCURACY_COLUMNS, region_rooms, room_accuracy, scenario_room_accuracy
from datlan.metrics.summary import (
    METRIC_COLUMNS,
    CurveBatch,
    curve_batch,
    greedy_performance,
    interaction_shares,
    learning_curve_bands,
    metrics_json,
    metrics_long,
    metrics_wide,
    per_seed_metrics,
    summarize,
    with_performance,
)
from datlan.metrics.transfer import (
    ThresholdTime,
    area_under_curve,
    asymptotic_performance,
    early_performance,
    jumpstart,
    time_to_threshold,
    transfer_ratio,
)

__all__ = [
    "iqm",
    "stratified_bootstrap_iqm",
    "bootstrap_curve_band",
    "ratio_interval",
    "MetricsConfig",
    "PERFORMANCE_MEASURES",
    "STEPS",
    "VICTORY",
    "SuccessTarget",
    "learned_by_steps",
    "learned_by_victory",
    "victory_rate",
    "censor",
    "censored_superiority",
    "censored_rank_test",
    "ROOM_ACCURACY_COLUMNS",
    "region_rooms",
    "room_accuracy",
    "scenario_room_accuracy",
    "SeedSummary",
    "t_interval",
    "bootstrap_interval",
    "moving_average",
    "final_level",
    "convergence_episode",
    "interactions_to_convergence",
    "total_interactions",
    "early_performance",
    "jumpstart",
    "asymptotic_performance",
    "area_under_curve",
    "transfer_ratio",
    "ThresholdTime",
    "time_to_threshold",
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
