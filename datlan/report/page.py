"""The generated report page (``reports/README.md``): tables, figures, and which claims held.

Every sentence that states a result is computed from the tables passed in; nothing about the
outcome is typed here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import pandas as pd

from datlan.report.claims import FAILS, HOLDS, UNKNOWN
from datlan.report.tables import MEASURE_NAMES, ComparisonTable, markdown_table

__all__ = ["RunDescription", "describe_run", "ClaimOutcome", "claim_outcomes", "report_page"]


@dataclass(frozen=True)
class RunDescription:
    """What was run: scenarios, agents, seeds and episodes found in the learning curves."""

    scenarios: tuple[str, ...]
    agents: tuple[str, ...]
    seeds: tuple[int, ...]
    episodes: tuple[int, ...]  # distinct run lengths
    #: (scenarios, their seeds) per distinct seed set, the largest set first: a profile may run a
    #: world set at fewer seeds (``profile.max_seeds``).
    seed_groups: tuple[tuple[tuple[str, ...], tuple[int, ...]], ...] = ()


def describe_run(curves: pd.DataFrame) -> RunDescription:
    """Read the run's extent off its learning curves."""
    lengths = curves.groupby(["scenario", "agent", "seed"])["episode"].nunique()
    by_seeds: dict[tuple[int, ...], list[str]] = {}
    for scenario, seeds in curves.groupby("scenario")["seed"]:
        by_seeds.setdefault(tuple(int(s) for s in sorted(seeds.unique())), []).append(str(scenario))
    return RunDescription(
        scenarios=tuple(sorted(curves["scenario"].unique())),
        agents=tuple(sorted(curves["agent"].unique())),
        seeds=tuple(int(s) for s in sorted(curves["seed"].unique())),
        episodes=tuple(int(n) for n in sorted(lengths.unique())),
        seed_groups=tuple((tuple(sorted(names)), seeds)
                          for seeds, names in sorted(by_seeds.items(), key=lambda kv: (-len(kv[0]), kv[0]))),
    )


def _seeds_line(run: RunDescription) -> str:
    if len(run.seed_groups) <= 1:
        return f"- Seeds: {len(run.seeds)} ({_range(run.seeds)})"
    return "- Seeds: " + "; ".join(f"{len(seeds)} ({_range(seeds)}) in {', '.join(names)}"
                                   for names, seeds in run.seed_groups)


@dataclass(frozen=True)
class ClaimOutcome:
    """One claim in one scenario, as checked in a table."""

    table: str
    scenario: str
    measure: str
    claim: str
    paper: str
    ours: str
    significant: str


def claim_outcomes(tables: Sequence[ComparisonTable]) -> list[ClaimOutcome]:
    """Every (table, scenario, claim) checked in ``tables``, in table order."""
    outcomes = []
    for table in tables:
        for record in table.frame.to_dict("records"):
            if not record["claim"]:
                continue
            parts = zip(*(record[k].split("; ") for k in ("claim", "paper_holds", "ours_holds", "significant")),
                        strict=True)
            for claim, paper, ours, significant in parts:
                outcomes.append(ClaimOutcome(table.key, record["scenario"], record["measure"], claim, paper, ours,
                                             significant))
    return outcomes


def _claim_overview(outcomes: Sequence[ClaimOutcome]) -> list[str]:
    """One row per claim: the scenarios where it held, failed, was significant, held for the paper."""
    groups: dict[tuple[str, str, str], list[ClaimOutcome]] = {}
    for o in outcomes:
        groups.setdefault((o.table, o.measure, o.claim), []).append(o)
    header = ["Table", "Measure", "Claim", "Held in", "Did not hold in", "Significant in", "Not checked in",
              "Holds on the paper's numbers in"]
    rows = []
    for (table, measure, claim), group in groups.items():

        def where(field: str, value: str) -> str:
            return ", ".join(o.scenario for o in group if getattr(o, field) == value) or "—"

        rows.append([table.replace("table", "Table "), MEASURE_NAMES.get(measure, measure), claim,
                     where("ours", HOLDS), where("ours", FAILS), where("significant", HOLDS), where("ours", UNKNOWN),
                     where("paper", HOLDS)])
    return [markdown_table(header, rows)]


def _range(values: Sequence[int]) -> str:
    if not values:
        return "none"
    if list(values) == list(range(values[0], values[0] + len(values))):
        return f"{values[0]}..{values[-1]}" if len(values) > 1 else f"{values[0]}"
    return ", ".join(str(v) for v in values)


