"""``make ablations``: run the beyond pipeline (beyond/dvc.yaml) on a profile, with a summary.

    python -m stages.ablations                      # the profile params.yaml names
    python -m stages.ablations --profile smoke      # another profile (rewrites params.yaml's line)
    python -m stages.ablations --workers 1          # worker processes per stage (DATLAN_WORKERS)
    python -m stages.ablations --with-main          # let dvc run the main stages whose outputs are missing
    python -m stages.ablations knn_off--filter_knn --force   # extra arguments go to dvc repro

The sibling of ``make repro`` (stages/repro.py) for the second pipeline (docs/ablations.md). Before
``dvc repro beyond/dvc.yaml`` it checks that beyond/dvc.yaml is what conf/beyond/ablations.yaml
makes (``python -m stages.beyond --check``), that every variant's overrides compose against
conf/ for every scenario they run, and that the main DAG's outputs the beyond stages read exist:
without them DVC would first run the main DAG (about half an hour at the paper profile), so it
stops and says to run ``make repro`` first, unless ``--with-main`` says that is meant. The
profile is set as ``make repro`` sets it (``set_profile``, params.yaml's mirror regenerated). It
prints the plan (each variant and what it reruns), passes DVC's progress through (one
``Running stage`` line per stage) and ends with the wall time and where the report is.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import subprocess
import sys
import time
from pathlib import Path

from datlan.config import ConfigError
from stages._common import INTERRUPTED, QUIET_INTERRUPT, available, compose, current_profile

__all__ = ["check_variants", "missing_main_outputs", "main"]

log = logging.getLogger("stages.ablations")


def stage_compositions(root: Path | None = None) -> list[tuple[str, list[str]]]:
    """``(stage, overrides)``: what each stage of beyond/dvc.yaml composes for its first item,
    read from its command (the item, then its overrides; ``profile`` and ``hydra`` ones left out)."""
    import shlex

    from stages.beyond import ROOT, pipeline

    out = []
    for name, st in pipeline(root or ROOT).items():
        args = shlex.split(st["cmd"])[3:]  # after `python -m stages.NAME`
        item = [a.split(",")[0] for a in args if a.startswith(("scenario=", "env="))]
        rest = [a for a in args if a != "-m" and not a.startswith(("scenario=", "env=", "profile=", "hydra"))]
        out.append((name, [*item, *rest]))
    return out


def check_variants(profile: str, root: Path | None = None) -> None:
    """Compose what every stage of beyond/dvc.yaml runs, for its first item, under ``profile``: an
    unknown key or a bad value stops here, naming the stage and the key, before any stage runs
    (each item's own config is validated by the stage itself, at its start)."""
    for stage, overrides in stage_compositions(root):
        try:
            compose([*overrides, f"profile={profile}"])
        except ConfigError as err:
            raise SystemExit(f"Error: stage {stage} of beyond/dvc.yaml (conf/beyond/ablations.yaml): {err}") from None


def missing_main_outputs(root: Path | None = None) -> list[str]:
    """The main DAG's folders (``${paths.X}``) that beyond/dvc.yaml's stages read and that do not
    exist, with the main stage that makes each (read from beyond/dvc.yaml, checked up to date first)."""
    import yaml

    from stages.beyond import BEYOND_DVC, ROOT, _main_paths, _out, main_pipeline

    root = root or ROOT
    paths = _main_paths(root)
    makers = {_out(n, s): n for n, s in main_pipeline(root)["stages"].items()
              if any(isinstance(o, str) for o in s.get("outs", []))}
    generated = yaml.safe_load((root / BEYOND_DVC).read_text(encoding="utf-8"))["stages"]
    wanted = sorted({d[len("${paths."):-1] for st in generated.values() for d in st.get("deps", [])
                     if d.startswith("${paths.")})
    return [f"{paths[k]} (stage {makers.get(k, '?')})" for k in wanted if not (root / paths[k]).is_dir()]


def main(argv: list[str] | None = None) -> int:
    from stages import beyond
    from stages.repro import WORKERS_VARIABLE, check_configs, set_profile

    parser = argparse.ArgumentParser(prog="python -m stages.ablations", description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default=None,
                        help="a conf/profile/ name (default: the one params.yaml names; another one rewrites it)")
    parser.add_argument("--workers", type=int, default=None, help=f"worker processes per stage (sets {WORKERS_VARIABLE})")
    parser.add_argument("--with-main", action="store_true",
                        help="run the main DAG's stages first when their outputs are missing (dvc does it)")
    args, dvc_args = parser.parse_known_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    start = time.perf_counter()
    named = current_profile()
    profile = args.profile or named
    if profile is None or profile not in available("profile"):
        raise SystemExit(f"profile {profile!r} is not defined; choose one of {', '.join(available('profile'))} "
                         "(conf/profile/), with --profile NAME (make ablations PROFILE=NAME)")
    if args.workers is not None and args.workers < 1:
        raise SystemExit(f"--workers must be >= 1, got {args.workers}")
    try:
        stale = beyond.check()
    except beyond.PlanError as err:
        raise SystemExit(f"Error: {err}") from None
    if stale:
        raise SystemExit(f"{beyond.BEYOND_DVC} is out of date with {beyond.ABLATIONS}: "
                         f"{'; '.join(stale)}. Run python -m stages.beyond --write (and commit it)")
    check_configs(profile)
    check_variants(profile)
    missing = missing_main_outputs()
    if missing and not args.with_main:
        raise SystemExit("the main DAG's outputs that the beyond pipeline reads are missing: " + ", ".join(missing)
                         + ". Run `make repro` first (or `make ablations WITH_MAIN=1` to let dvc run them too)")
    if set_profile(profile):
        log.info("params.yaml: profile %s (was %s); the main DAG's dvc.lock and reports/ will differ from the "
                 "committed ones too, since dvc reruns the main stages the beyond ones need", profile, named)
    from stages.params import regenerate

    for line in regenerate(profile, Path("params.yaml")):
        log.info("%s", line)
    log.info("make ablations: profile %s; %s", profile, f"{len(beyond.pipeline())} stages in {beyond.BEYOND_DVC}")
    for line in beyond.describe():
        log.info("  %s", line)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    env[QUIET_INTERRUPT] = "1"
    if args.workers is not None:
        env[WORKERS_VARIABLE] = str(args.workers)
    child = subprocess.Popen([sys.executable, "-m", "dvc", "repro", str(beyond.BEYOND_DVC), *dvc_args], env=env)
    try:
        code = child.wait()
    except KeyboardInterrupt:
        with contextlib.suppress(KeyboardInterrupt):
            child.wait()
        print(INTERRUPTED.replace("dvc repro", "make ablations"), file=sys.stderr)
        return 130
    wall = time.perf_counter() - start
    page = Path("reports/beyond/README.md")
    with contextlib.suppress(OSError, ValueError):
        import yaml

        page = Path((yaml.safe_load(beyond.REPORT_CONF.read_text()) or {})["paths"]["output"]) / "README.md"
    log.info("make ablations: profile %s, dvc repro %s exited with %d; wall time %.0f s (%s)", profile,
             beyond.BEYOND_DVC, code, wall, f"{int(wall // 60)} min {wall % 60:.0f} s")
    if page.is_file():
        log.info("report: %s", page.resolve())
    return code


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print(INTERRUPTED.replace("dvc repro", "make ablations"), file=sys.stderr)
        sys.exit(130)
