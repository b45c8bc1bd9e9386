"""DATL_AN-MF target learning: S1 (env1 -> env2), S5 (game1 -> game2), S7 (game5 -> game6).

Per seed the source GSL agent learns the source world (not timed: it is shared by the
scenarios); then, as the pipeline does, the target samples are built and the DANN, the KNN
filter and the mapping are made once (train_dann and filter_knn; timed apart, in the note), and
DATL_AN-MF learns the target through the runner's ``learn`` given them
(:class:`datlan.agents.datlan.TransferInputs`): exploration, samples, fitness, Algorithm 1,
gestation and the option engine. The timed rate is target agent-steps per second of that call,
what learn_target runs per agent; an agent without the inputs adds the DANN's time. S7 is the
heavy one: 6 state dims, so each option has ``4^6 = 4,096`` features. The plain rate is
:func:`datlan.agents.reference.run_episodes_plain`, the per-step numpy reference of the same
engine, on copies of the first seed's transferred options and top level.

Each line's note gives what the same runs learned, beside GSL and SARSA on the same target and
seeds: mean interactions up to convergence (docs/method.md, Metrics), as shares of SARSA's (the paper's section 5
figures). With ``--quick`` these are a smoke check, not results.
"""

from __future__ import annotations

import numpy as np

from bench.harness import BenchResult, timed, world
from datlan.agents import SarsaLambda
from datlan.agents.datlan import (DatlanAgent, DatlanConfig, SourceKnowledge, draw_dann_seed, target_samples,
                                  transfer_inputs)
from datlan.agents.runner import PhaseRngs, explore
from datlan.agents.gsl import GSL
from datlan.agents.options import OptionSet, TopLevel
from datlan.agents.reference import run_episodes_plain
from datlan.metrics.learning import interactions_to_convergence
from datlan.rng import make_rng
from datlan.transfer.dann import DANN, DannConfig

N_SEEDS = 30  # docs/method.md, Learners: 30 independent seeds
N_EPISODES = 1000  # docs/method.md, Learners: 1000 learning episodes
# the convergence of docs/method.md (Metrics) (conf/metrics/default.yaml)
WINDOW, TOLERANCE, N_FINAL = 20, 0.05, 100
# (scenario, source, target, episodes of the plain reference); plain episodes last
SCENARIOS = (("S1", "env1", "env2", 5), ("S5", "game1", "game2", 50), ("S7", "game5", "game6", 20))


def _spent(curve) -> float:
    return float(interactions_to_convergence(curve.steps, curve.interactions, WINDOW, TOLERANCE,
                                             min(N_FINAL, len(curve.steps))))


def _copy(options: OptionSet, top: TopLevel) -> tuple[OptionSet, TopLevel]:
    return OptionSet(*(np.array(a) for a in options)), TopLevel(np.array(top.weights), np.array(top.alpha))


def _inputs(env, knowledge: SourceKnowledge, seed: int):
    """export_samples, train_dann and filter_knn for one seed: the agent's samples, a DANN, the filter."""
    rngs = PhaseRngs.of(seed, "datlan_mf", env.name)  # the phases' generators, as the pipeline's
    cfg = DatlanConfig()
    samples = target_samples(env, explore(env, cfg.n_random_episodes, rngs.explore), cfg, rngs.samples)
    dann_seed = draw_dann_seed(rngs.dann)
    dann = DANN(DannConfig()).fit(knowledge.samples.x, knowledge.labels, samples.x, seed=dann_seed)
    return transfer_inputs(dann, dann_seed, knowledge, samples)


def run(quick: bool = False) -> list[BenchResult]:
    n_seeds, n_episodes = (2, 150) if quick else (N_SEEDS, N_EPISODES)
    results = []
    for scenario, source_name, target_name, plain_episodes in SCENARIOS:
        source_env, target_env = world(source_name), world(target_name)
        knowledge = []
        for seed in range(n_seeds):
            gsl = GSL()
            gsl.learn(source_env, n_episodes, make_rng(seed, "gsl", source_env.name))
            knowledge.append(SourceKnowledge.from_gsl(gsl, source_env, make_rng(seed, "samples", source_env.name)))
        inputs, dann_seconds = timed(lambda: [_inputs(target_env, knowledge[s], s) for s in range(n_seeds)])
        warm = DatlanAgent(DatlanConfig(), knowledge[0], transfer=inputs[0])  # compile outside timing
        warm.learn(target_env, 12, PhaseRngs.of(0, "datlan_mf", target_env.name))

        def learn_all():
            runs = []
            for seed in range(n_seeds):
                agent = DatlanAgent(DatlanConfig(), knowledge[seed], transfer=inputs[seed])
                runs.append((agent, agent.learn(target_env, n_episodes, PhaseRngs.of(seed, agent.name, target_env.name))))
            return runs

        runs, seconds = timed(learn_all)
        steps = sum(int(curve.steps.sum()) for _, curve in runs)
        agent = runs[0][0]
        options, top = _copy(agent.options_, agent.top_)
        start = agent.config.n_random_episodes + agent.config.gestation_episodes
        (_, plain_steps, _), ref_seconds = timed(lambda: run_episodes_plain(
            agent.engine_, top, options, make_rng(0, "plain"), first_episode=start, n_episodes=plain_episodes))
        shares = {}
        for name, make in (("gsl", GSL), ("sarsa", SarsaLambda)):
            shares[name] = np.nanmean([_spent(make().learn(target_env, n_episodes, make_rng(s, name, target_env.name)))
                                       for s in range(n_seeds)])
        datlan = np.nanmean([_spent(curve) for _, curve in runs])
        note = (f"DANN + filter once per seed {dann_seconds / n_seeds:.2f} s; "
                f"interactions to convergence: DATL_AN-MF {datlan:,.0f} ({datlan / shares['sarsa']:.0%} of SARSA), "
                f"GSL {shares['gsl']:,.0f} ({shares['gsl'] / shares['sarsa']:.0%}), SARSA {shares['sarsa']:,.0f}")
        results.append(BenchResult(f"datlan_mf {scenario} {source_name}->{target_name} ({n_seeds}x{n_episodes})",
                                   steps, seconds, int(np.sum(plain_steps)), ref_seconds, note=note))
    return results
