"""The beyond report (datlan.report.ablations): known answers on hand-made curves."""

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

from datlan.metrics import STEPS, VICTORY, MetricsConfig, SuccessTarget, jumpstart, per_seed_metrics
from datlan.report.ablations import (
    FEWER,
    HIGHER,
    LOWER,
    MORE,
    BeyondReportConfig,
    MultiSourceSpec,
    Variant,
    ablation_account,
    ablation_figure,
    ablation_table,
    best_single_source,
    build_beyond_report,
    multi_source_account,
    multi_source_table,
    paired_comparison,
    paired_ratio_interval,
    variants_from_mapping,
)
from datlan.rng import make_rng

CONF = Path(__file__).resolve().parents[2] / "conf"
N_SEEDS, N_EPISODES = 6, 60
# Short runs: windows that fit 60 episodes (the smoke profile's way of shrinking conf/metrics).
METRICS = MetricsConfig(final_window=20, convergence_window=10, threshold_window=5, bootstrap_resamples=200)
TARGETS = {"room": SuccessTarget(STEPS, optimal_steps=10.0, optimal_eval_steps=10.0), "arena": SuccessTarget(VICTORY)}
SAME, WORSE = Variant("same", "an exact copy of full MF"), Variant("worse", "a uniformly worse learner")


