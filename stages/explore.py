"""Stage 1, explore: random episodes (epsilon = 1) in one environment, for every seed.

    python -m stages.explore env=env1

Their transitions build the connectivity graph (extract_skills), are the first learning
episodes of GSL and DATL_AN (docs/method.md, GSL), and give the target samples of DATL_AN (docs/method.md, DATL_AN). They are
drawn with the explore phase's generator, ``make_rng(seed, "explore", env)``
(:class:`datlan.agents.runner.PhaseRngs`), which every agent starting with random episodes
shares: they are exactly those agents' own first episodes in the one-call library path, and
the later stages read them from here.

Reads
    conf/env/<env>.yaml, the number of random episodes (conf/agent/gsl.yaml).
Writes ``<paths.explore>/<env>/``
    ``transitions.parquet`` (schema ``exploration_transitions``, every seed),
    ``trajectories.mcap`` (one ``exploration_step`` message per transition of the first
    ``profile.replay_seeds`` seeds, on topic ``/explore/<env>/seed_<seed>``, the episodes one
    after the other, one second per step).
"""

from __future__ import annotations

import numpy as np

from datlan.agents.runner import EXPLORE, Transitions, explore, phase_rng
from datlan.envs import make_env
from datlan.io import write_table
from datlan.io.mcap import McapWriter, topic
from stages._common import TRAJECTORIES, TRANSITIONS, Stage, stage_main
from stages._parallel import map_seeds

__all__ = ["run", "main", "explore_seed", "transitions_table", "step_columns"]


def transitions_table(runs: list[Transitions]) -> dict[str, np.ndarray | list]:
    """The columns of ``exploration_transitions`` for the runs of every seed, in seed order."""
    return {
        "seed": np.concatenate([r.seed for r in runs]),
        "episode": np.concatenate([r.episode for r in runs]),
        "t": np.concatenate([r.t for r in runs]),
        "state": [s for r in runs for s in r.state],
        "action": np.concatenate([r.action for r in runs]),
        "reward": np.concatenate([r.reward for r in runs]),
        "next_state": [s for r in runs for s in r.next_state],
        "done": np.concatenate([r.done for r in runs]),
    }


def step_columns(run: Transitions) -> dict[str, np.ndarray]:
    """``exploration_step`` messages of one seed's run as columns, one row per transition in
    order (the rows of ``exploration_transitions``), for :meth:`datlan.io.McapWriter.write_rows`."""
    return {"seed": run.seed, "episode": run.episode, "t": run.t, "state": run.state, "action": run.action,
            "reward": run.reward, "next_state": run.next_state, "done": run.done}


def explore_seed(stage: Stage, seed: int, env) -> Transitions:
    """The random episodes of one seed (a worker's item, :func:`stages._parallel.map_seeds`)."""
    n_episodes = stage.cfg.agents.gsl.n_random_episodes
    transitions = explore(env, n_episodes, phase_rng(seed, EXPLORE, env.name), seed=seed)
    returns = transitions.episode_returns()
    stage.log_run(env.name, "random", seed, episodes=n_episodes, steps=len(transitions), mean_return=float(returns.mean()))
    return transitions


def run(stage: Stage) -> None:
    env = make_env(stage.env)
    runs = map_seeds(stage, explore_seed, stage.seeds, env, what=env.name)
    metadata = stage.metadata(env=env.name)
    with stage.output(f"{stage.cfg.paths.explore}/{env.name}") as out:
        write_table(out / TRANSITIONS, transitions_table(runs), "exploration_transitions", metadata=metadata)
        replay = stage.seeds[: stage.cfg.profile.replay_seeds]  # every seed's steps are in the table
        with McapWriter(out / TRAJECTORIES, metadata=metadata) as log:
            for transitions in (t for t in runs if len(t) and int(t.seed[0]) in replay):
                channel = topic("explore", env.name, f"seed_{int(transitions.seed[0])}")
                log.write_rows(channel, "exploration_step", step_columns(transitions))


main = stage_main("explore", run, needs="env", reads=("agents.gsl",))

if __name__ == "__main__":
    main()
