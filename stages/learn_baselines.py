"""Stage 7a, learn_baselines: SARSA, GSL and SCL learn one target environment without transfer.

Only the baselines that the scenarios on this target compare run (``scenario.agents``).

    python -m stages.learn_baselines env=env2

The baselines depend only on the target environment (docs/method.md, Scenarios), so each target is learned once,
whatever scenario compares against it. GSL learns as on a source environment: from explore's
random episodes and extract_skills' skills, with its own learning generator.

Reads
    ``<paths.explore>/<env>/transitions.parquet``, ``<paths.skills>/<env>/options_seed_<seed>.safetensors``
    (GSL), conf/agent/{sarsa,gsl,scl}.yaml,
    conf/scenario/ (which baselines).
Writes ``<paths.baselines>/<env>/``
    ``curves.parquet``, ``evaluation.parquet``, ``evaluation.mcap`` (every agent and seed).
"""

from __future__ import annotations

from datlan.agents.runner import LearningRecord, run_seeds
from datlan.agents.sarsa import SarsaLambda
from datlan.agents.scl import SkillChaining
from datlan.config import BASELINE_AGENTS
from datlan.envs import make_env
from stages._common import Stage, available, record_summary, stage_main
from stages._parallel import map_seeds
from stages._upstream import learn_gsl, read_transitions

__all__ = ["run", "main", "baseline_agents", "learn_baseline"]


def baseline_agents(stage: Stage, env_name: str) -> list[str]:
    """The baselines that the scenarios targeting ``env_name`` compare (``scenario.agents``).

    SCL is compared in the combat tables only (docs/method.md, Learners; paper Table 2): on Four Room its
    episodes can run to the 10,000-step cap, and nothing reports them.
    """
    wanted = set()
    for name in available("scenario"):
        scenario = stage.scenario_config(name)
        if scenario.target.name == env_name:
            wanted |= set(scenario.agents)
    if not wanted:
        raise ValueError(f"no scenario of conf/scenario/ has target {env_name}: nothing compares baselines there")
    return [agent for agent in BASELINE_AGENTS if agent in wanted]


def learn_baseline(stage: Stage, run: tuple[str, int], env, transitions) -> LearningRecord:
    """The learning record of one ``(agent, seed)`` run (a worker's item,
    :func:`stages._parallel.map_seeds`)."""
    agent, seed = run
    agents = stage.cfg.agents
    if agent == "gsl":  # from explore's episodes and extract_skills' skills
        _, record = learn_gsl(stage, env, seed, transitions)
    else:
        make = {"sarsa": lambda seed: SarsaLambda(agents.sarsa), "scl": lambda seed: SkillChaining(agents.scl)}
        (record,) = run_seeds(make[agent], env, [seed], stage.cfg.profile.n_episodes)
    stage.log_run(env.name, agent, seed, **record_summary(record))
    return record


def run(stage: Stage) -> None:
    env = make_env(stage.env)
    agents = baseline_agents(stage, env.name)
    transitions = read_transitions(stage, env.name) if "gsl" in agents else None
    runs = [(agent, seed) for agent in agents for seed in stage.seeds]
    records = map_seeds(stage, learn_baseline, runs, env, transitions, what=env.name)
    with stage.output(f"{stage.cfg.paths.baselines}/{env.name}") as out:
        stage.write_records(out, records, None, env=env.name)


main = stage_main("learn_baselines", run, needs="env", reads=("agents.sarsa", "agents.gsl", "agents.scl"))

if __name__ == "__main__":
    main()
