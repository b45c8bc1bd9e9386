"""Readers of the phases' artifacts into the library's typed artifacts, shared by the stages.

Each stage loads what its upstream stages wrote, as the library's types, and calls the next
phase (docs/method.md, "Random generators and phases"); no stage imports another stage, and
no stage re-runs an upstream phase. The per-seed file stems read here (``options``,
``knowledge``, ``target_samples``) are the ones their producers write.

Libraries only some stages need are imported in the functions that use them (every stage
start pays the import time of what is imported here; docs/developing.md, "Suite time").
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from stages._common import TRANSITIONS, Stage, seed_file

if TYPE_CHECKING:
    import pandas as pd

    from datlan.agents.datlan import SourceKnowledge
    from datlan.agents.gsl import Skills
    from datlan.agents.runner import LearningCurve, LearningRecord
    from datlan.transfer.samples import Samples

__all__ = ["read_transitions", "transitions_of", "read_skills", "read_knowledge", "read_source_knowledge",
           "read_target_samples",
           "samples_arrays", "samples_from_arrays", "learn_record", "learn_gsl"]


def read_transitions(stage: Stage, env_name: str) -> "pd.DataFrame":
    """explore's ``exploration_transitions`` table of ``env_name`` (every seed)."""
    from datlan.io import read_frame

    return stage.read(read_frame, f"{stage.cfg.paths.explore}/{env_name}/{TRANSITIONS}", "explore",
                      schema="exploration_transitions")


def transitions_of(frame: "pd.DataFrame", seed: int):
    """Seed ``seed``'s random episodes from explore's table: the :class:`Transitions` it explored."""
    from datlan.agents.runner import Transitions

    return Transitions.from_frame(frame, seed)


def _arrays(stage: Stage, path: str, producer: str) -> dict[str, np.ndarray]:
    from datlan.io import load_model

    tensors, _ = stage.read(load_model, path, producer)
    return {k: v.numpy() for k, v in tensors.items()}


def read_skills(stage: Stage, env_name: str, seed: int) -> "Skills":
    """The skills extract_skills built for seed ``seed`` of ``env_name``
    (``options_seed_<seed>.safetensors``: graph, regions, lookup, options after the replay)."""
    from datlan.agents.gsl import Skills

    return Skills.from_arrays(_arrays(stage, f"{stage.cfg.paths.skills}/{env_name}/{seed_file('options', seed)}",
                                      "extract_skills"))


def read_knowledge(stage: Stage, source_env: str, seed: int) -> "SourceKnowledge":
    """The source knowledge learn_source saved for seed ``seed`` of ``source_env``."""
    from datlan.agents.datlan import SourceKnowledge

    return SourceKnowledge.from_arrays(
        _arrays(stage, f"{stage.cfg.paths.source}/{source_env}/{seed_file('knowledge', seed)}", "learn_source"))


def read_source_knowledge(stage: Stage, seed: int) -> "SourceKnowledge":
    """The source knowledge of the scenario's seed ``seed``: learn_source's knowledge of its one
    source, or, for a multi-source scenario (``scenario.extra_sources``), every source's pooled
    into one source domain (:func:`datlan.agents.pooled.pool_knowledge`; docs/transfer.md,
    "Several sources")."""
    sources = stage.scenario.sources
    if len(sources) == 1:  # the paper's scenarios: exactly the single-source path
        return read_knowledge(stage, sources[0].name, seed)
    from datlan.agents.pooled import pool_knowledge

    return pool_knowledge([read_knowledge(stage, s.name, seed) for s in sources], [s.name for s in sources])


def samples_arrays(samples: "Samples") -> dict[str, np.ndarray]:
    """The arrays of one domain's :class:`Samples`, for safetensors (:func:`samples_from_arrays`)."""
    out = {"states": samples.states, "next_states": samples.next_states, "rewards": samples.rewards,
           "done": samples.done}
    if samples.q is not None:
        out["q"] = samples.q
    return {k: np.ascontiguousarray(v) for k, v in out.items()}


def samples_from_arrays(arrays: dict[str, np.ndarray]) -> "Samples":
    from datlan.transfer.samples import Samples

    return Samples(np.asarray(arrays["states"]), np.asarray(arrays["next_states"]), np.asarray(arrays["rewards"]),
                   np.asarray(arrays["done"], dtype=np.bool_), np.asarray(arrays["q"]) if "q" in arrays else None)


def read_target_samples(stage: Stage, scenario: str, seed: int) -> "Samples":
    """The target samples export_samples built for seed ``seed`` of ``scenario``."""
    return samples_from_arrays(
        _arrays(stage, f"{stage.cfg.paths.samples}/{scenario}/{seed_file('target_samples', seed)}", "export_samples"))


def learn_record(agent: Any, env: Any, seed: int, curve: "LearningCurve") -> "LearningRecord":
    """The record of ``agent`` after it learned ``curve``: it is evaluated greedily with the
    runner's ``make_rng(seed, agent.name, env.name, "eval")``
    (:func:`datlan.agents.runner.run_seeds`)."""
    from datlan.agents.runner import LearningRecord
    from datlan.rng import make_rng

    evaluation = agent.evaluate(env, make_rng(seed, agent.name, env.name, "eval"))
    return LearningRecord(agent.name, env.name, int(seed), curve, evaluation)


def learn_gsl(stage: Stage, env: Any, seed: int, transitions: "pd.DataFrame") -> tuple:
    """GSL learns ``env`` for the profile's episodes from explore's random episodes
    (``transitions``, every seed's) and extract_skills' skills, with its own learning generator:
    ``(agent, learning record)``. learn_source (on a source env) and learn_baselines (on a
    target env) learn GSL alike."""
    from datlan.agents.gsl import GSL
    from datlan.agents.runner import PhaseRngs

    agent = GSL(stage.cfg.agents.gsl)
    curve = agent.learn_from(env, transitions_of(transitions, seed), read_skills(stage, env.name, seed),
                             stage.cfg.profile.n_episodes, PhaseRngs.of(seed, agent.name, env.name).learn)
    return agent, learn_record(agent, env, seed, curve)
