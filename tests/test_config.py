"""datlan.config: structured configs refuse unknown keys, wrong types and out-of-range values."""

from __future__ import annotations

import dataclasses
from typing import Literal

import pytest
from hypothesis import given
from hypothesis import strategies as st

from datlan.config import (
    AGENT_NAMES,
    ConfigError,
    ExperimentConfig,
    PathsConfig,
    ProfileConfig,
    check_override_keys,
    validate,
)

PROFILE = {"name": "p", "n_seeds": 3, "first_seed": 5, "n_episodes": 40}


@dataclasses.dataclass(frozen=True)
class Inner:
    rate: float = 0.5
    mode: Literal["a", "b"] = "a"

    def __post_init__(self):
        if not 0 <= self.rate <= 1:
            raise ValueError(f"rate must be in [0, 1], got {self.rate}")


@dataclasses.dataclass(frozen=True)
class Other:
    size: int = 1


@dataclasses.dataclass(frozen=True)
class Outer:
    count: int
    widths: tuple[int, ...] = (1,)
    inner: Inner = Inner()
    either: Inner | Other | None = None


def test_profile_seeds_are_consecutive_from_first_seed():
    assert validate(ProfileConfig, PROFILE).seeds == (5, 6, 7)


def test_nested_values_are_converted():
    out = validate(Outer, {"count": 2, "widths": [3, 4], "inner": {"rate": 1}})
    assert out == Outer(count=2, widths=(3, 4), inner=Inner(rate=1.0))
    assert isinstance(out.inner.rate, float) and isinstance(out.widths, tuple)


def test_union_picks_the_alternative_that_fits():
    assert validate(Outer, {"count": 1, "either": {"size": 4}}).either == Other(size=4)
    assert validate(Outer, {"count": 1, "either": {"mode": "b"}}).either == Inner(mode="b")
    assert validate(Outer, {"count": 1, "either": None}).either is None


def test_unknown_key_names_key_closest_and_allowed():
    with pytest.raises(ConfigError) as err:
        validate(Outer, {"count": 1, "inner": {"rte": 0.1}}, "top")
    message = str(err.value)
    assert "'top.inner.rte'" in message
    assert "did you mean 'rate'" in message
    assert "rate, mode" in message


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        ({"count": "2"}, "'count' must be int, got '2' (str)"),
        ({"count": True}, "'count' must be int, got True (bool)"),
        ({"count": 1.5}, "'count' must be int"),
        ({"count": 1, "widths": 3}, "'widths' must be a list"),
        ({"count": 1, "widths": [1, "x"]}, "'widths[1]' must be int"),
        ({"count": 1, "inner": {"mode": "c"}}, "'inner.mode' must be one of 'a', 'b'; got 'c'"),
        ({"count": 1, "inner": 3}, "'inner' must be a mapping"),
        ({"count": None}, "'count' must be int, got null"),
        ({}, "'count' is missing"),
    ],
)
def test_wrong_type_names_key_and_expected_type(data, expected):
    with pytest.raises(ConfigError, match=None) as err:
        validate(Outer, data)
    assert expected in str(err.value)


def test_out_of_range_value_names_full_key():
    with pytest.raises(ConfigError) as err:
        validate(Outer, {"count": 1, "inner": {"rate": 2.0}}, "cfg")
    assert str(err.value) == "config key 'cfg.inner.rate' must be in [0, 1], got 2.0"


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("n_seeds", 0, "config key 'profile.n_seeds' must be >= 1, got 0"),
        ("first_seed", -1, "config key 'profile.first_seed' must be >= 0, got -1"),
        ("n_episodes", 0, "config key 'profile.n_episodes' must be >= 1, got 0"),
    ],
)
def test_profile_ranges(key, value, expected):
    with pytest.raises(ConfigError) as err:
        validate(ProfileConfig, {**PROFILE, key: value}, "profile")
    assert str(err.value) == expected


PATHS = {name: f"data/{name}" for name in PathsConfig.roots()}


def test_paths_must_be_relative():
    validate(PathsConfig, PATHS)
    with pytest.raises(ConfigError, match="'paths.knn' must be a relative path"):
        validate(PathsConfig, {**PATHS, "knn": "/tmp/knn"}, "paths")
    assert validate(PathsConfig, {**PATHS, "knn": "/tmp/knn", "allow_outside_repo": True}).knn == "/tmp/knn"


