"""Multi-source scenarios in conf/scenario/ (M1, M2) and their validation (datlan.config.ScenarioConfig):
``sources`` is ``source`` then ``extra_sources``; bad source sets are refused naming the value."""

from __future__ import annotations

import pytest
import yaml

from datlan.config import ConfigError
from stages._common import CONF_DIR, available, compose


def test_multi_source_scenarios_compose_their_sources_in_order():
    m1, m2 = (compose([f"scenario={n}", "profile=smoke"], reads=()).scenario for n in ("M1", "M2"))
    assert [s.name for s in m1.sources] == ["env1", "env2"] and m1.target.name == "env4"
    assert [s.name for s in m2.sources] == ["env1", "env2", "env3"] and m2.target.name == "env4"
    # the profile's env overrides reach every source
    assert {s.max_steps for s in m2.sources} == {500} and m2.extra_sources["env3"].n_eval_starts == 8
    assert m1.pipeline == m2.pipeline == "beyond" and m1.agents == ("sarsa", "gsl", "datlan_mf")


def test_the_paper_scenarios_have_one_source_and_run_in_the_main_dag():
    """S*/L* name no extra source and no pipeline (the default: main); the others are beyond's."""
    for name in available("scenario"):
        text = yaml.safe_load((CONF_DIR / "scenario" / f"{name}.yaml").read_text())
        if name[0] in "SL":
            assert "pipeline" not in text and not [d for d in text["defaults"] if "extra_sources" in str(d)], name
        else:
            assert compose([f"scenario={name}"], reads=()).scenario.pipeline == "beyond", name
    s3 = compose(["scenario=S3"], reads=()).scenario
    assert s3.pipeline == "main" and s3.extra_sources == {} and s3.sources == (s3.source,)


@pytest.mark.parametrize(("overrides", "message"), [
    (["+env@scenario.extra_sources.game1=game1"], r"extra_sources.game1 game1 has 8 state variables and 3 actions, "
                                                  r"the first source env1 2 state variables and 4 actions"),
    (["+env@scenario.extra_sources.env5=env5"], r"env5 has 3 state variables"),
    (["+env@scenario.extra_sources.env4=env4"], r"target env4 is also one of its sources \['env1', 'env2', 'env4'\]"),
    (["+env@scenario.extra_sources.env1=env1"], r"must be distinct, got \['env1', 'env2', 'env1'\]"),
    (["scenario.extra_sources.env2.name=env3"], r"extra_sources.env2 holds environment 'env3'"),
    (["+env@scenario.extra_sources.large_env3=large_env3"], r"extra_sources.large_env3 large_env3 is in 'large'"),
])
def test_a_bad_source_set_is_refused_naming_it(overrides, message):
    with pytest.raises(ConfigError, match=message):
        compose(["scenario=M1", *overrides], reads=())
