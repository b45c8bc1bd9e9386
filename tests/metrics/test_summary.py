"""docs/method.md, Metrics from long-format tables: a tiny hand-made scenario whose every number is worked out here."""

import json

import numpy as np
import pandas as pd
import pytest

from datlan.io import read_frame, write_table
from datlan.metrics import (
    STEPS,
    VICTORY,
    MetricsConfig,
    SuccessTarget,
    curve_batch,
    interaction_shares,
    learning_curve_bands,
    metrics_json,
    metrics_long,
    metrics_wide,
    per_seed_metrics,
    summarize,
)

# Windows shrunk to fit 6-episode runs: convergence window 2, final level over the last 2,
# jumpstart over episodes 2-3, threshold window 2.
CONFIG = MetricsConfig(
    convergence_window=2, final_window=2, jumpstart_first=2, jumpstart_last=3, threshold_window=2
)

RUNS = {  # agent -> seed -> (returns, steps)
    "gsl": {0: ([0, 0, 2, 2, 4, 4], [10, 10, 6, 6, 4, 4]), 1: ([0, 0, 4, 4, 6, 6], [10, 10, 6, 6, 4, 4])},
    "datlan_mf": {0: ([0, 4, 6, 6, 6, 6], [10, 8, 4, 2, 2, 2]), 1: ([0, 2, 4, 4, 4, 4], [10, 8, 4, 2, 2, 2])},
    "sarsa": {0: ([0, 0, 0, 1, 1, 1], [20, 20, 20, 8, 8, 8]), 1: ([0, 0, 0, 1, 1, 1], [20, 20, 20, 8, 8, 8])},
}
QUERIES = {"gsl": 0, "datlan_mf": 100, "sarsa": 0}  # DATL_AN's sample queries, counted before episode 1
# Optimal mean path 3 over the learning starts (3 x 3 = 9 >= every final level: 4, 2, 8), 2 over
# the evaluation starts (greedy mean 5 <= 3 x 2 = 6): every run learned.
TARGETS = {"env2": SuccessTarget(STEPS, optimal_steps=3.0, optimal_eval_steps=2.0)}


def make_curves() -> pd.DataFrame:
    rows = []
    for agent, seeds in RUNS.items():
        for seed, (returns, steps) in seeds.items():
            interactions = QUERIES[agent] + np.cumsum(steps)
            for episode in range(6):
                rows.append(("S1", "env2", agent, seed, episode, float(returns[episode]), steps[episode],
                             int(interactions[episode])))
    columns = ["scenario", "env", "agent", "seed", "episode", "return", "steps", "interactions"]
    return pd.DataFrame(rows, columns=columns)


def make_evaluation() -> pd.DataFrame:
    rows = []
    for agent in RUNS:
        for seed in (0, 1):
            for start, (ret, steps) in enumerate([(10.0, 4), (20.0, 6)]):
                rows.append(("S1", "env2", agent, seed, start, ret + seed, steps))
    return pd.DataFrame(rows, columns=["scenario", "env", "agent", "seed", "start", "return", "steps"])


@pytest.fixture(scope="module")
def per_seed() -> pd.DataFrame:
    return per_seed_metrics(make_curves(), make_evaluation(), CONFIG, TARGETS)


def value(frame, agent, seed, column):
    row = frame[(frame["agent"] == agent) & (frame["seed"] == seed)]
    assert len(row) == 1
    return row[column].iloc[0]


def test_greedy_return_and_steps_average_the_start_states(per_seed):
    assert value(per_seed, "gsl", 0, "greedy_return") == 15.0  # (10 + 20) / 2
    assert value(per_seed, "gsl", 1, "greedy_return") == 16.0
    assert value(per_seed, "sarsa", 1, "greedy_steps") == 5.0


