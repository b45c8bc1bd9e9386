"""stages/cli.py: the `datlan` console script hands each subcommand to its entry point."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from stages import cli


@pytest.fixture
def calls(monkeypatch):
    """Replace each entry point's ``main`` by a recorder; returns what each was called with."""
    import datlan.inspect
    import stages.repro
    import stages.report

    seen = []
    monkeypatch.setattr(stages.repro, "main", lambda argv: seen.append(("repro", argv)) or 3)
    monkeypatch.setattr(datlan.inspect, "main", lambda argv: seen.append(("inspect", argv)) or 2)
    monkeypatch.setattr(stages.report, "main", lambda: seen.append(("report", list(sys.argv))))
    return seen


def test_each_subcommand_calls_its_entry_point_with_the_rest_of_the_arguments(calls):
    argv = list(sys.argv)
    assert cli.main(["repro", "--profile", "smoke", "train_dann"]) == 3
    assert cli.main(["inspect", "data/explore/env1", "--head", "2"]) == 2
    assert cli.main(["report", "profile=smoke"]) == 0
    assert calls == [("repro", ["--profile", "smoke", "train_dann"]), ("inspect", ["data/explore/env1", "--head", "2"]),
                     ("report", ["datlan report", "profile=smoke"])]
    assert sys.argv == argv  # the Hydra app's arguments were set for it only


def test_an_unknown_or_missing_command_names_the_commands(calls, capsys):
    assert cli.main(["reproduce"]) == 2
    assert "unknown command 'reproduce'; choose one of repro, inspect, report" in capsys.readouterr().err
    assert cli.main([]) == 2
    assert "usage: datlan COMMAND" in capsys.readouterr().err
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    assert all(f"  {name} " in out for name in ("repro", "inspect", "report"))
    assert calls == []


def test_the_console_script_is_installed_with_the_package():
    script = Path(sys.executable).parent / "datlan"
    if not script.exists():
        script = shutil.which("datlan")
    assert script is not None and Path(script).exists(), "pip install -e . installs the `datlan` script"
    done = subprocess.run([str(script), "inspect", "--help"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "artifact file or folder" in done.stdout, done.stderr
