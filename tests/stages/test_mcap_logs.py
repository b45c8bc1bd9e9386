"""The stages' MCAP logs: topics with the scenario or environment, one message per step that
reads back into the episodes of the tables beside them (docs/artifacts.md, "MCAP conventions")."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from datlan.agents.runner import Evaluation, LearningCurve, LearningRecord, Trajectory
from datlan.io import read_frame
from datlan.io.mcap import McapFormat, episodes, mcap_info, read_mcap
from stages import explore
from stages._common import EVALUATION, EVALUATION_LOG, TRAJECTORIES, TRANSITIONS, Stage, compose, write_records
from stages.train_dann import checkpoint_messages

TINY = ["profile=smoke", "profile.n_seeds=2", "agents.gsl.n_random_episodes=3",
        "+profile.env_overrides.combat.explore_max_steps=15"]


def test_explore_log_holds_the_transitions_step_by_step(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    stage = Stage(name="explore", cfg=compose(["env=game1", *TINY], reads=("agents.gsl",)), log=logging.getLogger("t"))
    explore.run(stage)
    folder = tmp_path / "data" / "explore" / "game1"
    table = read_frame(folder / TRANSITIONS, "exploration_transitions")
    assert sorted(table["seed"].unique()) == [0, 1]  # the table holds every seed, the log the replay seed
    table = table[table["seed"] == 0]
    seeds = [0]  # profile.replay_seeds: 1
    info = mcap_info(folder / TRAJECTORIES)
    assert info.topics == {f"/explore/game1/seed_{s}": {"schema": "exploration_step", "messages": int((table["seed"] == s).sum())}
                           for s in seeds}
    messages = list(read_mcap(folder / TRAJECTORIES))
    assert len(messages) == len(table)
    for row, message in zip(table.itertuples(index=False), messages):  # the rows, in order
        assert (message.data["seed"], message.data["episode"], message.data["t"]) == (row.seed, row.episode, row.t)
        np.testing.assert_array_equal(message.data["state"], row.state)
        np.testing.assert_array_equal(message.data["next_state"], row.next_state)
        assert (message.data["action"], message.data["reward"], message.data["done"]) == (row.action, row.reward, row.done)
    # one step per tick, the episodes of a seed one after the other
    for s in seeds:
        assert [m.index for m in messages if m.data["seed"] == s] == list(range(int((table["seed"] == s).sum())))
    assert [len(e["actions"]) for e in episodes(messages, key="episode")] == \
        table.groupby(["seed", "episode"], sort=False).size().tolist()


def test_explore_log_writes_the_bytes_of_one_message_per_transition(tmp_path):
    """explore writes its log a column at a time (``write_rows``); the file is the one that one
    ``write`` per transition makes, byte for byte."""
    from datlan.agents.runner import EXPLORE, explore as random_episodes, phase_rng
    from datlan.envs import make_env
    from datlan.io.mcap import McapWriter, topic

    cfg = compose(["env=game1", *TINY], reads=("agents.gsl",))
    env = make_env(cfg.env)
    run = random_episodes(env, 3, phase_rng(0, EXPLORE, env.name), seed=0)
    cols = explore.step_columns(run)
    channel = topic("explore", env.name, "seed_0")
    with McapWriter(tmp_path / "rows.mcap", metadata={"k": "v"}) as log:
        log.write_rows(channel, "exploration_step", cols)
    with McapWriter(tmp_path / "one.mcap", metadata={"k": "v"}) as log:
        for i in range(len(run)):
            log.write(channel, "exploration_step", {
                "seed": int(run.seed[i]), "episode": int(run.episode[i]), "t": int(run.t[i]), "state": run.state[i],
                "action": int(run.action[i]), "reward": float(run.reward[i]), "next_state": run.next_state[i],
                "done": bool(run.done[i])})
    assert len(run) > 3
    assert (tmp_path / "rows.mcap").read_bytes() == (tmp_path / "one.mcap").read_bytes()


def _record(agent, env, seed, rng, lengths):
    trajectories = []
    for n, done in lengths:
        trajectories.append(Trajectory(rng.integers(0, 9, size=(n + 1, 2)).astype(float), rng.integers(0, 4, size=n),
                                       -np.ones(n), done))
    curve = LearningCurve.from_steps(np.array([-5.0, -3.0]), np.array([5, 3]))
    return LearningRecord(agent, env, seed, curve, Evaluation.from_trajectories(trajectories))


@pytest.mark.parametrize("scenario, prefix", [("S1", "/evaluation/S1"), (None, "/evaluation/env2")])
def test_evaluation_log_topics_and_episodes(tmp_path, scenario, prefix):
    rng = np.random.default_rng(0)
    records = [_record(agent, "env2", seed, rng, [(3, True), (2, False), (4, True)])
               for agent in ("sarsa", "gsl") for seed in (0, 1)]
    write_records(tmp_path, records, scenario, {"profile": "smoke"}, replay_seeds=[0])
    info = mcap_info(tmp_path / EVALUATION_LOG)
    # only the replay seed; the scenario, or the environment for runs shared by scenarios
    assert info.topics == {f"{prefix}/sarsa/seed_0": {"schema": "evaluation_step", "messages": 9},
                           f"{prefix}/gsl/seed_0": {"schema": "evaluation_step", "messages": 9}}
    assert info.end_time == 8 * McapFormat().tick_ns  # 9 steps of a topic at 0 .. 8 s
    back = episodes(read_mcap(tmp_path / EVALUATION_LOG), key="start")
    expected = [t for r in records if r.seed == 0 for t in r.evaluation.trajectories]
    assert len(back) == len(expected) == 6
    for trajectory, episode in zip(expected, back):
        np.testing.assert_array_equal(episode["states"], trajectory.states)
        np.testing.assert_array_equal(episode["actions"], trajectory.actions)
        np.testing.assert_array_equal(episode["rewards"], trajectory.rewards)
        assert episode["terminated"] is trajectory.done
        assert episode["fields"]["scenario"] == scenario and episode["fields"]["env"] == "env2"
    # the per-episode table beside the log agrees with it
    table = read_frame(tmp_path / EVALUATION, "evaluation_episodes")
    first = table[(table["seed"] == 0) & (table["agent"] == "sarsa")]
    assert first["steps"].tolist() == [len(e["actions"]) for e in back[:3]] == [3, 2, 4]
    assert first["return"].tolist() == [float(e["rewards"].sum()) for e in back[:3]]


def test_dann_checkpoints_leave_out_an_undefined_validation_accuracy():
    history = {"step": np.array([100, 200]), "progress": np.array([0.5, 1.0]), "lam": np.array([0.1, 0.2]),
               "lr": np.array([0.01, 0.005]), "label_loss": np.array([1.0, 0.5]), "domain_loss": np.array([0.7, 0.69]),
               "source_val_accuracy": np.array([np.nan, 0.75]), "domain_accuracy": np.array([0.5, 0.52])}
    messages = checkpoint_messages(3, history)
    assert [m["epoch"] for m in messages] == [0, 1]
    assert messages[0]["validation_accuracy"] is None and messages[1]["validation_accuracy"] == 0.75
