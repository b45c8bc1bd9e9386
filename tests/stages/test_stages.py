"""Every per-scenario chain stage, in process, on a tiny combat scenario (S5, one seed).

Each stage runs twice and must write byte-identical files; a stage whose upstream artifact is
missing fails naming the file and the stage that makes it.
"""

from __future__ import annotations

import hashlib
import logging
from pathlib import Path

import pytest

from datlan.io import MissingArtifactError
from stages import (
    compute_metrics,
    explore,
    export_samples,
    extract_skills,
    filter_knn,
    learn_baselines,
    learn_source,
    learn_target,
    train_dann,
)
from stages._common import Stage, compose

pytestmark = pytest.mark.slow

TINY = ["profile=smoke", "profile.n_seeds=1", "profile.n_episodes=20", "dann.n_steps=60", "dann.eval_every=20",
        "agents.gsl.n_random_episodes=4", "agents.datlan_mf.n_random_episodes=4",
        "agents.datlan_tf.n_random_episodes=4", "agents.datlan_mf.gestation_episodes=2",
        "agents.datlan_tf.gestation_episodes=2", "+profile.env_overrides.combat.max_steps=60",
        "+profile.env_overrides.combat.explore_max_steps=60", "metrics.final_window=5"]

#: (module, reads, choice) in pipeline order for S5 = game1 -> game2.
CHAIN = [
    (explore, ("agents.gsl",), "env=game1"),
    (explore, ("agents.gsl",), "env=game2"),
    (extract_skills, ("agents.gsl",), "env=game1"),
    (extract_skills, ("agents.gsl",), "env=game2"),
    (learn_source, ("agents.gsl", "agents.datlan_mf"), "env=game1"),
    (export_samples, ("agents",), "scenario=S5"),
    (train_dann, ("dann",), "scenario=S5"),
    (filter_knn, ("knn",), "scenario=S5"),
    (learn_baselines, ("agents.sarsa", "agents.gsl", "agents.scl"), "env=game2"),
    (learn_target, ("agents", "dann", "knn"), "scenario=S5"),
    (compute_metrics, ("metrics",), "scenario=S5"),
]


def _stage(module, reads, choice) -> Stage:
    name = module.__name__.rsplit(".", 1)[1]
    return Stage(name=name, cfg=compose([choice, *TINY], reads=reads), log=logging.getLogger(f"stages.{name}"))


def _digests(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("stages")


@pytest.fixture(scope="module")
def ran() -> set[int]:
    """The positions in :data:`CHAIN` of the stages already run in ``workdir``."""
    return set()


def _run_upstream(upto: int, ran: set[int]) -> None:
    """Run, once each, the stages of :data:`CHAIN` before position ``upto`` not yet run (in the
    current folder): each test finds its upstream artifacts whichever tests were selected."""
    for i, (module, reads, choice) in enumerate(CHAIN[:upto]):
        if i not in ran:
            module.run(_stage(module, reads, choice))
            ran.add(i)


def test_a_stage_without_its_input_names_the_producer(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # its own folder: the chain's outputs in workdir may exist already
    with pytest.raises(MissingArtifactError, match=r"data/explore/game1/transitions.parquet.*'explore'"):
        extract_skills.run(_stage(extract_skills, ("agents.gsl",), "env=game1"))


@pytest.mark.parametrize(("module", "reads", "choice"), CHAIN, ids=[f"{m.__name__[7:]}:{c}" for m, _, c in CHAIN])
def test_stage_twice_gives_the_same_bytes(workdir, ran, monkeypatch, module, reads, choice):
    monkeypatch.chdir(workdir)
    position = CHAIN.index((module, reads, choice))
    _run_upstream(position, ran)
    module.run(_stage(module, reads, choice))
    ran.add(position)
    first = _digests(workdir / "data")
    module.run(_stage(module, reads, choice))
    assert _digests(workdir / "data") == first
    assert not [p for p in (workdir / "data").rglob("*.tmp")]


def test_the_stage_chain_is_the_library_path(workdir, ran, monkeypatch):
    """What the chain wrote (one phase per stage, each reading its upstream artifacts) is what
    the one-call library path learns with the same seed: GSL on the source (learn_source) and on
    the target (learn_baselines), DATL_AN-MF and -TF training their own DANN (learn_target)."""
    import numpy as np

    from datlan.agents.datlan import DatlanAgent
    from datlan.agents.gsl import GSL
    from datlan.agents.runner import PhaseRngs
    from datlan.envs import make_env
    from datlan.io import load_model, read_frame
    from stages._upstream import read_knowledge

    monkeypatch.chdir(workdir)
    _run_upstream(len(CHAIN), ran)  # nothing left to run after the whole file's chain
    stage = _stage(learn_target, ("agents", "dann", "knn"), "scenario=S5")
    cfg, scenario, seed = stage.cfg, stage.scenario, stage.seeds[0]
    n = cfg.profile.n_episodes

    def saved(path):
        tensors, _ = load_model(workdir / path)
        return {k: v.numpy() for k, v in tensors.items()}

    def same_curve(agent, env, curve, folder):
        rows = read_frame(workdir / folder / "curves.parquet", "learning_curves")
        rows = rows[(rows["agent"] == agent) & (rows["seed"] == seed)].sort_values("episode")
        assert rows["return"].to_numpy().tobytes() == curve.returns.tobytes(), (agent, env.name)
        assert rows["interactions"].to_numpy().tobytes() == curve.interactions.tobytes(), (agent, env.name)

    for env_cfg, folder, learned in ((scenario.source, "data/source/game1", "gsl"),
                                     (scenario.target, "data/baselines/game2", None)):
        env = make_env(env_cfg)
        agent = GSL(cfg.agents.gsl)
        curve = agent.learn(env, n, PhaseRngs.of(seed, "gsl", env.name))
        same_curve("gsl", env, curve, folder)
        if learned:
            arrays = saved(f"{folder}/gsl_seed_{seed}.safetensors")
            assert arrays.keys() == agent.arrays().keys()
            for key, value in agent.arrays().items():
                assert arrays[key].tobytes() == np.ascontiguousarray(value).tobytes(), key
    target = make_env(scenario.target)
    knowledge = read_knowledge(stage, scenario.source.name, seed)
    for name in ("datlan_mf", "datlan_tf"):
        agent = DatlanAgent(getattr(cfg.agents, name), knowledge, cfg.dann, cfg.knn, name=name)
        curve = agent.learn(target, n, PhaseRngs.of(seed, name, target.name, scenario.name))
        same_curve(name, target, curve, "data/target/S5")
        arrays = saved(f"data/target/S5/{name}_seed_{seed}.safetensors")
        for key, value in agent.arrays().items():
            assert arrays[key].tobytes() == np.ascontiguousarray(value).tobytes(), (name, key)
