"""The representability table of the Four Room worlds (docs/worlds.md, "Choosing the layouts").

    python -m stages.worlds                      # every world of conf/worlds.yaml, 30 seeds
    python -m stages.worlds env1 env2 --seeds 5  # some worlds, fewer region seeds
    python -m stages.worlds --search env3        # rank env3's candidates, show the choice

Not a pipeline stage: a thin script that prints, for every world, the free cells, the rooms,
the optimal mean path (breadth-first, from every start state; turns count in env5), the
greedy reach of the least-squares fit of Q* on the learner's Fourier basis
(:func:`datlan.envs.planning.fit_reach`, with conf/agent/sarsa.yaml's order, basis and gamma),
and how often GSL's random episodes give one region per room (NMI of the regions against
:func:`datlan.envs.rooms.room_labels`, with conf/agent/gsl.yaml and the world's own exploration
cap, computed exactly as extract_skills does). The criteria come from conf/worlds.yaml.

``--search TARGET`` re-runs the choice of one of env1-env5: it draws every candidate of the
family conf/worlds.yaml's ``search`` names, ranks them (fit reach first, then the tie-break of
docs/worlds.md), runs the region check down the ranking until a candidate passes both
criteria, and says whether that candidate is the layout in conf/env/TARGET.yaml.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import itertools
import sys

import numpy as np
from omegaconf import OmegaConf

from datlan.agents.gsl import GSL, build_skills
from datlan.agents.runner import PhaseRngs, explore
from datlan.envs import make_env
from datlan.envs.planning import fit_reach, optimal_mean_steps, shortest_steps
from datlan.envs.layout import parse_layout
from datlan.envs.rooms import DOORWAY, FourRoomPlan, n_rooms, region_room_nmi, room_labels
from stages._common import CONF_DIR, compose

__all__ = ["criteria", "world_config", "region_scores", "WorldRow", "world_row", "candidates", "search", "main"]

#: The profile whose env_overrides are empty, so every world keeps its own caps (conf/profile/paper.yaml).
_OWN_VALUES = "profile=paper"


def criteria() -> dict:
    """conf/worlds.yaml as a plain mapping."""
    return OmegaConf.to_container(OmegaConf.load(CONF_DIR / "worlds.yaml"))


@functools.lru_cache(maxsize=None)
def world_config(name: str):
    """The validated config of world ``name`` (its own values) with the SARSA and GSL agents
    (composed once per name: a search builds thousands of candidates of one world)."""
    return compose([f"env={name}", _OWN_VALUES], reads=("env", "agents.sarsa", "agents.gsl"))


def region_scores(name: str, seeds, env=None) -> np.ndarray:
    """(NMI, number of regions) of GSL's regions for each seed: (len(seeds), 2).

    GSL's first phases, as the explore and extract_skills stages run them: its random episodes
    with the explore generator, its skills with the skills generator
    (:class:`datlan.agents.runner.PhaseRngs`); the graph nodes are mapped back to cells and
    compared with the rooms (doorway cells left out). ``env``: a candidate world in place of
    ``name``'s own.
    """
    cfg = world_config(name)
    env = make_env(cfg.env) if env is None else env
    rooms = room_labels(env.layout)
    low, span = env.state_low[env.feature_mask], (env.state_high - env.state_low)[env.feature_mask]
    out = []
    for seed in seeds:
        rngs = PhaseRngs.of(seed, GSL.name, env.name)
        skills = build_skills(env, explore(env, cfg.agents.gsl.n_random_episodes, rngs.explore), cfg.agents.gsl,
                              rngs.skills)
        states = np.rint(skills.graph.nodes * span + low)
        out.append((region_room_nmi(rooms, states, skills.regions.labels), skills.regions.n_regions))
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


def _world(name: str, text: str):
    """World ``name``'s config (its own caps, its name, hence its generators) with layout ``text``."""
    return make_env(dataclasses.replace(world_config(name).env, layout=text))


def _four_rooms(text: str) -> bool:
    try:
        layout = parse_layout(text)
        labels = room_labels(layout)
    except ValueError:  # unreachable cells, or two rooms in one quadrant
        return False
    return n_rooms(layout) == 4 and int((labels == DOORWAY).sum()) == 4