@pytest.mark.parametrize("value", ["../x", "data/../../x", "data/.."])
def test_paths_must_stay_inside_the_repository(value):
    with pytest.raises(ConfigError, match=r"'paths.explore' must stay inside the repository .*allow_outside_repo"):
        validate(PathsConfig, {**PATHS, "explore": value}, "paths")
    assert validate(PathsConfig, {**PATHS, "explore": value, "allow_outside_repo": True}).explore == value


@pytest.mark.parametrize(("key", "value"), [("skills", "data/explore"), ("skills", "data/explore/x"),
                                             ("explore", "data"), ("tmp", "data/dann/.tmp")])
def test_paths_roots_must_not_nest(key, value):
    with pytest.raises(ConfigError, match="must be separate folders"):
        validate(PathsConfig, {**PATHS, key: value}, "paths")


@pytest.mark.parametrize("value", ["", " ", "./data", "data//x"])
def test_paths_must_be_plain_folders(value):
    with pytest.raises(ConfigError, match="'paths.knn'"):
        validate(PathsConfig, {**PATHS, "knn": value}, "paths")


@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf")])
def test_floats_must_be_finite(value):
    with pytest.raises(ConfigError, match=r"config key 'inner.rate' must be a finite number"):
        validate(Outer, {"count": 1, "inner": {"rate": value}})


def test_ints_must_fit_int64():
    validate(Outer, {"count": 2**63 - 1})
    with pytest.raises(ConfigError, match=r"config key 'count' must fit in int64"):
        validate(Outer, {"count": 99999999999999999999})


def test_last_seed_must_fit_int64():
    validate(ProfileConfig, {**PROFILE, "first_seed": 2**63 - 3})  # seeds 2**63-3 .. 2**63-1
    with pytest.raises(ConfigError, match=r"config key 'profile.first_seed' must be <= "):
        validate(ProfileConfig, {**PROFILE, "first_seed": 2**63 - 2}, "profile")


def test_override_keys_are_checked_through_unions():
    check_override_keys(Outer, ["count", "inner.rate", "either.size", "either.mode"])
    with pytest.raises(ConfigError) as err:
        check_override_keys(Outer, ["either.sise"])
    assert "did you mean 'size'" in str(err.value)
    assert "rate, mode, size" in str(err.value)


def test_override_keys_of_the_experiment():
    check_override_keys(ExperimentConfig, ["profile.n_seeds", "scenario.source.max_steps", "env.name"])
    with pytest.raises(ConfigError, match=r"unknown config key 'profile.n_seed' \(did you mean 'n_seeds'\?\); allowed keys under 'profile': name, n_seeds"):
        check_override_keys(ExperimentConfig, ["profile.n_seed"])
    with pytest.raises(ConfigError, match=r"unknown config key 'profil' \(did you mean 'profile'\?\); allowed keys at the top level"):
        check_override_keys(ExperimentConfig, ["profil"])


@given(st.integers(min_value=1, max_value=50), st.integers(min_value=0, max_value=10_000))
def test_profile_seed_properties(n_seeds, first_seed):
    seeds = validate(ProfileConfig, {**PROFILE, "n_seeds": n_seeds, "first_seed": first_seed}).seeds
    assert len(seeds) == len(set(seeds)) == n_seeds
    assert min(seeds) == first_seed


def test_agent_names_cover_baselines_and_transfer():
    from datlan.config import BASELINE_AGENTS, TRANSFER_AGENTS

    assert set(BASELINE_AGENTS) | set(TRANSFER_AGENTS) == set(AGENT_NAMES)
    assert not set(BASELINE_AGENTS) & set(TRANSFER_AGENTS)


# -- layouts: each error names the key (env.layout) ----------------------------------------------

def _fourroom(layout: str) -> dict:
    return {"kind": "fourroom", "name": "t", "layout": layout}


