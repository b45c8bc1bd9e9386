"""Rooms of the Four Room layouts (datlan/envs/rooms.py) and the NMI that compares labellings."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import world
from datlan.envs.layout import parse_layout
from datlan.envs.rooms import (
    DOORWAY,
    WALL,
    FourRoomPlan,
    cell_rooms,
    n_rooms,
    normalized_mutual_information,
    region_room_nmi,
    room_labels,
)


def test_classic_rooms_by_quadrant():
    """Sutton, Precup & Singh's rooms: hallways (3,6), (6,2), (7,9) (the goal), (10,6)."""
    labels = room_labels(world("classic").layout)
    doorways = {tuple(c) for c in np.argwhere(labels == DOORWAY).tolist()}
    assert doorways == {(3, 6), (6, 2), (7, 9), (10, 6)}
    assert labels[1, 1] == 0 and labels[1, 11] == 1 and labels[11, 1] == 2 and labels[11, 11] == 3
    assert labels[6, 7] == 1  # the east rooms split at row 7: row 6 is still north-east
    assert labels[0, 0] == WALL
    sizes = [int((labels == k).sum()) for k in range(4)]
    assert sizes == [25, 30, 25, 20] and sum(sizes) + 4 == len(world("classic").layout.free_cells())


def test_gap_beside_an_obstacle_is_part_of_the_room():
    layout = parse_layout("#######\n#.....#\n#.#...#\n#....G#\n#######")
    labels = room_labels(layout)
    assert n_rooms(layout) == 1 and not (labels == DOORWAY).any()
    assert labels[2, 1] == labels[1, 1]  # (2, 1): walls west and east, but one room on both sides


def test_two_rooms_in_one_quadrant_are_refused():
    layout = parse_layout("\n".join([
        "###############",
        "#...#...#.....#",
        "#...#...#.....#",
        "#.......#.....#",
        "#...#...#.....#",
        "#####.###.....#",
        "#.............#",
        "#.............#",
        "#............G#",
        "###############",
    ]))
    with pytest.raises(ValueError, match="both in quadrant NW"):
        room_labels(layout)


def test_cell_rooms_ignores_heading():
    labels = room_labels(world("classic").layout)
    assert cell_rooms(labels, np.array([[1.0, 1.0, 3.0], [11.0, 11.0, 0.0]])).tolist() == [0, 3]


def test_nmi_known_values():
    a = np.array([0, 0, 1, 1, 2, 2])
    assert normalized_mutual_information(a, a) == pytest.approx(1.0)
    assert normalized_mutual_information(a, (a + 1) % 3 + 7) == pytest.approx(1.0)  # renamed
    assert normalized_mutual_information([0, 0, 1, 1], [0, 1, 0, 1]) == pytest.approx(0.0)
    # one class split in two: I = ln 2, H(a) = 0, H(b) = ln 2 -> 2 ln 2 / ln 2 ... of (0 + ln 2)
    assert normalized_mutual_information([0, 0, 0, 0], [0, 0, 1, 1]) == pytest.approx(0.0)
    # 4 rooms, each split in two halves: I = H(a) = ln 4, H(b) = ln 8 -> 2 ln 4 / (ln 4 + ln 8) = 0.8
    rooms = np.repeat(np.arange(4), 2)
    assert normalized_mutual_information(rooms, np.arange(8)) == pytest.approx(0.8)
    with pytest.raises(ValueError, match="same N"):
        normalized_mutual_information([0, 1], [0])


def test_region_room_nmi_leaves_doorways_out():
    labels = room_labels(world("classic").layout)
    states = np.array([[1.0, 1.0], [2.0, 2.0], [1.0, 8.0], [11.0, 1.0], [11.0, 11.0], [3.0, 6.0]])  # last: a doorway
    regions = np.array([5, 5, 6, 7, 8, 5])
    assert region_room_nmi(labels, states, regions) == pytest.approx(1.0)
    assert region_room_nmi(labels, states, np.array([5, 5, 6, 7, 8, 6])) == pytest.approx(1.0)
    merged = np.array([5, 5, 5, 7, 7, 0])  # two regions for four rooms
    assert region_room_nmi(labels, states, merged) < 0.8
    with pytest.raises(ValueError, match="no state lies in a room"):
        region_room_nmi(labels, np.array([[3.0, 6.0]]), np.array([0]))


def test_plan_draws_classic_and_rescales():
    classic = FourRoomPlan(13, 13, 6, 6, 7, 3, 10, 2, 9, (7, 9))
    layout = parse_layout(classic.text())
    assert np.array_equal(layout.walls, world("classic").layout.walls) and layout.goal == (7, 9)
    assert classic.rescaled(13, 13) == classic
    # rows and columns keep their relative place: 6 of 12 -> 5 of 10; 7 of 12 -> 5.83 -> 6; 3 -> 2.5 -> 2 (half to even)
    assert classic.rescaled(11, 11) == FourRoomPlan(11, 11, 5, 5, 6, 2, 8, 2, 8, (6, 8))
    with_obstacle = parse_layout(classic.text([(2, 2), (2, 3)]))
    assert with_obstacle.walls.sum() == layout.walls.sum() + 2