def _runs(scenario: str, env: str, agent: str, tau: float, offset: float = 0.0, learns: bool = True,
          seeds=range(N_SEEDS), noise_of: str | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Exponential learning curves; ``noise_of`` reuses another agent's noise (an identical copy)."""
    rows, evaluation = [], []
    for seed in seeds:
        rng = make_rng(seed, "ablation-test", scenario, noise_of or agent)
        k = np.arange(N_EPISODES, dtype=np.float64)
        final = 15.0 if learns else 300.0
        steps = np.round((final + 400.0 * np.exp(-k / tau)) * rng.uniform(0.9, 1.1, N_EPISODES))
        returns = 500.0 - steps - offset
        interactions = np.cumsum(steps).astype(np.int64)
        for e in range(N_EPISODES):
            rows.append((scenario, env, agent, seed, e + 1, returns[e], int(steps[e]), int(interactions[e]),
                         bool(learns and e >= 10)))
        evaluation.append((scenario, env, agent, seed, 0, returns[-1], int(steps[-1])))
    columns = ["scenario", "env", "agent", "seed", "episode", "return", "steps", "interactions", "success"]
    return (pd.DataFrame(rows, columns=columns),
            pd.DataFrame(evaluation, columns=["scenario", "env", "agent", "seed", "start", "return", "steps"]))


def _world(scenario: str = "A", env: str = "room") -> tuple[pd.DataFrame, pd.DataFrame]:
    parts = [_runs(scenario, env, "datlan_mf", 5.0),
             _runs(scenario, env, "same", 5.0, noise_of="datlan_mf"),
             _runs(scenario, env, "worse", 20.0, offset=50.0, learns=False)]
    curves = pd.concat([c for c, _ in parts], ignore_index=True)
    evaluation = pd.concat([e for _, e in parts], ignore_index=True)
    return curves, per_seed_metrics(curves, evaluation, METRICS, TARGETS)


@pytest.fixture(scope="module")
def world():
    curves_a, per_seed_a = _world("A", "room")
    curves_b, per_seed_b = _world("B", "arena")
    return pd.concat([curves_a, curves_b], ignore_index=True), pd.concat([per_seed_a, per_seed_b], ignore_index=True)


@pytest.fixture(scope="module")
def table(world):
    curves, per_seed = world
    return ablation_table(curves, per_seed, [SAME, WORSE], {"rooms": ["A"], "arenas": ["B"]}, "datlan_mf", METRICS)


def test_an_identical_variant_changes_nothing(table):
    same = table[table["variant"] == "same"]
    assert len(same) == 2
    for r in same.to_dict("records"):
        assert r["jumpstart"] == 0.0 and r["jumpstart_low"] == 0.0 and r["jumpstart_high"] == 0.0
        assert r["transfer_ratio"] == 0.0 and r["transfer_ratio_low"] == 0.0 and r["transfer_ratio_high"] == 0.0
        assert r["interactions_ratio"] == r["interactions_ratio_low"] == r["interactions_ratio_high"] == 1.0
        assert r["interactions"] == r["interactions_reference"]
        assert r["superiority"] == 0.5
        assert r["p_interactions"] >= 0.05
        assert r["learned_variant"] == r["learned_reference"] == N_SEEDS
        assert (r["interactions_mark"], r["jumpstart_mark"], r["transfer_ratio_mark"]) == ("", "", "")


def test_a_uniformly_worse_variant_is_marked(table):
    worse = table[table["variant"] == "worse"]
    assert worse["scenario"].tolist() == ["A", "B"]  # one row per scenario: the loop below checks both
    for r in worse.to_dict("records"):
        assert r["learned_variant"] == 0 and r["known_variant"] == N_SEEDS
        assert math.isnan(r["interactions"]) and math.isnan(r["interactions_ratio"])  # no learned run
        assert r["superiority"] == 0.0  # every run of the variant is censored above every reference run
        assert r["p_interactions"] < 0.05
        assert (r["interactions_mark"], r["jumpstart_mark"], r["transfer_ratio_mark"]) == (MORE, LOWER, LOWER)
        assert r["jumpstart_high"] < 0 and r["transfer_ratio_high"] < 0


def test_jumpstart_and_transfer_ratio_are_paired_differences():
    """A constant shift of the returns of every episode by c: jumpstart c, no spread, transfer ratio 100 c E / A."""
    rng = np.random.default_rng(3)
    ref = rng.uniform(0.0, 10.0, size=(5, 30))
    var = ref + 2.0
    learned, inter = np.ones(5), np.arange(1.0, 6.0)
    row = paired_comparison(ref, var, inter, inter * 2.0, learned, learned, METRICS, np.random.default_rng(0))
    assert row["jumpstart"] == pytest.approx(2.0) and row["jumpstart_mark"] == HIGHER
    assert row["jumpstart"] == pytest.approx(float(jumpstart(var, ref, METRICS.jumpstart_first,
                                                             METRICS.jumpstart_last).mean()))
    assert row["jumpstart_low"] == pytest.approx(2.0) and row["jumpstart_high"] == pytest.approx(2.0)
    ref_mean = ref.mean(axis=0)
    area = (ref_mean - ref_mean.min()).sum()
    assert row["transfer_ratio"] == pytest.approx(100.0 * 2.0 * 30 / area)
    assert row["interactions_ratio"] == row["interactions_ratio_low"] == row["interactions_ratio_high"] == 2.0
    assert row["interactions"] == pytest.approx(6.0) and row["interactions_reference"] == pytest.approx(3.0)


def test_the_ratio_bootstrap_keeps_the_pairs():
    rng = make_rng(0, "test")
    ref = rng.uniform(100.0, 200.0, size=20)
    ratio, low, high = paired_ratio_interval(ref * 1.5, ref, make_rng(1, "test"), 0.95, 500)
    assert ratio == pytest.approx(1.5) and low == pytest.approx(1.5) and high == pytest.approx(1.5)
    var = np.where(np.arange(20) < 5, np.nan, ref)  # 5 runs did not learn: the mean of the others
    ratio, low, high = paired_ratio_interval(var, ref, make_rng(1, "test"), 0.95, 500)
    assert ratio == pytest.approx(np.nanmean(var) / ref.mean()) and low <= ratio <= high
    assert math.isnan(paired_ratio_interval(np.full(3, np.nan), ref[:3], make_rng(1, "t"), 0.95, 10)[0])
    assert math.isnan(paired_ratio_interval(np.array([1.0, np.nan]), np.array([1.0, 2.0]), make_rng(1, "t"), 0.95,
                                            10)[1])


def test_fewer_interactions_are_marked_fewer():
    ref = np.zeros((8, 30))
    learned = np.ones(8)
    row = paired_comparison(ref, ref.copy(), np.arange(100.0, 108.0), np.arange(10.0, 18.0), learned, learned,
                            METRICS, np.random.default_rng(0))
    assert row["superiority"] == 1.0 and row["interactions_mark"] == FEWER


def test_runs_pair_by_seed(world):
    curves, per_seed = world
    curves = curves[~((curves["agent"] == "same") & (curves["seed"] == 0))]
    with pytest.raises(ValueError, match="pair by seed"):
        ablation_table(curves, per_seed, [SAME], {"g": ["A"]}, "datlan_mf", METRICS)


def test_the_account_follows_the_table(table):
    lines = ablation_account(table, [SAME, WORSE])
    assert lines[0] == ("`same` (an exact copy of full MF): no significant change against full DATL_AN-MF in any "
                        "of its 2 scenarios.")
    assert lines[1] == ("`worse` (a uniformly worse learner): significantly more interactions to learn, a lower "
                        "jumpstart and a lower transfer ratio in every scenario.")
    assert lines[2] == "Interactions to learn changed significantly most often with `worse` (2 of 2)."
    assert lines[3] == "Interactions to learn never changed significantly with `same`."


def test_the_account_names_only_the_marked_scenarios(table):
    edited = table.copy()
    edited.loc[(edited["variant"] == "worse") & (edited["scenario"] == "B"),
               ["interactions_mark", "jumpstart_mark", "transfer_ratio_mark"]] = ["", HIGHER, ""]
    line = ablation_account(edited, [WORSE])[0]
    assert line == ("`worse` (a uniformly worse learner): significantly more interactions to learn, a lower "
                    "jumpstart and a lower transfer ratio in A; a significantly higher jumpstart in B.")
    edited.loc[edited["variant"] == "worse", ["interactions_mark", "jumpstart_mark", "transfer_ratio_mark"]] = ""
    edited.loc[(edited["variant"] == "worse") & (edited["scenario"] == "A"), "jumpstart_mark"] = LOWER
    line = ablation_account(edited, [WORSE])[0]
    assert line == ("`worse` (a uniformly worse learner): a significantly lower jumpstart in A; no significant "
                    "change in B.")


def test_the_figure_has_a_column_per_group(table):
    figure = ablation_figure(table, [SAME, WORSE], (3.0, 2.5), 60, 0.95)
    axes = figure.get_axes()
    assert len(axes) == 6  # three rows (rank effect, ratio of means, transfer ratio) x two groups
    assert [a.get_title() for a in axes[:2]] == ["rooms (A)", "arenas (B)"]
    assert [t.get_text() for t in axes[0].get_yticklabels()] == ["worse", "same"]


def _markers(ax) -> list[tuple[float, bool]]:
    """(x, filled) of each round marker of a panel."""
    return [(float(line.get_xdata()[0]), line.get_markerfacecolor() not in ("white", "w", (1.0, 1.0, 1.0, 1.0)))
            for line in ax.get_lines() if line.get_marker() == "o" and len(line.get_xdata()) == 1]


def test_each_figure_row_fills_its_markers_by_its_own_statistic(table):
    """Row 1 is the rank test's effect, so a filled marker sits on the side its arrow says (the
    flaw of a mean-ratio position with a rank-test fill: a significant "more" drawn at 0.80x);
    row 2 is filled exactly where the ratio's own interval excludes 1."""
    edited = table.copy()
    worse = edited["variant"] == "worse"
    # a ratio whose mean says "fewer" while the ranks say "more": both rows must stay self-consistent
    edited.loc[worse, ["interactions_ratio", "interactions_ratio_low", "interactions_ratio_high"]] = [0.8, 0.7, 0.9]
    figure = ablation_figure(edited, [SAME, WORSE], (3.0, 2.5), 60, 0.95)
    rank_row, ratio_row = figure.get_axes()[:2], figure.get_axes()[2:4]
    for ax, group in zip(rank_row, ("rooms", "arenas")):
        rows = edited[edited["group"] == group]
        expected = sorted((1.0 - r.superiority, r.interactions_mark != "") for r in rows.itertuples())
        assert sorted(_markers(ax)) == expected
        for (x, filled), r in zip(sorted(_markers(ax)), sorted(rows.itertuples(), key=lambda r: 1.0 - r.superiority)):
            if filled:
                assert (x > 0.5) == (r.interactions_mark == MORE)
    for ax, group in zip(ratio_row, ("rooms", "arenas")):
        rows = edited[edited["group"] == group]
        expected = sorted((r.interactions_ratio, bool(r.interactions_ratio_low > 1 or r.interactions_ratio_high < 1))
                          for r in rows.itertuples())
        assert sorted(_markers(ax)) == expected


def _multi_world():
    """Target 'arena'; M pooled, G1 single (learns), G2 single (never learns); SARSA learns slowly."""
    parts = []
    for scenario, tau, learns in (("M", 4.0, True), ("G1", 6.0, True), ("G2", 6.0, False)):
        parts.append(_runs(scenario, "arena", "datlan_mf", tau, learns=learns))
        parts.append(_runs(scenario, "arena", "sarsa", 15.0, offset=20.0))
    curves = pd.concat([c for c, _ in parts], ignore_index=True)
    evaluation = pd.concat([e for _, e in parts], ignore_index=True)
    return curves, per_seed_metrics(curves, evaluation, METRICS, TARGETS)


def test_multi_source_beside_the_best_single_source():
    curves, per_seed = _multi_world()
    spec = MultiSourceSpec(target="arena", pooled=("M",), single=("G1", "G2"))
    sources = {"M": ["g1", "g2"], "G1": ["g1"], "G2": ["g2"]}
    table = multi_source_table(curves, per_seed, spec, sources, METRICS)
    assert table["scenario"].tolist() == ["M", "G1", "G2"] and table["kind"].tolist() == ["pooled", "single", "single"]
    assert table["sources"].tolist() == ["g1 + g2", "g1", "g2"]
    assert table["learned"].tolist() == [N_SEEDS, N_SEEDS, 0]
    g1 = table.set_index("scenario").loc["G1"]
    assert g1["pct_of_baseline"] < 100.0 and g1["jumpstart"] > 0 and g1["transfer_ratio"] > 0
    assert best_single_source(per_seed, spec) == "G1"
    lines = multi_source_account(table, per_seed, spec, 0.05)
    assert lines[0].startswith("The best single source into arena is G1 (g1): datlan_mf learned in 6/6 runs, "
                               "interactions to learn ")
    assert lines[1].startswith("M (g1 + g2): learned in 6/6 runs, interactions to learn ")
    assert lines[1].endswith(("than G1 (censored rank test, p = ", "from G1 (p = "), 0, lines[1].rindex("p = ") + 4)


def test_the_whole_report(world):
    curves, per_seed = world
    multi_curves, multi_per_seed = _multi_world()
    config = BeyondReportConfig(groups={"rooms": ("A",), "arenas": ("B",)},
                                multi_source=MultiSourceSpec("arena", ("M",), ("G1", "G2")),
                                bootstrap_resamples=100, dpi=50, panel_size=(3.0, 2.5))
    report = build_beyond_report(curves, per_seed, [SAME, WORSE], config, METRICS, multi_curves, multi_per_seed,
                                 {"M": ["g1", "g2"], "G1": ["g1"], "G2": ["g2"]}, run_line="a test run")
    assert set(report.texts) == {"README.md", "metrics.json", "tables/ablations.csv", "tables/ablations.md",
                                 "tables/multi_source.csv", "tables/multi_source.md"}
    assert set(report.figures) == {"figures/ablations.png"}
    headline = json.loads(report.texts["metrics.json"])
    assert headline["ablations"]["same"]["A"] == {"interactions_ratio": 1.0, "learned_share": 1.0, "jumpstart": 0.0,
                                                  "transfer_ratio": 0.0}
    assert headline["ablations"]["worse"]["B"]["interactions_ratio"] is None
    assert headline["multi_source_best_single"] == "G1"
    page = report.texts["README.md"]
    for line in ablation_account(ablation_table(curves, per_seed, [SAME, WORSE], config.groups, "datlan_mf", METRICS),
                                 [SAME, WORSE]):
        assert f"- {line}" in page
    assert "figures/ablations.png" in page and "The best single source into arena is G1" in page
    again = build_beyond_report(curves, per_seed, [SAME, WORSE], config, METRICS, multi_curves, multi_per_seed,
                                {"M": ["g1", "g2"], "G1": ["g1"], "G2": ["g2"]}, run_line="a test run")
    assert again.texts == report.texts  # same inputs, same bytes (the bootstrap is seeded)


def test_config_files_and_their_errors():
    config = BeyondReportConfig.from_mapping(OmegaConf.to_container(OmegaConf.load(CONF / "beyond" / "report.yaml")))
    assert config.reference == "datlan_mf" and config.main_agents == {"tf_fitness": "datlan_tf"}
    assert config.scenarios == ("S1", "S2", "S3", "S4", "S5", "S6", "S7", "L1", "L2", "L3", "L4")
    assert config.multi_source.pooled == ("M1", "M2") and config.multi_source.in_main_grid == ("S3",)
    good = {"groups": {"g": ["A"]}, "multi_source": {"target": "t", "pooled": ["M"], "single": ["G"]}}
    with pytest.raises(ValueError, match=r"unknown keys \['colour'\]"):
        BeyondReportConfig.from_mapping({**good, "colour": 1})
    with pytest.raises(ValueError, match="in_main_grid.*not in multi_source.single"):
        BeyondReportConfig.from_mapping({**good, "multi_source": {**good["multi_source"], "in_main_grid": ["X"]}})
    with pytest.raises(ValueError, match="unknown paths"):
        BeyondReportConfig.from_mapping({**good, "paths": {"data": "x"}})
    variants = variants_from_mapping({"variants": [{"name": "a", "title": "A", "overrides": ["k=1"],
                                                    "first_phase": "train_dann", "extra": 1},
                                                   {"name": "b", "title": "B", "first_phase": None}]})
    assert variants == (Variant("a", "A", ("k=1",), "train_dann"), Variant("b", "B", (), None))
    with pytest.raises(ValueError, match=r"variants\[0\].title"):
        variants_from_mapping({"variants": [{"name": "a"}]})
    with pytest.raises(ValueError, match="more than once"):
        variants_from_mapping({"variants": [{"name": "a", "title": "A"}, {"name": "a", "title": "B"}]})