def test_final_window_return_and_steps_and_the_primary_one(per_seed):
    # last 2 episodes: GSL seed 1 returns 6, 6 and steps 4, 4; SARSA steps 8, 8
    assert value(per_seed, "gsl", 1, "final_return") == 6.0
    assert value(per_seed, "sarsa", 0, "final_steps") == 8.0
    # the default (final_window) makes the tables' Return and Steps the final window's ...
    assert value(per_seed, "gsl", 1, "return") == 6.0 and value(per_seed, "gsl", 1, "steps") == 4.0
    # ... and performance = greedy the greedy evaluation's
    config = MetricsConfig(**{**CONFIG.__dict__, "performance": "greedy"})
    greedy = per_seed_metrics(make_curves(), make_evaluation(), config, TARGETS)
    assert value(greedy, "gsl", 1, "return") == 16.0 and value(greedy, "gsl", 1, "steps") == 5.0


def test_learned_runs_judged_against_the_optimal_path(per_seed):
    assert (per_seed["learned"] == 1.0).all() and (per_seed["learned_greedy"] == 1.0).all()
    assert (per_seed["optimal_steps"] == 3.0).all() and per_seed["victory_rate"].isna().all()
    # optimal 2: SARSA's final level 8 > 3 x 2 = 6 fails, GSL's 4 and DATL_AN's 2 pass; greedy 5 > 3 x 1.5
    targets = {"env2": SuccessTarget(STEPS, optimal_steps=2.0, optimal_eval_steps=1.5)}
    frame = per_seed_metrics(make_curves(), make_evaluation(), CONFIG, targets)
    assert list(frame.loc[frame["agent"] == "sarsa", "learned"]) == [0.0, 0.0]
    assert (frame.loc[frame["agent"] != "sarsa", "learned"] == 1.0).all()
    assert (frame["learned_greedy"] == 0.0).all()
    # a run that did not learn has no convergence episode and no interactions to convergence,
    # although its curve is flat at its final level (SARSA "converges" at episode 5 on length alone)
    sarsa = frame[frame["agent"] == "sarsa"]
    assert sarsa["interactions"].isna().all() and sarsa["convergence_episode"].isna().all()
    assert list(sarsa["total_interactions"]) == [76.0 + 8.0] * 2  # total interactions are still reported
    assert value(frame, "gsl", 0, "interactions") == 40.0
    summary = summarize(frame, CONFIG)
    row = summary[(summary["agent"] == "sarsa") & (summary["metric"] == "interactions")].iloc[0]
    assert row["n_valid"] == 0 and row["n_seeds"] == 2


def test_without_a_target_learned_is_unknown():
    frame = per_seed_metrics(make_curves(), make_evaluation(), CONFIG)
    assert frame[["learned", "learned_greedy", "interactions", "convergence_episode"]].isna().all().all()


def test_combat_learned_by_victory_rate():
    curves = make_curves()
    # GSL seed 0 wins its last two episodes, seed 1 one of them; the others win nothing
    won = (curves["agent"] == "gsl") & (curves["episode"] >= 4) & ~((curves["seed"] == 1) & (curves["episode"] == 5))
    curves["success"] = won
    config = MetricsConfig(**{**CONFIG.__dict__, "victory_level": 0.5})
    frame = per_seed_metrics(curves, make_evaluation(), config, {"env2": SuccessTarget(VICTORY)})
    assert list(frame.loc[frame["agent"] == "gsl", "victory_rate"]) == [1.0, 0.5]
    assert list(frame.loc[frame["agent"] == "gsl", "learned"]) == [1.0, 1.0]  # 0.5 >= 0.5
    assert (frame.loc[frame["agent"] != "gsl", "learned"] == 0.0).all()
    assert frame["learned_greedy"].isna().all()  # the evaluation table records no victories
    strict = per_seed_metrics(curves, make_evaluation(), CONFIG, {"env2": SuccessTarget(VICTORY)})  # level 0.95
    assert list(strict.loc[strict["agent"] == "gsl", "learned"]) == [1.0, 0.0]
    # without a success column a victory target leaves the status unknown
    unknown = per_seed_metrics(make_curves(), make_evaluation(), CONFIG, {"env2": SuccessTarget(VICTORY)})
    assert unknown["learned"].isna().all() and unknown["interactions"].isna().all()


