"""The rooms of a Four Room layout, in an order that matches across the worlds of one family.

:func:`room_labels` closes the doorways and labels the connected components that remain. A
**doorway** is a free cell with walls on both sides along one axis (north and south, or west
and east) that touches two different rooms once all such cells are closed; it belongs to
either room and gets the label :data:`DOORWAY` (-1), also when it is the goal (classic's goal
is a hallway). A candidate cell that touches only one room (a one-cell gap between an
obstacle and a wall, say) is part of that room, and so is a pocket of fewer than
:data:`MIN_ROOM_CELLS` cells that closing such gaps cut off. Walls are labelled :data:`WALL` (-2).

Rooms are numbered by the quadrant of their centroid in the ``[0, 1]^2`` scaling of the free
cells' bounding box (the learners' scaling, ``World.scale``): north-west 0, north-east 1,
south-west 2, south-east 3. So the room of a target cell and the room of a source region can be
compared across worlds (docs/worlds.md). A layout with two rooms in one quadrant, or more than
four rooms, is refused.

:func:`normalized_mutual_information` compares two labellings (the regions GSL finds against
these rooms: the region criterion of docs/worlds.md). :class:`FourRoomPlan` draws the
four-room layouts the worlds were chosen among.

Shapes: ``H x W`` grid, ``N`` labelled items.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from datlan.envs.layout import Layout

__all__ = ["DOORWAY", "WALL", "QUADRANTS", "room_labels", "n_rooms", "cell_rooms",
           "normalized_mutual_information", "region_room_nmi", "FourRoomPlan"]

DOORWAY = -1
WALL = -2
QUADRANTS = ("NW", "NE", "SW", "SE")
#: Smallest room: the rooms of every layout here have 20 cells or more (classic's smallest is
#: 20); a pocket of a few cells beside an obstacle is not a room.
MIN_ROOM_CELLS = 8

_MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1))


def _components(free: np.ndarray) -> np.ndarray:
    """4-connected components of ``free`` (H, W) bool: labels 0.. in row-major order of first cell, -1 elsewhere."""
    labels = np.full(free.shape, -1, dtype=np.int64)
    height, width = free.shape
    count = 0
    for r0, c0 in np.argwhere(free).tolist():
        if labels[r0, c0] >= 0:
            continue
        labels[r0, c0] = count
        queue = deque([(r0, c0)])
        while queue:
            r, c = queue.popleft()
            for dr, dc in _MOVES:
                rr, cc = r + dr, c + dc
                if 0 <= rr < height and 0 <= cc < width and free[rr, cc] and labels[rr, cc] < 0:
                    labels[rr, cc] = count
                    queue.append((rr, cc))
        count += 1
    return labels


def _absorb_pockets(parts: np.ndarray, candidate: np.ndarray, min_cells: int) -> np.ndarray:
    """Join every component smaller than ``min_cells`` (a corner pocket that closing gaps cut
    off, not a room) with the components its neighbouring closed cells touch, with those cells."""
    height, width = parts.shape
    parts = parts.copy()
    while True:
        ids, sizes = np.unique(parts[parts >= 0], return_counts=True)
        small = ids[sizes < min_cells]
        if small.size == 0 or len(ids) == 1:
            return _renumber(parts)
        k = int(small[0])
        merge, gaps = {k}, []
        for r, c in np.argwhere(candidate & (parts < 0)).tolist():
            near = {int(parts[r + dr, c + dc]) for dr, dc in _MOVES
                    if 0 <= r + dr < height and 0 <= c + dc < width and parts[r + dr, c + dc] >= 0}
            if k in near:
                merge |= near
                gaps.append((r, c))
        if len(merge) == 1:  # an isolated pocket: nothing to join
            return _renumber(parts)
        target = min(merge)
        for j in merge:
            parts[parts == j] = target
        for r, c in gaps:
            parts[r, c] = target


def _renumber(parts: np.ndarray) -> np.ndarray:
    out = np.full(parts.shape, -1, dtype=np.int64)
    for new, old in enumerate(np.unique(parts[parts >= 0])):
        out[parts == old] = new
    return out


def room_labels(layout: Layout, min_room_cells: int = MIN_ROOM_CELLS) -> np.ndarray:
    """The room of every cell: (H, W) int64, 0-3 by quadrant, :data:`DOORWAY` or :data:`WALL`.

    ``min_room_cells``: a component smaller than this is a pocket cut off by closing one-cell
    gaps next to an obstacle, not a room, and joins its neighbours.

    Raises ``ValueError`` if two rooms fall into one quadrant (the numbering would not match
    across worlds); the message names the rooms' centroids.
    """
    walls = layout.walls
    free = ~walls
    padded = np.pad(walls, 1, constant_values=True)
    vertical = padded[:-2, 1:-1] & padded[2:, 1:-1]  # walls north and south
    horizontal = padded[1:-1, :-2] & padded[1:-1, 2:]  # walls west and east
    candidate = free & (vertical | horizontal)
    parts = _components(free & ~candidate)
    height, width = walls.shape
    parts = _absorb_pockets(parts, candidate, min_room_cells)
    labels = parts.copy()
    doorways = []
    for r, c in np.argwhere(candidate).tolist():
        touching = {int(parts[r + dr, c + dc]) for dr, dc in _MOVES
                    if 0 <= r + dr < height and 0 <= c + dc < width and parts[r + dr, c + dc] >= 0}
        if len(touching) == 1:
            labels[r, c] = touching.pop()
        else:
            doorways.append((r, c))
    cells = np.argwhere(free)
    low, span = cells.min(axis=0), np.maximum(cells.max(axis=0) - cells.min(axis=0), 1)
    n_parts = int(parts.max()) + 1
    quadrant_of = {}
    centroids = {}
    for k in range(n_parts):
        centroid = (np.argwhere(labels == k).mean(axis=0) - low) / span
        q = 2 * int(centroid[0] >= 0.5) + int(centroid[1] >= 0.5)
        if q in quadrant_of.values():
            other = next(j for j, v in quadrant_of.items() if v == q)
            raise ValueError(
                f"rooms with scaled centroids {np.round(centroids[other], 3).tolist()} and "
                f"{np.round(centroid, 3).tolist()} are both in quadrant {QUADRANTS[q]}; room_labels "
                "numbers at most one room per quadrant (docs/worlds.md)")
        quadrant_of[k] = q
        centroids[k] = centroid
    out = np.full(walls.shape, WALL, dtype=np.int64)
    for k, q in quadrant_of.items():
        out[labels == k] = q
    for r, c in doorways:
        out[r, c] = DOORWAY
    return out


def n_rooms(layout: Layout, min_room_cells: int = MIN_ROOM_CELLS) -> int:
    """Number of rooms of a layout (doorways closed)."""
    labels = room_labels(layout, min_room_cells)
    return int(len(np.unique(labels[labels >= 0])))


def cell_rooms(labels: np.ndarray, states: np.ndarray) -> np.ndarray:
    """The room (N,) of states (N, d) whose first two entries are ``(row, col)`` (a heading is ignored)."""
    states = np.asarray(states)
    rows = np.rint(states[:, 0]).astype(np.int64)
    cols = np.rint(states[:, 1]).astype(np.int64)
    return labels[rows, cols]


def normalized_mutual_information(a: np.ndarray, b: np.ndarray) -> float:
    """NMI of two labellings (N,) of the same items, normalised by the mean of the entropies.

    1 for identical partitions (up to renaming), 0 for independent ones; 1 when both are a
    single class. Raises ``ValueError`` on different lengths or no items.
    """
    a, b = np.asarray(a).ravel(), np.asarray(b).ravel()
    if a.shape != b.shape or a.size == 0:
        raise ValueError(f"NMI needs two labellings of the same N >= 1 items, got {a.size} and {b.size}")
    _, ia = np.unique(a, return_inverse=True)
    _, ib = np.unique(b, return_inverse=True)
    joint = np.zeros((ia.max() + 1, ib.max() + 1))
    np.add.at(joint, (ia, ib), 1.0)
    p = joint / joint.sum()
    pa, pb = p.sum(axis=1), p.sum(axis=0)
    nz = p > 0
    mi = float(np.sum(p[nz] * np.log(p[nz] / np.outer(pa, pb)[nz])))
    ha = float(-np.sum(pa[pa > 0] * np.log(pa[pa > 0])))
    hb = float(-np.sum(pb[pb > 0] * np.log(pb[pb > 0])))
    if ha + hb == 0.0:
        return 1.0
    return 2.0 * mi / (ha + hb)


def region_room_nmi(rooms: np.ndarray, states: np.ndarray, regions: np.ndarray) -> float:
    """NMI between the regions (N,) of states (N, d) and the rooms of their cells.

    ``rooms`` is :func:`room_labels` of the world's layout; states in doorways are left out
    (a doorway belongs to either room), as are walls. This is the region criterion of
    docs/worlds.md: GSL's regions of a world's random episodes against its rooms.
    """
    cells = cell_rooms(rooms, states)
    keep = cells >= 0
    if not keep.any():
        raise ValueError("no state lies in a room; check that states are (row, col[, heading]) of this layout")
    return normalized_mutual_information(cells[keep], np.asarray(regions)[keep])


@dataclass(frozen=True)
class FourRoomPlan:
    """A four-room layout: a vertical wall, a horizontal wall on each side of it, four doorways.

    Attributes
    ----------
    height, width : int
        Grid size, the outer walls included.
    wall_col : int
        Column of the vertical wall.
    west_row, east_row : int
        Rows of the horizontal walls west and east of it (Sutton, Precup & Singh's are offset).
    north_door, south_door : int
        Rows of the doorways in the vertical wall (above and below the horizontal walls).
    west_door, east_door : int
        Columns of the doorways in the west and east horizontal walls.
    goal : tuple[int, int]

    ``classic`` is ``FourRoomPlan(13, 13, 6, 6, 7, 3, 10, 2, 9, (7, 9))``.
    """

    height: int
    width: int
    wall_col: int
    west_row: int
    east_row: int
    north_door: int
    south_door: int
    west_door: int
    east_door: int
    goal: tuple[int, int]

    def text(self, obstacles=()) -> str:
        """The ASCII layout (see :mod:`datlan.envs.layout`), with extra wall cells ``obstacles``."""
        grid = np.full((self.height, self.width), ".")
        grid[[0, -1], :] = "#"
        grid[:, [0, -1]] = "#"
        grid[:, self.wall_col] = "#"
        grid[self.west_row, 1:self.wall_col] = "#"
        grid[self.east_row, self.wall_col + 1:-1] = "#"
        for cell in ((self.north_door, self.wall_col), (self.south_door, self.wall_col),
                     (self.west_row, self.west_door), (self.east_row, self.east_door)):
            grid[cell] = "."
        for cell in obstacles:
            grid[tuple(cell)] = "#"
        grid[self.goal] = "G"
        return "\n".join("".join(row) for row in grid)

    def rescaled(self, height: int, width: int) -> "FourRoomPlan":
        """The same plan on another grid: every row and column at the same relative place.

        A row ``r`` goes to ``round(r (height - 1) / (self.height - 1))`` (Python's rounding,
        half to even), a column likewise.
        """
        def row(v: int) -> int:
            return int(round(v * (height - 1) / (self.height - 1)))

        def col(v: int) -> int:
            return int(round(v * (width - 1) / (self.width - 1)))

        return FourRoomPlan(height, width, col(self.wall_col), row(self.west_row), row(self.east_row),
                            row(self.north_door), row(self.south_door), col(self.west_door),
                            col(self.east_door), (row(self.goal[0]), col(self.goal[1])))