@pytest.mark.parametrize(("layout", "expected"), [
    ("###\n#G#\n###", "no start cell"),
    ("####\n#G.#\n####\n", None),
    ("#####\n#G#.#\n#####", r"cannot be reached from 1 start cell\(s\) \(row, col\) \(1, 3\)"),
    ("####\n#..#\n####", "exactly one goal 'G', found 0"),
    ("#####\n#GG.#\n#####", "exactly one goal 'G', found 2"),
    ("####\n#G.#\n###", "same length; row 2 has 3"),
    ("####\n#Gx#\n####", r"unknown characters \['x'\]"),
    ("#.##\n#G.#\n####", "enclosed by walls"),
    ("", "layout is empty"),
])
def test_layouts_are_checked_naming_the_key(layout, expected):
    data = {"profile": PROFILE, "paths": PATHS, "env": _fourroom(layout)}
    if expected is None:
        assert validate(ExperimentConfig, data).env.layout == layout
        return
    with pytest.raises(ConfigError, match=r"^config key 'env.layout': .*" + expected):
        validate(ExperimentConfig, data)


def test_a_world_set_caps_its_seeds():
    profile = validate(ProfileConfig, {**PROFILE, "max_seeds": {"large": 2}})
    assert profile.seeds_in("large") == (5, 6) and profile.seeds_in("main") == profile.seeds == (5, 6, 7)
    assert validate(ProfileConfig, {**PROFILE, "max_seeds": {"large": 9}}).seeds_in("large") == (5, 6, 7)
    with pytest.raises(ConfigError, match=r"max_seeds.large must be a whole number >= 1, got 0"):
        validate(ProfileConfig, {**PROFILE, "max_seeds": {"large": 0}}, "profile")


def test_a_scenario_stays_in_one_world_set():
    world = _fourroom("####\n#G.#\n####")
    scenario = {"name": "S1", "kind": "homogeneous", "agents": ["gsl"], "source": world,
                "target": {**world, "world_set": "large"}}
    with pytest.raises(ConfigError, match=r"invalid config 'scenario': .*source t is in 'main', target t in 'large'"):
        validate(ExperimentConfig, {"profile": PROFILE, "paths": PATHS, "scenario": scenario})
    with pytest.raises(ConfigError, match=r"config key 'env.world_set' must be a plain name"):
        validate(ExperimentConfig, {"profile": PROFILE, "paths": PATHS, "env": {**world, "world_set": "a b"}})


def test_scenario_layouts_name_their_side():
    good, bad = _fourroom("####\n#G.#\n####"), _fourroom("###\n#G#\n###")
    scenario = {"name": "S1", "kind": "homogeneous", "agents": ["gsl"], "source": good, "target": bad}
    with pytest.raises(ConfigError, match=r"^config key 'scenario.target.layout': layout has no start cell"):
        validate(ExperimentConfig, {"profile": PROFILE, "paths": PATHS, "scenario": scenario})


@given(st.lists(st.lists(st.sampled_from("#.."), min_size=3, max_size=6), min_size=3, max_size=6).filter(
    lambda rows: len({len(r) for r in rows}) == 1))
def test_accepted_layouts_reach_the_goal_from_every_start(rows):
    """Property: a layout parse_layout accepts has a start cell and BFS reaches the goal from each."""
    import numpy as np

    from datlan.envs.layout import parse_layout, shortest_path_lengths

    grid = [["#"] * (len(rows[0]) + 2)] + [["#", *r, "#"] for r in rows] + [["#"] * (len(rows[0]) + 2)]
    free = [(i, j) for i, r in enumerate(grid) for j, c in enumerate(r) if c == "."]
    if not free:
        return
    grid[free[0][0]][free[0][1]] = "G"
    text = "\n".join("".join(r) for r in grid)
    try:
        layout = parse_layout(text)
    except ValueError as err:
        assert "no start cell" in str(err) or "cannot be reached" in str(err)
        return
    dist = shortest_path_lengths(layout)
    starts = layout.start_cells()
    assert len(starts) >= 1 and np.all(dist[starts[:, 0], starts[:, 1]] >= 1)


# -- world and agent ranges, through the composed config (each names its key) -------------------

@pytest.mark.parametrize(("override", "key"), [
    ("env.noise_sigma=-1", "env.noise_sigma"), ("env.step_length=0", "env.step_length"),
    ("env.agent_hp=0", "env.agent_hp"), ("env.enemy_hp=-3", "env.enemy_hp"), ("env.agent_range=-1", "env.agent_range"),
    ("env.step_reward=nan", "env.step_reward"), ("env.noise_sigma=inf", "env.noise_sigma"),
])
def test_combat_values_out_of_range_name_the_key(override, key):
    from stages._common import compose

    with pytest.raises(ConfigError, match=rf"config key '{key}' must be"):
        compose(["env=game1", override], reads=())


