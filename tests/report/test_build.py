"""The report builder on a small synthetic run: every table and figure, links, determinism."""

import json
import re

import numpy as np
import pytest
from matplotlib.figure import Figure

from datlan.io.figures import save_figure
from datlan.report import build_report


@pytest.fixture(scope="module")
def report(run, metrics_config, report_config, method):
    curves, per_seed = run
    return build_report(curves, per_seed, metrics_config, report_config, method)


def test_every_table_in_every_format(report):
    for key in ("table1", "table2", "table3", "interaction_shares"):
        for ext in ("md", "csv", "tex"):
            assert report.texts[f"tables/{key}.{ext}"], (key, ext)


def test_every_figure_in_every_format(report):
    expected = {"figure4", "figure5", "aggregate_iqm", "interaction_shares", "regions_S1", "embedding_S1", "regions_S5"}
    assert {stem.split("/")[-1] for stem in report.figures} == expected
    files = [path for path, figure, _ in report.figure_files()]
    assert len(files) == 2 * len(expected) and all(isinstance(f, Figure) for _, f, _ in report.figure_files())
    assert {p.rsplit(".", 1)[1] for p in files} == {"png", "svg"}


def test_page_links_resolve_and_claims_are_summarised(report):
    page = report.texts["README.md"]
    files = set(report.texts) | {path for path, _, _ in report.figure_files()}
    links = re.findall(r"\]\(([^)]+)\)", page)
    local = [link for link in links if not link.startswith("../")]
    assert local and all(link in files for link in local), set(local) - files
    assert "## Which of the paper's claims held" in page
    assert "141,095" in page  # the paper's numbers are on the page
    assert "Seeds: 3 (0..2)" in page and "Learning episodes per run: 300" in page


def test_a_failed_claim_is_reported(run, metrics_config, report_config, report):
    curves, per_seed = run
    before = int(re.search(r"(\d+) did not", report.texts["README.md"]).group(1))
    per_seed = per_seed.copy()
    worse = (per_seed["scenario"] == "S2") & (per_seed["agent"] == "datlan_mf")
    per_seed.loc[worse, "interactions"] = 10 * per_seed.loc[worse, "interactions"]
    page = build_report(curves, per_seed, metrics_config, report_config).texts["README.md"]
    row = next(line for line in page.splitlines() if line.startswith("| Table 1 | Interactions |"))
    held, failed = row.split(" | ")[3:5]
    assert held == "S1, S3, S4" and failed == "S2"
    assert f"{before + 1} did not" in page


def test_metrics_json_and_dvc_curves(report, run):
    curves, _ = run
    blob = json.loads(report.texts["metrics.json"])
    assert set(blob) == {f"S{i}" for i in range(1, 8)} | {"claims"}
    assert set(blob["S1"]) == {"interactions_pct_of_sarsa", "learned_share", "jumpstart", "claims_held"}
    assert set(blob["S1"]["interactions_pct_of_sarsa"]) == {"gsl", "datlan_mf"}
    assert blob["S1"]["learned_share"] == {"datlan_mf": 1.0}  # every synthetic Four Room run learned
    assert blob["claims"]["held"] == sum(blob[f"S{i}"]["claims_held"] for i in range(1, 8))
    assert sum(1 for _ in _leaves(blob)) == 5 * 7 + 2  # curated: five numbers per scenario and two totals
    header = report.texts["plots/return_S5.csv"].splitlines()[0].split(",")
    assert header == ["episode", "datlan_mf", "datlan_tf", "gsl", "sarsa", "scl"]
    assert len(report.texts["plots/steps_S1.csv"].splitlines()) == 1 + curves["episode"].nunique()


def test_same_input_same_bytes(run, metrics_config, report_config, method, report, tmp_path):
    curves, per_seed = run
    again = build_report(curves, per_seed, metrics_config, report_config, method)
    assert again.texts == report.texts
    first = {path: figure for path, figure, _ in report.figure_files()}
    compared = []
    for path, figure, kwargs in again.figure_files():
        if not path.endswith(("interaction_shares.png", "regions_S1.svg")):
            continue
        suffix = "." + kwargs["format"]
        (a,) = save_figure(figure, (tmp_path / "a").with_suffix(suffix), dpi=kwargs["dpi"])
        (b,) = save_figure(first[path], (tmp_path / "b").with_suffix(suffix), dpi=kwargs["dpi"])
        assert a.read_bytes() == b.read_bytes(), path
        compared.append(path.rsplit("/", 1)[-1])
    assert sorted(compared) == ["interaction_shares.png", "regions_S1.svg"]  # both were saved and compared
    assert np.isfinite(float(json.loads(report.texts["metrics.json"])["S1"]["interactions_pct_of_sarsa"]["gsl"]))


