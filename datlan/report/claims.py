"""The paper's qualitative claims, checked on its own numbers and on this run's.

A claim is judged on means over seeds ("holds"), and separately on the seeds' spread
("significant": every compared pair differs in the claimed direction by a one-sided Welch
t-test, or, for ``positive``, a one-sample t-test). Non-strict relations (``>=``) hold on ties
but their significance tests the strict direction. A claim is ``n/a`` when a needed value is
missing (an agent not run, a paper cell not printed, fewer than two seeds for a test).

Interactions to convergence exist only for runs that learned (:data:`CENSORED_BY`). A claim on
them compares every run, a run that did not learn counting as needing more interactions than
any run that learned (censored, ranked last): it holds when, for each compared pair, a run of
the claimed winner needs fewer interactions than a run of the other with probability above 1/2
(ties count half; :func:`datlan.metrics.censored_superiority`), and it is significant when a
one-sided Mann-Whitney test on those ranks (Gehan's test for this censoring) is below the level.
Runs whose learned status is unknown are left out; with none known the claim is ``n/a``.
"""

from __future__ import annotations

import math
import operator
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from datlan.metrics.learned import censor, censored_rank_test, censored_superiority
from datlan.report.config import ClaimSpec, ReportConfig

__all__ = ["ClaimResult", "claim_text", "evaluate_claim", "HOLDS", "FAILS", "UNKNOWN", "CENSORED_BY"]

HOLDS, FAILS, UNKNOWN = "yes", "no", "n/a"
_COMPARE = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge}
#: Measures defined only for learned runs -> the per-seed column that says whether a run learned.
CENSORED_BY = {"interactions": "learned", "convergence_episode": "learned"}


@dataclass(frozen=True)
class ClaimResult:
    """Outcome of one claim in one scenario: each field is :data:`HOLDS`, :data:`FAILS` or :data:`UNKNOWN`."""

    claim: str
    paper: str
    ours: str
    significant: str


def claim_text(spec: ClaimSpec, config: ReportConfig) -> str:
    """The claim in words, e.g. ``DATL_AN-MF < GSL < SARSA``."""
    if spec.kind == "chain":
        return f" {spec.relation} ".join(config.label(a) for a in spec.agents)
    if spec.kind == "best":
        others = ", ".join(config.label(a) for a in spec.agents[1:])
        return f"{config.label(spec.agents[0])} {spec.relation} each of {others}"
    if spec.kind == "positive":
        return "> 0"
    return "reached in every seed"


def _pairs(spec: ClaimSpec) -> list[tuple[str, str]]:
    if spec.kind == "chain":
        return list(zip(spec.agents[:-1], spec.agents[1:], strict=True))
    return [(spec.agents[0], other) for other in spec.agents[1:]]


def _ordered(values: dict[str, float], spec: ClaimSpec) -> str:
    if any(math.isnan(values.get(a, math.nan)) for a in spec.agents):
        return UNKNOWN
    compare = _COMPARE[spec.relation]
    return HOLDS if all(compare(values[a], values[b]) for a, b in _pairs(spec)) else FAILS


def _welch(a: np.ndarray, b: np.ndarray, relation: str, level: float) -> str:
    a, b = a[~np.isnan(a)], b[~np.isnan(b)]
    if a.size < 2 or b.size < 2:
        return UNKNOWN
    if np.all(a == a[0]) and np.all(b == b[0]):  # no spread: the means decide
        return HOLDS if _COMPARE[relation.rstrip("=")](a[0], b[0]) else FAILS
    alternative = "less" if relation.startswith("<") else "greater"
    with warnings.catch_warnings():  # one constant sample: scipy warns about precision, the test is still valid
        warnings.simplefilter("ignore", RuntimeWarning)
        p = stats.ttest_ind(a, b, equal_var=False, alternative=alternative).pvalue
    return HOLDS if p < level else FAILS


def _censored(a: np.ndarray, b: np.ndarray, relation: str, level: float) -> tuple[str, str]:
    """(holds, significant) of ``a relation b`` on censored samples (+inf = did not learn)."""
    if a.size == 0 or b.size == 0:
        return UNKNOWN, UNKNOWN
    superiority = censored_superiority(a, b)  # P(a < b) + P(a = b) / 2
    holds = HOLDS if _COMPARE[relation](0.5, superiority) else FAILS
    p = censored_rank_test(a, b, "less" if relation.startswith("<") else "greater")
    significant = UNKNOWN if math.isnan(p) else (HOLDS if p < level else FAILS)
    return holds, significant


