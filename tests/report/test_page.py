"""datlan.report.page: the run's description at the top of reports/README.md."""

from __future__ import annotations

import pandas as pd

from datlan.report.page import _seeds_line, describe_run


def _curves(seeds_by_scenario: dict[str, list[int]]) -> pd.DataFrame:
    rows = [(name, "gsl", seed, episode) for name, seeds in seeds_by_scenario.items() for seed in seeds
            for episode in (1, 2)]
    return pd.DataFrame(rows, columns=["scenario", "agent", "seed", "episode"])


def test_one_seed_set_is_one_line():
    run = describe_run(_curves({"S1": [0, 1, 2], "S2": [0, 1, 2]}))
    assert _seeds_line(run) == "- Seeds: 3 (0..2)"
    assert run.episodes == (2,)


def test_a_capped_world_set_is_named_with_its_seeds():
    run = describe_run(_curves({"S1": [0, 1, 2], "L2": [0], "S2": [0, 1, 2], "L1": [0]}))
    assert run.seed_groups == ((("S1", "S2"), (0, 1, 2)), (("L1", "L2"), (0,)))
    assert _seeds_line(run) == "- Seeds: 3 (0..2) in S1, S2; 1 (0) in L1, L2"
