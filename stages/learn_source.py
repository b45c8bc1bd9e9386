"""Stage 3, learn_source: GSL learns one source environment, for every seed.

    python -m stages.learn_source env=env1

Source learning depends only on the source environment, so env1 is learned once for S1-S4
(docs/method.md, Scenarios). GSL starts from explore's random episodes and extract_skills'
skills and learns the rest of the episodes with its own learning generator
(:meth:`datlan.agents.gsl.GSL.learn_from`): the one-call library path
``GSL.learn(env, n, PhaseRngs.of(seed, "gsl", env))`` gives the same result.

Reads
    ``<paths.explore>/<env>/transitions.parquet``, ``<paths.skills>/<env>/options_seed_<seed>.safetensors``,
    conf/agent/gsl.yaml, conf/agent/datlan_mf.yaml (samples).
Writes ``<paths.source>/<env>/``
    ``gsl_seed_<seed>.safetensors`` (every learned array: top level, options, region lookup),
    ``knowledge_seed_<seed>.safetensors`` (what DATL_AN transfers: the source samples of eq. 3
    with their skill ids, the options' values at them, the region graph; docs/method.md, DATL_AN),
    ``curves.parquet``, ``evaluation.parquet``, ``evaluation.mcap``.
"""

from __future__ import annotations

from datlan.agents.datlan import SourceKnowledge
from datlan.agents.gsl import GSL
from datlan.envs import make_env
from datlan.io import save_model
from datlan.rng import make_rng
from stages._common import Stage, record_summary, seed_file, stage_main
from stages._parallel import map_seeds
from stages._upstream import learn_gsl, read_transitions

__all__ = ["run", "main", "learn_seed"]


def learn_seed(stage: Stage, seed: int, env, transitions) -> tuple:
    """``(seed, GSL's arrays, the source knowledge's arrays, learning record)`` of one seed (a
    worker's item, :func:`stages._parallel.map_seeds`)."""
    agent, record = learn_gsl(stage, env, seed, transitions)
    # The source samples query the simulator; both DATL_AN agents build them alike (checked in config).
    knowledge = SourceKnowledge.from_gsl(agent, env, make_rng(seed, "source_samples", env.name),
                                         stage.cfg.agents.datlan_mf.samples)
    stage.log_run(env.name, GSL.name, seed, samples=len(knowledge.labels), **record_summary(record))
    return seed, agent.arrays(), knowledge.to_arrays(), record


def run(stage: Stage) -> None:
    env = make_env(stage.env)
    transitions = read_transitions(stage, env.name)
    learned = map_seeds(stage, learn_seed, stage.seeds, env, transitions, what=env.name)
    with stage.output(f"{stage.cfg.paths.source}/{env.name}") as out:
        for seed, arrays, knowledge, _ in learned:
            save_model(out / seed_file("gsl", seed), arrays, metadata=stage.metadata(env=env.name, seed=seed))
            save_model(out / seed_file("knowledge", seed), knowledge, metadata=stage.metadata(env=env.name, seed=seed))
        stage.write_records(out, [record for *_, record in learned], None, env=env.name)


main = stage_main("learn_source", run, needs="env", reads=("agents.gsl", "agents.datlan_mf"))

if __name__ == "__main__":
    main()
