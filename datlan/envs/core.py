"""The numba side of the worlds: one parameter tuple and one step function for every world.

Every world (Four Room, Combat) describes itself to compiled code as an :class:`EnvParams`
named tuple of arrays and scalars with the same field types for every world, so that a
single compiled kernel (SARSA, GSL, SCL, DATL_AN) serves all of them: :func:`env_step`
dispatches on ``params.kind``. The Python classes in :mod:`datlan.envs.fourroom` and
:mod:`datlan.envs.combat` carry a plain numpy implementation of the same dynamics that
draws the same random numbers in the same order; tests compare the two.

Shapes: ``d`` state dims (``params.state_dim``), ``d'`` fed dims (``feature_dims``),
``K`` start states, ``N`` query states, ``A`` actions, ``n`` enemies.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = [
    "FOURROOM",
    "COMBAT",
    "REWARD_TABLE2",
    "REWARD_EQ9",
    "FIRE_STAY",
    "FIRE_APPROACH",
    "DEAD_KEEP",
    "DEAD_NEAREST",
    "EnvParams",
    "env_step",
    "env_success",
    "env_reset",
    "env_scale",
    "env_state_index",
    "env_outcomes",
]

#: ``EnvParams.kind`` of a Four Room world.
FOURROOM = 0
#: ``EnvParams.kind`` of a Combat world.
COMBAT = 1
#: ``EnvParams.reward_kind``: the reading of eq. 9 that reproduces Table 2 (docs/method.md, Combat).
REWARD_TABLE2 = 0
#: ``EnvParams.reward_kind``: the literal reading of the printed eq. 9 (docs/method.md, Combat alternative).
REWARD_EQ9 = 1
#: ``EnvParams.fire_out_of_range``: firing at a living enemy out of range does nothing (old rule).
FIRE_STAY = 0
#: ``EnvParams.fire_out_of_range``: firing at a living enemy out of range steps toward it, as
#: ``move_i`` does (an attack order; docs/diagnosis_combat.md).
FIRE_APPROACH = 1
#: ``EnvParams.dead_target``: move and fire at a dead enemy act on it as if alive (old rule).
DEAD_KEEP = 0
#: ``EnvParams.dead_target``: move and fire at a dead enemy act on the nearest living enemy.
DEAD_NEAREST = 1

# Headings of the oriented agent, clockwise: north, east, south, west.
_HEADING_DROW = np.array([-1, 0, 1, 0], dtype=np.int64)
_HEADING_DCOL = np.array([0, 1, 0, -1], dtype=np.int64)


class EnvParams(NamedTuple):
    """Everything compiled code needs to simulate one world.

    Fields unused by a world hold empty or zero values of the same type, so that both
    worlds share one numba type and one compiled kernel.
    """

    kind: int  # FOURROOM or COMBAT
    n_actions: int  # A
    state_dim: int  # d
    max_steps: int  # episode cap
    explore_max_steps: int  # cap of a random (epsilon = 1) episode
    low: np.ndarray  # (d,) float64 state lower bounds
    high: np.ndarray  # (d,) float64 state upper bounds
    feature_dims: np.ndarray  # (d',) int64 dims fed to function approximators
    start_states: np.ndarray  # (K, d) float64, reset draws one uniformly
    step_reward: float  # reward of an ordinary step
    # Four Room
    walls: np.ndarray  # (H, W) bool; (1, 1) for Combat
    goal: np.ndarray  # (2,) int64 goal cell (row, col)
    oriented: bool  # state carries a heading; actions forward/backward/turn left/turn right
    n_headings: int  # 4 when oriented, else 1
    wall_reward: float  # reward of a step into a wall (replaces step_reward)
    goal_bonus: float  # added on reaching the goal
    # Combat
    enemy_pos: np.ndarray  # (n, 2) float64; (0, 2) for Four Room
    home: np.ndarray  # (2,) float64, where retreat leads (the agent's start)
    arena_size: float  # arena is [0, arena_size]^2
    step_length: float  # length of a move or retreat step
    agent_range: float
    enemy_range: float
    hit_prob: float
    damage_reward: float  # per point of damage dealt, minus per point taken
    kill_bonus: float
    victory_bonus: float
    noise_sigma: float  # std of the reward noise when noise is on
    reward_kind: int  # REWARD_TABLE2 or REWARD_EQ9
    # What actions do that cannot act as named (docs/diagnosis_combat.md). The defaults are the
    # old rules, so that a world that does not set them (Four Room) keeps one numba type.
    fire_out_of_range: int = 0  # FIRE_STAY or FIRE_APPROACH
    dead_target: int = 0  # DEAD_KEEP or DEAD_NEAREST
    wasted_fire_reward: float = 0.0  # added to the reward of a fire that cannot happen


@njit(cache=True, inline="always")
def _fourroom_step(params, state, action, out):
    row = int(state[0])
    col = int(state[1])
    for j in range(state.shape[0]):
        out[j] = state[j]
    if params.oriented:
        heading = int(state[2])
        if action == 2:  # turn left
            out[2] = (heading + 3) % 4
            return params.step_reward, False
        if action == 3:  # turn right
            out[2] = (heading + 1) % 4
            return params.step_reward, False
        sign = 1 if action == 0 else -1  # forward / backward
        drow = sign * _HEADING_DROW[heading]
        dcol = sign * _HEADING_DCOL[heading]
    else:  # north, south, west, east
        drow = -1 if action == 0 else (1 if action == 1 else 0)
        dcol = -1 if action == 2 else (1 if action == 3 else 0)
    new_row = row + drow
    new_col = col + dcol
    height, width = params.walls.shape
    if new_row < 0 or new_row >= height or new_col < 0 or new_col >= width or params.walls[new_row, new_col]:
        return params.wall_reward, False
    out[0] = new_row
    out[1] = new_col
    if new_row == params.goal[0] and new_col == params.goal[1]:
        return params.step_reward + params.goal_bonus, True
    return params.step_reward, False


@njit(cache=True, inline="always")
def _move_toward(params, out, tx, ty):
    dx = tx - out[0]
    dy = ty - out[1]
    dist = np.sqrt(dx * dx + dy * dy)
    if dist > 0.0:
        length = min(params.step_length, dist)
        out[0] = min(max(out[0] + dx / dist * length, 0.0), params.arena_size)
        out[1] = min(max(out[1] + dy / dist * length, 0.0), params.arena_size)


@njit(cache=True, inline="always")
def _nearest_living(params, state, i):
    """``i`` if enemy i is alive, else the nearest living enemy (the lowest index on a tie);
    ``i`` itself when every enemy is dead (a terminal state)."""
    if state[3 + 3 * i + 2] > 0.0:
        return i
    best = i
    best_dist = np.inf
    for j in range(params.enemy_pos.shape[0]):
        if state[3 + 3 * j + 2] <= 0.0:
            continue
        dx = params.enemy_pos[j, 0] - state[0]
        dy = params.enemy_pos[j, 1] - state[1]
        dist = np.sqrt(dx * dx + dy * dy)
        if dist < best_dist:
            best_dist = dist
            best = j
    return best


@njit(cache=True, inline="always")
def _combat_step(params, state, action, rng, noise, out):
    n = params.enemy_pos.shape[0]
    for j in range(state.shape[0]):
        out[j] = state[j]
    dealt = 0.0
    kills = 0.0
    wasted = False
    if action < 2 * n:  # move toward / fire at enemy i
        i = action if action < n else action - n
        if params.dead_target == DEAD_NEAREST:
            i = _nearest_living(params, out, i)
        if action < n:
            _move_toward(params, out, params.enemy_pos[i, 0], params.enemy_pos[i, 1])
        else:
            hp_index = 3 + 3 * i + 2
            dx = params.enemy_pos[i, 0] - out[0]
            dy = params.enemy_pos[i, 1] - out[1]
            if out[hp_index] > 0.0 and np.sqrt(dx * dx + dy * dy) <= params.agent_range:
                if rng.random() < params.hit_prob:
                    out[hp_index] -= 1.0
                    dealt = 1.0
                    if out[hp_index] <= 0.0:
                        kills = 1.0
            elif out[hp_index] > 0.0 and params.fire_out_of_range == FIRE_APPROACH:
                _move_toward(params, out, params.enemy_pos[i, 0], params.enemy_pos[i, 1])
            else:
                wasted = True
    else:  # retreat
        _move_toward(params, out, params.home[0], params.home[1])
    taken = 0.0
    alive = 0
    for j in range(n):
        if out[3 + 3 * j + 2] <= 0.0:
            continue
        alive += 1
        dx = params.enemy_pos[j, 0] - out[0]
        dy = params.enemy_pos[j, 1] - out[1]
        if out[2] > 0.0 and np.sqrt(dx * dx + dy * dy) <= params.enemy_range:
            if rng.random() < params.hit_prob:
                out[2] -= 1.0
                taken += 1.0
    victory = alive == 0
    done = victory or out[2] <= 0.0
    draw = noise and params.noise_sigma > 0.0
    if params.reward_kind == REWARD_TABLE2:
        reward = (
            params.damage_reward * (dealt - taken)
            + params.kill_bonus * kills
            + (params.victory_bonus if victory else 0.0)
            + params.step_reward
        )
        if draw:
            reward += rng.normal(0.0, params.noise_sigma)
    else:
        ra = rng.normal(0.0, params.noise_sigma) if draw else 0.0
        reward = params.damage_reward * (dealt - n * taken + n * (ra + params.step_reward))
    if wasted:
        reward += params.wasted_fire_reward
    return reward, done


@njit(cache=True, inline="always")
def env_step(params, state, action, rng, noise, out_next_state):
    """One step of any world: write ``s'`` into ``out_next_state`` and return ``(r, done)``.

    Parameters
    ----------
    params : EnvParams
    state : (d,) float64
    action : int in ``[0, A)``
    rng : numpy.random.Generator
        Drawn from only by Combat (hits, then reward noise), never by Four Room.
    noise : bool
        Reward noise on (learning) or off (evaluation).
    out_next_state : (d,) float64, overwritten (may not alias ``state``).

    Returns
    -------
    reward : float
    done : bool
        True on termination (goal, victory or death), never on the episode cap.
    """
    if params.kind == FOURROOM:
        return _fourroom_step(params, state, action, out_next_state)
    return _combat_step(params, state, action, rng, noise, out_next_state)


@njit(cache=True)
def env_success(params, state):
    """Whether ``state`` is a successful end of an episode: the goal cell (Four Room), every enemy
    dead (Combat, a victory). Learning records it per episode (docs/metrics.md, "Learned runs")."""
    if params.kind == FOURROOM:
        return int(np.rint(state[0])) == params.goal[0] and int(np.rint(state[1])) == params.goal[1]
    for j in range(params.enemy_pos.shape[0]):
        if state[3 + 3 * j + 2] > 0.0:
            return False
    return True


@njit(cache=True)
def env_reset(params, rng, out_state):
    """Write a start state drawn uniformly from ``params.start_states`` into ``out_state``.

    Draws ``rng.integers(0, K)`` only when there are ``K > 1`` start states.
    """
    n_starts = params.start_states.shape[0]
    k = rng.integers(0, n_starts) if n_starts > 1 else 0
    for j in range(out_state.shape[0]):
        out_state[j] = params.start_states[k, j]


@njit(cache=True, inline="always")
def env_scale(params, state, out_x):
    """Write the fed dims of ``state`` scaled to ``[0, 1]`` into ``out_x`` of shape (d',)."""
    for j in range(params.feature_dims.shape[0]):
        dim = params.feature_dims[j]
        out_x[j] = (state[dim] - params.low[dim]) / (params.high[dim] - params.low[dim])


@njit(cache=True, inline="always")
def env_state_index(params, state):
    """Index of a Four Room state in ``[0, H * W * n_headings)``; -1 for Combat."""
    if params.kind != FOURROOM:
        return -1
    width = params.walls.shape[1]
    cell = int(state[0]) * width + int(state[1])
    heading = int(state[2]) if params.oriented else 0
    return cell * params.n_headings + heading


@njit(cache=True)
def env_outcomes(params, states, rng, noise, out_next_states, out_rewards, out_done):
    """Try every action from every state, in order: state-major, then action.

    Parameters
    ----------
    states : (N, d) float64
    out_next_states : (N, A, d) float64
    out_rewards : (N, A) float64
    out_done : (N, A) bool
    """
    for i in range(states.shape[0]):
        for a in range(params.n_actions):
            reward, done = env_step(params, states[i], a, rng, noise, out_next_states[i, a])
            out_rewards[i, a] = reward
            out_done[i, a] = done
