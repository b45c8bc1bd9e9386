"""What success is per world (compute_metrics' success_target), checked against an independent BFS."""

from pathlib import Path

import numpy as np
import yaml

from datlan.envs import make_env
from datlan.envs.combat import CombatConfig
from datlan.envs.fourroom import FourRoomConfig
from datlan.envs.layout import shortest_path_lengths
from datlan.metrics import STEPS, VICTORY
from stages.compute_metrics import success_target

# The classic layout, read from its config (one source for the layout).
CLASSIC = yaml.safe_load((Path(__file__).resolve().parents[2] / "conf" / "env" / "classic.yaml")
                         .read_text(encoding="utf-8"))["layout"]


def test_four_room_target_is_the_mean_shortest_path_over_each_start_set():
    world = make_env(FourRoomConfig(name="classic", layout=CLASSIC, n_eval_starts=8))
    target = success_target(world)
    dist = shortest_path_lengths(world.layout)  # (H, W), north/south/west/east moves
    cells = world.start_states.astype(int)
    evals = world.eval_starts.astype(int)
    assert target.kind == STEPS
    assert target.optimal_steps == np.mean(dist[cells[:, 0], cells[:, 1]])  # learning starts: every free cell
    assert target.optimal_eval_steps == np.mean(dist[evals[:, 0], evals[:, 1]])  # the 8 evaluation starts
    assert target.optimal_steps != target.optimal_eval_steps


def test_oriented_paths_count_the_turns():
    plain = success_target(make_env(FourRoomConfig(name="classic", layout=CLASSIC)))
    oriented = success_target(make_env(FourRoomConfig(name="classic", layout=CLASSIC, oriented=True)))
    assert oriented.optimal_steps > plain.optimal_steps


def test_combat_target_is_victory():
    world = make_env(CombatConfig(name="game1", enemies=((3.0, 10.0),)))
    assert success_target(world).kind == VICTORY


def test_outcomes_join_the_curves_and_a_missing_one_is_named():
    import pandas as pd
    import pytest

    from stages.compute_metrics import with_success

    keys = {"scenario": ["S1"] * 3, "agent": ["gsl"] * 3, "seed": [0] * 3, "episode": [1, 2, 3]}
    curves = pd.DataFrame({**keys, "steps": [9, 8, 7]})
    outcomes = pd.DataFrame({**keys, "env": ["env2"] * 3, "success": [False, True, True]})
    joined = with_success(curves, outcomes)
    assert list(joined["success"]) == [False, True, True] and list(joined["steps"]) == [9, 8, 7]
    with pytest.raises(ValueError, match=r"episode outcomes are missing for \(agent, seed\) \[\('gsl', 0\)\]"):
        with_success(curves, outcomes.iloc[:2])
