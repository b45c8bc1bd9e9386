"""Tables 1-3 of the paper from this run's metrics, beside the paper's numbers.

A :class:`ComparisonTable` holds one numeric row per (scenario, measure): for each agent this
run's mean, std and valid/total seed counts, and the paper's mean and std; then the claim on that
measure and whether it holds on the paper's numbers, on ours, and significantly. It renders to
CSV (all numbers), markdown and LaTeX (formatted). Rendering is pure: strings, no files.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from datlan.report.claims import evaluate_claim
from datlan.report.config import ReportConfig

__all__ = [
    "MEASURE_NAMES",
    "COUNT_MEASURES",
    "measure_name",
    "resolve_measure",
    "ComparisonTable",
    "comparison_table",
    "share_table",
    "format_number",
    "format_mean_std",
    "markdown_table",
    "latex_table",
]

#: Display names of the measures (paper's row names where it has them).
MEASURE_NAMES = {
    "return": "Return",
    "steps": "Steps",
    "final_return": "Return (final window)",
    "final_steps": "Steps (final window)",
    "greedy_return": "Return (greedy)",
    "greedy_steps": "Steps (greedy)",
    "learned": "Learned (final window)",
    "learned_greedy": "Learned (greedy)",
    "victory_rate": "Victory rate (final window)",
    "optimal_steps": "Optimal mean path",
    "interactions": "Interactions",
    "total_interactions": "Interactions (total)",
    "convergence_episode": "Convergence episode",
    "jumpstart": "Jumpstart",
    "asymptotic_performance": "Asymptotic performance",
    "transfer_ratio": "Transfer ratio (%)",
    "time_to_threshold": "Time to threshold",
}
#: Table measures that stand for the Return and Steps *not* chosen by ``metrics.performance``.
OTHER_PERFORMANCE = {"return_other": "return", "steps_other": "steps"}
_PERFORMANCE_PREFIX = {"final_window": "final", "greedy": "greedy"}
#: Measures shown as a count of seeds ("k/n"), not as mean ± std.
COUNT_MEASURES = ("learned", "learned_greedy")
_MISSING = "—"
#: What "no valid seed" means for a measure whose value can be undefined.
_UNDEFINED = {
    "time_to_threshold": "not reached",
    "interactions": "not learned",
    "convergence_episode": "not learned",
}


def measure_name(measure: str, performance: str = "final_window") -> str:
    """Display name of a table row; the paper's Return and Steps say which measure they are.

    >>> measure_name("return", "greedy"), measure_name("steps_other", "greedy")
    ('Return (greedy)', 'Steps (final window)')
    """
    measure = resolve_measure(measure, performance)
    if measure in ("return", "steps"):
        return MEASURE_NAMES[f"{_PERFORMANCE_PREFIX[performance]}_{measure}"]
    return MEASURE_NAMES.get(measure, measure)


def resolve_measure(measure: str, performance: str) -> str:
    """The metric column behind a table measure (``return_other`` -> ``greedy_return`` or ``final_return``)."""
    if measure not in OTHER_PERFORMANCE:
        return measure
    other = "greedy" if _PERFORMANCE_PREFIX[performance] == "final" else "final"
    return f"{other}_{OTHER_PERFORMANCE[measure]}"


def format_number(x: float) -> str:
    """Thousands separated integers from 1000 on, otherwise two decimals; NaN as a dash.

    >>> format_number(141095.0), format_number(916.716), format_number(float("nan"))
    ('141,095', '916.72', '—')
    """
    if x is None or math.isnan(x):
        return _MISSING
    if abs(x) >= 1000:
        return f"{x:,.0f}"
    return f"{x:.2f}"


def format_mean_std(mean: float, std: float) -> str:
    """``mean ± std``, or the mean alone when std is NaN."""
    if math.isnan(mean):
        return _MISSING
    return format_number(mean) if math.isnan(std) else f"{format_number(mean)} ± {format_number(std)}"


def _format_paper(mean: float, std: float) -> str:
    """The paper's numbers as it prints them (no rounding added)."""
    if math.isnan(mean):
        return _MISSING

    def show(x: float) -> str:
        return f"{x:,.0f}" if float(x).is_integer() else f"{x:g}"

    return show(mean) if math.isnan(std) else f"{show(mean)} ± {show(std)}"


