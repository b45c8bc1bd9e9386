"""The representability table of the Four Room worlds (docs/worlds.md, "Choosing the layouts").

    python -m stages.worlds                      # every world of conf/worlds.yaml, 30 seeds
    python -m stages.worlds env1 env2 --seeds 5  # some worlds, fewer region seeds

Not a pipeline stage: a thin script that prints, for every world, the free cells, the rooms,
the optimal mean path (breadth-first, from every start state; turns count in env5), the
greedy reach of the least-squares fit of Q* on the learner's Fourier basis
(:func:`datlan.envs.planning.fit_reach`, with conf/agent/sarsa.yaml's order, basis and gamma),
and how often GSL's random episodes give one region per room (NMI of the regions against
:func:`datlan.envs.rooms.room_labels`, with conf/agent/gsl.yaml and the world's own exploration
cap, computed exactly as extract_skills does). The criteria come from conf/worlds.yaml.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np
from omegaconf import OmegaConf

from datlan.agents.gsl import GSL
from datlan.envs import make_env
from datlan.envs.planning import fit_reach, optimal_mean_steps, shortest_steps
from datlan.envs.rooms import n_rooms, region_room_nmi, room_labels
from datlan.rng import make_rng
from stages._common import CONF_DIR, EXPLORER, compose

__all__ = ["criteria", "world_config", "region_scores", "WorldRow", "world_row", "main"]

#: The profile whose env_overrides are empty, so every world keeps its own caps (conf/profile/paper.yaml).
_OWN_VALUES = "profile=paper"


def criteria() -> dict:
    """conf/worlds.yaml as a plain mapping."""
    return OmegaConf.to_container(OmegaConf.load(CONF_DIR / "worlds.yaml"))


def world_config(name: str):
    """The validated config of world ``name`` (its own values) with the SARSA and GSL agents."""
    return compose([f"env={name}", _OWN_VALUES], reads=("env", "agents.sarsa", "agents.gsl"))


def region_scores(name: str, seeds) -> np.ndarray:
    """(NMI, number of regions) of GSL's regions for each seed: (len(seeds), 2).

    GSL learns its first ``n_random_episodes`` with ``make_rng(seed, EXPLORER, env)``, as
    extract_skills' ``build_skills``; the graph nodes are mapped back to cells and compared with
    the rooms (doorway cells left out).
    """
    cfg = world_config(name)
    env = make_env(cfg.env)
    rooms = room_labels(env.layout)
    low, span = env.state_low[env.feature_mask], (env.state_high - env.state_low)[env.feature_mask]
    out = []
    for seed in seeds:
        agent = GSL(cfg.agents.gsl)
        agent.learn(env, cfg.agents.gsl.n_random_episodes, make_rng(seed, EXPLORER, env.name))
        states = np.rint(agent.graph_.nodes * span + low)
        out.append((region_room_nmi(rooms, states, agent.regions_.labels), agent.regions_.n_regions))
    return np.array(out, dtype=np.float64).reshape(-1, 2)


@dataclasses.dataclass(frozen=True)
class WorldRow:
    """One row of the representability table."""

    name: str
    grid: str
    oriented: bool
    free_cells: int
    start_states: int
    rooms: int
    optimal_mean: float
    optimal_max: int
    reach: float
    reach_steps: float
    greedy_optimal: float
    rmse: float
    region_success: float
    region_nmi_median: float
    four_regions: float


def world_row(name: str, seeds, min_nmi: float) -> WorldRow:
    """Every figure of the table for world ``name``."""
    cfg = world_config(name)
    env = make_env(cfg.env)
    sarsa = cfg.agents.sarsa
    fit = fit_reach(env, sarsa.order, sarsa.gamma, kind=sarsa.basis)
    scores = region_scores(name, seeds)
    height, width = env.layout.shape
    return WorldRow(
        name=name, grid=f"{height}x{width}", oriented=bool(env.oriented),
        free_cells=int(len(env.layout.free_cells())), start_states=int(len(env.start_states)),
        rooms=n_rooms(env.layout), optimal_mean=optimal_mean_steps(env, env.start_states),
        optimal_max=int(shortest_steps(env).max()), reach=fit.reach, reach_steps=fit.mean_steps,
        greedy_optimal=fit.greedy_optimal, rmse=fit.rmse,
        region_success=float(np.mean(scores[:, 0] >= min_nmi)),
        region_nmi_median=float(np.median(scores[:, 0])), four_regions=float(np.mean(scores[:, 1] == 4)),
    )


def _table(rows, n_seeds: int, min_nmi: float) -> str:
    head = ("| world | grid | free cells | starts | rooms | optimal mean path | max | fit reach | "
            "its mean steps | greedy-optimal | RMSE | region NMI >= %g | median NMI | 4 regions |" % min_nmi)
    lines = [head, "|" + "---|" * head.count(" |")]
    for r in rows:
        lines.append(
            f"| `{r.name}`{' (oriented)' if r.oriented else ''} | {r.grid} | {r.free_cells} | {r.start_states} | "
            f"{r.rooms} | {r.optimal_mean:.2f} | {r.optimal_max} | {100 * r.reach:.1f}% | {r.reach_steps:.2f} | "
            f"{100 * r.greedy_optimal:.1f}% | {r.rmse:.2f} | {100 * r.region_success:.0f}% of {n_seeds} | "
            f"{r.region_nmi_median:.3f} | {100 * r.four_regions:.0f}% |")
    return "\n".join(lines)


def main(argv=None) -> int:
    crit = criteria()
    parser = argparse.ArgumentParser(prog="python -m stages.worlds", description=__doc__.splitlines()[0])
    parser.add_argument("worlds", nargs="*", default=crit["worlds"], help="conf/env names (default: conf/worlds.yaml)")
    parser.add_argument("--seeds", type=int, default=crit["region_seeds"], help="region-check seeds 0..N-1")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds must be >= 1, got {args.seeds}")
    rows = [world_row(name, range(args.seeds), crit["min_region_nmi"]) for name in args.worlds]
    print(_table(rows, args.seeds, crit["min_region_nmi"]))
    for r in rows:
        if r.name == crit["source"]:
            ok = r.reach >= crit["min_source_reach"] and r.region_success >= crit["min_region_success"]
            print(f"\nsource {r.name}: fit reach {100 * r.reach:.1f}% (>= {100 * crit['min_source_reach']:.0f}%), "
                  f"region NMI >= {crit['min_region_nmi']} in {100 * r.region_success:.0f}% of seeds "
                  f"(>= {100 * crit['min_region_success']:.0f}%): {'meets' if ok else 'FAILS'} the criteria")
    return 0


if __name__ == "__main__":
    sys.exit(main())