def evaluate_claim(
    spec: ClaimSpec, scenario: str, summary: pd.DataFrame, per_seed: pd.DataFrame, config: ReportConfig
) -> ClaimResult:
    """Check ``spec`` in ``scenario`` on the paper's numbers and on ours.

    Parameters
    ----------
    spec : ClaimSpec
    scenario : str
    summary : DataFrame
        :func:`datlan.metrics.summarize` output.
    per_seed : DataFrame
        :func:`datlan.metrics.per_seed_metrics` output (for the significance tests).
    config : ReportConfig
        Agent labels, the paper's numbers and the significance level.
    """
    rows = summary[(summary["scenario"] == scenario) & (summary["metric"] == spec.measure)]
    means = dict(zip(rows["agent"], rows["mean"], strict=True))
    seeds = per_seed[per_seed["scenario"] == scenario]

    def samples(agent: str) -> np.ndarray:
        return seeds.loc[seeds["agent"] == agent, spec.measure].to_numpy(dtype=np.float64)

    table_agent = config.tables[spec.table].agents[0]
    if spec.kind in ("chain", "best") and spec.measure in CENSORED_BY:
        paper = {a: config.paper.value(spec.table, scenario, spec.measure, a)[0] for a in spec.agents}
        paper_holds = _ordered(paper, spec)
        status = CENSORED_BY[spec.measure]

        def censored(agent: str) -> np.ndarray:
            rows = seeds[seeds["agent"] == agent]
            return censor(rows[spec.measure].to_numpy(dtype=np.float64), rows[status].to_numpy(dtype=np.float64))

        pairs = [_censored(censored(a), censored(b), spec.relation, config.significance_level) for a, b in _pairs(spec)]
        holds = [h for h, _ in pairs]
        ours = UNKNOWN if UNKNOWN in holds else (HOLDS if all(h == HOLDS for h in holds) else FAILS)
        tests = [t for _, t in pairs]
    elif spec.kind in ("chain", "best"):
        paper = {a: config.paper.value(spec.table, scenario, spec.measure, a)[0] for a in spec.agents}
        paper_holds = _ordered(paper, spec)
        ours = _ordered(means, spec)
        tests = [_welch(samples(a), samples(b), spec.relation, config.significance_level) for a, b in _pairs(spec)]
    elif spec.kind == "positive":
        paper_value = config.paper.value(spec.table, scenario, spec.measure, table_agent)[0]
        paper_holds = UNKNOWN if math.isnan(paper_value) else (HOLDS if paper_value > 0 else FAILS)
        mean = means.get(table_agent, math.nan)
        ours = UNKNOWN if math.isnan(mean) else (HOLDS if mean > 0 else FAILS)
        x = samples(table_agent)
        x = x[~np.isnan(x)]
        if x.size < 2:
            tests = [UNKNOWN]
        elif np.all(x == x[0]):
            tests = [HOLDS if x[0] > 0 else FAILS]
        else:
            p = stats.ttest_1samp(x, 0.0, alternative="greater").pvalue
            tests = [HOLDS if p < config.significance_level else FAILS]
    else:  # reached: the paper reports a time, so its runs reached the threshold
        paper_value = config.paper.value(spec.table, scenario, spec.measure, table_agent)[0]
        paper_holds = UNKNOWN if math.isnan(paper_value) else HOLDS
        row = rows[rows["agent"] == table_agent]
        if row.empty or int(row["n_seeds"].iloc[0]) == 0:
            ours = UNKNOWN
        else:
            ours = HOLDS if int(row["n_valid"].iloc[0]) == int(row["n_seeds"].iloc[0]) else FAILS
        tests = [UNKNOWN]
    if ours == UNKNOWN or UNKNOWN in tests:
        significant = UNKNOWN
    elif ours == FAILS:
        significant = FAILS
    else:
        significant = HOLDS if all(t == HOLDS for t in tests) else FAILS
    return ClaimResult(claim=claim_text(spec, config), paper=paper_holds, ours=ours, significant=significant)
