"""SARSA(lambda), order-5 Fourier, 30 seeds: ``classic`` (full basis) and Combat game5 (coupled).

The fast run is the numba kernel over every seed (one generator per seed, as the pipeline runs
them); the plain run is :func:`datlan.agents.reference.sarsa_plain`, the per-step numpy
reference of the same learner, on the first seed's first episodes (it is ~50x slower, so it
gets a smaller share of the same workload; rates are steps per second of each).

The evaluation line is the greedy evaluation of ``classic`` from every start after a short
learning run (most greedy episodes then loop to the 10,000-step cap): the closed form
(:func:`datlan.agents.options.greedy_rollout` repeating a detected cycle) against the same
episodes run out (``closed_form=False``); its rates count the evaluation steps either accounts
for, and the two give identical trajectories.
"""

from __future__ import annotations

import numpy as np

from bench.harness import BenchResult, best_of, timed, world
from datlan.agents import SarsaConfig, SarsaLambda
from datlan.agents.reference import sarsa_plain
from datlan.features import FourierBasis
from datlan.rng import make_rng

N_SEEDS = 30  # docs/method.md, Learners: 30 independent seeds
N_EPISODES = 1000  # docs/method.md, Learners: 1000 learning episodes
EVAL_EPISODES = 20  # learning episodes before the evaluation line (ours: leaves most starts looping)


def _fast(env, n_seeds: int, n_episodes: int) -> int:
    steps = 0
    for seed in range(n_seeds):
        agent = SarsaLambda(SarsaConfig())
        steps += int(agent.learn(env, n_episodes, make_rng(seed, "sarsa", env.name)).steps.sum())
    return steps


def _plain(env, n_episodes: int) -> int:
    agent = SarsaLambda(SarsaConfig())
    agent._setup(env)
    _, steps = sarsa_plain(agent, env, n_episodes, make_rng(0, "sarsa", env.name))
    return int(steps.sum())


def run(quick: bool = False) -> list[BenchResult]:
    n_seeds, n_episodes = (3, 200) if quick else (N_SEEDS, N_EPISODES)
    results = []
    for name, basis, plain_episodes in (("classic", "full", 100), ("game5", "coupled", 30)):
        env = world(name)
        _fast(env, 1, 2)  # compile (or load the numba cache) outside the timing
        steps, seconds = best_of(lambda: _fast(env, n_seeds, n_episodes), 1 if quick else 3)
        ref_steps, ref_seconds = timed(lambda: _plain(env, plain_episodes))
        n_features = FourierBasis.from_config(env.n_features_in, SarsaConfig().fourier).n_features
        results.append(
            BenchResult(
                f"sarsa {name} ({basis} F={n_features}, {n_seeds}x{n_episodes})",
                steps, seconds, ref_steps, ref_seconds,
            )
        )
    results.append(_evaluation(world("classic"), 3 if quick else 10))
    return results


def _evaluation(env, n_seeds: int) -> BenchResult:
    agents = []
    for seed in range(n_seeds):
        agent = SarsaLambda(SarsaConfig())
        agent.learn(env, EVAL_EPISODES, make_rng(seed, "sarsa", env.name))
        agents.append(agent)

    def evaluate(closed_form: bool) -> list:
        rng = make_rng(0, "sarsa", env.name, "eval")
        return [agent.rollout(env, s, rng, closed_form=closed_form) for agent in agents for s in env.eval_starts]

    evaluate(True), evaluate(False)  # compile outside the timing
    closed, seconds = timed(lambda: evaluate(True))
    full, ref_seconds = timed(lambda: evaluate(False))
    same = all(np.array_equal(a.states, b.states) and np.array_equal(a.rewards, b.rewards) for a, b in zip(closed, full))
    steps = sum(t.steps for t in closed)
    looped = sum(not t.done for t in closed)
    return BenchResult(f"sarsa classic greedy evaluation ({n_seeds}x{len(env.eval_starts)} starts)", steps, seconds,
                       steps, ref_seconds, note=f"{looped} of {len(closed)} loop to the cap; identical {same}")
