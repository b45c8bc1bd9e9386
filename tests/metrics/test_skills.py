"""DANN room accuracy on the classic four rooms, with hand-made region and skill assignments."""

import math

import numpy as np
import pytest

from datlan.envs import make_env
from datlan.envs.fourroom import FourRoomConfig
from datlan.envs.rooms import room_labels
from datlan.metrics.skills import region_rooms, room_accuracy, sample_rooms

CLASSIC = """
#############
#.....#.....#
#.....#.....#
#...........#
#.....#.....#
#.....#.....#
##.####.....#
#.....###G###
#.....#.....#
#.....#.....#
#...........#
#.....#.....#
#############
"""


@pytest.fixture(scope="module")
def world():
    return make_env(FourRoomConfig(name="classic", layout=CLASSIC))


@pytest.fixture(scope="module")
def rooms(world):
    return room_labels(world.layout)


def test_regions_take_the_majority_room(rooms, world):
    cells = world.start_states  # (N, 2)
    room = rooms[cells[:, 0].astype(int), cells[:, 1].astype(int)]
    # region k = room (3 - k), doorways go to region 0: the doorways do not vote
    regions = np.where(room >= 0, 3 - room, 0)
    np.testing.assert_array_equal(region_rooms(rooms, cells, regions, 5), [3, 2, 1, 0, -1])
    # a region with 3 cells in room 1 and 2 in room 0 is room 1's
    mixed = np.array([[1, 7], [1, 8], [1, 9], [1, 1], [1, 2]])
    np.testing.assert_array_equal(region_rooms(rooms, mixed, np.zeros(5, int), 1), [1])
    with pytest.raises(ValueError, match="region ids must be in 0..0"):
        region_rooms(rooms, mixed, np.ones(5, int), 1)


def test_doorway_samples_lie_in_both_rooms(rooms):
    inside = sample_rooms(rooms, np.array([[3, 6], [6, 2], [1, 1], [8, 8]]))
    np.testing.assert_array_equal(inside, [[1, 1, 0, 0], [1, 0, 1, 0], [1, 0, 0, 0], [0, 0, 0, 1]])


def test_known_accuracies(rooms, world):
    cells = world.start_states
    room = rooms[cells[:, 0].astype(int), cells[:, 1].astype(int)]
    identity = np.arange(4)
    skill = np.where(room >= 0, room, 0)  # every cell assigned to its own room's region (doorways to room 0)
    # doorways: (3, 6) joins 0-1, (6, 2) joins 0-2 -> right; (10, 6) joins 2-3, so region 0 is wrong there
    n = cells.shape[0]
    assert room_accuracy(rooms, cells, skill, identity) == pytest.approx((n - 1) / n)
    # every cell to the region of the room diagonally across: nothing right
    across = np.where(room >= 0, 3 - room, 0)
    doorway_right = 2  # (3, 6) and (6, 2) touch room 0, the region the doorways were given
    assert room_accuracy(rooms, cells, across, identity) == pytest.approx(doorway_right / n)
    # half of the states right, half wrong, in a hand-made list
    states = np.array([[1, 1], [1, 8], [8, 1], [8, 8]])
    assert room_accuracy(rooms, states, np.array([0, 1, 0, 0]), identity) == 0.5
    # the heading of an oriented state is ignored
    oriented = np.column_stack([states, [0, 1, 2, 3]])
    assert room_accuracy(rooms, oriented, np.array([0, 1, 0, 0]), identity) == 0.5
    # a region without a room matches nothing; no samples, no accuracy
    assert room_accuracy(rooms, states, np.array([0, 1, 2, 4]), np.array([0, 1, 2, 3, -1])) == 0.75
    assert math.isnan(room_accuracy(rooms, states[:0], np.zeros(0, int), identity))
    with pytest.raises(ValueError, match="skill ids must be in 0..3"):
        room_accuracy(rooms, states, np.array([0, 1, 2, 9]), identity)


def test_scenario_room_accuracy_from_the_pipeline_tables(rooms):
    import pandas as pd

    from datlan.metrics.skills import ROOM_ACCURACY_COLUMNS, scenario_room_accuracy

    # source regions: region k covers room k (two cells each); target samples: one per room
    source = [((1, 1), 0), ((2, 2), 0), ((1, 8), 1), ((2, 8), 1), ((8, 1), 2), ((9, 2), 2), ((8, 8), 3), ((9, 9), 3)]
    target = [(1, 1), (1, 8), (8, 1), (8, 8)]
    rows, predictions = [], []
    for seed, assigned in ((0, [0, 1, 2, 3]), (1, [0, 1, 3, 2])):  # seed 1 swaps the southern rooms
        for i, (state, label) in enumerate(source):
            rows.append(("source", seed, i, list(map(float, state)), label))
        for i, state in enumerate(target):
            rows.append(("target", seed, i, list(map(float, state)), None))
            predictions.append((seed, "target", i, assigned[i]))
    samples = pd.DataFrame(rows, columns=["domain", "seed", "index", "state", "label"])
    predictions = pd.DataFrame(predictions, columns=["seed", "domain", "index", "predicted_skill"])
    kept = pd.DataFrame({"seed": [0, 0, 1, 1], "index": [0, 1, 2, 3]})  # seed 1 keeps only the swapped ones
    frame = scenario_room_accuracy("S1", rooms, rooms, samples, predictions, kept)
    assert tuple(frame.columns) == ROOM_ACCURACY_COLUMNS
    assert list(frame["all"]) == [1.0, 0.5] and list(frame["kept"]) == [1.0, 0.0]
    assert list(frame["n_kept"]) == [2, 2] and list(frame["n_all"]) == [4, 4]
    # a seed whose filter kept nothing has no kept accuracy
    empty = scenario_room_accuracy("S1", rooms, rooms, samples, predictions, kept[kept["seed"] == 0])
    assert math.isnan(empty["kept"].iloc[1]) and empty["all"].iloc[1] == 0.5
