"""``make verify``: rerun the pipeline in a fresh clone and compare its results with the commit.

    python -m stages.verify                 # clone HEAD, `make repro` there (its own venv), compare
    python -m stages.verify --venv .venv    # reuse this venv: `python -m stages.repro` in the clone

Clones the committed HEAD of this repository (uncommitted changes are not part of it) into a
temporary folder, removes the clone's ``reports/`` but for the folders another pipeline writes
(``reports/beyond``, the beyond pipeline's report, which ``make repro`` never remakes:
``stages._common.FOREIGN_ENTRIES``), so that the report stage must remake it (with it present,
DVC skips the report once its regenerated inputs match dvc.lock), runs ``make
repro`` there (the profile the committed ``params.yaml`` names, from nothing: no DVC cache, no
numba cache, and with ``--venv`` absent a venv installed from requirements.lock), then checks that the clone's git tree is clean: the regenerated
``reports/`` and ``dvc.lock`` are byte-identical to the committed ones
(``git status --porcelain``, ``git diff --exit-code``). If not, it names each differing file,
and for ``dvc.lock`` each stage whose output hashes differ, and keeps the clone for a look.
Exits 0 when everything matches.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

__all__ = ["lock_differences", "clear_report", "main"]

ROOT = Path(__file__).resolve().parents[1]


def _git(args: list[str], cwd: Path) -> str:
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, check=True).stdout


def lock_differences(committed: str, regenerated: str) -> list[str]:
    """The stages of two ``dvc.lock`` texts whose outputs differ: ``"stage: path (md5 a -> b)"``."""
    def outs(text: str) -> dict[str, dict[str, str]]:
        stages = (yaml.safe_load(text) or {}).get("stages", {})
        return {name: {o["path"]: o.get("md5", "") for o in body.get("outs", [])} for name, body in stages.items()}

    old, new = outs(committed), outs(regenerated)
    lines = []
    for name in sorted(set(old) | set(new)):
        if name not in new:
            lines.append(f"{name}: in the committed dvc.lock only")
        elif name not in old:
            lines.append(f"{name}: in the regenerated dvc.lock only")
        else:
            for path in sorted(set(old[name]) | set(new[name])):
                if old[name].get(path) != new[name].get(path):
                    lines.append(f"{name}: {path} (md5 {old[name].get(path)} -> {new[name].get(path)})")
    return lines


def clear_report(reports: Path, keep: tuple[str, ...]) -> list[str]:
    """Remove every entry of ``reports`` but the folders named in ``keep`` (those another
    pipeline writes); returns the removed names, sorted."""
    removed = []
    for entry in sorted(reports.iterdir()):
        if entry.name in keep and entry.is_dir() and not entry.is_symlink():
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()
        removed.append(entry.name)
    return removed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m stages.verify", description=__doc__.splitlines()[0])
    parser.add_argument("--venv", type=Path, default=None,
                        help="reuse this venv (default: the clone installs its own from requirements.lock)")
    parser.add_argument("--dir", type=Path, default=None, help="clone here (default: a new temporary folder)")
    parser.add_argument("--keep", action="store_true", help="keep the clone even when everything matches")
    args = parser.parse_args(argv)
    if _git(["status", "--porcelain", "--untracked-files=no"], ROOT).strip():
        print("note: the working tree has uncommitted changes; verify checks the committed HEAD only", flush=True)
    base = args.dir or Path(tempfile.mkdtemp(prefix="datlan_verify_"))
    clone = base / "datlan"
    head = _git(["rev-parse", "HEAD"], ROOT).strip()
    subprocess.run(["git", "clone", "--quiet", "--no-hardlinks", str(ROOT), str(clone)], check=True)
    print(f"verify: HEAD {head[:12]} cloned into {clone}", flush=True)
    if not (clone / "dvc.lock").exists() or not (clone / "reports").is_dir():
        print("verify: the commit holds no dvc.lock or reports/: nothing to compare (commit a `make repro` first)")
        return 2
    # Every file of reports/ but reports/beyond is an output of the report stage (cache: false,
    # tracked by git). With them present, DVC finds the report's regenerated inputs equal to
    # dvc.lock's and skips the stage, so the report itself would never be remade: remove them, and
    # the stage must run. reports/beyond is the beyond pipeline's (make ablations), which make
    # repro does not run: it stays, and the report stage carries it over as it is.
    from stages._common import FOREIGN_ENTRIES

    keep = FOREIGN_ENTRIES.get("reports", ())
    removed = clear_report(clone / "reports", keep)
    print(f"verify: removed the clone's reports/ ({', '.join(removed)}; kept {', '.join(keep) or 'nothing'}), "
          "so that the report stage remakes it", flush=True)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    if args.venv is None:
        make = ["make", "repro"]
    else:  # make's venv rule would reinstall into it (the clone's files are newer than its stamp)
        bin_dir = args.venv.resolve() / "bin"
        env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
        make = [str(bin_dir / "python"), "-m", "stages.repro"]
    start = time.perf_counter()
    code = subprocess.call(make, cwd=clone, env=env)
    wall = time.perf_counter() - start
    print(f"verify: `{' '.join(make)}` exited with {code} after {wall:.0f} s ({wall / 60:.1f} min)", flush=True)
    if code != 0:
        print(f"verify: FAILED, the pipeline did not run through; the clone is kept in {clone}")
        return code
    status = _git(["status", "--porcelain"], clone).splitlines()
    if not status:
        print("verify: OK, the regenerated reports/ and dvc.lock are byte-identical to the committed ones, "
              "and the git tree is clean")
        if not args.keep:
            shutil.rmtree(base if args.dir is None else clone, ignore_errors=True)
        return 0
    print("verify: FAILED, the rerun differs from the commit:")
    for line in status:
        print(f"  {line}")
    if any(line[3:] == "dvc.lock" for line in status):
        committed = _git(["show", "HEAD:dvc.lock"], clone)
        for line in lock_differences(committed, (clone / "dvc.lock").read_text()):
            print(f"  dvc.lock: {line}")
    print(_git(["diff", "--stat"], clone))
    print(f"the clone is kept in {clone} (`git -C {clone} diff` shows the differences)")
    return 1


if __name__ == "__main__":
    sys.exit(main())