def test_room_accuracy_table_and_figure_title(run, metrics_config, report_config, method):
    import pandas as pd

    from datlan.report.build import room_accuracy_table

    curves, per_seed = run
    accuracy = pd.DataFrame({"scenario": ["S1", "S1", "S2", "S2"], "seed": [0, 1, 0, 1],
                             "kept": [0.9, 0.7, float("nan"), 0.5], "all": [0.6, 0.4, 0.25, 0.25],
                             "n_kept": [10, 20, 0, 4], "n_all": [100, 100, 50, 50]})
    summary, header, rows = room_accuracy_table(accuracy)
    s1 = summary.set_index("scenario").loc["S1"]
    assert s1["kept_mean"] == pytest.approx(0.8) and s1["all_mean"] == pytest.approx(0.5)
    assert s1["kept_std"] == pytest.approx(np.std([0.9, 0.7], ddof=1)) and s1["kept_samples"] == 15.0
    assert rows[0][:3] == ["S1", "80.00 ± 14.14", "50.00 ± 14.14"]
    assert rows[1][1] == "50.00 (1/2)"  # S2 seed 0 kept nothing: one seed has a kept accuracy
    report = build_report(curves, per_seed, metrics_config, report_config, method, room_accuracy=accuracy)
    page = report.texts["README.md"]
    assert "## Does the DANN find the right skills? Room accuracy" in page and "80.00 ± 14.14" in page
    assert {"tables/room_accuracy.md", "tables/room_accuracy.csv", "tables/room_accuracy.tex"} <= set(report.texts)
    title = report.figures["figures/regions_S1"].texts[0].get_text()
    assert title.endswith("room accuracy, seed 0: kept 90%, all 60%"), title
    # without the table, no section and the plain title
    plain = build_report(curves, per_seed, metrics_config, report_config, method)
    assert "Room accuracy" not in plain.texts["README.md"] and "tables/room_accuracy.md" not in plain.texts


def _leaves(tree):
    for value in tree.values():
        if isinstance(value, dict):
            yield from _leaves(value)
        else:
            yield value


def test_headline_metrics_from_a_hand_made_table(report_config):
    import pandas as pd

    from datlan.report.build import headline_metrics
    from datlan.report.page import ClaimOutcome

    summary = pd.DataFrame(
        [("S1", "datlan_mf", "learned", 0.5), ("S1", "datlan_mf", "jumpstart", 12.5), ("S1", "gsl", "learned", 1.0),
         ("S1", "datlan_mf", "interactions", 30.0), ("S1", "sarsa", "interactions", 120.0),
         ("S2", "datlan_mf", "learned", 0.0), ("S2", "datlan_mf", "jumpstart", float("nan"))],
        columns=["scenario", "agent", "metric", "mean"])
    shares = pd.DataFrame({"scenario": ["S1", "S1"], "agent": ["datlan_mf", "gsl"], "share": [25.0, float("nan")]})
    outcomes = [ClaimOutcome("table1", "S1", "return", "a", "yes", "yes", "no"),
                ClaimOutcome("table1", "S1", "steps", "b", "yes", "no", "no"),
                ClaimOutcome("table1", "S2", "steps", "b", "yes", "n/a", "n/a"),
                ClaimOutcome("table1", "S2", "return", "a", "yes", "yes", "yes")]
    blob = headline_metrics(summary, shares, outcomes, report_config)
    assert blob == {
        "S1": {"interactions_pct_of_sarsa": {"gsl": None, "datlan_mf": 25.0}, "learned_share": {"datlan_mf": 0.5},
               "jumpstart": 12.5, "claims_held": 1},
        "S2": {"interactions_pct_of_sarsa": {"gsl": None, "datlan_mf": None}, "learned_share": {"datlan_mf": 0.0},
               "jumpstart": None, "claims_held": 1},
        "claims": {"held": 2, "checked": 3},
    }
    import dataclasses

    only_s2 = dataclasses.replace(report_config, headline=dataclasses.replace(report_config.headline, scenarios=("S2",)))
    assert headline_metrics(summary, shares, outcomes, only_s2) == {"S2": blob["S2"], "claims": {"held": 1, "checked": 1}}


def test_share_error_bars_bracket_the_share(run, metrics_config):
    from datlan.metrics import interaction_shares, summarize, with_performance
    from datlan.report.build import share_intervals

    _, per_seed = run
    per_seed = with_performance(per_seed, metrics_config.performance)
    shares = share_intervals(interaction_shares(summarize(per_seed, metrics_config), metrics_config), per_seed,
                             "sarsa", 0.95, 500)
    finite = shares.dropna(subset=["share", "share_low", "share_high"])
    assert len(finite) > 0
    assert (finite["share_low"] <= finite["share"]).all() and (finite["share"] <= finite["share_high"]).all()
