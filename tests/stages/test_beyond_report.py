"""stages.beyond_report on hand-made runs in a temporary root (smoke profile): it reads the main grid's,
the variants' and the multi-source runs where the beyond pipeline writes them and writes reports/beyond."""

import hashlib
import json
import logging
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from datlan.io import write_table
from datlan.io.errors import MissingArtifactError
from datlan.metrics import STEPS, SuccessTarget, metrics_long, per_seed_metrics
from datlan.report.ablations import BeyondReportConfig, MultiSourceSpec, Variant
from stages import beyond_report
from stages._common import CURVES, EVALUATION, METRICS, OUTCOMES, Stage, compose

SMOKE = ("profile=smoke",)
KNN_OFF = Variant("knn_off", "KNN filter off", ("knn.rule=none",), "filter_knn")
TF = Variant("tf_fitness", "trajectory fitness", (), None)
CONFIG = BeyondReportConfig(groups={"Four Room": ("S1",), "Combat": ("S5",)},
                            multi_source=MultiSourceSpec("env4", ("M1",), ("S3", "E24"), in_main_grid=("S3",)),
                            main_agents={"tf_fitness": "datlan_tf"}, bootstrap_resamples=50, dpi=40,
                            panel_size=(3.0, 2.4))
LAYOUT = beyond_report.Layout("data/beyond", "multi")


def _tables(scenario: str, env: str, agents: dict[str, tuple[float, bool]], seeds, n_episodes: int):
    """Curves, outcomes and evaluation: agent -> (final steps, wins); steps fall from 300 to the final level."""
    curves, outcomes, evaluation = [], [], []
    for agent, (final, wins) in agents.items():
        for seed in seeds:
            k = np.arange(n_episodes, dtype=np.float64)
            steps = np.round(final + (300.0 - final) * np.exp(-k / 3.0) + (seed % 2))
            interactions = np.cumsum(steps).astype(np.int64)
            for e in range(n_episodes):
                curves.append((scenario, env, agent, seed, e + 1, 500.0 - steps[e], int(steps[e]), int(interactions[e])))
                outcomes.append((scenario, env, agent, seed, e + 1, bool(wins and e >= 5)))
            evaluation.append((scenario, env, agent, seed, 0, 500.0 - final, int(final)))
    keys = ["scenario", "env", "agent", "seed"]
    return (pd.DataFrame(curves, columns=[*keys, "episode", "return", "steps", "interactions"]),
            pd.DataFrame(outcomes, columns=[*keys, "episode", "success"]),
            pd.DataFrame(evaluation, columns=[*keys, "start", "return", "steps"]))


def _write_learning(folder: Path, tables) -> None:
    curves, outcomes, evaluation = tables
    write_table(folder / CURVES, curves, "learning_curves")
    write_table(folder / OUTCOMES, outcomes, "episode_outcomes")
    write_table(folder / EVALUATION, evaluation, "evaluation_episodes")


def _write_metrics(folder: Path, tables, target: SuccessTarget, cfg) -> None:
    curves, outcomes, evaluation = tables
    with_success = curves.merge(outcomes, on=["scenario", "env", "agent", "seed", "episode"])
    per_seed = per_seed_metrics(with_success, evaluation, cfg.metrics, {curves["env"].iloc[0]: target})
    write_table(folder / METRICS, metrics_long(per_seed), "metrics")
    write_table(folder / CURVES, curves, "learning_curves")


