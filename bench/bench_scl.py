"""SCL (skill chaining), 30 seeds: ``classic``, Combat game1 and game5.

The fast run is the numba kernel over every seed (one generator per seed, as the pipeline runs
them); the plain run is :func:`datlan.agents.reference.scl_plain`, the per-step numpy reference of the
same learner, on the first seed's first episodes (rates are steps per second of each).

game1 and game5 run the paper's 1000 episodes per seed, and their notes give what the run
learned beside plain SARSA on the same seeds: the mean and the median (over seeds) of the
interactions up to convergence (docs/method.md, Metrics, :mod:`datlan.metrics.learning`), the
seeds in which SCL needed fewer, the greedy evaluation return and steps, and the chain's length
and start-state coverage at the end. ``classic`` runs 100 episodes per seed (SCL's early Four
Room episodes reach the 10,000-step cap), enough for a rate, not for a learning comparison.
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


def _summary(env, runs) -> tuple[np.ndarray, float, float]:
    """Per-seed interactions to convergence (S,), and the mean greedy return and steps."""
    spent, returns, steps = [], [], []
    for seed, (agent, curve) in enumerate(runs):
        spent.append(interactions_to_convergence(curve.steps, curve.interactions, WINDOW, TOLERANCE, min(N_FINAL, len(curve.steps))))
        evaluation = agent.evaluate(env, make_rng(seed, agent.name, env.name, "eval"))
        returns.append(evaluation.returns.mean())
        steps.append(evaluation.steps.mean())
    return np.array(spent, dtype=np.float64), float(np.mean(returns)), float(np.mean(steps))


# (world, learning episodes per seed, plain reference episodes, learning summary)
WORKLOADS = (("classic", 100, 10, False), ("game1", N_EPISODES, 100, True), ("game5", N_EPISODES, 10, True))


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
            mean_scl, mean_sarsa = np.nanmean(scl[0]), np.nanmean(sarsa[0])
            note += (
                f"; interactions to convergence scl {mean_scl:,.0f} sarsa {mean_sarsa:,.0f} ({mean_scl / mean_sarsa:.0%}), "
                f"medians {np.nanmedian(scl[0]):,.1f} and {np.nanmedian(sarsa[0]):,.1f}, "
                f"scl fewer in {int((scl[0] < sarsa[0]).sum())} of {n_seeds} seeds; "
                f"greedy return/steps scl {scl[1]:.1f}/{scl[2]:.1f} sarsa {sarsa[1]:.1f}/{sarsa[2]:.1f}"
            )
        results.append(
            BenchResult(
                f"scl {name} ({n_seeds}x{n_episodes})",
                steps, seconds, int(plain["steps"].sum()), ref_seconds, note,
            )
        )
    return results
