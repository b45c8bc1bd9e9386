"""Four Room (docs/method.md, Four Room): a grid of rooms joined by one-cell doorways, a fixed goal.

State ``(row, col)`` with actions north, south, west, east; or, for the oriented agent
(env5), ``(row, col, heading)`` with heading 0-3 = north, east, south, west and actions
forward, backward, turn left, turn right. A move into a wall leaves the state unchanged and
gives ``wall_reward`` for that step instead of ``step_reward``; entering the goal gives
``step_reward + goal_bonus`` and ends the episode, so a wall-free episode of n steps returns
``goal_bonus - n``.

Shapes: ``d`` = 2 or 3 state dims, ``K`` start states (every free non-goal cell, times four
headings when oriented), ``H x W`` grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from datlan.envs.core import FOURROOM, REWARD_TABLE2, EnvParams
from datlan.envs.layout import Layout, parse_layout
from datlan.envs.world import World, check_world_set

__all__ = ["FourRoomConfig", "FourRoom"]

_MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1))  # north, south, west, east
_HEADINGS = ((-1, 0), (0, 1), (1, 0), (0, -1))  # north, east, south, west
N_HEADINGS = 4


@dataclass(frozen=True)
class FourRoomConfig:
    """Parameters of a Four Room world (defaults: conf/env/fourroom_base.yaml).

    Attributes
    ----------
    name : str
        Environment id (``classic``, ``env1``, ...).
    layout : str
        The ASCII layout (see :mod:`datlan.envs.layout`).
    oriented : bool
        State carries a heading; forward/backward/turn actions (env5).
    step_reward, wall_reward, goal_bonus : float
        docs/method.md, Four Room: -1 per step, -10 for a wall hit instead, +1000 on the goal (``goal_bonus: 100``
        is the paper text's alternative).
    max_steps : int
        Episode cap.
    explore_max_steps : int
        Cap of each random exploration episode.
    n_eval_starts : int
        Number of greedy evaluation start states, spread evenly over the start states in
        row-major order; 0 evaluates from every start state.
    world_set : str
        The set of worlds this one belongs to (``main``; ``large`` for the large set of
        docs/worlds.md). A profile may cap the seeds of a set (``profile.max_seeds``); the
        world itself does not depend on it.
    """

    name: str
    layout: str
    oriented: bool = False
    step_reward: float = -1.0
    wall_reward: float = -10.0
    goal_bonus: float = 1000.0
    max_steps: int = 10_000
    explore_max_steps: int = 1_000
    n_eval_starts: int = 0
    world_set: str = "main"

    def __post_init__(self) -> None:
        check_world_set(self.world_set)
        for key in ("max_steps", "explore_max_steps"):
            if getattr(self, key) < 1:
                raise ValueError(f"{key} must be >= 1, got {getattr(self, key)}")
        if self.n_eval_starts < 0:
            raise ValueError(f"n_eval_starts must be >= 0 (0 = all), got {self.n_eval_starts}")


class FourRoom(World):
    """A Four Room world built from a :class:`FourRoomConfig`.

    Attributes
    ----------
    layout : Layout
    n_states : int
        Size of the state index space, ``H * W * n_headings`` (walls included).
    """

    discrete = True

    def __init__(self, config: FourRoomConfig):
        self.config = config
        self.name = config.name
        self.layout: Layout = parse_layout(config.layout)
        self.oriented = bool(config.oriented)
        self.n_headings = N_HEADINGS if self.oriented else 1
        self.max_steps = int(config.max_steps)
        self.explore_max_steps = int(config.explore_max_steps)
        self.n_actions = 4
        if self.oriented:
            self.action_names = ("forward", "backward", "turn_left", "turn_right")
            self.state_names = ("row", "col", "heading")
        else:
            self.action_names = ("north", "south", "west", "east")
            self.state_names = ("row", "col")
        free = self.layout.free_cells()
        low = free.min(axis=0).astype(np.float64)
        high = free.max(axis=0).astype(np.float64)
        cells = self.layout.start_cells().astype(np.float64)
        if self.oriented:
            low = np.append(low, 0.0)
            high = np.append(high, N_HEADINGS - 1.0)
            headings = np.arange(N_HEADINGS, dtype=np.float64)
            cells = np.column_stack(
                [np.repeat(cells, N_HEADINGS, axis=0), np.tile(headings, len(cells))]
            )
        self.state_low, self.state_high = low, high  # (d,)
        self.feature_mask = high > low  # (d,) every dim varies in a real layout
        self.start_states = cells  # (K, d)
        if config.n_eval_starts == 0 or config.n_eval_starts >= len(cells):
            self.eval_starts = cells.copy()
        else:
            picks = np.linspace(0, len(cells) - 1, config.n_eval_starts).round().astype(np.int64)
            self.eval_starts = cells[picks]
        height, width = self.layout.shape
        self.n_states = height * width * self.n_headings
        self.params = EnvParams(
            kind=FOURROOM,
            n_actions=self.n_actions,
            state_dim=self.state_dim,
            max_steps=self.max_steps,
            explore_max_steps=self.explore_max_steps,
            low=self.state_low.copy(),
            high=self.state_high.copy(),
            feature_dims=np.flatnonzero(self.feature_mask).astype(np.int64),
            start_states=self.start_states.copy(),
            step_reward=float(config.step_reward),
            walls=self.layout.walls.copy(),
            goal=np.array(self.layout.goal, dtype=np.int64),
            oriented=self.oriented,
            n_headings=self.n_headings,
            wall_reward=float(config.wall_reward),
            goal_bonus=float(config.goal_bonus),
            enemy_pos=np.zeros((0, 2), dtype=np.float64),
            home=np.zeros(2, dtype=np.float64),
            arena_size=0.0,
            step_length=0.0,
            agent_range=0.0,
            enemy_range=0.0,
            hit_prob=0.0,
            damage_reward=0.0,
            kill_bonus=0.0,
            victory_bonus=0.0,
            noise_sigma=0.0,
            reward_kind=REWARD_TABLE2,
        )

    def step(self, state, action, rng=None, noise=True):
        """Plain dynamics ``(s', r, done)``; deterministic, ``rng`` and ``noise`` unused."""
        cfg = self.config
        row, col = int(state[0]), int(state[1])
        next_state = np.array(state, dtype=np.float64)
        if self.oriented:
            heading = int(state[2])
            if action in (2, 3):
                next_state[2] = (heading + (3 if action == 2 else 1)) % N_HEADINGS
                return next_state, float(cfg.step_reward), False
            sign = 1 if action == 0 else -1
            drow, dcol = sign * _HEADINGS[heading][0], sign * _HEADINGS[heading][1]
        else:
            drow, dcol = _MOVES[action]
        r, c = row + drow, col + dcol
        height, width = self.layout.shape
        if not (0 <= r < height and 0 <= c < width) or self.layout.walls[r, c]:
            return next_state, float(cfg.wall_reward), False
        next_state[0], next_state[1] = r, c
        if (r, c) == self.layout.goal:
            return next_state, float(cfg.step_reward + cfg.goal_bonus), True
        return next_state, float(cfg.step_reward), False

    def state_index(self, state) -> int:
        """Index in ``[0, n_states)``: ``(row * W + col) * n_headings + heading``."""
        width = self.layout.shape[1]
        heading = int(state[2]) if self.oriented else 0
        return (int(state[0]) * width + int(state[1])) * self.n_headings + heading

    def index_state(self, index: int) -> np.ndarray:
        """The state (d,) of an index from :meth:`state_index`."""
        cell, heading = divmod(int(index), self.n_headings)
        row, col = divmod(cell, self.layout.shape[1])
        values = [row, col, heading] if self.oriented else [row, col]
        return np.array(values, dtype=np.float64)

    def all_states(self) -> np.ndarray:
        """Every valid state (free cells, goal included; times headings): (n_valid, d)."""
        cells = self.layout.free_cells().astype(np.float64)
        if not self.oriented:
            return cells
        headings = np.arange(N_HEADINGS, dtype=np.float64)
        return np.column_stack([np.repeat(cells, N_HEADINGS, axis=0), np.tile(headings, len(cells))])
