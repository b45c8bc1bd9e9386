"""The experiment grid, item by item of every stage: CPU and wall time of each, and a slice.

    python -m bench.grid --profile paper profile.n_seeds=1     # every stage instance, one paper seed
    python -m bench.grid --slice S1,S5 --profile paper          # the S1 and S5 chains, projected to the grid
    python -m bench.grid --only S5 --profile medium workers.n_workers=1   # one chain, no projection

Runs each item of each dvc.yaml stage (``python -m stages.NAME env=... profile=...``: one job of
the stage's multirun, in its own process; ``explore@env1`` below) one after the other, in DAG order, in a copy of the tracked files in a temporary folder
(``--dir`` to choose it; never the working tree, whose data/ is shared), and prints one line
per instance: wall seconds and CPU seconds (user + system of the stage process and every
worker process it waited for, from ``getrusage(RUSAGE_CHILDREN)``). CPU time depends much less
than wall time on what else runs on the machine.

With ``--slice``, only the instances the named scenarios need run at ``--profile``. The whole
grid is then projected from them, per stage and world family: every instance of the grid is
first run at the small ``--reference`` profile, and an instance's cost at ``--profile`` is its
reference cost times the ratio (slice cost at ``--profile``) / (slice cost at the reference)
of the slice instances of the same stage and family (``learn_target@S3`` scales like
``learn_target@S1``), taken per seed, so that an instance whose world set caps its seeds
(``profile.max_seeds``: the large Four Room set) is projected at its own seed count. The grid's wall time is projected as its projected CPU time times the
slice's measured wall / CPU ratio (which carries the parallel workers' speedup and the load).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

__all__ = ["Instance", "Timing", "instances", "run_instance", "project", "main"]

ROOT = Path(__file__).resolve().parents[1]


@dataclasses.dataclass(frozen=True)
class Instance:
    """One item of a dvc.yaml stage, labelled ``stage@key``, with its Hydra choice and world family."""

    stage: str
    key: str | None
    choice: str | None
    family: str

    @property
    def name(self) -> str:
        return self.stage if self.key is None else f"{self.stage}@{self.key}"


@dataclasses.dataclass(frozen=True)
class Timing:
    """One instance's wall and CPU seconds, and the root seeds it ran (the profile's, capped
    for its world set: ``profile.max_seeds``)."""

    instance: Instance
    wall: float
    cpu: float
    seeds: int = 1


def _items(root: Path) -> dict[str, list[str]]:
    """dvc.yaml's ``items``: the environments and scenarios each phase runs over."""
    dvc = yaml.safe_load((root / "dvc.yaml").read_text())
    items = next(entry["items"] for entry in dvc["vars"] if isinstance(entry, dict) and "items" in entry)
    return {group: text.split(",") for group, text in items.items()}


def _family(env) -> str:
    return type(env).__name__.removesuffix("Config").lower()


def instances(root: Path, scenarios: list[str] | None = None) -> list[Instance]:
    """The items of every dvc.yaml stage, in DAG order; with ``scenarios``, only those they need."""
    from stages._common import compose

    v = _items(root)
    unknown = sorted(set(scenarios or ()) - set(v["scenarios"]))
    if unknown:
        raise SystemExit(f"no scenario {unknown} in dvc.yaml; choose from {', '.join(v['scenarios'])}")
    chosen = {k: compose([f"scenario={k}"], reads=()).scenario for k in v["scenarios"]
              if scenarios is None or k in scenarios}
    family = {e.name: _family(e) for s in chosen.values() for e in (s.source, s.target)}
    sources = {s.source.name for s in chosen.values()}
    targets = {s.target.name for s in chosen.values()}
    out: list[Instance] = []
    for stage in ("explore", "extract_skills"):
        out += [Instance(stage, e, f"env={e}", family[e]) for e in v["envs"] if e in family]
    out += [Instance("learn_source", e, f"env={e}", family[e]) for e in v["sources"] if e in sources]
    for stage in ("export_samples", "train_dann", "filter_knn"):
        out += [Instance(stage, k, f"scenario={k}", family[s.source.name]) for k, s in chosen.items()]
    out += [Instance("learn_baselines", e, f"env={e}", family[e]) for e in v["targets"] if e in targets]
    for stage in ("learn_target", "compute_metrics"):
        out += [Instance(stage, k, f"scenario={k}", family[s.source.name]) for k, s in chosen.items()]
    if scenarios is None:
        out.append(Instance("report", None, None, "all"))
    return out