def test_a_steps_target_needs_an_optimal_path():
    with pytest.raises(ValueError, match="optimal_steps > 0"):
        SuccessTarget(STEPS)
    with pytest.raises(ValueError, match="kind must be"):
        SuccessTarget("goal")


def test_convergence_and_interactions(per_seed):
    # DATL_AN steps 10, 8, 4, 2, 2, 2: final 2; averages at episodes 2..6 = 9, 6, 3, 2, 2 -> episode 5.
    assert value(per_seed, "datlan_mf", 0, "convergence_episode") == 5.0
    # interactions at the end of episode 5: 100 queries + 10 + 8 + 4 + 2 + 2 = 126; total 128.
    assert value(per_seed, "datlan_mf", 0, "interactions") == 126.0
    assert value(per_seed, "datlan_mf", 0, "total_interactions") == 128.0
    # SARSA 20, 20, 20, 8, 8, 8: final 8; averages 20, 20, 14, 8 -> episode 5, 20+20+20+8+8 = 76.
    assert value(per_seed, "sarsa", 0, "interactions") == 76.0


def test_transfer_metrics(per_seed):
    # jumpstart over episodes 2-3: DATL_AN (4+6)/2 = 5 and (2+4)/2 = 3; GSL (0+2)/2, (0+4)/2 -> 1.5
    assert value(per_seed, "datlan_mf", 0, "jumpstart") == 3.5
    assert value(per_seed, "datlan_mf", 1, "jumpstart") == 1.5
    # floor 0 (both mean curves start at 0); A_GSL = 0+0+3+3+5+5 = 16; A_0 = 28, A_1 = 18
    assert value(per_seed, "datlan_mf", 0, "transfer_ratio") == 75.0
    assert value(per_seed, "datlan_mf", 1, "transfer_ratio") == 12.5
    # threshold = GSL asymptotic performance = mean(4, 6) = 5; window-2 averages of seed 0:
    # 2, 5, ... -> episode 3; seed 1: 1, 3, 4, 4, 4 never reaches 5.
    assert value(per_seed, "datlan_mf", 0, "time_to_threshold") == 3.0
    assert value(per_seed, "datlan_mf", 0, "threshold_reached")
    assert np.isnan(value(per_seed, "datlan_mf", 1, "time_to_threshold"))
    assert not value(per_seed, "datlan_mf", 1, "threshold_reached")
    # agents that do not transfer carry no transfer metrics
    assert per_seed.loc[per_seed["agent"] != "datlan_mf", ["jumpstart", "transfer_ratio"]].isna().all().all()


def test_asymptotic_performance(per_seed):
    assert value(per_seed, "gsl", 1, "asymptotic_performance") == 6.0


def test_summary_counts_valid_seeds_and_mean_ratio_equals_mean_curve_ratio(per_seed):
    summary = summarize(per_seed, CONFIG)
    row = summary[(summary["agent"] == "datlan_mf") & (summary["metric"] == "time_to_threshold")].iloc[0]
    assert row["n_seeds"] == 2 and row["n_valid"] == 1 and row["mean"] == 3.0 and np.isnan(row["std"])
    ratio = summary[(summary["agent"] == "datlan_mf") & (summary["metric"] == "transfer_ratio")].iloc[0]
    # mean curve 0, 3, 5, 5, 5, 5: area 23 against 16 -> 43.75%, the mean of 75 and 12.5
    assert ratio["mean"] == 43.75


