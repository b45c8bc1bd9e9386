"""Per-episode success (the goal, a victory) recorded by every learner, checked where the return decides it.

Four Room with a one-step cap: an episode returns step_reward + goal_bonus = 999 exactly when it
enters the goal, -1 or -10 otherwise. Combat without reward noise (one enemy): (return + steps) / 10
is 13 n + 8 - taken >= 13 n - 1 after a victory and at most 13 n - 11 otherwise (docs/metrics.md).
"""

from pathlib import Path

import numpy as np
import yaml
import pytest

from datlan.agents.gsl import GSL, GslConfig
from datlan.agents.runner import Transitions, outcome_table, run_seeds
from datlan.agents.sarsa import SarsaLambda
from datlan.agents.scl import SkillChaining
from datlan.envs import make_env
from datlan.envs.combat import CombatConfig
from datlan.envs.core import env_success
from datlan.envs.fourroom import FourRoomConfig

# The classic layout, read from its config (one source for the layout).
CLASSIC = yaml.safe_load((Path(__file__).resolve().parents[2] / "conf" / "env" / "classic.yaml")
                         .read_text(encoding="utf-8"))["layout"]
# A 3x3 room around the goal: half of the starts are one step from it.
ROOM = "#####\n#...#\n#.G.#\n#...#\n#####"
AGENTS = {"sarsa": lambda seed: SarsaLambda(), "gsl": lambda seed: GSL(GslConfig()), "scl": lambda seed: SkillChaining()}


def test_env_success_is_the_goal_or_every_enemy_dead():
    room = make_env(FourRoomConfig(name="classic", layout=CLASSIC))
    assert env_success(room.params, np.array([7.0, 9.0])) and not env_success(room.params, np.array([8.0, 9.0]))
    game = make_env(CombatConfig(name="g", enemies=((3.0, 10.0), (10.0, 10.0))))
    alive = np.array([3.0, 3.0, 10.0, 3.0, 10.0, 0.0, 10.0, 10.0, 1.0])  # second enemy has 1 HP left
    assert not env_success(game.params, alive)
    alive[-1] = 0.0
    assert env_success(game.params, alive)


def test_random_episodes_success_from_their_last_transition():
    room = make_env(FourRoomConfig(name="classic", layout=CLASSIC))
    tr = Transitions(seed=np.zeros(3, int), episode=np.array([0, 0, 1]), t=np.array([0, 1, 0]),
                     state=np.array([[6.0, 9.0], [6.0, 9.0], [1.0, 1.0]]), action=np.zeros(3, int),
                     reward=np.zeros(3), next_state=np.array([[6.0, 9.0], [7.0, 9.0], [1.0, 2.0]]),
                     done=np.array([False, True, False]))
    np.testing.assert_array_equal(tr.episode_success(room.params), [True, False])


@pytest.mark.parametrize("agent", sorted(AGENTS))
def test_four_room_success_is_entering_the_goal(agent):
    world = make_env(FourRoomConfig(name="room", layout=ROOM, max_steps=1, explore_max_steps=1, n_eval_starts=1))
    (record,) = run_seeds(AGENTS[agent], world, [0], 300, evaluate=False)
    success = record.curve.success
    np.testing.assert_array_equal(success, record.returns == 999.0)
    assert 0 < success.sum() < success.size  # both kinds occur: the test can fail
    table = outcome_table([record], "S0")
    assert list(table.columns) == ["scenario", "env", "agent", "seed", "episode", "success"]
    np.testing.assert_array_equal(table["episode"], np.arange(1, 301))
    np.testing.assert_array_equal(table["success"], success)


@pytest.mark.parametrize("agent", sorted(AGENTS))
def test_combat_success_is_a_victory(agent):
    world = make_env(CombatConfig(name="game1", enemies=((3.0, 10.0),), noise_sigma=0.0, max_steps=8,
                                  explore_max_steps=8))
    (record,) = run_seeds(AGENTS[agent], world, [0], 60, evaluate=False)
    x = (record.returns + record.steps) / 10.0
    np.testing.assert_array_equal(record.curve.success, x >= 13 - 1)
    assert not np.any((x > 13 - 11) & (x < 13 - 1))  # the two ranges are apart: the rule is exact
    assert 0 < record.curve.success.sum() < record.curve.success.size