def candidates(target: str, crit: dict) -> list[tuple[tuple, str, str]]:
    """Every candidate layout of ``target``'s family: ``(rank key, label, layout text)``, unsorted.

    The key sorts descending: fit reach first, then the tie-break of docs/worlds.md.
    """
    s = crit["search"]
    classic = FourRoomPlan(*s["classic"], goal=(0, 0))
    sarsa = world_config(target).agents.sarsa

    def fit(text):
        env = _world(target, text)
        return env, fit_reach(env, sarsa.order, sarsa.gamma, kind=sarsa.basis)

    out = []
    if target == "env1":
        rooms = room_labels(parse_layout(dataclasses.replace(classic, goal=(1, 1)).text()))
        for r, c in np.argwhere(rooms == s["goal_room"]).tolist():
            text = dataclasses.replace(classic, goal=(r, c)).text()
            env, f = fit(text)
            out.append(((f.reach, optimal_mean_steps(env, env.start_states)), f"goal ({r}, {c})", text))
        return out
    env1 = dataclasses.replace(classic, goal=tuple(make_env(world_config("env1").env).layout.goal))
    if target == "env2":
        p, move = env1, s["min_door_move"]
        low, high = min(p.west_row, p.east_row), max(p.west_row, p.east_row)
        for north, south, west, east in itertools.product(
                range(1, low), range(high + 1, p.height - 1), range(1, p.wall_col), range(p.wall_col + 1, p.width - 1)):
            shifts = (abs(north - p.north_door), abs(south - p.south_door), abs(west - p.west_door), abs(east - p.east_door))
            plan = dataclasses.replace(p, north_door=north, south_door=south, west_door=west, east_door=east)
            if min(shifts) < move or plan.goal in ((north, p.wall_col), (south, p.wall_col)) or not _four_rooms(plan.text()):
                continue
            _, f = fit(plan.text())
            out.append(((f.reach, sum(shifts)), f"doorways ({north}, {p.wall_col}) ({south}, {p.wall_col}) "
                        f"({p.west_row}, {west}) ({p.east_row}, {east})", plan.text()))
        return out
    if target == "env3":
        layout = parse_layout(env1.text())
        rooms = room_labels(layout)
        blocked = layout.walls | (rooms == DOORWAY)
        blocked[layout.goal] = True
        near = np.zeros_like(blocked)
        for dr, dc in itertools.product((-1, 0, 1), repeat=2):
            near |= np.roll(np.roll(blocked, dr, axis=0), dc, axis=1)
        per_room = []
        for k in range(4):
            cells = {tuple(c) for c in np.argwhere((rooms == k) & ~near).tolist()}
            shapes = [((0, 0), (0, 1)), ((0, 0), (1, 0))]
            if s["obstacle_cells"] != 2:
                raise ValueError(f"search.obstacle_cells must be 2 (dominoes), got {s['obstacle_cells']}")
            per_room.append([tuple((r + a, c + b) for a, b in shape) for r, c in sorted(cells) for shape in shapes
                             if all((r + a, c + b) in cells for a, b in shape)])
        for choice in itertools.product(*per_room):
            cells = [cell for obstacle in choice for cell in obstacle]
            text = env1.text(cells)
            env, f = fit(text)
            out.append(((f.reach, f.greedy_optimal, optimal_mean_steps(env, env.start_states), -f.rmse),
                        "obstacles " + " ".join(f"{a}-{b}" for a, b in choice), text))
        return out
    if target == "env4":
        for n in s["square_sizes"]:
            text = env1.rescaled(n, n).text()
            if _four_rooms(text):
                _, f = fit(text)
                out.append(((f.reach,), f"{n}x{n}", text))
        return out
    if target == "env5":
        lo, hi = s["side_range"]
        for h, w in itertools.product(range(lo, hi + 1), repeat=2):
            text = env1.rescaled(h, w).text()
            if h != w and _four_rooms(text):
                _, f = fit(text)
                out.append(((f.reach,), f"{h}x{w}", text))
        return out
    raise ValueError(f"--search takes env1, env2, env3, env4 or env5, got {target!r}")


def search(target: str, seeds, crit: dict) -> tuple[list, int | None]:
    """The ranked candidates of ``target`` and the index of the first that meets both criteria.

    Each row is ``(key, label, text, region success or None if not checked)``; the region check
    runs down the ranking only as far as the first candidate with reach >= the source's bar
    that passes it.
    """
    ranked = sorted(candidates(target, crit), key=lambda row: row[0], reverse=True)
    rows, chosen = [], None
    for key, label, text in ranked:
        success = None
        if chosen is None and key[0] >= crit["min_source_reach"]:
            scores = region_scores(target, seeds, env=_world(target, text))
            success = float(np.mean(scores[:, 0] >= crit["min_region_nmi"]))
            if success >= crit["min_region_success"]:
                chosen = len(rows)
        rows.append((key, label, text, success))
    return rows, chosen


def _print_search(target: str, seeds, crit: dict, shown: int = 10) -> None:
    rows, chosen = search(target, seeds, crit)
    print(f"{target}: {len(rows)} candidates, best first (key: fit reach, then the tie-break)")
    for i, (key, label, _, success) in enumerate(rows[:max(shown, (chosen or 0) + 1)]):
        region = "" if success is None else f"  region check {100 * success:.0f}% of {len(seeds)} seeds"
        print(f"{'*' if i == chosen else ' '} {label}: key {tuple(round(k, 4) for k in key)}{region}")
    if chosen is None:
        print("no candidate meets both criteria")
        return
    text = rows[chosen][2]
    print(text)
    same = parse_layout(text).walls.tolist() == make_env(world_config(target).env).layout.walls.tolist() and \
        parse_layout(text).goal == make_env(world_config(target).env).layout.goal
    print(f"the choice {'is' if same else 'is NOT'} the layout of conf/env/{target}.yaml")


def main(argv=None) -> int:
    crit = criteria()
    parser = argparse.ArgumentParser(prog="python -m stages.worlds", description=__doc__.splitlines()[0])
    parser.add_argument("worlds", nargs="*", default=crit["worlds"], help="conf/env names (default: conf/worlds.yaml)")
    parser.add_argument("--seeds", type=int, default=crit["region_seeds"], help="region-check seeds 0..N-1")
    parser.add_argument("--search", metavar="TARGET", help="rank the candidates of env1..env5 instead")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds must be >= 1, got {args.seeds}")
    if args.search:
        _print_search(args.search, range(args.seeds), crit)
        return 0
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
