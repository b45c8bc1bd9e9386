"""``make repro``: run ``dvc repro`` on a profile, check the configs first, end with a summary.

    python -m stages.repro                            # the profile params.yaml names (plain `make repro`)
    python -m stages.repro --profile smoke            # the whole DAG on the smoke profile
    python -m stages.repro --profile paper train_dann      # extra arguments go to dvc repro
    python -m stages.repro --workers 1                # one worker process per stage (DATLAN_WORKERS)

The profile is the ``profile`` parameter in ``params.yaml``; every stage's command carries it
(``profile=${profile}`` in dvc.yaml), so switching profiles reruns the DAG, and switching back
restores earlier results from DVC's run cache instead of recomputing them.

Without ``--profile``, or with the profile ``params.yaml`` already names, nothing is written:
a ``make repro`` of the committed profile leaves the git tree as it was (its outputs,
``dvc.lock`` and ``reports/``, are the committed ones, byte for byte). Only another profile
rewrites the ``profile:`` line of ``params.yaml``, and says so: that run's ``dvc.lock`` and
``reports/`` then differ from the committed ones too. The worker count (``--workers``) is an
environment variable of the stages, never a parameter: it changes no command, hash or artifact.

It ends with a summary (:func:`summary`): the profile, ``dvc repro``'s exit status, the wall
time, how many claim checks held (read from the report after the run) and where the report's
README.md is. ``datlan repro`` (stages/cli.py) runs the same.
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
from datlan.io import write_text
from stages._common import INTERRUPTED, QUIET_INTERRUPT, available, compose, current_profile
from stages.provenance import commit_line

__all__ = ["PARAMS_FILE", "WORKERS_VARIABLE", "current_profile", "set_profile", "check_configs", "claims_held",
           "summary", "main"]

log = logging.getLogger("stages.repro")

#: DVC's default params file, loaded as `vars` by dvc.yaml.
PARAMS_FILE = Path("params.yaml")

_HEADER = (
    "# The profile (conf/profile/<name>.yaml) that `dvc repro` and plain `make repro` run.\n"
    "# `make repro PROFILE=smoke` (python -m stages.repro --profile smoke) rewrites this line.\n"
)

#: The environment variable conf/workers/default.yaml reads the worker count from.
WORKERS_VARIABLE = "DATLAN_WORKERS"


def set_profile(name: str, params_file: Path = PARAMS_FILE) -> bool:
    """Make ``name`` the profile of ``params_file``; return whether the file changed.

    A file that already names ``name`` is left untouched, byte for byte (comments included);
    otherwise only its ``profile:`` line is replaced (or the file is written anew).
    """
    if current_profile(params_file) == name:
        return False
    if params_file.exists() and current_profile(params_file) is not None:
        lines = params_file.read_text(encoding="utf-8").splitlines(keepends=True)
        text = "".join(f"profile: {name}\n" if line.partition(":")[0].strip() == "profile"
                       and not line.startswith((" ", "#")) else line for line in lines)
    else:
        text = f"{_HEADER}profile: {name}\n"
    write_text(params_file, text)
    return True


def _minutes(seconds: float) -> str:
    return f"{int(seconds // 60)} min {seconds % 60:.0f} s"


def check_configs(profile: str) -> None:
    """Validate every config group for every scenario and environment under ``profile``.

    A single stage validates only the groups it reads; this runs once before ``dvc repro``, so
    that a mistake anywhere in conf/ stops the whole pipeline before any work.
    """
    try:
        for name in available("scenario"):
            compose([f"scenario={name}", f"profile={profile}"])
        for name in available("env"):
            compose([f"env={name}", f"profile={profile}"], reads=())
    except ConfigError as err:
        raise SystemExit(f"Error: {err}") from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m stages.repro", description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default=None,
                        help="a conf/profile/ name (default: the one params.yaml names; another one rewrites it)")
    parser.add_argument("--workers", type=int, default=None,
                        help=f"worker processes per stage (default: conf/workers/, the cores available); "
                             f"sets {WORKERS_VARIABLE}")
    args, dvc_args = parser.parse_known_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    start, started = time.perf_counter(), time.time()
    named = current_profile()
    profile = args.profile or named
    if profile is None:
        raise SystemExit(f"{PARAMS_FILE} names no profile: run with --profile NAME "
                         f"(one of {', '.join(available('profile'))})")
    if profile not in available("profile"):
        raise SystemExit(f"profile '{profile}' is not defined; choose one of "
                         f"{', '.join(available('profile'))} (conf/profile/)")
    if args.workers is not None and args.workers < 1:
        raise SystemExit(f"--workers must be >= 1, got {args.workers}")
    check_configs(profile)
    if set_profile(profile):
        log.info("params.yaml: profile %s (was %s). This rewrites a tracked file: the run's dvc.lock and "
                 "reports/ will differ from the committed ones, which are profile %s's.", profile, named, named)
    from stages.params import regenerate  # params.yaml's mirror of conf/ for this profile, edits kept
    for line in regenerate(profile, PARAMS_FILE):
        log.info("%s", line)
    # The stages run `python` from PATH: make it this interpreter's environment.
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    env[QUIET_INTERRUPT] = "1"  # on Ctrl-C the stage ends silently and this process prints the one line
    if args.workers is not None:
        env[WORKERS_VARIABLE] = str(args.workers)
    commit = commit_line()  # the run's code: in the summary and logs/ only, never in an artifact
    child = subprocess.Popen([sys.executable, "-m", "dvc", "repro", *dvc_args], env=env)
    try:
        code = child.wait()
    except KeyboardInterrupt:  # DVC and its stage got the SIGINT too: let them clean up, then one line
        with contextlib.suppress(KeyboardInterrupt):
            child.wait()
        print(INTERRUPTED, file=sys.stderr)
        return 130
    wall = time.perf_counter() - start
    log.info("code: %s", commit)
    for line in summary(profile, code, wall, _reports_folder(profile), since=started):
        log.info("%s", line)
    return code


def _reports_folder(profile: str) -> Path:
    """The report's folder (``paths.reports``), relative to where the pipeline runs."""
    try:
        return Path(compose([f"profile={profile}"], reads=()).paths.reports)
    except ConfigError:  # check_configs passed, so only a conf/ edited during the run gets here
        return Path("reports")