@dataclass(frozen=True)
class ComparisonTable:
    """One of the paper's tables, ours beside the paper's.

    Attributes
    ----------
    key : str
        ``table1`` ... ``table3``.
    title : str
    agents : tuple of str
    labels : tuple of str
        Display names of ``agents``.
    frame : DataFrame
        Columns ``scenario, measure``; per agent ``<agent>_mean, <agent>_std, <agent>_n_valid,
        <agent>_n_seeds, <agent>_paper_mean, <agent>_paper_std``, and for ``interactions`` rows
        ``<agent>_n_learned, <agent>_n_known`` (seeds that learned, seeds whose status is known);
        then ``claim, paper_holds, ours_holds, significant``.
    performance : str
        ``metrics.performance``: which measure the Return and Steps rows are.
    """

    key: str
    title: str
    agents: tuple[str, ...]
    labels: tuple[str, ...]
    frame: pd.DataFrame
    performance: str = "final_window"

    def to_csv(self) -> str:
        """Every number of the table, one row per (scenario, measure)."""
        return self.frame.to_csv(index=False, lineterminator="\n")

    def display(self) -> tuple[list[str], list[list[str]]]:
        """Header and formatted rows, shared by markdown and LaTeX."""
        header = ["Scenario", "Measure"]
        for label in self.labels:
            header += [f"{label} (ours)", f"{label} (paper)"]
        header += ["Claim", "Paper", "Ours", "Significant"]
        rows = []
        for record in self.frame.to_dict("records"):
            row = [record["scenario"], measure_name(record["measure"], self.performance)]
            for agent in self.agents:
                paper = _format_paper(record[f"{agent}_paper_mean"], record[f"{agent}_paper_std"])
                row += [_format_ours(record, agent), paper]
            row += [record["claim"], record["paper_holds"], record["ours_holds"], record["significant"]]
            rows.append(row)
        return header, rows

    def to_markdown(self, with_title: bool = True) -> str:
        header, rows = self.display()
        body = markdown_table(header, rows)
        return f"**{self.title}**\n\n{body}" if with_title else body

    def to_latex(self) -> str:
        header, rows = self.display()
        return latex_table(header, rows, caption=self.title, label=f"tab:{self.key}")


def _format_ours(record: dict, agent: str) -> str:
    n_valid, n_seeds = record[f"{agent}_n_valid"], record[f"{agent}_n_seeds"]
    measure = record["measure"]
    if n_seeds == 0:
        return _MISSING
    if measure in COUNT_MEASURES:
        if n_valid == 0:
            return f"unknown (0/{n_seeds} known)"
        k = int(round(record[f"{agent}_mean"] * n_valid))
        return f"{k}/{n_seeds}" if n_valid == n_seeds else f"{k}/{n_valid} ({n_seeds - n_valid} unknown)"
    if measure in ("interactions", "convergence_episode") and f"{agent}_n_learned" in record:
        known = int(record[f"{agent}_n_known"])
        if known == 0:
            return f"unknown whether learned (0/{n_seeds} known)"
        learned = int(record[f"{agent}_n_learned"])  # a float once the frame holds NaN rows
        if learned == 0:
            return f"not learned (0/{n_seeds})"
        if n_valid == 0:
            return f"not converged (0/{n_seeds}; learned {learned}/{n_seeds})"
        text = format_mean_std(record[f"{agent}_mean"], record[f"{agent}_std"])
        if n_valid == n_seeds:
            return text
        if n_valid == learned:
            return f"{text} (learned {n_valid}/{n_seeds})"
        return f"{text} (converged {n_valid}/{n_seeds}; learned {learned}/{n_seeds})"
    if n_valid == 0:
        return _UNDEFINED.get(measure, _MISSING) + f" (0/{n_seeds})"
    text = format_mean_std(record[f"{agent}_mean"], record[f"{agent}_std"])
    return text if n_valid == n_seeds else f"{text} ({n_valid}/{n_seeds})"