def report_page(
    run: RunDescription,
    tables: Sequence[ComparisonTable],
    share_rows: tuple[list[str], list[list[str]]],
    figures: Mapping[str, str],
    table_files: Mapping[str, Sequence[str]],
    metrics_doc: str,
    significance_level: float,
    room_accuracy: tuple[list[str], list[list[str]]] | None = None,
) -> str:
    """The markdown of ``reports/README.md``.

    Parameters
    ----------
    run : RunDescription
    tables : sequence of ComparisonTable
        Tables 1-3, in order.
    share_rows : (header, rows)
        The formatted interaction-share table.
    figures : mapping
        Caption -> relative link of each figure, in display order.
    table_files : mapping
        Table key (and ``interaction_shares``) -> relative links of its CSV and LaTeX files.
    metrics_doc : str
        Relative link to the metric definitions (``docs/metrics.md``).
    significance_level : float
        Level of the tests behind the "significant" column, stated on the page.
    room_accuracy : (header, rows), optional
        The formatted DANN room-accuracy table (Four Room scenarios).
    """
    outcomes = claim_outcomes(tables)
    held = [o for o in outcomes if o.ours == HOLDS]
    failed = [o for o in outcomes if o.ours == FAILS]
    unknown = [o for o in outcomes if o.ours == UNKNOWN]
    significant = [o for o in held if o.significant == HOLDS]
    paper_held = sum(o.paper == HOLDS for o in outcomes)
    paper_checked = sum(o.paper != UNKNOWN for o in outcomes)
    lines = [
        "# DATL_AN: this run beside the paper",
        "",
        "Generated by the report stage from this run's data; do not edit by hand.",
        "",
        f"- Scenarios: {', '.join(run.scenarios) or 'none'}",
        f"- Agents: {', '.join(run.agents) or 'none'}",
        _seeds_line(run),
        f"- Learning episodes per run: {', '.join(str(e) for e in run.episodes) or 'none'}",
        f"- Metric definitions: [{metrics_doc}]({metrics_doc})",
        "",
        "## Which of the paper's claims held",
        "",
        f"Of {len(outcomes)} claim checks (a claim in one scenario), {len(held)} held on the means over seeds "
        f"({len(significant)} of them significantly), {len(failed)} did not, and {len(unknown)} could not be "
        f"checked because this run lacks the values. The paper's own numbers satisfy {paper_held} of the "
        f"{paper_checked} checks they allow.",
        "",
    ]
    lines += _claim_overview(outcomes)
    lines += [
        "A claim holds when this run's means over seeds are ordered as the paper claims; it is significant when, "
        f"in addition, every compared pair differs in the claimed direction by a one-sided Welch t-test at level "
        f"{significance_level:g} (a one-sample t-test against 0 for \"> 0\"). Claims on interactions to "
        "convergence compare every run instead, a run that did not learn ranked as needing more interactions than "
        "any run that did: such a claim holds when a run of the claimed winner needs fewer than a run of the other "
        "with probability above 1/2 (ties count half), and is significant by a one-sided Mann-Whitney test on "
        "those ranks (Gehan's test for this censoring; its smallest p-value with n seeds per agent is "
        "1/C(2n, n), 0.05 for 3 seeds).",
        "",
    ]
    for table in tables:
        links = " · ".join(f"[{link.rsplit('.', 1)[-1]}]({link})" for link in table_files.get(table.key, ()))
        lines += [f"## {table.title}", "", table.to_markdown(with_title=False), links, ""]
    header, rows = share_rows
    links = " · ".join(f"[{link.rsplit('.', 1)[-1]}]({link})" for link in table_files.get("interaction_shares", ()))
    lines += [
        "## Sample efficiency: interactions as a share of SARSA's",
        "",
        "Interactions to convergence, mean over the seeds that learned, as a percentage of SARSA's in the same "
        "scenario, with the number of seeds that learned (interactions to convergence exist only for them); the "
        "paper's shares are from its section 5.",
        "",
        markdown_table(header, rows),
        links,
        "",
    ]
    if room_accuracy is not None:
        header, rows = room_accuracy
        links = " · ".join(f"[{link.rsplit('.', 1)[-1]}]({link})" for link in table_files.get("room_accuracy", ()))
        lines += [
            "## Does the DANN find the right skills? Room accuracy",
            "",
            "Share of target samples whose DANN-assigned source skill (region) lies in the sample's room, "
            "rooms numbered alike in every world and a region's room the majority room of its cells "
            "(paper section 4.2); mean ± std over seeds, for the samples the KNN filter kept and for all "
            f"target samples (filter off). Definitions: [{metrics_doc}]({metrics_doc}).",
            "",
            markdown_table(header, rows),
            links,
            "",
        ]
    lines += [
        "## Figures",
        "",
    ]
    for caption, link in figures.items():
        lines += [f"### {caption}", "", f"![{caption}]({link})", ""]
    return "\n".join(lines).rstrip("\n") + "\n"