def n_seeds(inst: Instance, profile: str, overrides: list[str] = ()) -> int:
    """The root seeds ``inst`` runs at ``profile``: its world set's cap (``profile.max_seeds``),
    as :attr:`stages._common.Stage.seeds` counts them; the report reads every seed."""
    from stages._common import compose

    cfg = compose([*([inst.choice] if inst.choice else []), f"profile={profile}", *overrides], reads=())
    world = cfg.env or (cfg.scenario.source if cfg.scenario is not None else None)
    return len(cfg.profile.seeds if world is None else cfg.profile.seeds_in(world.world_set))


def run_instance(root: Path, inst: Instance, profile: str, overrides: list[str]) -> Timing:
    """Run one stage instance in ``root``; fail with its output if it fails."""
    from stages.repro import set_profile

    set_profile(profile, root / "params.yaml")  # as DVC would: a stage refuses another profile than params.yaml's
    args = [sys.executable, "-m", f"stages.{inst.stage}", *([inst.choice] if inst.choice else []),
            f"profile={profile}", *overrides]
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    env.pop("PYTHONPATH", None)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(args, cwd=root, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(args[1:])} failed ({done.returncode}):\n{done.stderr[-4000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return Timing(inst, wall, cpu, n_seeds(inst, profile, overrides))


def project(reference: list[Timing], slice_small: list[Timing], slice_big: list[Timing],
            big_seeds: dict[str, int] | None = None) -> dict[str, float]:
    """Projected CPU seconds of every grid instance at the big profile (see the module docstring).

    ``reference``: every grid instance at the small profile; ``slice_small`` and ``slice_big``:
    the slice's instances at the small and the big profile; ``big_seeds``: the seeds each
    instance runs at the big profile (default: as many as at the small one).

    The ratio is taken per seed: a seed's cost at the big profile over its cost at the small
    one, per stage and world family. An instance whose world set caps its seeds (the large Four
    Room set runs 5 of the paper's 30) is projected at its own seed count, not the slice's.
    """
    def per_seed(timings):
        kinds: dict[tuple[str, str], list[float]] = {}
        for t in timings:
            cpu_seeds = kinds.setdefault((t.instance.stage, t.instance.family), [0.0, 0])
            cpu_seeds[0] += t.cpu
            cpu_seeds[1] += t.seeds
        return {kind: cpu / seeds for kind, (cpu, seeds) in kinds.items()}

    small, big = per_seed(slice_small), per_seed(slice_big)
    projected = {}
    for t in reference:
        kind = (t.instance.stage, t.instance.family)
        seeds = (big_seeds or {}).get(t.instance.name, t.seeds)
        if kind in small and small[kind] > 0:
            projected[t.instance.name] = t.cpu / t.seeds * seeds * big[kind] / small[kind]
        else:  # report: it reads every scenario, and runs once; its cost barely grows with the profile
            projected[t.instance.name] = t.cpu
    return projected


def _copy(dest: Path) -> None:
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    for name in filter(None, listed.decode().split("\0")):
        if (ROOT / name).is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)


def _run_all(root: Path, todo: list[Instance], profile: str, overrides: list[str], label: str) -> list[Timing]:
    timings = []
    for inst in todo:
        t = run_instance(root, inst, profile, overrides)
        timings.append(t)
        print(f"{label:<10} {inst.name:<26} wall {t.wall:8.1f} s  cpu {t.cpu:8.1f} s", flush=True)
    return timings


def _summary(timings: list[Timing], label: str) -> None:
    stages: dict[str, list[float]] = {}
    for t in timings:
        s = stages.setdefault(t.instance.stage, [0.0, 0.0, 0])
        s[0] += t.wall
        s[1] += t.cpu
        s[2] += 1
    total_cpu = sum(t.cpu for t in timings) or 1.0
    print(f"{label}: per stage (instances, wall s, cpu s, share of cpu)")
    for stage, (wall, cpu, n) in stages.items():
        print(f"  {stage:<16} {n:3d} {wall:9.1f} {cpu:9.1f} {100 * cpu / total_cpu:5.1f}%")
    print(f"  {'total':<16} {len(timings):3d} {sum(t.wall for t in timings):9.1f} {sum(t.cpu for t in timings):9.1f}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.grid", description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default="paper", help="the profile to time (default: %(default)s)")
    parser.add_argument("--slice", default=None, help="comma-separated scenarios: time their chains, project the grid")
    parser.add_argument("--only", default=None, help="comma-separated scenarios: time their chains, no projection")
    parser.add_argument("--start", default=None, help="with --only: begin at this stage (its upstream is in --dir)")
    parser.add_argument("--reference", default="smoke", help="small profile of the projection (default: %(default)s)")
    parser.add_argument("--dir", type=Path, default=None, help="work here (a copy is made into it if it is empty)")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides for every stage (profile.n_seeds=1)")
    args = parser.parse_args(argv)
    root = args.dir or Path(tempfile.mkdtemp(prefix="datlan_grid_"))
    if args.dir is None or not (root / "dvc.yaml").exists():
        root.mkdir(parents=True, exist_ok=True)
        _copy(root)
    print(f"# bench.grid in {root}; {os.cpu_count()} cores; load {os.getloadavg()[0]:.1f}", flush=True)
    if args.slice is None:
        todo = instances(root, args.only.split(",") if args.only else None)
        if args.start:
            order = [i.stage for i in todo]
            if args.start not in order:
                raise SystemExit(f"--start {args.start}: no such stage; choose from {', '.join(dict.fromkeys(order))}")
            todo = todo[order.index(args.start):]
        _summary(_run_all(root, todo, args.profile, args.overrides, args.profile), args.profile)
        return
    chosen = args.slice.split(",")
    start_wall, start_cpu = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    reference = _run_all(root, instances(root), args.reference, args.overrides, args.reference)
    slice_small = [t for t in reference if t.instance in instances(root, chosen)]
    ref_wall, ref_cpu = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    slice_big = _run_all(root, instances(root, chosen), args.profile, args.overrides, args.profile)
    end_wall, end_cpu = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = lambda a, b: (b.ru_utime - a.ru_utime) + (b.ru_stime - a.ru_stime)  # noqa: E731
    _summary(slice_big, f"slice {args.slice} at {args.profile}")
    wall_big, cpu_big = end_wall - ref_wall, cpu(ref_cpu, end_cpu)
    big_seeds = {t.instance.name: n_seeds(t.instance, args.profile, args.overrides) for t in reference}
    projected = project(reference, slice_small, slice_big, big_seeds)
    grid_cpu = sum(projected.values())
    grid_wall = grid_cpu * wall_big / cpu_big
    print(f"reference grid at {args.reference}: wall {ref_wall - start_wall:.0f} s, cpu {cpu(start_cpu, ref_cpu):.0f} s")
    print(f"slice {args.slice} at {args.profile}: wall {wall_big:.0f} s, cpu {cpu_big:.0f} s "
          f"(cpu / wall {cpu_big / wall_big:.2f})")
    print(f"projected grid at {args.profile}: cpu {grid_cpu:.0f} s, wall {grid_wall:.0f} s ({grid_wall / 60:.1f} min)"
          f" = cpu x the slice's wall / cpu; per stage and family, instance cpu = reference cpu x slice ratio")


if __name__ == "__main__":
    main()