def test_bootstrap_summary_is_seeded():
    config = MetricsConfig(**{**CONFIG.__dict__, "interval": "bootstrap", "bootstrap_resamples": 200})
    frame = per_seed_metrics(make_curves(), make_evaluation(), config, TARGETS)
    summary = summarize(frame, config, seed=3)
    pd.testing.assert_frame_equal(summary, summarize(frame, config, seed=3))
    # DATL_AN-MF's returns 6 and 4 (seeds 0, 1): a resampled mean is 4, 5 or 6, the outer two a
    # quarter of the time each, so the 2.5% and 97.5% points are 4 and 6 (the t interval: 5 +- 12.7)
    row = summary[(summary["agent"] == "datlan_mf") & (summary["metric"] == "return")].iloc[0]
    assert (row["mean"], row["low"], row["high"]) == (5.0, 4.0, 6.0)


def test_interaction_shares(per_seed):
    frame = interaction_shares(summarize(per_seed, CONFIG), CONFIG).set_index("agent")
    assert list(frame["n_learned"]) == [2, 2] and list(frame["reference_learned"]) == [2, 2]
    shares = frame["share"]
    # GSL 10, 10, 6, 6, 4, 4: final 4, averages at episodes 2..6 = 10, 8, 6, 5, 4 -> episode 6,
    # 40 interactions; SARSA 76.
    assert shares["gsl"] == pytest.approx(100 * 40 / 76)
    assert shares["datlan_mf"] == pytest.approx(100 * 126 / 76)
    assert "sarsa" not in shares


def test_long_table_round_trip_and_json(per_seed):
    long = metrics_long(per_seed)
    assert list(long.columns) == ["scenario", "agent", "seed", "metric", "value"]
    back = metrics_wide(long)
    pd.testing.assert_frame_equal(back, per_seed.drop(columns="env"), check_dtype=False)
    blob = metrics_json(summarize(per_seed, CONFIG))
    assert blob["S1"]["datlan_mf"]["time_to_threshold"]["n_valid"] == 1
    assert blob["S1"]["sarsa"]["jumpstart"]["mean"] is None
    json.dumps(blob, allow_nan=False)  # strict JSON: no NaN


def test_learning_curve_bands():
    bands = learning_curve_bands(make_curves(), 0.95)
    gsl = bands[bands["agent"] == "gsl"]
    np.testing.assert_array_equal(gsl["episode"], np.arange(1, 7))
    np.testing.assert_array_equal(gsl["return_mean"], [0, 0, 3, 3, 5, 5])
    sarsa = bands[bands["agent"] == "sarsa"]
    np.testing.assert_array_equal(sarsa["return_low"], sarsa["return_mean"])  # identical seeds: zero width


def test_uneven_seeds_are_refused():
    curves = make_curves()
    curves = curves[~((curves["agent"] == "gsl") & (curves["seed"] == 1) & (curves["episode"] == 5))]
    with pytest.raises(ValueError, match="different episodes"):
        curve_batch(curves, "S1", "gsl")


def test_same_input_same_output():
    a = per_seed_metrics(make_curves(), make_evaluation(), CONFIG, TARGETS)
    b = per_seed_metrics(make_curves(), make_evaluation(), CONFIG, TARGETS)
    pd.testing.assert_frame_equal(a, b)


def test_short_runs_name_the_window_to_change():
    with pytest.raises(ValueError, match="runs of S1/datlan_mf have 6 episodes, but metrics.final_window = 100"):
        per_seed_metrics(make_curves(), make_evaluation(), MetricsConfig())


def test_metrics_table_survives_the_parquet_schema(per_seed, tmp_path):
    path = tmp_path / "metrics.parquet"
    write_table(path, metrics_long(per_seed), "metrics")
    back = metrics_wide(read_frame(path, "metrics"))
    pd.testing.assert_frame_equal(back, per_seed.drop(columns="env"), check_dtype=False)
    summary = summarize(back, CONFIG)
    row = summary[(summary["agent"] == "datlan_mf") & (summary["metric"] == "time_to_threshold")]
    assert row["n_valid"].item() == 1