@pytest.fixture
def root(tmp_path, monkeypatch):
    """The runs of S1 (Four Room) and S5 (Combat) and of the multi-source scenarios, every seed of the profile."""
    monkeypatch.chdir(tmp_path)
    cfg = compose(list(SMOKE), reads=("metrics", "report"))
    seeds, n = cfg.profile.seeds, cfg.profile.n_episodes
    # full MF learns; knn_off never does in S1 (300 steps) and wins in S5; TF learns
    for scenario, env in (("S1", "env2"), ("S5", "game2")):
        _write_learning(tmp_path / "data/target" / scenario,
                        _tables(scenario, env, {"datlan_mf": (5.0, True), "datlan_tf": (6.0, True)}, seeds, n))
        off = 300.0 if scenario == "S1" else 5.0
        _write_learning(tmp_path / "data/beyond/knn_off/target" / scenario,
                        _tables(scenario, env, {"datlan_mf": (off, True)}, seeds, n))
    target = SuccessTarget(STEPS, optimal_steps=10.0, optimal_eval_steps=10.0)
    for scenario, folder, mf in (("M1", "data/beyond/multi/metrics", 5.0), ("E24", "data/beyond/multi/metrics", 8.0),
                                 ("S3", "data/metrics", 12.0)):
        agents = {"sarsa": (25.0, True), "gsl": (15.0, True), "datlan_mf": (mf, True)}
        _write_metrics(tmp_path / folder / scenario, _tables(scenario, "env4", agents, seeds, n), target, cfg)
    return tmp_path, cfg


def _stage(root: Path, cfg) -> Stage:
    return Stage(name="beyond_report", cfg=cfg, log=logging.getLogger("stages.beyond_report"), overrides=SMOKE,
                 repo=root)


def _digests(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_the_stage_writes_the_report(root):
    tmp, cfg = root
    beyond_report.run(_stage(tmp, cfg), (CONFIG, (KNN_OFF, TF), LAYOUT))
    out = tmp / "reports/beyond"
    assert set(_digests(out)) == {"README.md", "metrics.json", "figures/ablations.png", "tables/ablations.csv",
                                  "tables/ablations.md", "tables/multi_source.csv", "tables/multi_source.md"}
    headline = json.loads((out / "metrics.json").read_text())
    assert set(headline) == {"ablations", "multi_source", "multi_source_best_single", "provenance"}
    assert headline["ablations"]["knn_off"]["S1"]["learned_share"] == 0.0  # 300 steps: 30x the optimal path
    assert headline["ablations"]["knn_off"]["S5"]["learned_share"] == 1.0
    assert headline["ablations"]["tf_fitness"]["S1"]["learned_share"] == 1.0
    assert headline["multi_source_best_single"] == "E24"  # 8 steps against S3's 12
    table = pd.read_csv(out / "tables/ablations.csv")
    assert table[["scenario", "variant"]].values.tolist() == [["S1", "knn_off"], ["S1", "tf_fitness"],
                                                              ["S5", "knn_off"], ["S5", "tf_fitness"]]
    page = (out / "README.md").read_text()
    assert "Profile `smoke`" in page and "figures/ablations.png" in page
    assert "M1 (env1 + env2)" in page and "The best single source into env4 is E24 (env2)" in page
    before = _digests(out)
    beyond_report.run(_stage(tmp, cfg), (CONFIG, (KNN_OFF, TF), LAYOUT))
    assert _digests(out) == before  # same inputs, same bytes


def test_a_missing_variant_run_names_the_beyond_pipeline(root):
    tmp, cfg = root
    missing = Variant("no_gestation", "no gestation", (), "learn_target")
    with pytest.raises(MissingArtifactError, match=r"data/beyond/no_gestation/target/S1/curves.parquet.*beyond/dvc"):
        beyond_report.run(_stage(tmp, cfg), (CONFIG, (KNN_OFF, missing), LAYOUT))
    assert not (tmp / "reports/beyond").exists()


def test_the_committed_config_files_load():
    config, variants, layout = beyond_report.load_config()
    assert layout == beyond_report.Layout("data/beyond", "multi")
    names = [v.name for v in variants]
    assert "tf_fitness" in names and next(v for v in variants if v.name == "tf_fitness").first_phase is None
    assert all(v.first_phase is not None or v.name in config.main_agents for v in variants)
