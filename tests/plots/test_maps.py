"""Region maps: majority labels per cell, walls, the figure."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from datlan.plots.maps import RegionMap, RegionScatter, label_grid, region_maps_figure
from datlan.plots.style import skill_color


def test_label_grid_majority_ties_walls_and_unlabelled():
    walls = np.array([[False, False], [True, False]])
    cells = np.array([[0, 0], [0, 0], [0, 0], [0, 1], [0, 1]])
    labels = np.array([3, 3, 1, 2, 0])  # (0,0): 3 wins 2-1; (0,1): tie 2 vs 0 -> 0
    grid = label_grid(walls, cells, labels)
    np.testing.assert_array_equal(grid, [[3, 0], [-1, -2]])


def test_label_grid_rejects_bad_input():
    with pytest.raises(ValueError, match="one label per cell"):
        label_grid(np.zeros((2, 2), bool), np.array([[0, 0]]), np.array([1, 2]))
    with pytest.raises(ValueError, match=">= 0"):
        label_grid(np.zeros((2, 2), bool), np.array([[0, 0]]), np.array([-1]))


def test_skill_colours_are_stable_and_distinct():
    colours = [skill_color(k) for k in range(20)]
    assert len(set(colours)) == 20
    assert skill_color(3) == skill_color(23)


def test_region_maps_figure_one_panel_per_map():
    walls = np.zeros((3, 3), bool)
    walls[1, 1] = True
    cells = np.argwhere(~walls)
    maps = [RegionMap("source", walls, cells, np.arange(8) % 2, goal=(2, 2)),
            RegionScatter("combat", np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([0, 5]))]
    figure = region_maps_figure(maps, (3.0, 3.0), 72, title="t")
    assert isinstance(figure, Figure) and len(figure.axes) == 2
    assert [t.get_text() for t in figure.legends[0].get_texts()] == ["skill 0", "skill 1", "skill 5"]
    with pytest.raises(ValueError, match="at least one panel"):
        region_maps_figure([], (3.0, 3.0), 72)


def test_from_states_takes_the_position():
    states = np.array([[0.0, 1.0, 2.0], [0.0, 1.0, 3.0], [1.0, 0.0, 0.0]])  # (row, col, heading)
    region = RegionMap.from_states("env5", np.zeros((2, 2), bool), states, np.array([4, 4, 1]))
    np.testing.assert_array_equal(label_grid(region.walls, region.cells, region.labels), [[-2, 4], [1, -2]])
    scatter = RegionScatter.from_states("game2", np.array([[3.0, 4.0, 10.0]]), np.array([2]))
    np.testing.assert_array_equal(scatter.points, [[3.0, 4.0]])


def test_hp_bins_cover_zero_to_the_top():
    from datlan.plots.maps import hp_bins

    assert hp_bins(10.0, 2) == [(5.0, 10.0), (0.0, 5.0)]
    with pytest.raises(ValueError, match="at least one HP panel"):
        hp_bins(10.0, 0)


def test_region_scatter_figure_one_panel_per_map_and_hp_range():
    from datlan.plots.maps import region_scatter_figure

    # source: HP 10, 9, 2; target: HP 10 and 4. Ranges of 3 panels over (0, 10]: HP 7-10, 4-6, 1-3.
    source = RegionScatter.from_states("game1", np.array([[3.0, 4.0, 10.0], [3.0, 5.0, 9.0], [3.0, 6.0, 2.0]]),
                                       np.array([0, 1, 2]), bounds=((0.0, 13.0), (0.0, 13.0)))
    target = RegionScatter.from_states("game2", np.array([[1.0, 1.0, 10.0], [2.0, 2.0, 4.0]]), np.array([1, 1]),
                                       bounds=((0.0, 13.0), (0.0, 13.0)))
    figure = region_scatter_figure([source, target], 3, (4.0, 3.0), 72, title="S5")
    assert isinstance(figure, Figure) and len(figure.axes) == 6  # 2 maps x 3 HP ranges
    titles = [ax.get_title() for ax in figure.axes]
    assert titles == ["game1, HP 7-10", "game1, HP 4-6", "game1, HP 1-3", "game2, HP 7-10", "game2, HP 4-6",
                      "game2, HP 1-3"]
    counts = [sum(len(c.get_offsets()) for c in ax.collections) for ax in figure.axes]
    assert counts == [2, 0, 1, 1, 1, 0]
    assert any(t.get_text() == "no states" for t in figure.axes[1].texts)
    assert all(ax.get_xlim() == (0.0, 13.0) for ax in figure.axes)
    assert figure.axes[3].get_xlabel() == "agent x" and figure.axes[0].get_ylabel() == "agent y"
    assert figure.axes[0].get_xlabel() == ""  # only the bottom row names x
    assert [t.get_text() for t in figure.legends[0].get_texts()] == ["skill 0", "skill 1", "skill 2"]
