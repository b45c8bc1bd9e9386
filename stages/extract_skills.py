"""Stage 2, extract_skills: connectivity graph, accessible regions and options of one environment.

    python -m stages.extract_skills env=env1

GSL builds its skills from its first ``n_random_episodes`` random episodes (docs/method.md, GSL).
This stage reads those episodes from explore and calls that phase,
:func:`datlan.agents.gsl.build_skills`, for every seed, with the skills phase's own generator
``make_rng(seed, "skills", env)``; learn_source and learn_baselines learn on from what it saves.

Reads
    ``<paths.explore>/<env>/transitions.parquet``, conf/agent/gsl.yaml.
Writes ``<paths.skills>/<env>/``
    ``graph_seed_<seed>.json`` (node-link connectivity graph; nodes carry ``state`` and
    ``region``), ``skill_ids.parquet`` (schema ``skill_ids``: the region of every graph node),
    ``options_seed_<seed>.safetensors`` (every array of the :class:`datlan.agents.gsl.Skills`:
    graph nodes and edges, regions, region lookup, the options after the off-policy replay of
    the random episodes; ``Skills.from_arrays`` rebuilds them exactly).
"""

from __future__ import annotations

import networkx as nx
import numpy as np

from datlan.agents.gsl import GSL, Skills, build_skills
from datlan.agents.runner import SKILLS, Transitions, phase_rng
from datlan.envs import make_env
from datlan.io import save_model, write_graph, write_table
from stages._common import SKILL_IDS, Stage, seed_file, stage_main
from stages._parallel import map_seeds
from stages._upstream import read_transitions, transitions_of

__all__ = ["run", "main", "skills_seed", "node_states", "labelled_graph"]


def node_states(env, transitions: Transitions, skills: Skills) -> np.ndarray:
    """The full state ``(N, d)`` of each graph node (nodes live in the scaled space ``d'``).

    Every node is the scaled image of a state the random episodes visited; the first such
    state is taken (in Combat, constant dims are equal for all of them anyway).
    """
    full = np.concatenate([transitions.state, transitions.next_state])  # (2T, d)
    scaled = env.scale(full)  # (2T, d')
    first = {}
    for row, key in enumerate(map(bytes, scaled)):
        first.setdefault(key, row)
    return full[[first[bytes(node)] for node in skills.graph.nodes]]


def labelled_graph(skills: Skills, states: np.ndarray, env_name: str, seed: int) -> nx.Graph:
    """The connectivity graph; each node carries its full ``state`` and its ``region``."""
    graph = nx.Graph(env=env_name, seed=seed)
    for node, (state, region) in enumerate(zip(states, skills.regions.labels)):
        graph.add_node(node, state=state.tolist(), region=int(region))
    graph.add_weighted_edges_from(skills.graph.graph.edges(data="weight"))
    return graph


def skills_seed(stage: Stage, seed: int, env, transitions) -> tuple:
    """One seed's skills: ``(node states (N, d), region labels (N,), labelled graph, skill
    arrays)`` (a worker's item, :func:`stages._parallel.map_seeds`)."""
    explored = transitions_of(transitions, seed)
    skills = build_skills(env, explored, stage.cfg.agents.gsl, phase_rng(seed, SKILLS, env.name))
    states = node_states(env, explored, skills)  # (N, d)
    stage.log_run(env.name, GSL.name, seed, nodes=skills.graph.n_nodes, regions=skills.regions.n_regions,
                  options=skills.options.n_options)
    return states, skills.regions.labels, labelled_graph(skills, states, env.name, seed), skills.to_arrays()


def run(stage: Stage) -> None:
    env = make_env(stage.env)
    transitions = read_transitions(stage, env.name)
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


main = stage_main("extract_skills", run, needs="env", reads=("agents.gsl",))

if __name__ == "__main__":
    main()