def comparison_table(
    key: str, summary: pd.DataFrame, per_seed: pd.DataFrame, config: ReportConfig, performance: str = "final_window"
) -> ComparisonTable:
    """Build table ``key`` of ``config.tables`` from this run's metrics and the paper's numbers.

    Parameters
    ----------
    key : str
        ``table1``, ``table2`` or ``table3``.
    summary : DataFrame
        :func:`datlan.metrics.summarize` output.
    per_seed : DataFrame
        :func:`datlan.metrics.per_seed_metrics` output (significance tests).
    config : ReportConfig
    performance : str
        ``metrics.performance``; resolves the ``return_other``/``steps_other`` measures.

    Returns
    -------
    ComparisonTable
        Scenarios absent from this run keep their rows, with the paper's values and ``n/a`` claims.
    """
    spec = config.tables[key]
    stats = summary.set_index(["scenario", "agent", "metric"])
    records = []
    for scenario in spec.scenarios:
        for table_measure in spec.measures:
            measure = resolve_measure(table_measure, performance)
            record: dict = {"scenario": scenario, "measure": measure}
            for agent in spec.agents:
                found = (scenario, agent, measure) in stats.index
                row = stats.loc[(scenario, agent, measure)] if found else None
                record[f"{agent}_mean"] = float(row["mean"]) if found else np.nan
                record[f"{agent}_std"] = float(row["std"]) if found else np.nan
                record[f"{agent}_n_valid"] = int(row["n_valid"]) if found else 0
                record[f"{agent}_n_seeds"] = int(row["n_seeds"]) if found else 0
                if measure in ("interactions", "convergence_episode"):
                    status = (scenario, agent, "learned")
                    known = int(stats.loc[status, "n_valid"]) if status in stats.index else 0
                    record[f"{agent}_n_known"] = known
                    record[f"{agent}_n_learned"] = int(round(stats.loc[status, "mean"] * known)) if known else 0
                paper_mean, paper_std = config.paper.value(key, scenario, measure, agent)
                record[f"{agent}_paper_mean"] = paper_mean
                record[f"{agent}_paper_std"] = paper_std
            claims = [c for c in config.claims if c.table == key and c.measure == measure]
            results = [evaluate_claim(c, scenario, summary, per_seed, config) for c in claims]
            record["claim"] = "; ".join(r.claim for r in results)
            record["paper_holds"] = "; ".join(r.paper for r in results)
            record["ours_holds"] = "; ".join(r.ours for r in results)
            record["significant"] = "; ".join(r.significant for r in results)
            records.append(record)
    return ComparisonTable(
        key=key,
        title=spec.title,
        agents=spec.agents,
        labels=tuple(config.label(a) for a in spec.agents),
        frame=pd.DataFrame.from_records(records),
        performance=performance,
    )


def share_table(
    shares: pd.DataFrame, config: ReportConfig, scenarios: Sequence[str], agents: Sequence[str]
) -> pd.DataFrame:
    """Interactions as a percentage of SARSA's, ours and the paper's (section 5), with learned counts.

    Returns
    -------
    DataFrame
        Columns ``scenario, reference_learned, reference_seeds``, then per agent
        ``<agent>_share, <agent>_learned, <agent>_seeds, <agent>_paper_share``.
    """
    table = shares.set_index(["scenario", "agent"]) if not shares.empty else None
    records = []
    for scenario in scenarios:
        record: dict = {"scenario": scenario, "reference_learned": 0, "reference_seeds": 0}
        for agent in agents:
            row = table.loc[(scenario, agent)] if table is not None and (scenario, agent) in table.index else None
            record[f"{agent}_share"] = float(row["share"]) if row is not None else np.nan
            record[f"{agent}_learned"] = int(row["n_learned"]) if row is not None else 0
            record[f"{agent}_seeds"] = int(row["n_seeds"]) if row is not None else 0
            record[f"{agent}_paper_share"] = config.paper.interaction_shares.get(scenario, {}).get(agent, np.nan)
            if row is not None:
                record["reference_learned"] = int(row["reference_learned"])
                record["reference_seeds"] = int(row["reference_seeds"])
        records.append(record)
    return pd.DataFrame.from_records(records)


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub markdown table; ``|`` inside cells is escaped.

    >>> print(markdown_table(["a", "b"], [["1", "x|y"]]), end="")
    | a | b |
    |---|---|
    | 1 | x\\|y |
    """

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |\n"

    return line(header) + "|" + "---|" * len(header) + "\n" + "".join(line(r) for r in rows)


_LATEX_ESCAPES = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
                  "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}
_LATEX_SYMBOLS = {"±": r"$\pm$", "—": "--", "≥": r"$\geq$", "≤": r"$\leq$", "<": r"$<$", ">": r"$>$"}


def _latex_escape(text: str) -> str:
    out = []
    for char in str(text).replace(">=", "≥").replace("<=", "≤"):
        out.append(_LATEX_ESCAPES.get(char) or _LATEX_SYMBOLS.get(char) or char)
    return "".join(out)


def latex_table(header: Sequence[str], rows: Sequence[Sequence[str]], caption: str, label: str) -> str:
    """A booktabs ``table`` environment; first two columns left-aligned, the others too (text cells).

    Needs ``\\usepackage{booktabs}``.
    """
    spec = "l" * len(header)
    lines = [
        r"\begin{table}",
        r"\centering",
        r"\footnotesize",
        rf"\caption{{{_latex_escape(caption)}}}",
        rf"\label{{{label}}}",
        rf"\begin{{tabular}}{{{spec}}}",
        r"\toprule",
        " & ".join(_latex_escape(h) for h in header) + r" \\",
        r"\midrule",
    ]
    lines += [" & ".join(_latex_escape(c) for c in row) + r" \\" for row in rows]
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    return "\n".join(lines)