def claims_held(reports: Path) -> tuple[int, int] | None:
    """``(held, checked)`` claim checks of the report in ``reports``, or ``None`` without one.

    Read from ``metrics.json``'s ``claims`` entry (``{"held": ..., "checked": ...}``), or else
    from the sentence of ``README.md``'s "Which of the paper's claims held" section.
    """
    import json
    import re

    with contextlib.suppress(OSError, ValueError, TypeError, KeyError):
        claims = json.loads((reports / "metrics.json").read_text(encoding="utf-8"))["claims"]
        return int(claims["held"]), int(claims["checked"])
    with contextlib.suppress(OSError):
        text = (reports / "README.md").read_text(encoding="utf-8")
        found = re.search(r"Of (\d+) claim checks[^,]*, (\d+) held", text)
        if found:
            return int(found.group(2)), int(found.group(1))
    return None


def summary(profile: str, code: int, wall: float, reports: Path, since: float | None = None) -> list[str]:
    """The lines ``make repro`` ends with: profile, exit status, wall time, claims held, the report.

    Parameters
    ----------
    profile : str
        The profile that ran.
    code : int
        ``dvc repro``'s exit status.
    wall : float
        Seconds since ``make repro`` started (the config check included).
    reports : Path
        The report's folder (``paths.reports``); read after the run.
    since : float, optional
        When the run started (``time.time()``): a report older than that was not made by this
        run (it was up to date, or not among the run's targets), and the summary says so.
    """
    page = reports / "README.md"
    lines = [f"make repro: profile {profile}, dvc repro exited with {code}; wall time {wall:.0f} s ({_minutes(wall)})"]
    claims = claims_held(reports)
    if claims is None:
        lines.append(f"claims: no report in {reports}/ (the report stage did not run)")
    else:
        held, checked = claims
        older = since is not None and page.is_file() and page.stat().st_mtime < since
        lines.append(f"claims: {held} of {checked} claim checks held on the means over seeds"
                     + (" (the report was not remade by this run: up to date, or not among its targets)"
                        if older else ""))
    if page.is_file():
        lines.append(f"report: {page.resolve()} (tables, figures, which claims held)")
    return lines


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print(INTERRUPTED, file=sys.stderr)
        sys.exit(130)
