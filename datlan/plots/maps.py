"""Accessible regions drawn over a layout: source regions, and target cells coloured by skill.

A source map colours each free cell by its accessible region (GSL's skill id); a target map
colours each free cell by the skill the DANN assigned to it, in the same colours
(:func:`datlan.plots.style.skill_color`), so matching colours mean a transferred skill. For
continuous worlds the same figure takes points (e.g. the agent's (x, y)) instead of cells.

Shapes: ``H x W`` grid, ``N`` labelled cells or points.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from datlan.plots.style import new_figure, skill_color

__all__ = ["RegionMap", "RegionScatter", "label_grid", "hp_bins", "region_maps_figure", "region_scatter_figure"]

_WALL_RGBA = (0.15, 0.15, 0.15, 1.0)
_UNLABELLED_RGBA = (1.0, 1.0, 1.0, 1.0)


@dataclass(frozen=True)
class RegionMap:
    """Labelled cells of one grid layout.

    Attributes
    ----------
    title : str
    walls : array (H, W) of bool
    cells : array (N, 2) of int
        ``(row, col)`` of labelled cells.
    labels : array (N,) of int
        Skill id per cell; a cell listed more than once takes its most frequent label (ties: the
        smallest).
    goal : (int, int) or None
    """

    title: str
    walls: np.ndarray
    cells: np.ndarray
    labels: np.ndarray
    goal: tuple[int, int] | None = None

    @classmethod
    def from_states(cls, title: str, walls: np.ndarray, states: np.ndarray, labels: np.ndarray,
                    goal: tuple[int, int] | None = None) -> RegionMap:
        """From full Four Room states ``(N, d)`` whose first two entries are ``(row, col)``
        (env5's heading, the third entry, is dropped: its cells take the majority label)."""
        states = np.asarray(states, dtype=np.float64)
        return cls(title, np.asarray(walls, dtype=bool), np.rint(states[:, :2]).astype(np.int64),
                   np.asarray(labels, dtype=np.int64), goal)


@dataclass(frozen=True)
class RegionScatter:
    """Labelled points of a continuous world.

    Attributes
    ----------
    title : str
    points : array (N, 2) of float
    labels : array (N,) of int
    hp : array (N,) of float or None
        The agent's hit points per point (combat); :func:`region_scatter_figure` splits by it.
    bounds : ((x_low, x_high), (y_low, y_high)) or None
        The arena, so that panels show the whole of it.
    """

    title: str
    points: np.ndarray
    labels: np.ndarray
    hp: np.ndarray | None = None
    bounds: tuple[tuple[float, float], tuple[float, float]] | None = None

    @classmethod
    def from_states(cls, title: str, states: np.ndarray, labels: np.ndarray,
                    bounds: tuple[tuple[float, float], tuple[float, float]] | None = None) -> RegionScatter:
        """From full combat states ``(N, d)``: the agent's ``(x, y, HP)`` are the first three entries."""
        states = np.asarray(states, dtype=np.float64)
        hp = states[:, 2].copy() if states.shape[1] > 2 else None
        return cls(title, states[:, :2], np.asarray(labels, dtype=np.int64), hp, bounds)


def label_grid(walls: np.ndarray, cells: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Majority skill id per cell.

    Parameters
    ----------
    walls : array (H, W) of bool
    cells : array (N, 2) of int
    labels : array (N,) of int, non-negative

    Returns
    -------
    array (H, W) of int
        Majority label (ties: smallest); -1 on walls, -2 on free cells without a label.

    >>> label_grid(np.array([[False, True, False]]), np.array([[0, 0], [0, 0], [0, 0]]), np.array([2, 1, 1]))
    array([[ 1, -1, -2]])
    """
    walls = np.asarray(walls, dtype=bool)
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    labels = np.asarray(labels, dtype=np.int64)
    if labels.shape != (cells.shape[0],):
        raise ValueError(f"need one label per cell, got {cells.shape[0]} cells and labels of shape {labels.shape}")
    if labels.size and labels.min() < 0:
        raise ValueError(f"skill ids must be >= 0, got {labels.min()}")
    grid = np.full(walls.shape, -2, dtype=np.int64)  # (H, W)
    if labels.size:
        n_labels = int(labels.max()) + 1
        flat = cells[:, 0] * walls.shape[1] + cells[:, 1]  # (N,)
        counts = np.zeros((walls.size, n_labels), dtype=np.int64)  # (H * W, K)
        np.add.at(counts, (flat, labels), 1)
        seen = counts.sum(axis=1) > 0
        grid.ravel()[seen] = np.argmax(counts[seen], axis=1)
    grid[walls] = -1
    return grid


def _draw_grid(ax, panel: RegionMap) -> set[int]:
    grid = label_grid(panel.walls, panel.cells, panel.labels)
    image = np.empty(grid.shape + (4,))  # (H, W, 4)
    for index in np.ndindex(grid.shape):
        value = grid[index]
        image[index] = _WALL_RGBA if value == -1 else _UNLABELLED_RGBA if value == -2 else skill_color(value)
    ax.imshow(image, interpolation="nearest")
    if panel.goal is not None:
        ax.plot(panel.goal[1], panel.goal[0], marker="*", color="black", markersize=9)
    ax.set_xticks([])
    ax.set_yticks([])
    return {int(v) for v in np.unique(grid) if v >= 0}


def _draw_points(ax, panel: RegionScatter) -> set[int]:
    points = np.asarray(panel.points, dtype=np.float64)
    labels = np.asarray(panel.labels, dtype=np.int64)
    ax.scatter(points[:, 0], points[:, 1], s=5, c=[skill_color(k) for k in labels])
    ax.set_aspect("equal")
    return {int(v) for v in np.unique(labels)}


def region_maps_figure(
    panels: Sequence[RegionMap | RegionScatter], panel_size: tuple[float, float], dpi: int, title: str = ""
) -> Figure:
    """One panel per map, side by side, with one legend of the skill colours.

    Parameters
    ----------
    panels : sequence of RegionMap or RegionScatter
        Typically the source map and the target map of one scenario.
    panel_size : (float, float)
    dpi : int
    title : str

    Returns
    -------
    Figure
    """
    if not panels:
        raise ValueError("region_maps_figure needs at least one panel")
    figure, axes = new_figure(1, len(panels), panel_size, dpi)
    skills: set[int] = set()
    for ax, panel in zip(axes[0], panels, strict=True):
        skills |= _draw_grid(ax, panel) if isinstance(panel, RegionMap) else _draw_points(ax, panel)
        ax.set_title(panel.title)
    handles = [Patch(color=skill_color(k), label=f"skill {k}") for k in sorted(skills)]
    if handles:
        figure.legend(handles=handles, loc="outside right center", fontsize="small")
    if title:
        figure.suptitle(title)
    return figure


def hp_bins(hp_max: float, n_bins: int) -> list[tuple[float, float]]:
    """``n_bins`` equal HP ranges ``(low, high]`` covering ``(0, hp_max]``, highest first.

    >>> hp_bins(9.0, 3)
    [(6.0, 9.0), (3.0, 6.0), (0.0, 3.0)]
    """
    if n_bins < 1:
        raise ValueError(f"need at least one HP panel, got {n_bins}")
    edges = np.linspace(0.0, float(hp_max), n_bins + 1)
    return [(float(edges[i]), float(edges[i + 1])) for i in reversed(range(n_bins))]


def _hp_text(low: float, high: float) -> str:
    first, last = int(np.floor(low)) + 1, int(np.floor(high))
    return f"HP {first}" if first >= last else f"HP {first}-{last}"


def region_scatter_figure(
    panels: Sequence[RegionScatter], n_hp_panels: int, panel_size: tuple[float, float], dpi: int, title: str = ""
) -> Figure:
    """Combat regions: the skill of each state drawn at the agent's (x, y), one panel per HP range.

    Rows are the maps (source regions, target states by DANN skill), columns the agent's HP
    ranges (:func:`hp_bins` of the highest HP in any panel), highest HP on the left. Every panel
    shows the whole arena (``bounds``) on equal axes.

    Parameters
    ----------
    panels : sequence of RegionScatter
        Each with ``hp``; a panel without ``hp`` gets a single column of every point.
    n_hp_panels : int
    panel_size : (float, float)
    dpi : int
    title : str

    Returns
    -------
    Figure
        ``len(panels) x n_hp_panels`` axes labelled ``agent x`` / ``agent y``.
    """
    if not panels:
        raise ValueError("region_scatter_figure needs at least one panel")
    hp_max = max((float(np.max(p.hp)) for p in panels if p.hp is not None and p.hp.size), default=1.0)
    bins = hp_bins(hp_max, n_hp_panels)
    size = (panel_size[1], panel_size[1])  # square panels: the arena is square
    figure, axes = new_figure(len(panels), len(bins), size, dpi, sharex=True, sharey=True)
    skills: set[int] = set()
    for row, panel in enumerate(panels):
        points = np.asarray(panel.points, dtype=np.float64)
        labels = np.asarray(panel.labels, dtype=np.int64)
        for column, (low, high) in enumerate(bins):
            ax = axes[row, column]
            keep = np.ones(labels.shape, dtype=bool) if panel.hp is None else (panel.hp > low) & (panel.hp <= high)
            if keep.any():
                ax.scatter(points[keep, 0], points[keep, 1], s=10, c=[skill_color(k) for k in labels[keep]],
                           linewidths=0)
                skills |= {int(v) for v in np.unique(labels[keep])}
            else:
                ax.text(0.5, 0.5, "no states", transform=ax.transAxes, ha="center", va="center", fontsize="small")
            if panel.bounds is not None:
                (x0, x1), (y0, y1) = panel.bounds
                ax.set_xlim(x0, x1)
                ax.set_ylim(y0, y1)
            ax.set_aspect("equal")
            ax.set_title(f"{panel.title}, {_hp_text(low, high)}", fontsize="small")
            if row == len(panels) - 1:
                ax.set_xlabel("agent x")
            if column == 0:
                ax.set_ylabel("agent y")
    handles = [Patch(color=skill_color(k), label=f"skill {k}") for k in sorted(skills)]
    if handles:
        figure.legend(handles=handles, loc="outside right center", fontsize="small")
    if title:
        figure.suptitle(title)
    return figure
