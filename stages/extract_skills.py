"""Stage 2, extract_skills: connectivity graph, accessible regions and options of one environment.

    python -m stages.extract_skills env=env1

GSL builds its skills from its first ``n_random_episodes`` random episodes (docs/method.md, GSL). This stage
runs exactly that part of the GSL agent, for every seed, with the generator GSL learns with,
and saves what it built; learn_source and learn_baselines then learn with the same agent and
check that it rebuilt these very skills. The random episodes are the explore stage's (same
generator): this stage checks that too.

Reads
    ``<paths.explore>/<env>/transitions.parquet``, conf/agent/gsl.yaml.
Writes ``<paths.skills>/<env>/``
    ``graph_seed_<seed>.json`` (node-link connectivity graph; nodes carry ``state`` and
    ``region``), ``skill_ids.parquet`` (schema ``skill_ids``: the region of every graph node),
    ``options_seed_<seed>.safetensors`` (region adjacency, border nodes, the options' initial
    weights after the off-policy replay of the random episodes).
"""

from __future__ import annotations

import networkx as nx
import numpy as np
import pandas as pd

from datlan.agents.gsl import GSL
from datlan.agents.runner import LearningRecord
from datlan.envs import World, make_env
from datlan.io import read_frame, save_model, write_graph, write_table
from datlan.rng import make_rng
from stages._common import EXPLORER, SKILL_IDS, TRANSITIONS, Stage, learn_record, seed_file, stage_main
from stages._parallel import map_seeds

__all__ = ["run", "main", "skills_seed", "build_skills", "node_states", "labelled_graph", "read_skill_ids", "learn_gsl"]


def build_skills(stage: Stage, env, seed: int) -> GSL:
    """A GSL agent after its random episodes: graph, regions and options built (docs/method.md, GSL)."""
    agent = GSL(stage.cfg.agents.gsl)
    agent.learn(env, stage.cfg.agents.gsl.n_random_episodes, make_rng(seed, EXPLORER, env.name))
    return agent


def node_states(env, agent: GSL) -> np.ndarray:
    """The full state ``(N, d)`` of each graph node (nodes live in the scaled space ``d'``).

    Every node is the scaled image of a state the random episodes visited; the first such
    state is taken (in Combat, constant dims are equal for all of them anyway).
    """
    full = np.concatenate([agent.transitions_.state, agent.transitions_.next_state])  # (2T, d)
    scaled = env.scale(full)  # (2T, d')
    first = {}
    for row, key in enumerate(map(bytes, scaled)):
        first.setdefault(key, row)
    return full[[first[bytes(node)] for node in agent.graph_.nodes]]


def labelled_graph(agent: GSL, states: np.ndarray, env_name: str, seed: int) -> nx.Graph:
    """The connectivity graph; each node carries its full ``state`` and its ``region``."""
    graph = nx.Graph(env=env_name, seed=seed)
    for node, (state, region) in enumerate(zip(states, agent.regions_.labels)):
        graph.add_node(node, state=state.tolist(), region=int(region))
    graph.add_weighted_edges_from(agent.graph_.graph.edges(data="weight"))
    return graph


def skills_seed(stage: Stage, seed: int, env, transitions: pd.DataFrame) -> tuple:
    """One seed's skills: ``(node states (N, d), region labels (N,), labelled graph, option
    arrays)`` (a worker's item, :func:`stages._parallel.map_seeds`)."""
    agent = build_skills(stage, env, seed)
    explored = transitions[transitions["seed"] == seed]
    if not np.array_equal(np.stack(explored["state"]), agent.transitions_.state):
        raise RuntimeError(f"{env.name} seed {seed}: GSL's random episodes differ from what explore wrote for {env.name}")
    states = node_states(env, agent)  # (N, d)
    stage.log_run(env.name, GSL.name, seed, nodes=agent.graph_.n_nodes, regions=agent.regions_.n_regions,
                  options=agent.options_.n_options)
    arrays = {"regions.adjacency": agent.regions_.adjacency, "regions.border": agent.regions_.border,
              **agent.options_.to_arrays()}
    return states, agent.regions_.labels, labelled_graph(agent, states, env.name, seed), arrays


def run(stage: Stage) -> None:
    env = make_env(stage.env)
    transitions = stage.read(read_frame, f"{stage.cfg.paths.explore}/{env.name}/{TRANSITIONS}",
                             "explore", schema="exploration_transitions")
    rows = {k: [] for k in ("env", "seed", "node", "state", "skill_id")}
    built = map_seeds(stage, skills_seed, stage.seeds, env, transitions, what=env.name)
    for seed, (states, labels, _, _) in zip(stage.seeds, built):
        for key, values in (("env", [env.name] * len(labels)), ("seed", [seed] * len(labels)),
                            ("node", range(len(labels))), ("state", list(states)), ("skill_id", labels)):
            rows[key].extend(values)
    with stage.output(f"{stage.cfg.paths.skills}/{env.name}") as out:
        write_table(out / SKILL_IDS, rows, "skill_ids", metadata=stage.metadata(env=env.name))
        for seed, (_, _, graph, arrays) in zip(stage.seeds, built):
            write_graph(out / seed_file("graph", seed, "json"), graph, metadata=stage.metadata(env=env.name, seed=seed))
            save_model(out / seed_file("options", seed), arrays, metadata=stage.metadata(env=env.name, seed=seed))


def read_skill_ids(stage: Stage, env_name: str) -> pd.DataFrame:
    """The skill ids extract_skills saved for ``env_name``."""
    return stage.read(read_frame, f"{stage.cfg.paths.skills}/{env_name}/{SKILL_IDS}",
                      "extract_skills", schema="skill_ids")


def learn_gsl(stage: Stage, env: World, seed: int, skill_ids: pd.DataFrame) -> tuple[GSL, LearningRecord]:
    """GSL learns ``env`` for the profile's episodes; its regions must be extract_skills' ones."""
    agent = GSL(stage.cfg.agents.gsl)
    record = learn_record(agent, env, seed, stage.cfg.profile.n_episodes)
    saved = skill_ids[skill_ids["seed"] == seed].sort_values("node")["skill_id"].to_numpy()
    if not np.array_equal(saved, agent.regions_.labels):
        raise RuntimeError(f"{env.name} seed {seed}: GSL's regions differ from what extract_skills wrote for {env.name}; "
                           "rerun `dvc repro extract_skills`")
    return agent, record


main = stage_main("extract_skills", run, needs="env", reads=("agents.gsl",))

if __name__ == "__main__":
    main()
