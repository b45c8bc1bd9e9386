"""Border states and the initial value of a gestated skill."""

import numpy as np

from datlan.transfer.gestation import border_initial_values, border_mask, exit_mask


def test_border_mask_by_hand():
    regions = np.array([0, 0, 0, 1, 1])
    next_regions = np.array([[0, 0], [0, 1], [0, 0], [0, 1], [1, 1]])
    assert border_mask(regions, next_regions).tolist() == [False, True, False, True, False]


def test_initial_value_is_the_maximum_over_border_states_of_the_region():
    # 4 states; option 0 starts in region 0 (states 0-2), option 1 in region 1 (state 3).
    q = np.zeros((4, 2, 2))
    q[0, 0] = [50.0, 99.0]   # interior state: its 99 must not count
    q[1, 0] = [10.0, 20.0]   # border
    q[2, 0] = [30.0, 5.0]    # border
    q[3, 1] = [-4.0, -2.0]   # border of region 1
    q[3, 0] = [500.0, 0.0]   # option 0 outside its region: must not count
    border = np.array([False, True, True, True])
    values = border_initial_values(q, np.array([0, 0, 0, 1]), border, np.array([0, 1]))
    assert values.tolist() == [30.0, -2.0]


def test_region_without_border_states_keeps_nan():
    values = border_initial_values(np.ones((2, 1, 2)), np.array([0, 0]), np.array([False, False]), np.array([0]))
    assert np.isnan(values).all()


def test_exit_mask_by_hand():
    # States 0-2 in region 0, state 3 in region 1; two actions; options 0 -> 1 and 0 -> 2.
    regions = np.array([0, 0, 0, 1])
    next_regions = np.array([[1, 0], [0, 2], [0, 0], [0, 1]])
    mask = exit_mask(regions, next_regions, np.array([0, 0]), np.array([1, 2]))
    assert mask.tolist() == [[True, False], [False, True], [False, False], [False, False]]


def test_exit_reading_values_each_option_at_its_own_exit():
    # Region 0 has two exits: toward region 1 (state 1, Q 10) and toward the goal's region 2
    # (state 2, Q 900). Over the whole region's border both options of region 0 would enter at
    # 900; over their own exits the option toward region 1 gets 10 and the other 900.
    regions = np.array([0, 0, 0, 1, 2])
    next_regions = np.array([[0, 0], [1, 0], [0, 2], [1, 0], [2, 0]])
    q = np.zeros((5, 2, 2))
    q[:, :, 0] = np.array([50.0, 10.0, 900.0, 3.0, 999.0])[:, None]
    source, target = np.array([0, 0]), np.array([1, 2])
    region_values = border_initial_values(q, regions, border_mask(regions, next_regions), source)
    exit_values = border_initial_values(q, regions, exit_mask(regions, next_regions, source, target), source)
    assert region_values.tolist() == [900.0, 900.0]
    assert exit_values.tolist() == [10.0, 900.0]


def test_option_without_exit_state_keeps_nan():
    regions = np.array([0, 0])
    mask = exit_mask(regions, np.array([[0, 0], [0, 0]]), np.array([0]), np.array([1]))
    assert np.isnan(border_initial_values(np.ones((2, 1, 2)), regions, mask, np.array([0]))).all()