@pytest.mark.parametrize(("override", "key"), [
    ("agents.sarsa.alpha=nan", "agents.sarsa.alpha"), ("dann.mu_0=nan", "dann.mu_0"),
    ("agents.datlan_tf.fitness.theta=2", "agents.datlan_tf.fitness.theta"),
    ("profile.first_seed=99999999999999999999", "profile.first_seed"),
    ("env.layout='###\n#G#\n###'", "env.layout"),
])
def test_bad_numbers_are_refused_at_composition_naming_the_key(override, key):
    from stages._common import compose

    with pytest.raises(ConfigError, match=rf"config key '{key}'"):
        compose(["env=env1", override])


def test_the_option_engine_is_one_file_composed_into_three_agents():
    import yaml

    from stages._common import CONF_DIR, compose

    shared = yaml.safe_load((CONF_DIR / "agent" / "engine" / "option.yaml").read_text())
    for name in ("gsl", "datlan_mf", "datlan_tf"):
        own = yaml.safe_load((CONF_DIR / "agent" / f"{name}.yaml").read_text())
        assert "engine" not in own and {"engine@engine": "option"} in own["defaults"], name  # composed, not copied
    agents = compose(reads=("agents",)).agents
    engines = {name: getattr(agents, name).engine for name in ("gsl", "datlan_mf", "datlan_tf")}
    assert {dataclasses.asdict(e) == shared for e in engines.values()} == {True}, engines
    with pytest.raises(ConfigError, match="agents.datlan_mf.engine.lam"):  # the composed block is each agent's own node
        compose(["agents.datlan_mf.engine.lam=2"], reads=("agents",))
    assert compose(["agents.gsl.engine.lam=0.5"], reads=("agents",)).agents.datlan_tf.engine.lam == shared["lam"]


def test_metrics_are_checked_field_by_field_naming_the_key():
    from stages._common import compose

    with pytest.raises(ConfigError, match=r"unknown config key 'metrics.final_windw' \(did you mean 'final_window'\?\)"):
        compose(["+metrics.final_windw=10"], reads=("metrics",))
    with pytest.raises(ConfigError, match=r"config key 'metrics.final_window' must be int, got 'x'"):
        compose(["metrics.final_window=x"], reads=("metrics",))
    with pytest.raises(ConfigError, match=r"metrics.confidence must be in \(0, 1\), got 1.5"):
        compose(["metrics.confidence=1.5"], reads=("metrics",))
    assert compose(["metrics.transfer_agents=[gsl]"], reads=("metrics",)).metrics.transfer_agents == ("gsl",)


# -- fields checked in __post_init__ rather than by their annotation (docs/developing.md, Config) -----

@pytest.mark.parametrize(("overrides", "message"), [
    (["scenario=S3", "scenario.kind=homogenous"],
     r"config key 'scenario.kind' must be one of 'homogeneous', 'heterogeneous', 'continuous'; got 'homogenous'"),
    (["scenario=M1", "scenario.pipeline=side"], r"config key 'scenario.pipeline' must be one of 'main', 'beyond'; got 'side'"),
    (["workers.start_method=thread"],
     r"config key 'workers.start_method' must be one of 'fork', 'spawn', 'forkserver'; got 'thread'"),
    (["env=game1", "env.agent_start=[3.0,3.0,1.0]"], r"config key 'env.agent_start' must be a "),
    (["env=game1", "env.enemies=[[3.0]]"], r"enemies\[0\] must be a position \[x, y\] of two numbers, got \[3.0\]"),
    (["env=game1", "env.enemies=[[3.0,true]]"], r"enemies\[0\] must be a position \[x, y\] of two numbers"),
])
def test_choices_and_positions_are_checked_naming_the_value(overrides, message):
    from stages._common import compose

    with pytest.raises(ConfigError, match=message):
        compose(overrides, reads=())


def test_positions_and_lists_arrive_as_tuples_of_their_type():
    from stages._common import compose

    cfg = compose(["scenario=S5", "scenario.target.enemies=[[3,10],[10,3]]"], reads=())
    assert cfg.scenario.target.enemies == ((3.0, 10.0), (10.0, 3.0))
    assert all(type(v) is float for p in cfg.scenario.target.enemies for v in p)
    assert type(cfg.scenario.source.agent_start) is tuple and type(cfg.scenario.agents) is tuple
