"""Layout parsing and the shipped Four Room layouts (docs/method.md, Four Room)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from conftest import world
from datlan.envs.layout import parse_layout, shortest_path_lengths
from datlan.envs.rooms import DOORWAY, room_labels


def test_parse_small_layout():
    layout = parse_layout("#####\n#..G#\n#####\n")
    assert layout.shape == (3, 5)
    assert layout.goal == (1, 3)
    assert layout.free_cells().tolist() == [[1, 1], [1, 2], [1, 3]]
    assert layout.start_cells().tolist() == [[1, 1], [1, 2]]
    assert shortest_path_lengths(layout)[1].tolist() == [-1, 2, 1, 0, -1]


@pytest.mark.parametrize(
    "text, message",
    [
        ("####\n#.G#\n###", "same length"),
        ("####\n#xG#\n####", "unknown characters"),
        ("####\n#..#\n####", "exactly one goal"),
        ("####\n#GG#\n####", "exactly one goal"),
        ("####\n..G#\n####", "enclosed"),
    ],
)
def test_parse_errors_say_what_is_wrong(text, message):
    with pytest.raises(ValueError, match=message):
        parse_layout(text)


def test_classic_matches_sutton_precup_singh():
    """104 free cells, the four hallways, the goal; BFS optimum 7.59 mean and 14 maximum."""
    layout = world("classic").layout
    assert layout.shape == (13, 13)
    assert len(layout.free_cells()) == 104
    assert layout.goal == (7, 9)
    for row, col in [(3, 6), (6, 2), (7, 9), (10, 6)]:
        assert not layout.walls[row, col]
        # a hallway: walls on two opposite sides
        assert (layout.walls[row - 1, col] and layout.walls[row + 1, col]) or (
            layout.walls[row, col - 1] and layout.walls[row, col + 1]
        )
    dist = shortest_path_lengths(layout)
    starts = layout.start_cells()
    steps = dist[starts[:, 0], starts[:, 1]]
    assert (steps > 0).all()
    assert round(float(steps.mean()), 2) == 7.59
    assert int(steps.max()) == 14


def doorways(layout) -> set[tuple[int, int]]:
    """Free cells between two walls on opposite sides, open on the other two."""
    w = layout.walls
    cells = set()
    for row, col in layout.free_cells():
        vertical = w[row - 1, col] and w[row + 1, col] and not w[row, col - 1] and not w[row, col + 1]
        horizontal = w[row, col - 1] and w[row, col + 1] and not w[row - 1, col] and not w[row + 1, col]
        if vertical or horizontal:
            cells.add((int(row), int(col)))
    return cells


@pytest.mark.parametrize("name", ["classic", "env1", "env2", "env3", "env4", "env5",
                                  "large_env1", "large_env2", "large_env3", "large_env4", "large_env5"])
def test_four_rooms_joined_by_four_doorways(name):
    """Four doorways (room_labels'), and closing them, checked with scipy, leaves four rooms.

    Every doorway is a one-cell passage; in env3 the gaps beside an obstacle are one-cell
    passages too, but they lead around it and separate nothing."""
    layout = world(name).layout
    doors = {tuple(c) for c in np.argwhere(room_labels(layout) == DOORWAY).tolist()}
    assert len(doors) == 4 and doors <= doorways(layout)
    free = ~layout.walls
    assert ndimage.label(free)[1] == 1  # every cell reaches the goal
    closed = free.copy()
    for cell in doors:
        closed[cell] = False
    assert ndimage.label(closed)[1] == 4


def test_env1_is_classic_with_the_goal_in_a_room():
    """docs/worlds.md: env1 keeps Sutton, Precup & Singh's walls and hallways; its goal is inside
    the south-east room instead of in the hallway (7, 9). The other relations between the layouts
    are in tests/envs/test_worlds.py."""
    classic, env1 = world("classic").layout, world("env1").layout
    assert np.array_equal(classic.walls, env1.walls) and doorways(env1) == doorways(classic)
    assert env1.goal == (8, 11) and env1.goal not in doorways(env1) and classic.goal in doorways(classic)
