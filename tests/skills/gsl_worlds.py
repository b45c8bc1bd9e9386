"""Worlds for the GSL tests: the project's own configs (conf/env/<name>.yaml), and hand-made
grids walked with plain numpy so that the skill code is tested on its own.

A module with a unique name (not conftest.py) so that test files of other folders can import it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from datlan.envs import make_env

CONF_ENV = Path(__file__).resolve().parents[2] / "conf" / "env"


def env_mapping(name: str) -> dict:
    """``conf/env/<name>.yaml`` merged over the defaults it names (one level, as Hydra does)."""
    data = yaml.safe_load((CONF_ENV / f"{name}.yaml").read_text())
    merged: dict = {}
    for entry in data.pop("defaults", []):
        if entry != "_self_":
            merged.update(env_mapping(entry))
    merged.update(data)
    return merged


def load_world(name: str, **overrides):
    """The world ``name`` with config fields replaced by ``overrides``."""
    return make_env({**env_mapping(name), **overrides})

# Sutton, Precup & Singh (1999), docs/method.md, Four Room: hallways (3,6), (6,2), (7,9), (10,6); goal (7,9)
CLASSIC = """\
#############
#.....#.....#
#.....#.....#
#...........#
#.....#.....#
#.....#.....#
##.####.....#
#.....###.###
#.....#.....#
#.....#.....#
#...........#
#.....#.....#
#############"""
CLASSIC_GOAL = (7, 9)
HALLWAYS = {(3, 6), (6, 2), (7, 9), (10, 6)}
MOVES = np.array([[-1, 0], [1, 0], [0, -1], [0, 1]])


def parse(layout: str) -> np.ndarray:
    """Boolean free-cell mask, shape (H, W)."""
    return np.array([[c != "#" for c in row] for row in layout.splitlines()])


def random_walk(free: np.ndarray, goal, rng, n_episodes=10, cap=10_000):
    """Transitions (T, 2) -> (T, 2) of uniform random episodes from uniform starts."""
    cells = [tuple(c) for c in np.argwhere(free) if tuple(c) != tuple(goal)]
    states, next_states = [], []
    for _ in range(n_episodes):
        s = np.array(cells[rng.integers(len(cells))])
        for _ in range(cap):
            n = s + MOVES[rng.integers(4)]
            if not free[n[0], n[1]]:
                n = s
            states.append(s)
            next_states.append(n)
            s = n
            if tuple(s) == tuple(goal):
                break
    return np.array(states, dtype=float), np.array(next_states, dtype=float)


def classic_room(cell) -> int:
    """True room of a classic cell (0 NW, 1 NE, 2 SW, 3 SE), -1 for a hallway."""
    r, c = int(cell[0]), int(cell[1])
    if (r, c) in HALLWAYS:
        return -1
    if c <= 5:
        return 0 if r <= 5 else 2
    return 1 if r <= 6 else 3


def nmi(a, b) -> float:
    """Normalized mutual information (arithmetic mean of the entropies)."""
    _, ia = np.unique(a, return_inverse=True)
    _, ib = np.unique(b, return_inverse=True)
    joint = np.zeros((ia.max() + 1, ib.max() + 1))
    np.add.at(joint, (ia.ravel(), ib.ravel()), 1.0)
    p = joint / joint.sum()
    pa, pb = p.sum(1), p.sum(0)
    mi = sum(
        p[i, j] * math.log(p[i, j] / (pa[i] * pb[j]))
        for i in range(p.shape[0])
        for j in range(p.shape[1])
        if p[i, j] > 0
    )
    ha = -sum(x * math.log(x) for x in pa if x > 0)
    hb = -sum(x * math.log(x) for x in pb if x > 0)
    return 1.0 if ha + hb == 0 else 2 * mi / (ha + hb)
