"""Combat (docs/method.md, Combat): the abstract StarCraft: Broodwar maneuvering model.

An agent in the arena ``[0, arena_size]^2`` faces ``n`` stationary enemies. Actions, ``2n + 1``
of them: ``move_i`` (a step of ``step_length`` toward enemy i), ``fire_i`` (hit with
probability ``hit_prob`` for 1 HP when enemy i is alive and within ``agent_range``; the agent
stays), ``retreat`` (a step toward the agent's start). Then every living enemy with the agent
within ``enemy_range`` fires, hitting with ``hit_prob`` for 1 HP. The episode ends on victory
(all enemies dead) or the agent's death; the cap ``max_steps`` is a truncation.

Actions that cannot act as named (docs/diagnosis_combat.md), chosen in the config:

- ``dead_target``: ``nearest`` (default): ``move_i`` and ``fire_i`` at a dead enemy act on the
  nearest living enemy instead (a killed unit is eliminated, paper section 5); ``keep``: they
  act on the dead enemy (a move walks to its position, a fire does nothing).
- ``fire_out_of_range``: ``approach`` (default): firing at a living enemy out of range steps
  toward it, as ``move_i`` does (an attack order); ``stay``: it does nothing.
- ``wasted_fire_reward`` is added to the reward of a fire that does nothing (default 0).

With ``keep`` and ``stay`` (the old rules) a fire out of range or at a dead enemy leaves the
state unchanged, and the greedy policies of the paper's learner loop on it (the diagnosis).

State, ``d = 3 + 3n + 2``: ``(x, y, HP)`` of the agent, ``(x_i, y_i, HP_i)`` of each enemy, then
the agent's and the enemies' weapon ranges. Enemy positions and the ranges are constant within
a game and are masked out of ``feature_mask`` (they stay in the state, hence in DANN samples).

Random draws per step, in order: the agent's shot (only when it is fired at a living enemy within
range; never when a fire approaches or does nothing), each in-range living
enemy's shot in enemy order (only while the agent lives), then one normal reward noise draw when
``noise`` is on and ``noise_sigma > 0``.

Rewards (``reward`` in the config):

- ``table2`` (default): ``damage_reward * (dealt - taken) + kill_bonus * kills
  + victory_bonus * victory + step_reward + N(0, sigma)``; with no damage taken an episode of
  T steps returns ``80 + 130 n - T``, the identity of Table 2.
- ``eq9``: the printed eq. 9 read literally, ``damage_reward * sum_i [(HP_i(s) - HP_i(s'))
  - (HP(s) - HP(s')) + ra - 1]`` with ``ra ~ N(0, sigma)`` drawn once per step, which is
  ``damage_reward * (dealt - n taken + n (ra + step_reward))``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from datlan.envs.core import (
    COMBAT,
    DEAD_KEEP,
    DEAD_NEAREST,
    FIRE_APPROACH,
    FIRE_STAY,
    REWARD_EQ9,
    REWARD_TABLE2,
    EnvParams,
)
from datlan.envs.world import World, check_world_set

__all__ = ["CombatConfig", "Combat", "REWARD_KINDS", "FIRE_RULES", "DEAD_RULES"]

#: Config names of the reward readings and their ``EnvParams.reward_kind`` codes.
REWARD_KINDS = {"table2": REWARD_TABLE2, "eq9": REWARD_EQ9}
#: Config names of what a fire at a living enemy out of range does (``EnvParams.fire_out_of_range``).
FIRE_RULES = {"stay": FIRE_STAY, "approach": FIRE_APPROACH}
#: Config names of what a move or fire at a dead enemy does (``EnvParams.dead_target``).
DEAD_RULES = {"keep": DEAD_KEEP, "nearest": DEAD_NEAREST}


@dataclass(frozen=True)
class CombatConfig:
    """Parameters of a Combat game (defaults: conf/env/combat_base.yaml, docs/method.md, Combat).

    Attributes
    ----------
    name : str
        Game id (``game1`` ... ``game6``).
    enemies : tuple of (x, y)
        Enemy positions (docs/method.md, Scenarios).
    n_eval_episodes : int
        Greedy evaluation episodes, all from the single start state.
    fire_out_of_range : str
        ``approach`` or ``stay`` (module docstring).
    dead_target : str
        ``nearest`` or ``keep`` (module docstring).
    wasted_fire_reward : float
        Added to the reward of a fire that does nothing.
    world_set : str
        The set of worlds this one belongs to (as :class:`datlan.envs.fourroom.FourRoomConfig`'s).
    """

    name: str
    enemies: tuple[Any, ...]  # of (x, y) pairs; a list of lists from a config, made tuples in __post_init__
    agent_start: tuple[float, float] = (3.0, 3.0)
    arena_size: float = 13.0
    agent_hp: float = 10.0
    enemy_hp: float = 3.0
    agent_range: float = 4.0
    enemy_range: float = 3.0
    hit_prob: float = 0.7
    step_length: float = 1.0
    damage_reward: float = 10.0
    kill_bonus: float = 100.0
    victory_bonus: float = 80.0
    step_reward: float = -1.0
    noise_sigma: float = 1.0
    reward: str = "table2"
    max_steps: int = 200
    explore_max_steps: int = 200
    n_eval_episodes: int = 10
    fire_out_of_range: str = "approach"
    dead_target: str = "nearest"
    wasted_fire_reward: float = 0.0
    world_set: str = "main"

    def __post_init__(self) -> None:
        # Configs give positions as lists (YAML, OmegaConf): stored as tuples of two floats.
        if isinstance(self.enemies, (str, bytes)) or not isinstance(self.enemies, Sequence):
            raise ValueError(f"enemies must be a list of positions [[x, y], ...], got {self.enemies!r}")
        object.__setattr__(self, "enemies", tuple(_position(f"enemies[{i}]", p) for i, p in enumerate(self.enemies)))
        object.__setattr__(self, "agent_start", _position("agent_start", self.agent_start))
        check_world_set(self.world_set)
        if self.reward not in REWARD_KINDS:
            raise ValueError(f"reward must be one of {sorted(REWARD_KINDS)}, got {self.reward!r}")
        if self.fire_out_of_range not in FIRE_RULES:
            raise ValueError(
                f"fire_out_of_range must be one of {sorted(FIRE_RULES)}, got {self.fire_out_of_range!r}"
            )
        if self.dead_target not in DEAD_RULES:
            raise ValueError(f"dead_target must be one of {sorted(DEAD_RULES)}, got {self.dead_target!r}")
        if len(self.enemies) < 1:
            raise ValueError("a combat game needs at least one enemy; set enemies: [[x, y], ...]")
        if not 0.0 <= self.hit_prob <= 1.0:
            raise ValueError(f"hit_prob must be in [0, 1], got {self.hit_prob}")
        for key in ("max_steps", "explore_max_steps", "n_eval_episodes"):
            if getattr(self, key) < 1:
                raise ValueError(f"{key} must be >= 1, got {getattr(self, key)}")
        # Reliability (issue 13): sizes, ranges and the noise must make sense before any step.
        for key in ("arena_size", "agent_hp", "enemy_hp", "step_length"):
            if not getattr(self, key) > 0:
                raise ValueError(f"{key} must be > 0, got {getattr(self, key)}")
        for key in ("agent_range", "enemy_range", "noise_sigma"):  # 0: never hits / no noise, used by tests
            if not getattr(self, key) >= 0:
                raise ValueError(f"{key} must be >= 0, got {getattr(self, key)}")
        for x, y in list(self.enemies) + [self.agent_start]:
            if not (0.0 <= x <= self.arena_size and 0.0 <= y <= self.arena_size):
                raise ValueError(f"position ({x}, {y}) is outside the arena [0, {self.arena_size}]^2")


def _position(key: str, value: Any) -> tuple[float, float]:
    """``value`` as an ``(x, y)`` pair of floats; ``key`` names it in the error."""
    if (isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
        raise ValueError(f"{key} must be a position [x, y] of two numbers, got {value!r}")
    return (float(value[0]), float(value[1]))


class Combat(World):
    """A Combat game built from a :class:`CombatConfig`."""

    discrete = False

    def __init__(self, config: CombatConfig):
        self.config = config
        self.name = config.name
        self.enemy_pos = np.array(config.enemies, dtype=np.float64).reshape(-1, 2)  # (n, 2)
        n = self.n_enemies = len(self.enemy_pos)
        self.n_actions = 2 * n + 1
        self.action_names = tuple(
            [f"move_{i}" for i in range(n)] + [f"fire_{i}" for i in range(n)] + ["retreat"]
        )
        self.state_names = tuple(
            ["x", "y", "hp"]
            + [f"enemy{i}_{v}" for i in range(n) for v in ("x", "y", "hp")]
            + ["agent_range", "enemy_range"]
        )
        self.max_steps = int(config.max_steps)
        self.explore_max_steps = int(config.explore_max_steps)
        size = float(config.arena_size)
        low = [0.0, 0.0, 0.0]
        high = [size, size, float(config.agent_hp)]
        start = [config.agent_start[0], config.agent_start[1], config.agent_hp]
        for x, y in self.enemy_pos:
            low += [x, y, 0.0]
            high += [x, y, float(config.enemy_hp)]
            start += [x, y, config.enemy_hp]
        low += [config.agent_range, config.enemy_range]
        high += [config.agent_range, config.enemy_range]
        start += [config.agent_range, config.enemy_range]
        self.state_low = np.array(low, dtype=np.float64)  # (d,)
        self.state_high = np.array(high, dtype=np.float64)  # (d,)
        self.feature_mask = self.state_high > self.state_low  # (d,)
        self.start_states = np.array([start], dtype=np.float64)  # (1, d)
        self.eval_starts = np.repeat(self.start_states, config.n_eval_episodes, axis=0)
        self.params = EnvParams(
            kind=COMBAT,
            n_actions=self.n_actions,
            state_dim=self.state_dim,
            max_steps=self.max_steps,
            explore_max_steps=self.explore_max_steps,
            low=self.state_low.copy(),
            high=self.state_high.copy(),
            feature_dims=np.flatnonzero(self.feature_mask).astype(np.int64),
            start_states=self.start_states.copy(),
            step_reward=float(config.step_reward),
            walls=np.zeros((1, 1), dtype=np.bool_),
            goal=np.zeros(2, dtype=np.int64),
            oriented=False,
            n_headings=1,
            wall_reward=0.0,
            goal_bonus=0.0,
            enemy_pos=self.enemy_pos.copy(),
            home=np.array(config.agent_start, dtype=np.float64),
            arena_size=size,
            step_length=float(config.step_length),
            agent_range=float(config.agent_range),
            enemy_range=float(config.enemy_range),
            hit_prob=float(config.hit_prob),
            damage_reward=float(config.damage_reward),
            kill_bonus=float(config.kill_bonus),
            victory_bonus=float(config.victory_bonus),
            noise_sigma=float(config.noise_sigma),
            reward_kind=REWARD_KINDS[config.reward],
            fire_out_of_range=FIRE_RULES[config.fire_out_of_range],
            dead_target=DEAD_RULES[config.dead_target],
            wasted_fire_reward=float(config.wasted_fire_reward),
        )

    def _move_toward(self, s: np.ndarray, target: np.ndarray) -> None:
        dx, dy = target[0] - s[0], target[1] - s[1]
        dist = np.sqrt(dx * dx + dy * dy)
        if dist > 0.0:
            length = min(self.config.step_length, dist)
            s[0] = min(max(s[0] + dx / dist * length, 0.0), self.config.arena_size)
            s[1] = min(max(s[1] + dy / dist * length, 0.0), self.config.arena_size)

    def _nearest_living(self, s: np.ndarray, i: int) -> int:
        """``i`` if enemy i is alive, else the nearest living enemy (the lowest index on a tie);
        ``i`` itself when every enemy is dead (a terminal state)."""
        if s[3 + 3 * i + 2] > 0.0:
            return i
        best, best_dist = i, np.inf
        for j in range(self.n_enemies):
            if s[3 + 3 * j + 2] <= 0.0:
                continue
            dx, dy = self.enemy_pos[j, 0] - s[0], self.enemy_pos[j, 1] - s[1]
            dist = np.sqrt(dx * dx + dy * dy)
            if dist < best_dist:
                best, best_dist = j, dist
        return best

    def step(self, state, action, rng, noise=True):
        """Plain dynamics ``(s', r, done)``, drawing from ``rng`` as the module docstring says."""
        cfg = self.config
        n = self.n_enemies
        s = np.array(state, dtype=np.float64)
        dealt = kills = 0.0
        wasted = False
        if action < 2 * n:
            i = action if action < n else action - n
            if cfg.dead_target == "nearest":
                i = self._nearest_living(s, i)
            if action < n:
                self._move_toward(s, self.enemy_pos[i])
            else:
                hp = 3 + 3 * i + 2
                dx, dy = self.enemy_pos[i, 0] - s[0], self.enemy_pos[i, 1] - s[1]
                if s[hp] > 0.0 and np.sqrt(dx * dx + dy * dy) <= cfg.agent_range:
                    if rng.random() < cfg.hit_prob:
                        s[hp] -= 1.0
                        dealt = 1.0
                        kills = 1.0 if s[hp] <= 0.0 else 0.0
                elif s[hp] > 0.0 and cfg.fire_out_of_range == "approach":
                    self._move_toward(s, self.enemy_pos[i])
                else:
                    wasted = True
        else:
            self._move_toward(s, np.asarray(cfg.agent_start, dtype=np.float64))
        taken = 0.0
        alive = 0
        for j in range(n):
            if s[3 + 3 * j + 2] <= 0.0:
                continue
            alive += 1
            dx, dy = self.enemy_pos[j, 0] - s[0], self.enemy_pos[j, 1] - s[1]
            if s[2] > 0.0 and np.sqrt(dx * dx + dy * dy) <= cfg.enemy_range:
                if rng.random() < cfg.hit_prob:
                    s[2] -= 1.0
                    taken += 1.0
        victory = alive == 0
        done = victory or s[2] <= 0.0
        draw = noise and cfg.noise_sigma > 0.0
        if cfg.reward == "table2":
            reward = (
                cfg.damage_reward * (dealt - taken)
                + cfg.kill_bonus * kills
                + (cfg.victory_bonus if victory else 0.0)
                + cfg.step_reward
            )
            if draw:
                reward += rng.normal(0.0, cfg.noise_sigma)
        else:
            ra = rng.normal(0.0, cfg.noise_sigma) if draw else 0.0
            reward = cfg.damage_reward * (dealt - n * taken + n * (ra + cfg.step_reward))
        if wasted:
            reward += cfg.wasted_fire_reward
        return s, float(reward), bool(done)
