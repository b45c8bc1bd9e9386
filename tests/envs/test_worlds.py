"""The Four Room worlds meet the criteria they were chosen by (docs/worlds.md, "Choosing the
layouts"; conf/worlds.yaml): representability of Q* on the learner's basis, GSL's regions
against the rooms, and the layout relations of the paper's scenario descriptions."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import world
from datlan.envs.layout import parse_layout
from datlan.envs.planning import fit_reach
from datlan.envs.rooms import DOORWAY, FourRoomPlan, n_rooms, room_labels
from stages import worlds

CRITERIA = worlds.criteria()
SMALL = ("env1", "env2", "env3", "env4", "env5")
LARGE = tuple(f"large_env{i}" for i in range(1, 6))


def _fit(name):
    cfg = worlds.world_config(name)
    return fit_reach(world(name), cfg.agents.sarsa.order, cfg.agents.sarsa.gamma, kind=cfg.agents.sarsa.basis)


def _doorways(layout) -> set[tuple[int, int]]:
    return {tuple(c) for c in np.argwhere(room_labels(layout) == DOORWAY).tolist()}


def test_source_fit_reaches_the_goal_from_95_percent_of_starts():
    assert CRITERIA["source"] == "env1"
    fit = _fit("env1")
    assert fit.reach >= CRITERIA["min_source_reach"], fit


@pytest.mark.parametrize("name", SMALL[1:])
def test_targets_are_representable(name):
    """Each target's figure is reported in docs/worlds.md; none falls below the source's bar."""
    assert _fit(name).reach >= CRITERIA["min_source_reach"]


@pytest.mark.parametrize("name", ["large_env1", "large_env4"])
def test_large_set_is_not_representable(name):
    """Why the large set is kept apart: the order-5 fit fails there (docs/diagnosis_fourroom.md)."""
    assert _fit(name).reach < 0.5


def test_source_regions_are_the_rooms():
    """GSL's 10 random episodes give the rooms (NMI >= 0.8) in >= 90% of the 30 seeds.

    The full criterion (30 seeds of extract_skills' GSL run, about 0.25 s each on an idle core).
    """
    scores = worlds.region_scores("env1", range(CRITERIA["region_seeds"]))
    success = np.mean(scores[:, 0] >= CRITERIA["min_region_nmi"])
    assert success >= CRITERIA["min_region_success"], scores[:, 0]


@pytest.mark.parametrize("name", ("classic",) + SMALL + LARGE)
def test_every_layout_has_four_rooms_and_four_doorways(name):
    layout = world(name).layout
    assert n_rooms(layout) == 4
    assert len(_doorways(layout)) == 4
    labels = room_labels(layout)
    assert sorted(np.unique(labels[labels >= 0]).tolist()) == [0, 1, 2, 3]  # one room per quadrant


@pytest.mark.parametrize("prefix", ["", "large_"])
def test_layouts_differ_as_the_paper_describes(prefix):
    env1, env2, env3, env4, env5 = (world(f"{prefix}env{i}") for i in range(1, 6))
    a, b, c = env1.layout, env2.layout, env3.layout
    # S1: env1's walls with every doorway moved by at least 2 cells along its wall
    doors1, doors2 = sorted(_doorways(a)), sorted(_doorways(b))
    assert b.shape == a.shape and b.goal == a.goal
    walls_a, walls_b = a.walls.copy(), b.walls.copy()
    for cell in doors1 + doors2:
        walls_a[cell] = walls_b[cell] = True
    assert np.array_equal(walls_a, walls_b)
    assert all(min(abs(np.subtract(d, e)).sum() for e in doors2) >= 2 for d in doors1)
    # S2: env1 plus obstacles inside the rooms; same doorways and goal
    assert (c.walls >= a.walls).all() and c.walls.sum() > a.walls.sum()
    assert _doorways(c) == _doorways(a) and c.goal == a.goal
    # S3: another grid size, so another state range; S4: the oriented agent on a layout of its own
    assert env4.layout.shape != a.shape and not np.array_equal(env4.state_high, env1.state_high)
    assert env5.oriented and not env1.oriented and env5.layout.shape != a.shape


def test_small_obstacles_keep_clear_of_walls_doorways_and_goal():
    """env3's obstacle cells have no wall, doorway or goal among their 8 neighbours in env1."""
    a, c = world("env1").layout, world("env3").layout
    labels = room_labels(a)
    for r, col in np.argwhere(c.walls & ~a.walls).tolist():
        around = [(r + dr, col + dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]
        assert all(not a.walls[x] and labels[x] != DOORWAY and x != a.goal for x in around), (r, col)


def test_worlds_command_prints_the_table(capsys):
    assert worlds.main(["classic", "--seeds", "2"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("| world | grid | free cells |") and out[1].startswith("|---|")
    row = [x.strip() for x in out[2].strip("|").split("|")]
    assert row[:7] == ["`classic`", "13x13", "104", "103", "4", "7.59", "14"]
    assert row[7] == "100.0%"


def test_configs_are_the_plans_docs_describe():
    """env1 is classic's plan with the goal at (8, 11); env4 and env5 rescale it; env2 moves its
    doorways; env3 adds obstacles (docs/worlds.md, "Choosing the layouts")."""
    env1 = FourRoomPlan(*CRITERIA["search"]["classic"], goal=world("env1").layout.goal)
    assert env1.goal == (8, 11)

    def same(name, text):
        layout = parse_layout(text)
        return np.array_equal(layout.walls, world(name).layout.walls) and layout.goal == world(name).layout.goal

    assert same("env1", env1.text())
    h4, w4 = world("env4").layout.shape
    h5, w5 = world("env5").layout.shape
    assert same("env4", env1.rescaled(h4, w4).text()) and same("env5", env1.rescaled(h5, w5).text())
    assert world("env4").layout.shape[0] in CRITERIA["search"]["square_sizes"]


def test_env4_search_ranks_the_shipped_layout_first():
    """The cheap searches rerun here (env4: 4 grids; no region check); the others are
    `python -m stages.worlds --search TARGET` (env3's 12,240 candidates take minutes)."""
    ranked = sorted(worlds.candidates("env4", CRITERIA), key=lambda row: row[0], reverse=True)
    assert [label for _, label, _ in ranked][0] == "11x11"
    assert "9x9" not in [label for _, label, _ in ranked]  # three rooms: not a candidate
    assert parse_layout(ranked[0][2]).walls.tolist() == world("env4").layout.walls.tolist()
