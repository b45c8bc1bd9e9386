"""GSL on env1, 30 seeds x 1000 episodes (docs/method.md, Learners): agent-steps/s of the option engine.

The fast run is :class:`datlan.agents.gsl.GSL` as the pipeline runs it, one generator per seed
(exploration, graph, regions, option replay and the compiled SMDP SARSA(lambda) kernel; the
steps counted are every primitive step, the 10 random episodes included). The plain run is
:func:`datlan.agents.reference.run_episodes_plain`, the per-step numpy reference of the same
engine, continuing the first seed's agent for a few episodes (it is far slower, so it gets a
smaller share of the same workload). The note gives the learning figures of the fast run:
mean interactions to convergence (docs/method.md, Metrics, conf/metrics/default.yaml) and the mean episode
length of the last 100 episodes, over the seeds.
"""

from __future__ import annotations

import numpy as np

from bench.harness import BenchResult, timed, world
from datlan.agents.gsl import GSL
from datlan.agents.options import OptionSet, TopLevel
from datlan.agents.reference import run_episodes_plain
from datlan.metrics.learning import interactions_to_convergence
from datlan.rng import make_rng

N_SEEDS = 30  # docs/method.md, Learners: 30 independent seeds
N_EPISODES = 1000  # docs/method.md, Learners: 1000 learning episodes
CONVERGENCE = dict(window=20, tolerance=0.05, n_final=100)  # docs/method.md, Metrics, conf/metrics/default.yaml


def _fast(env, n_seeds: int, n_episodes: int):
    curves = []
    for seed in range(n_seeds):
        curves.append(GSL().learn(env, n_episodes, make_rng(seed, "gsl", env.name)))
    return curves


def _plain(env, n_episodes: int) -> int:
    agent = GSL()
    rng = make_rng(0, "gsl", env.name)
    agent.learn(env, agent.config.n_random_episodes, rng)  # exploration, graph, options, replay
    options = OptionSet(*(a.copy() for a in agent.options_))
    top = TopLevel(agent.top_.weights.copy(), agent.top_.alpha.copy())
    _, steps, _ = run_episodes_plain(agent.engine_, top, options, rng, first_episode=agent.episodes_, n_episodes=n_episodes)
    return int(steps.sum())


def run(quick: bool = False) -> list[BenchResult]:
    n_seeds, n_episodes = (3, 100) if quick else (N_SEEDS, N_EPISODES)
    env = world("env1")
    _fast(env, 1, 12)  # compile (or load the numba cache) outside the timing
    curves, seconds = timed(lambda: _fast(env, n_seeds, n_episodes))
    ref_steps, ref_seconds = timed(lambda: _plain(env, 2 if quick else 5))
    steps = np.stack([c.steps for c in curves])  # (B, E)
    interactions = np.stack([c.interactions for c in curves])  # (B, E)
    note = ""
    if n_episodes >= CONVERGENCE["n_final"] + CONVERGENCE["window"]:
        converged = interactions_to_convergence(steps, interactions, **CONVERGENCE)
        note = (
            f"interactions to convergence {np.nanmean(converged):,.0f} (converged {np.mean(~np.isnan(converged)):.0%}), "
            f"last-100 steps {steps[:, -100:].mean():.1f}"
        )
    return [BenchResult(f"gsl env1 ({n_seeds}x{n_episodes})", int(steps.sum()), seconds, ref_steps, ref_seconds, note)]
