"""Tables 1-3 from a synthetic run: layout, the paper's numbers, formatting, CSV and LaTeX."""

import io
import math

import numpy as np
import pandas as pd
import pytest

from datlan.metrics import summarize, with_performance
from datlan.report import comparison_table, format_mean_std, format_number, latex_table, markdown_table


@pytest.fixture(scope="module")
def tables(run, metrics_config, report_config):
    _, per_seed = run
    summary = summarize(per_seed, metrics_config)
    return {key: comparison_table(key, summary, per_seed, report_config) for key in report_config.tables}


def test_rows_are_scenario_by_measure(tables, report_config):
    for key, table in tables.items():
        spec = report_config.tables[key]
        assert len(table.frame) == len(spec.scenarios) * len(spec.measures)
        assert list(table.frame["scenario"].unique()) == list(spec.scenarios)


def test_tables_carry_the_papers_values(tables):
    t1 = tables["table1"].frame.set_index(["scenario", "measure"])
    assert t1.loc[("S1", "interactions"), "datlan_mf_paper_mean"] == 141095
    assert t1.loc[("S4", "return"), "sarsa_paper_mean"] == 836.9
    assert math.isnan(t1.loc[("S1", "interactions"), "datlan_mf_paper_std"])  # Table 1 prints no std
    t2 = tables["table2"].frame.set_index(["scenario", "measure"])
    cell = t2.loc[("S6", "interactions")]
    assert (cell["scl_paper_mean"], cell["scl_paper_std"]) == (12622, 2703)
    t3 = tables["table3"].frame.set_index(["scenario", "measure"])
    assert t3.loc[("S2", "jumpstart"), "datlan_mf_paper_mean"] == 2976
    markdown = tables["table2"].to_markdown()
    assert "1,719 ± 314" in markdown and "79,168 ± 10,621" in markdown
    assert "13.98 ± 0.01" in tables["table3"].to_markdown()


def test_ours_are_the_summary_means(tables, run, metrics_config):
    _, per_seed = run
    t1 = tables["table1"].frame.set_index(["scenario", "measure"])
    rows = per_seed[(per_seed["scenario"] == "S3") & (per_seed["agent"] == "gsl")]
    assert t1.loc[("S3", "interactions"), "gsl_mean"] == pytest.approx(rows["interactions"].mean())
    assert t1.loc[("S3", "interactions"), "gsl_std"] == pytest.approx(rows["interactions"].std(ddof=1))
    assert t1.loc[("S3", "interactions"), "gsl_n_seeds"] == 3


def test_claim_columns(tables):
    t1 = tables["table1"].frame.set_index(["scenario", "measure"])
    assert t1.loc[("S1", "interactions"), "claim"] == "DATL_AN-MF < GSL < SARSA"
    assert t1.loc[("S1", "interactions"), "paper_holds"] == "yes"
    assert t1.loc[("S1", "total_interactions"), "claim"] == ""  # no claim on totals


def test_csv_round_trips_the_numbers(tables):
    frame = tables["table3"].frame
    back = pd.read_csv(io.StringIO(tables["table3"].to_csv()), keep_default_na=False, na_values=[""])
    np.testing.assert_allclose(back["datlan_mf_mean"], frame["datlan_mf_mean"], rtol=1e-15)
    np.testing.assert_allclose(back["datlan_mf_paper_std"], frame["datlan_mf_paper_std"])


def test_latex_is_escaped_and_complete(tables):
    latex = tables["table1"].to_latex()
    assert latex.startswith("\\begin{table}") and "\\end{tabular}" in latex
    assert "DATL\\_AN-MF" in latex and "$\\pm$" in latex and "$<$" in latex and "$\\geq$" in latex
    assert latex.count("\\\\") == 1 + len(tables["table1"].frame)  # header + one line per row


def test_undefined_values_are_reported_as_such(run, metrics_config, report_config):
    _, per_seed = run
    per_seed = per_seed.copy()
    never = (per_seed["scenario"] == "S5") & (per_seed["agent"] == "datlan_mf")
    per_seed.loc[never, "time_to_threshold"] = np.nan
    per_seed.loc[never, "threshold_reached"] = False
    table = comparison_table("table3", summarize(per_seed, metrics_config), per_seed, report_config)
    frame = table.frame.set_index(["scenario", "measure"])
    assert frame.loc[("S5", "time_to_threshold"), "ours_holds"] == "no"
    assert "not reached (0/3)" in table.to_markdown()


def test_formatting():
    assert format_number(653243.0) == "653,243"
    assert format_number(-12.345) == "-12.35"
    assert format_mean_std(1.0, float("nan")) == "1.00"
    assert format_mean_std(float("nan"), 1.0) == "—"
    assert markdown_table(["a"], [["1"]]) == "| a |\n|---|\n| 1 |\n"
    assert "100\\%" in latex_table(["x"], [["100%"]], caption="c", label="l")


def test_learned_counts_and_censored_interactions(tables):
    # the synthetic S7 SARSA never wins: learned 0/3, no interactions to convergence
    t2 = tables["table2"]
    header, rows = t2.display()
    cells = {(r[0], r[1]): dict(zip(header, r, strict=True)) for r in rows}
    assert cells[("S7", "Learned (final window)")]["SARSA (ours)"] == "0/3"
    assert cells[("S7", "Learned (final window)")]["GSL (ours)"] == "3/3"
    assert cells[("S7", "Interactions")]["SARSA (ours)"] == "not learned (0/3)"
    assert cells[("S7", "Victory rate (final window)")]["SARSA (ours)"] == "0.00 ± 0.00"
    # the claim still compares SARSA, ranked behind every run that learned
    assert cells[("S7", "Interactions")]["Ours"] == "yes"
    # a run that learned but never settled: converged and learned counts apart, as integers
    record = {"measure": "interactions", "gsl_n_valid": 1, "gsl_n_seeds": 2, "gsl_mean": 1763.0, "gsl_std": np.nan,
              "gsl_n_known": 2.0, "gsl_n_learned": 2.0}
    from datlan.report.tables import _format_ours
    assert _format_ours(record, "gsl") == "1,763 (converged 1/2; learned 2/2)"


def test_primary_return_and_steps_with_the_other_beside(run, metrics_config, report_config):
    _, per_seed = run
    final = comparison_table("table1", summarize(per_seed, metrics_config), per_seed, report_config, "final_window")
    as_greedy = with_performance(per_seed, "greedy")
    greedy = comparison_table("table1", summarize(as_greedy, metrics_config), as_greedy, report_config, "greedy")
    assert list(final.frame["measure"][:4]) == ["return", "steps", "greedy_return", "greedy_steps"]
    assert list(greedy.frame["measure"][:4]) == ["return", "steps", "final_return", "final_steps"]
    names = [row[1] for row in greedy.display()[1][:4]]
    assert names == ["Return (greedy)", "Steps (greedy)", "Return (final window)", "Steps (final window)"]
    # the paper's value sits beside the primary measure only
    frame = final.frame.set_index(["scenario", "measure"])
    assert frame.loc[("S1", "return"), "sarsa_paper_mean"] == 916.11
    assert math.isnan(frame.loc[("S1", "greedy_return"), "sarsa_paper_mean"])
    # labels and numbers agree: the greedy table's Return is the greedy mean
    swapped = greedy.frame.set_index(["scenario", "measure"])
    assert swapped.loc[("S1", "return"), "gsl_mean"] == frame.loc[("S1", "greedy_return"), "gsl_mean"]
    assert swapped.loc[("S1", "final_return"), "gsl_mean"] == frame.loc[("S1", "return"), "gsl_mean"]
