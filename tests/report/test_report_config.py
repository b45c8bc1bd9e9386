"""The report config: conf/ values, the paper's numbers, validation."""

import math
from dataclasses import fields

import pytest

from datlan.report import ClaimSpec, FigureSettings, ReportConfig


def test_report_scalar_defaults_equal_conf(conf):
    report = conf["report"]
    for name in ("significance_level", "figure_dir", "table_dir", "curve_dir"):
        assert report[name] == next(f.default for f in fields(ReportConfig) if f.name == name), name
    figures = report["figures"]
    for f in fields(FigureSettings):
        if f.name not in ("figure4", "figure5"):
            value = figures[f.name]
            assert (tuple(value) if isinstance(value, list) else value) == f.default, f.name


def test_paper_table_values_are_parsed(report_config):
    paper = report_config.paper
    assert paper.value("table1", "S1", "interactions", "datlan_mf") == (141095.0, pytest.approx(math.nan, nan_ok=True))
    assert paper.value("table2", "S7", "interactions", "sarsa") == (79168.0, 10621.0)
    assert paper.value("table3", "S4", "time_to_threshold", "datlan_mf") == (631.0, 71.0)
    assert all(math.isnan(x) for x in paper.value("table1", "S1", "return", "scl"))


def test_table1_return_plus_steps_is_1000(report_config):
    # docs/method.md, Four Room: every row of the paper's Table 1 satisfies Return + Steps = 1000 (a check on the typing).
    for scenario in ("S1", "S2", "S3", "S4"):
        for agent in ("datlan_mf", "gsl", "sarsa"):
            ret = report_config.paper.value("table1", scenario, "return", agent)[0]
            steps = report_config.paper.value("table1", scenario, "steps", agent)[0]
            assert ret + steps == pytest.approx(1000.0), (scenario, agent)


def test_spec9_shares_agree_with_the_tables(report_config):
    # the paper's rounded shares (section 5) follow from Tables 1-2: interactions over SARSA's, to within 1.5 points
    # (the paper's text rounds loosely; S7's GSL share is 66.3%).
    paper = report_config.paper
    for scenario, shares in paper.interaction_shares.items():
        table = "table1" if scenario in ("S1", "S2", "S3", "S4") else "table2"
        sarsa = paper.value(table, scenario, "interactions", "sarsa")[0]
        for agent, share in shares.items():
            ratio = 100.0 * paper.value(table, scenario, "interactions", agent)[0] / sarsa
            assert abs(ratio - share) <= 1.5, (scenario, agent, ratio, share)


def test_every_table_scenario_has_paper_values(report_config):
    # the paper's tables (the large set is ours: the paper has no values for it)
    for key, spec in report_config.tables.items():
        if key not in report_config.paper.tables:
            assert all(s.startswith("L") for s in spec.scenarios), key
            continue
        for scenario in spec.scenarios:
            for agent in spec.agents:
                assert not math.isnan(report_config.paper.value(key, scenario, spec.measures[0], agent)[0])


def test_bad_values_are_named(conf):
    with pytest.raises(ValueError, match="relation"):
        ClaimSpec(table="table1", measure="return", kind="chain", relation="=>", agents=("a", "b"))
    bad = {**conf["report"], "figures": {**conf["report"]["figures"], "smoothing_window": 0}}
    with pytest.raises(ValueError, match="smoothing_window"):
        ReportConfig.from_mapping(bad)
    with pytest.raises(ValueError, match="unknown keys"):
        ReportConfig.from_mapping({**conf["report"], "colour": "red"})
