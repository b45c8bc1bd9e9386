"""The multi-source scenario M1 (env1 + env2 -> env4) through the stage chain, in process, on a
tiny profile: export_samples pools the sources, train_dann, filter_knn and learn_target run on
the pooled source unchanged, and what the chain learns is the one-call library path on the
pooled knowledge (docs/transfer.md, "Several sources")."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from stages import explore, export_samples, extract_skills, filter_knn, learn_source, learn_target, train_dann
from stages._common import Stage, compose

pytestmark = pytest.mark.slow

TINY = ["profile=smoke", "profile.n_seeds=1", "profile.n_episodes=16", "dann.n_steps=60", "dann.eval_every=20",
        "agents.gsl.n_random_episodes=4", "agents.datlan_mf.n_random_episodes=4",
        "agents.datlan_tf.n_random_episodes=4", "agents.datlan_mf.gestation_episodes=2",
        "agents.datlan_tf.gestation_episodes=2", "profile.env_overrides.fourroom.max_steps=200",
        "profile.env_overrides.fourroom.explore_max_steps=200"]

CHAIN = [
    *((explore, ("agents.gsl",), f"env={e}") for e in ("env1", "env2", "env4")),
    *((extract_skills, ("agents.gsl",), f"env={e}") for e in ("env1", "env2")),
    *((learn_source, ("agents.gsl", "agents.datlan_mf"), f"env={e}") for e in ("env1", "env2")),
    (export_samples, ("agents",), "scenario=M1"),
    (train_dann, ("dann",), "scenario=M1"),
    (filter_knn, ("knn",), "scenario=M1"),
    (learn_target, ("agents", "dann", "knn"), "scenario=M1"),
]


def _stage(module, reads, choice) -> Stage:
    name = module.__name__.rsplit(".", 1)[1]
    return Stage(name=name, cfg=compose([choice, *TINY], reads=reads), log=logging.getLogger(f"stages.{name}"))


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    root = tmp_path_factory.mktemp("multi")
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(root)
        for module, reads, choice in CHAIN:
            module.run(_stage(module, reads, choice))
    return root


def test_export_samples_pools_the_sources(chain, monkeypatch):
    from datlan.agents.pooled import region_offsets
    from datlan.io import read_frame, read_metadata
    from stages._upstream import read_knowledge

    monkeypatch.chdir(chain)
    stage = _stage(export_samples, ("agents",), "scenario=M1")
    seed = stage.seeds[0]
    env1, env2 = (read_knowledge(stage, name, seed) for name in ("env1", "env2"))
    path = chain / "data/samples/M1/samples.parquet"
    rows = read_frame(path, "samples")
    source = rows[rows["domain"] == "source"].sort_values("index")
    assert source["env"].tolist() == ["env1"] * len(env1.labels) + ["env2"] * len(env2.labels)
    assert source["label"].tolist() == [*env1.labels.tolist(), *(env2.labels + env1.n_regions).tolist()]
    assert np.array_equal(np.stack(source["x"]), np.concatenate([env1.samples.x, env2.samples.x]))
    pooled = read_metadata(path)["pooled_sources"][str(seed)]
    assert [p["env"] for p in pooled] == ["env1", "env2"]
    assert [p["first_skill"] for p in pooled] == region_offsets([env1, env2]).tolist()
    assert [p["first_sample"] for p in pooled] == [0, len(env1.labels)]


def test_a_single_source_scenario_records_no_pooling(chain, monkeypatch):
    from datlan.io import read_metadata

    monkeypatch.chdir(chain)
    stage = _stage(export_samples, ("agents",), "scenario=E24")
    export_samples.run(stage)
    assert "pooled_sources" not in read_metadata(chain / "data/samples/E24/samples.parquet")


def test_the_multi_source_chain_is_the_library_path(chain, monkeypatch):
    """learn_target's DATL_AN-MF on M1 is DatlanAgent.learn on the pooled knowledge, training its
    own DANN with the scenario's phase generators (the same curve and arrays, bit for bit)."""
    from datlan.agents.datlan import DatlanAgent
    from datlan.agents.pooled import pool_knowledge
    from datlan.agents.runner import PhaseRngs
    from datlan.envs import make_env
    from datlan.io import load_model, read_frame
    from stages._upstream import read_knowledge

    monkeypatch.chdir(chain)
    stage = _stage(learn_target, ("agents", "dann", "knn"), "scenario=M1")
    cfg, scenario, seed = stage.cfg, stage.scenario, stage.seeds[0]
    knowledge = pool_knowledge([read_knowledge(stage, s.name, seed) for s in scenario.sources])
    target = make_env(scenario.target)
    agent = DatlanAgent(cfg.agents.datlan_mf, knowledge, cfg.dann, cfg.knn, name="datlan_mf")
    curve = agent.learn(target, cfg.profile.n_episodes, PhaseRngs.of(seed, "datlan_mf", target.name, scenario.name))
    rows = read_frame(chain / "data/target/M1/curves.parquet", "learning_curves")
    assert set(rows["agent"]) == {"datlan_mf"}  # M1's transfer agents: MF only
    rows = rows[rows["seed"] == seed].sort_values("episode")
    assert rows["return"].to_numpy().tobytes() == curve.returns.tobytes()
    assert rows["interactions"].to_numpy().tobytes() == curve.interactions.tobytes()
    tensors, _ = load_model(chain / f"data/target/M1/datlan_mf_seed_{seed}.safetensors")
    for key, value in agent.arrays().items():
        assert tensors[key].numpy().tobytes() == np.ascontiguousarray(value).tobytes(), key
    assert tensors["transfer.fitness"].shape == (knowledge.n_regions,)
