"""``make repro``: choose the profile DVC reproduces, then run ``dvc repro``.

    python -m stages.repro --profile smoke            # the whole DAG on the smoke profile
    python -m stages.repro --profile paper train_dann@S3   # extra arguments go to dvc repro

The profile is the ``profile`` parameter in ``params.yaml``; every stage's command carries it
(``profile=${profile}`` in dvc.yaml), so switching profiles reruns the DAG, and switching back
restores earlier results from DVC's run cache instead of recomputing them. The file is only
rewritten when the profile changes.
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
from stages._common import INTERRUPTED, available, compose

__all__ = ["PARAMS_FILE", "set_profile", "check_configs", "main"]

log = logging.getLogger("stages.repro")

#: DVC's default params file, loaded as `vars` by dvc.yaml.
PARAMS_FILE = Path("params.yaml")

_HEADER = (
    "# The profile (conf/profile/<name>.yaml) that `dvc repro` runs; `make repro PROFILE=smoke`\n"
    "# (python -m stages.repro --profile smoke) rewrites this line before calling `dvc repro`.\n"
)


def set_profile(name: str, params_file: Path = PARAMS_FILE) -> bool:
    """Make ``name`` the profile of ``params_file``; return whether the file changed."""
    text = f"{_HEADER}profile: {name}\n"
    if params_file.exists() and params_file.read_text(encoding="utf-8") == text:
        return False
    write_text(params_file, text)
    return True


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
    parser.add_argument("--profile", default="default", help="a conf/profile/ name (default: %(default)s)")
    args, dvc_args = parser.parse_known_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    if args.profile not in available("profile"):
        raise SystemExit(f"profile '{args.profile}' is not defined; choose one of "
                         f"{', '.join(available('profile'))} (conf/profile/)")
    check_configs(args.profile)
    if set_profile(args.profile):
        log.info("params.yaml: profile %s", args.profile)
    # The stages run `python` from PATH: make it this interpreter's environment.
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    start = time.perf_counter()
    child = subprocess.Popen([sys.executable, "-m", "dvc", "repro", *dvc_args], env=env)
    try:
        code = child.wait()
    except KeyboardInterrupt:  # DVC and its stage got the SIGINT too: wait for them, then one line
        with contextlib.suppress(KeyboardInterrupt):
            child.wait()
        print(INTERRUPTED, file=sys.stderr)
        return 130
    log.info("dvc repro (profile %s) exited with %d after %.0f s", args.profile, code, time.perf_counter() - start)
    return code


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print(INTERRUPTED, file=sys.stderr)
        sys.exit(130)
