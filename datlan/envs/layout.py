"""ASCII Four Room layouts: parsing and breadth-first shortest paths.

A layout is text with one row per line: ``#`` wall, ``.`` free, ``G`` goal (free, exactly
one). A valid layout is rectangular, enclosed by walls, has at least one free cell besides the
goal (a start cell), and the goal is reachable from every start cell (breadth-first search);
:func:`parse_layout` refuses anything else, saying what is wrong and where. Cells are indexed ``(row, col)`` from 0 at the top-left character, the outer wall
included: the classic layout's hallway "(3, 6)" is line 3, character 6.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

__all__ = ["Layout", "check_layout", "parse_layout", "shortest_path_lengths"]

_WALL, _FREE, _GOAL = "#", ".", "G"


@dataclass(frozen=True)
class Layout:
    """A parsed grid.

    Attributes
    ----------
    walls : (H, W) bool
        True where the cell is a wall.
    goal : tuple[int, int]
        The goal cell ``(row, col)``.
    """

    walls: np.ndarray
    goal: tuple[int, int]

    @property
    def shape(self) -> tuple[int, int]:
        return self.walls.shape

    def free_cells(self) -> np.ndarray:
        """All free cells (the goal included), row-major: (n_free, 2) int64."""
        return np.argwhere(~self.walls).astype(np.int64)

    def start_cells(self) -> np.ndarray:
        """Free cells other than the goal, row-major: (n_free - 1, 2) int64."""
        cells = self.free_cells()
        keep = ~((cells[:, 0] == self.goal[0]) & (cells[:, 1] == self.goal[1]))
        return cells[keep]


def parse_layout(text: str) -> Layout:
    """Parse and check an ASCII layout.

    >>> layout = parse_layout("####\\n#.G#\\n####")
    >>> layout.goal, int((~layout.walls).sum())
    ((1, 2), 2)

    Raises
    ------
    ValueError
        Ragged rows, unknown characters, not exactly one goal, an open border, no start cell,
        or start cells from which the goal cannot be reached (the first few are named).
    """
    if not isinstance(text, str):
        raise ValueError(f"layout must be text, got {type(text).__name__}")
    lines = [line.rstrip() for line in text.strip("\n").splitlines()]
    if not lines or not lines[0]:
        raise ValueError("layout is empty; give rows of '#', '.' and one 'G'")
    lengths = [len(line) for line in lines]
    if len(set(lengths)) != 1:
        bad = [i for i, n in enumerate(lengths) if n != lengths[0]]
        raise ValueError(f"layout rows must all have the same length; row {bad[0]} has {lengths[bad[0]]} "
                         f"characters, row 0 has {lengths[0]} (check for ragged lines)")
    chars = np.array([list(line) for line in lines])
    unknown = {str(c) for c in np.unique(chars)} - {_WALL, _FREE, _GOAL}
    if unknown:
        raise ValueError(f"layout has unknown characters {sorted(unknown)}; use '#', '.', 'G'")
    goals = np.argwhere(chars == _GOAL)
    if len(goals) != 1:
        raise ValueError(f"layout must have exactly one goal 'G', found {len(goals)}")
    walls = chars == _WALL
    border = np.concatenate([walls[0], walls[-1], walls[:, 0], walls[:, -1]])
    if not border.all():
        raise ValueError("layout must be enclosed by walls ('#') on all four sides")
    layout = Layout(walls=walls, goal=(int(goals[0, 0]), int(goals[0, 1])))
    starts = layout.start_cells()
    if len(starts) == 0:
        raise ValueError("layout has no start cell: it needs at least one free cell '.' besides the goal")
    dist = shortest_path_lengths(layout)
    cut = starts[dist[starts[:, 0], starts[:, 1]] < 0]
    if len(cut):
        shown = ", ".join(f"({r}, {c})" for r, c in cut[:5].tolist()) + (", ..." if len(cut) > 5 else "")
        raise ValueError(f"layout: the goal {layout.goal} cannot be reached from {len(cut)} start cell(s) "
                         f"(row, col) {shown}; open a path or wall them off")
    return layout


def check_layout(text: str) -> None:
    """Raise ``ValueError`` when ``text`` is not a valid layout (see :func:`parse_layout`)."""
    parse_layout(text)


def shortest_path_lengths(layout: Layout) -> np.ndarray:
    """Breadth-first number of north/south/west/east moves from each cell to the goal.

    Returns
    -------
    (H, W) int64
        Steps to the goal; -1 for walls and cells that cannot reach it. O(H W).
    """
    dist = np.full(layout.shape, -1, dtype=np.int64)
    dist[layout.goal] = 0
    queue = deque([layout.goal])
    height, width = layout.shape
    while queue:
        row, col = queue.popleft()
        for drow, dcol in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            r, c = row + drow, col + dcol
            if 0 <= r < height and 0 <= c < width and not layout.walls[r, c] and dist[r, c] < 0:
                dist[r, c] = dist[row, col] + 1
                queue.append((r, c))
    return dist
