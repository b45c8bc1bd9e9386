"""Claims checked on hand-made summaries: holds, fails, n/a, significance."""

import numpy as np
import pandas as pd

from datlan.metrics import METRIC_COLUMNS, MetricsConfig, summarize
from datlan.report import ClaimSpec, evaluate_claim
from datlan.report.claims import FAILS, HOLDS, UNKNOWN


def per_seed_frame(values: dict[str, list[float]], measure: str = "interactions") -> pd.DataFrame:
    rows = []
    for agent, xs in values.items():
        for seed, x in enumerate(xs):
            rows.append({"scenario": "S1", "env": "env2", "agent": agent, "seed": seed, measure: x})
    frame = pd.DataFrame(rows)
    for column in METRIC_COLUMNS:
        if column not in frame:
            frame[column] = np.nan
    frame["threshold_reached"] = ~frame["time_to_threshold"].isna()
    frame["learned"] = (~frame["interactions"].isna()).astype(float)  # interactions exist for learned runs only
    return frame


CHAIN = ClaimSpec(table="table1", measure="interactions", kind="chain", relation="<",
                  agents=("datlan_mf", "gsl", "sarsa"))


def check(spec, per_seed, report_config):
    return evaluate_claim(spec, "S1", summarize(per_seed, MetricsConfig()), per_seed, report_config)


def test_chain_holds_and_is_significant(report_config):
    # 4 seeds: fully separated samples give the rank test p = 1/70 (3 seeds cannot go below 1/20)
    frame = per_seed_frame({"datlan_mf": [10, 11, 12, 13], "gsl": [20, 21, 22, 23], "sarsa": [30, 31, 32, 33]})
    result = check(CHAIN, frame, report_config)
    assert result.claim == "DATL_AN-MF < GSL < SARSA"
    assert (result.paper, result.ours, result.significant) == (HOLDS, HOLDS, HOLDS)


def test_chain_holds_on_ranks_but_not_significantly(report_config):
    # DATL_AN-MF needs fewer than GSL in 6 of 9 pairs (> 1/2), but with spread 8 that is no evidence
    frame = per_seed_frame({"datlan_mf": [2, 10, 18], "gsl": [3, 11, 19], "sarsa": [30, 31, 32]})
    result = check(CHAIN, frame, report_config)
    assert (result.ours, result.significant) == (HOLDS, FAILS)


def test_chain_fails(report_config):
    frame = per_seed_frame({"datlan_mf": [25, 25, 25], "gsl": [20, 21, 22], "sarsa": [30, 31, 32]})
    result = check(CHAIN, frame, report_config)
    assert (result.ours, result.significant) == (FAILS, FAILS)


def test_missing_agent_is_not_checked(report_config):
    frame = per_seed_frame({"datlan_mf": [10, 11, 12], "sarsa": [30, 31, 32]})
    result = check(CHAIN, frame, report_config)
    assert (result.paper, result.ours, result.significant) == (HOLDS, UNKNOWN, UNKNOWN)


def test_best_claim_compares_the_first_with_every_other(report_config):
    spec = ClaimSpec(table="table2", measure="interactions", kind="best", relation="<",
                     agents=("datlan_mf", "gsl", "scl", "sarsa"))
    # SCL worse than SARSA does not matter for "best"
    frame = per_seed_frame({"datlan_mf": [1, 2, 3], "gsl": [20, 21, 22], "scl": [50, 51, 52], "sarsa": [30, 31, 32]})
    result = evaluate_claim(spec, "S1", summarize(frame, MetricsConfig()), frame, report_config)
    assert result.ours == HOLDS and result.claim == "DATL_AN-MF < each of GSL, SCL, SARSA"


def test_positive_and_reached(report_config):
    frame = per_seed_frame({"datlan_mf": [5.0, 7.0, 9.0]}, measure="jumpstart")
    frame["time_to_threshold"] = [100.0, np.nan, 300.0]
    frame["threshold_reached"] = [True, False, True]
    positive = ClaimSpec(table="table3", measure="jumpstart", kind="positive")
    reached = ClaimSpec(table="table3", measure="time_to_threshold", kind="reached")
    assert check(positive, frame, report_config).ours == HOLDS
    assert check(positive, frame, report_config).significant == HOLDS
    result = check(reached, frame, report_config)
    assert (result.paper, result.ours) == (HOLDS, FAILS)  # one seed of three never reached it
    frame["jumpstart"] = [-5.0, -7.0, 1.0]
    assert check(positive, frame, report_config).ours == FAILS


def test_a_run_that_did_not_learn_counts_as_needing_more_never_fewer(report_config):
    # GSL learned once, early (50); its other three runs did not learn. Over learned runs only,
    # GSL (50) would beat DATL_AN-MF (about 1,150); censored, DATL_AN-MF wins 12 of 16 pairs.
    frame = per_seed_frame({"datlan_mf": [1000, 1100, 1200, 1300], "gsl": [50, np.nan, np.nan, np.nan]})
    spec = ClaimSpec(table="table1", measure="interactions", kind="chain", relation="<", agents=("datlan_mf", "gsl"))
    result = check(spec, frame, report_config)
    assert result.ours == HOLDS and result.significant == FAILS
    # none of GSL's runs learned: every DATL_AN-MF run beats every GSL run, and significantly
    frame = per_seed_frame({"datlan_mf": [1000, 1100, 1200, 1300], "gsl": [np.nan] * 4})
    assert (check(spec, frame, report_config).ours, check(spec, frame, report_config).significant) == (HOLDS, HOLDS)
    # and the other way round the claim fails
    frame = per_seed_frame({"datlan_mf": [np.nan] * 4, "gsl": [1000, 1100, 1200, 1300]})
    assert check(spec, frame, report_config).ours == FAILS


def test_no_run_learned_is_a_tie_and_does_not_hold(report_config):
    frame = per_seed_frame({"datlan_mf": [np.nan] * 4, "gsl": [np.nan] * 4})
    spec = ClaimSpec(table="table1", measure="interactions", kind="chain", relation="<", agents=("datlan_mf", "gsl"))
    assert (check(spec, frame, report_config).ours, check(spec, frame, report_config).significant) == (FAILS, FAILS)


def test_unknown_learned_status_is_not_checked(report_config):
    frame = per_seed_frame({"datlan_mf": [np.nan] * 3, "gsl": [np.nan] * 3})
    frame["learned"] = np.nan  # e.g. combat curves without a success record
    spec = ClaimSpec(table="table1", measure="interactions", kind="chain", relation="<", agents=("datlan_mf", "gsl"))
    assert (check(spec, frame, report_config).ours, check(spec, frame, report_config).significant) == (UNKNOWN,
                                                                                                       UNKNOWN)
