"""bench/grid.py: the items of every dvc.yaml stage in DAG order, a scenario slice, the projection."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from bench.grid import Instance, Timing, instances, n_seeds, project

ROOT = Path(__file__).resolve().parents[2]


def test_the_grid_is_every_item_of_every_dvc_yaml_stage_in_dag_order():
    grid = instances(ROOT)
    dvc = yaml.safe_load((ROOT / "dvc.yaml").read_text())
    items = next(e["items"] for e in dvc["vars"] if isinstance(e, dict) and "items" in e)
    expected = sum(len(items[group].split(",")) for body in dvc["stages"].values()
                   for group in re.findall(r"=\$\{items\.(\w+)\}", body["cmd"]))
    assert expected > len(dvc["stages"])
    assert len(grid) == expected + 1  # + report
    assert len({i.name for i in grid}) == len(grid)
    order = list(dvc["stages"])
    ranks = [order.index(i.stage) for i in grid]
    assert ranks == sorted(ranks)


def test_a_slice_holds_exactly_what_its_scenarios_need():
    names = [i.name for i in instances(ROOT, ["S1", "S5"])]
    assert names == [
        "explore@env1", "explore@game1", "explore@env2", "explore@game2",
        "extract_skills@env1", "extract_skills@game1", "extract_skills@env2", "extract_skills@game2",
        "learn_source@env1", "learn_source@game1",
        "export_samples@S1", "export_samples@S5", "train_dann@S1", "train_dann@S5", "filter_knn@S1", "filter_knn@S5",
        "learn_baselines@env2", "learn_baselines@game2",
        "learn_target@S1", "learn_target@S5", "compute_metrics@S1", "compute_metrics@S5",
    ]


def test_the_projection_scales_each_instance_by_its_stage_and_family():
    a, b = Instance("learn_target", "S1", "scenario=S1", "fourroom"), Instance("learn_target", "S3", "scenario=S3", "fourroom")
    c, r = Instance("learn_target", "S5", "scenario=S5", "combat"), Instance("report", None, None, "all")
    reference = [Timing(a, 1.0, 2.0), Timing(b, 1.0, 6.0), Timing(c, 1.0, 1.0), Timing(r, 1.0, 5.0)]
    small = [Timing(a, 1.0, 2.0), Timing(c, 1.0, 1.0)]
    big = [Timing(a, 9.0, 20.0), Timing(c, 9.0, 3.0)]
    assert project(reference, small, big) == {"learn_target@S1": 20.0, "learn_target@S3": 60.0,
                                              "learn_target@S5": 3.0, "report": 5.0}


def test_the_projection_counts_each_instance_at_its_own_seeds():
    """A capped world set (5 of 30 seeds) is projected per seed, not at the slice's seed count."""
    a = Instance("learn_target", "S1", "scenario=S1", "fourroom")
    capped = Instance("learn_target", "L1", "scenario=L1", "fourroom")
    reference = [Timing(a, 1.0, 2.0, seeds=2), Timing(capped, 1.0, 4.0, seeds=2)]
    small = [Timing(a, 1.0, 2.0, seeds=2)]     # 1 CPU second per seed
    big = [Timing(a, 9.0, 300.0, seeds=30)]    # 10 per seed: a seed costs 10 times as much
    assert project(reference, small, big, {"learn_target@S1": 30, "learn_target@L1": 5}) == {
        "learn_target@S1": 300.0, "learn_target@L1": 4.0 / 2 * 5 * 10}


def test_seed_counts_follow_the_profile_and_the_world_sets_cap():
    from stages._common import compose

    paper = compose(["profile=paper"], reads=()).profile
    large = [s for s in instances(ROOT) if s.key and s.key.startswith("L")]
    assert large, "the grid has large-set scenarios"
    assert n_seeds(large[0], "paper") == len(paper.seeds_in("large")) < paper.n_seeds
    assert n_seeds(Instance("learn_target", "S1", "scenario=S1", "fourroom"), "paper") == paper.n_seeds
