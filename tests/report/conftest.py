"""A small synthetic run (all seven scenarios, every agent, 3 seeds) and the real conf/ files."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from datlan.config import validate
from datlan.metrics import STEPS, VICTORY, MetricsConfig, SuccessTarget, per_seed_metrics
from datlan.plots import RegionMap, RegionScatter
from datlan.report import EmbeddingInput, MethodScenario, ReportConfig
from datlan.rng import make_rng

CONF = Path(__file__).resolve().parents[2] / "conf"
N_SEEDS, N_EPISODES = 3, 300
# Learning speed (episodes to 1/e of the gap) per agent: the transferring agents learn fastest.
TAU = {"datlan_mf": 8.0, "datlan_tf": 10.0, "gsl": 20.0, "scl": 25.0, "sarsa": 40.0}
FOURROOM, COMBAT = ("S1", "S2", "S3", "S4"), ("S5", "S6", "S7")
# Four Room: every agent ends near 80 steps, within 3x of an optimal mean path of 40 (greedy: 30),
# so every run learned. Combat: episodes after the first 20 are victories, except SARSA's in S7
# (so S7's SARSA never learned).
TARGETS = {
    **{f"{s}-target": SuccessTarget(STEPS, optimal_steps=40.0, optimal_eval_steps=30.0) for s in FOURROOM},
    **{f"{s}-target": SuccessTarget(VICTORY) for s in COMBAT},
}


def load_conf() -> dict:
    """The ``metrics`` and ``report`` groups exactly as the stages compose them."""
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(overrides=["+report=default", "+metrics=default"])
    return OmegaConf.to_container(cfg, resolve=True)


@pytest.fixture(scope="session")
def conf() -> dict:
    return load_conf()


@pytest.fixture(scope="session")
def report_config(conf) -> ReportConfig:
    return ReportConfig.from_mapping(conf["report"])


@pytest.fixture(scope="session")
def metrics_config(conf) -> MetricsConfig:
    return validate(MetricsConfig, conf["metrics"], "metrics")


def synthetic_run() -> tuple[pd.DataFrame, pd.DataFrame]:
    """Exponential learning curves with noise; exploration (episodes 1-10) random for skill agents."""
    curves, evaluation = [], []
    for scenario in FOURROOM + COMBAT:
        agents = ["sarsa", "gsl", "datlan_mf", "datlan_tf"] + (["scl"] if scenario in COMBAT else [])
        final_steps, first_steps = (80.0, 3000.0) if scenario in FOURROOM else (20.0, 200.0)
        for agent in agents:
            for seed in range(N_SEEDS):
                rng = make_rng(seed, "synthetic", scenario, agent)
                k = np.arange(N_EPISODES, dtype=np.float64)
                steps = final_steps + (first_steps - final_steps) * np.exp(-k / TAU[agent])
                steps = np.round(steps * rng.uniform(0.95, 1.05, N_EPISODES))  # (E,)
                returns = 1000.0 - steps if scenario in FOURROOM else 80.0 + 130.0 - steps
                queries = 500 if agent.startswith("datlan") else 0
                interactions = queries + np.cumsum(steps)
                won = (scenario in COMBAT) and not (scenario == "S7" and agent == "sarsa")
                for e in range(N_EPISODES):
                    curves.append((scenario, f"{scenario}-target", agent, seed, e, returns[e], int(steps[e]),
                                   int(interactions[e]), bool(won and e >= 20)))
                for start in range(4):
                    greedy_steps = final_steps * (1.0 + TAU[agent] / 400.0) + start
                    ret = 1000.0 - greedy_steps if scenario in FOURROOM else 210.0 - greedy_steps
                    evaluation.append((scenario, f"{scenario}-target", agent, seed, start, ret, int(greedy_steps)))
    curves_frame = pd.DataFrame(curves, columns=["scenario", "env", "agent", "seed", "episode", "return", "steps",
                                                 "interactions", "success"])
    evaluation_columns = ["scenario", "env", "agent", "seed", "start", "return", "steps"]
    evaluation_frame = pd.DataFrame(evaluation, columns=evaluation_columns)
    return curves_frame, evaluation_frame


@pytest.fixture(scope="session")
def run(metrics_config):
    curves, evaluation = synthetic_run()
    return curves, per_seed_metrics(curves, evaluation, metrics_config, TARGETS)


def synthetic_method() -> list[MethodScenario]:
    """Region maps of a 7x7 four-room grid and a combat scatter, a random embedding."""
    rng = make_rng(0, "synthetic", "method")
    walls = np.zeros((7, 7), dtype=bool)
    walls[3, :] = True
    walls[:, 3] = True
    walls[3, 1] = walls[1, 3] = walls[5, 3] = walls[3, 5] = False  # four doorways
    cells = np.argwhere(~walls)
    rooms = (cells[:, 0] > 3).astype(int) * 2 + (cells[:, 1] > 3).astype(int)  # (N,)
    features = np.concatenate([rng.normal(size=(40, 6)) + 3 * np.eye(6)[rng.integers(0, 4, 40)] for _ in range(2)])
    embedding = EmbeddingInput(features=features, domain=np.repeat([0, 1], 40), skill=rng.integers(0, 4, 80))
    grid = [RegionMap("source env1", walls, cells, rooms, goal=(6, 6)), RegionMap("target env2", walls, cells, rooms)]
    points = RegionScatter("target game2", rng.uniform(0, 13, (50, 2)), rng.integers(0, 3, 50))
    return [MethodScenario("S1", grid, embedding, seed=0), MethodScenario("S5", [points], None)]


@pytest.fixture(scope="session")
def method() -> list[MethodScenario]:
    return synthetic_method()
