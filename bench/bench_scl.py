"""SCL (skill chaining), 30 seeds: ``classic``, Combat game1 and game5.

The fast run is the numba kernel over every seed (one generator per seed, as the pipeline runs
them); the plain run is :func:`datlan.agents.reference.scl_plain`, the per-step numpy reference of the
same learner, on the first seed's first episodes (rates are steps per second of each).

game1 runs the paper's 1000 episodes per seed, and its note gives what the run learned beside
plain SARSA on the same seeds: the mean (over seeds) interactions up to convergence (docs/method.md, Metrics,
:mod:`datlan.metrics.learning`), the greedy evaluation return and steps, and the chain's length
and start-state coverage at the end. ``classic`` and game5 run fewer episodes per seed (SCL's
early Four Room episodes reach the 10,000-step cap, and game5's order-3 option basis has 4,096
features), enough for a rate, not for a learning comparison.
"""

from __future__ import annotations

import numpy as np

from bench.harness import BenchResult, timed, world
from datlan.agents import SarsaLambda
from datlan.agents.reference import scl_plain
from datlan.agents.scl import TRAINED, SclConfig, SkillChaining
from datlan.metrics.learning import interactions_to_convergence
from datlan.rng import make_rng

N_SEEDS = 30  # docs/method.md, Learners: 30 independent seeds
N_EPISODES = 1000  # docs/method.md, Learners: 1000 learning episodes
# the convergence of docs/method.md (Metrics): 20-episode moving average within 5% of the mean of the last 100 episodes
# (conf/metrics/default.yaml).
WINDOW, TOLERANCE, N_FINAL = 20, 0.05, 100


def _learn(make, env, n_seeds: int, n_episodes: int) -> list:
    runs = []
    for seed in range(n_seeds):
        agent = make()
        curve = agent.learn(env, n_episodes, make_rng(seed, agent.name, env.name))
        runs.append((agent, curve))
    return runs


def _summary(env, runs) -> tuple[float, float, float]:
    spent, returns, steps = [], [], []
    for seed, (agent, curve) in enumerate(runs):
        spent.append(interactions_to_convergence(curve.steps, curve.interactions, WINDOW, TOLERANCE, min(N_FINAL, len(curve.steps))))
        evaluation = agent.evaluate(env, make_rng(seed, agent.name, env.name, "eval"))
        returns.append(evaluation.returns.mean())
        steps.append(evaluation.steps.mean())
    return float(np.nanmean(spent)), float(np.mean(returns)), float(np.mean(steps))


# (world, learning episodes per seed, plain reference episodes, learning summary)
WORKLOADS = (("classic", 100, 10, False), ("game1", N_EPISODES, 100, True), ("game5", 100, 10, False))


def run(quick: bool = False) -> list[BenchResult]:
    results = []
    for name, n_episodes, plain_episodes, summarise in WORKLOADS:
        n_seeds, n_episodes = (3, min(n_episodes, 200)) if quick else (N_SEEDS, n_episodes)
        env = world(name)
        _learn(SkillChaining, env, 1, 2)  # compile (or load the numba cache) outside the timing
        runs, seconds = timed(lambda: _learn(SkillChaining, env, n_seeds, n_episodes))
        steps = sum(int(curve.steps.sum()) for _, curve in runs)
        plain, ref_seconds = timed(lambda: scl_plain(env, SclConfig(), plain_episodes, make_rng(0, "scl", env.name)))
        n_trained = np.mean([(agent.chain_.status == TRAINED).sum() for agent, _ in runs])
        coverage = np.mean([agent.coverage_[-1] for agent, _ in runs])
        note = f"options {n_trained:.1f}, coverage {coverage:.2f}"
        if summarise:
            scl = _summary(env, runs)
            sarsa = _summary(env, _learn(SarsaLambda, env, n_seeds, n_episodes))
            note += (
                f"; interactions to convergence scl {scl[0]:,.0f} sarsa {sarsa[0]:,.0f} ({scl[0] / sarsa[0]:.0%}); "
                f"greedy return/steps scl {scl[1]:.1f}/{scl[2]:.1f} sarsa {sarsa[1]:.1f}/{sarsa[2]:.1f}"
            )
        results.append(
            BenchResult(
                f"scl {name} ({n_seeds}x{n_episodes})",
                steps, seconds, int(plain["steps"].sum()), ref_seconds, note,
            )
        )
    return results
