"""Does the DANN find the right skills? Room accuracy in Four Room (paper section 4.2).

In Four Room the true correspondence between the tasks is known: a target cell lies in a room,
and a source skill (an accessible region) covers a room, rooms being numbered alike in every
world (north-west 0, north-east 1, south-west 2, south-east 3; :func:`datlan.envs.rooms.room_labels`).
The **room accuracy** of a set of target samples is the share whose DANN-assigned source skill
lies in the sample's room (docs/metrics.md, "DANN room accuracy"):

- a region's room is the majority room of its cells (doorway cells do not vote; ties go to the
  lower room number; a region of doorway cells only has no room and matches nothing);
- a target sample's room is the room of its ``(row, col)`` (a heading is ignored); a sample on a
  doorway cell lies in each room the doorway joins, so it is right when its region's room is one
  of them.

It is computed for the target samples the KNN filter kept and for all target samples (filter off),
per seed (:func:`scenario_room_accuracy`, from the pipeline's tables).

Shapes: ``H x W`` grid, ``N`` states, ``K`` source regions.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

__all__ = ["DOORWAY", "ROOM_ACCURACY_COLUMNS", "region_rooms", "sample_rooms", "room_accuracy",
           "scenario_room_accuracy"]

#: Room label of a doorway cell (as :data:`datlan.envs.rooms.DOORWAY`).
DOORWAY = -1
_MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1))


def _cells(states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    states = np.asarray(states, dtype=np.float64)
    if states.ndim != 2 or states.shape[1] < 2:
        raise ValueError(f"states must be (N, d >= 2) with (row, col) first, got shape {states.shape}")
    return np.rint(states[:, 0]).astype(np.int64), np.rint(states[:, 1]).astype(np.int64)


def region_rooms(rooms: np.ndarray, states: np.ndarray, regions: np.ndarray, n_regions: int) -> np.ndarray:
    """The room of each source region: the majority room of its cells.

    Parameters
    ----------
    rooms : (H, W) int
        Room labels of the source layout (0-3, :data:`DOORWAY`, walls negative).
    states : (N, d)
        States of the region's cells (connectivity-graph nodes), ``(row, col)`` first.
    regions : (N,) int
        Region (skill id) of each state, ``0 <= region < n_regions``.
    n_regions : int
        K, the number of source skills (regions without cells get no room).

    Returns
    -------
    (K,) int64
        Room of each region; -1 where a region has no cell in a room.

    >>> rooms = np.array([[0, 0, -1, 1, 1]])
    >>> region_rooms(rooms, np.array([[0, 0], [0, 1], [0, 2], [0, 3], [0, 4]]), np.array([0, 0, 0, 1, 1]), 3)
    array([ 0,  1, -1])
    """
    rows, cols = _cells(states)
    regions = np.asarray(regions, dtype=np.int64)
    if regions.shape != rows.shape:
        raise ValueError(f"{rows.size} states but {regions.size} region ids")
    if regions.size and (regions.min() < 0 or regions.max() >= n_regions):
        raise ValueError(f"region ids must be in 0..{n_regions - 1}, got {regions.min()}..{regions.max()}")
    cell_room = np.asarray(rooms)[rows, cols]
    n_rooms = int(max(np.asarray(rooms).max(), -1)) + 1
    votes = np.zeros((n_regions, max(n_rooms, 1)), dtype=np.int64)  # (K, rooms)
    inside = cell_room >= 0
    np.add.at(votes, (regions[inside], cell_room[inside]), 1)
    return np.where(votes.sum(axis=1) > 0, votes.argmax(axis=1), -1).astype(np.int64)


def sample_rooms(rooms: np.ndarray, states: np.ndarray) -> np.ndarray:
    """Which rooms each target state lies in: (N, R) bool, R = number of rooms.

    A room cell lies in its room; a doorway cell in each room among its four neighbours.

    >>> rooms = np.array([[0, 0, -1, 1, 1]])
    >>> sample_rooms(rooms, np.array([[0, 1], [0, 2]])).astype(int)
    array([[1, 0],
           [1, 1]])
    """
    rooms = np.asarray(rooms)
    rows, cols = _cells(states)
    n_rooms = int(max(rooms.max(), 0)) + 1
    height, width = rooms.shape
    out = np.zeros((rows.size, n_rooms), dtype=bool)
    label = rooms[rows, cols]
    inside = label >= 0
    out[np.flatnonzero(inside), label[inside]] = True
    for i in np.flatnonzero(label == DOORWAY):
        for dr, dc in _MOVES:
            r, c = rows[i] + dr, cols[i] + dc
            if 0 <= r < height and 0 <= c < width and rooms[r, c] >= 0:
                out[i, rooms[r, c]] = True
    return out


def room_accuracy(target_rooms: np.ndarray, states: np.ndarray, skills: np.ndarray, rooms_of_regions: np.ndarray
                  ) -> float:
    """Share of target states whose assigned source region lies in the state's room.

    Parameters
    ----------
    target_rooms : (H, W) int
        Room labels of the target layout.
    states : (N, d)
        Target sample states, ``(row, col)`` first.
    skills : (N,) int
        DANN-assigned source skill (region) of each sample.
    rooms_of_regions : (K,) int
        :func:`region_rooms` of the source.

    Returns
    -------
    float
        NaN when there are no samples.

    >>> rooms = np.array([[0, 0, -1, 1, 1]])
    >>> room_accuracy(rooms, np.array([[0, 0], [0, 2], [0, 4]]), np.array([0, 1, 0]), np.array([0, 1]))
    0.6666666666666666
    """
    skills = np.asarray(skills, dtype=np.int64)
    if skills.size == 0:
        return math.nan
    rooms_of_regions = np.asarray(rooms_of_regions, dtype=np.int64)
    if skills.min() < 0 or skills.max() >= rooms_of_regions.size:
        raise ValueError(f"skill ids must be in 0..{rooms_of_regions.size - 1}, got {skills.min()}..{skills.max()}")
    inside = sample_rooms(target_rooms, states)  # (N, R)
    region_room = rooms_of_regions[skills]  # (N,)
    known = (region_room >= 0) & (region_room < inside.shape[1])
    hit = np.zeros(skills.size, dtype=bool)
    hit[known] = inside[np.flatnonzero(known), region_room[known]]
    return float(hit.mean())


#: Columns of :func:`scenario_room_accuracy`.
ROOM_ACCURACY_COLUMNS = ("scenario", "seed", "kept", "all", "n_kept", "n_all")


def scenario_room_accuracy(
    scenario: str,
    source_rooms: np.ndarray,
    target_rooms: np.ndarray,
    samples: pd.DataFrame,
    predictions: pd.DataFrame,
    kept: pd.DataFrame,
) -> pd.DataFrame:
    """Room accuracy of one scenario's DANN, per seed, over the kept and over all target samples.

    Parameters
    ----------
    scenario : str
    source_rooms, target_rooms : (H, W) int
        :func:`datlan.envs.rooms.room_labels` of the source and target layouts.
    samples : DataFrame
        The scenario's ``samples`` table (``domain, seed, index, state, label``): the source
        samples are the cells of the source regions, labelled with their skill id; the target
        samples are the cells the DANN assigns.
    predictions : DataFrame
        The ``dann_predictions`` table (``seed, domain, index, predicted_skill``).
    kept : DataFrame
        The ``kept_samples`` table (``seed, index``): target samples the KNN filter kept.

    Returns
    -------
    DataFrame
        :data:`ROOM_ACCURACY_COLUMNS`, one row per seed of ``predictions``; ``kept`` is NaN for a
        seed whose filter kept nothing.
    """
    target = predictions[predictions["domain"] == "target"].merge(
        samples.loc[samples["domain"] == "target", ["seed", "index", "state"]], on=["seed", "index"], how="left"
    )
    if target["state"].isna().any():
        raise ValueError(f"{scenario}: DANN predictions name target samples that the samples table lacks")
    rows = []
    for seed in sorted(int(s) for s in target["seed"].unique()):
        regions = samples[(samples["domain"] == "source") & (samples["seed"] == seed)]
        if regions.empty:
            raise ValueError(f"{scenario}: no source samples (the regions' cells) for seed {seed}")
        in_seed = target[target["seed"] == seed].sort_values("index", kind="stable")
        skills = in_seed["predicted_skill"].to_numpy(dtype=np.int64)
        labels = regions["label"].to_numpy(dtype=np.int64)
        n_regions = int(max(labels.max(), skills.max())) + 1
        rooms_of_regions = region_rooms(source_rooms, np.stack(regions["state"].to_numpy()), labels, n_regions)
        states = np.stack(in_seed["state"].to_numpy())  # (N, d)
        keep = in_seed["index"].isin(kept.loc[kept["seed"] == seed, "index"]).to_numpy()
        rows.append({
            "scenario": scenario,
            "seed": seed,
            "kept": room_accuracy(target_rooms, states[keep], skills[keep], rooms_of_regions),
            "all": room_accuracy(target_rooms, states, skills, rooms_of_regions),
            "n_kept": int(keep.sum()),
            "n_all": int(keep.size),
        })
    return pd.DataFrame(rows, columns=list(ROOM_ACCURACY_COLUMNS))
