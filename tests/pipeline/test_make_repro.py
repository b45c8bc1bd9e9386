"""stages/repro.py and stages/verify.py: plain `make repro` writes no tracked file; verify names
what differs.

``dvc repro`` itself is replaced by a stand-in here (tests/pipeline/test_repro.py runs the real
DAG); what is checked is what these helpers write, pass on and print.
"""

from __future__ import annotations

import logging

import pytest

from stages import repro
from stages.verify import lock_differences

COMMITTED = "# a comment kept as it is\nprofile: smoke   # trailing note\n"


@pytest.fixture
def fake_dvc(monkeypatch, tmp_path):
    """Run stages.repro in ``tmp_path`` with a stand-in for ``dvc repro``; returns its calls."""
    calls = []

    class Dvc:  # what stages.repro uses of subprocess.Popen
        def __init__(self, args, env):
            calls.append((args, env))

        def wait(self):
            return 0

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(repro.subprocess, "Popen", Dvc)
    monkeypatch.setattr(repro, "check_configs", lambda profile: None)
    (tmp_path / "params.yaml").write_text(COMMITTED)
    return calls


def test_plain_repro_runs_the_named_profile_and_writes_nothing(fake_dvc, tmp_path, caplog):
    before = (tmp_path / "params.yaml").stat().st_mtime_ns
    with caplog.at_level(logging.INFO, logger="stages.repro"):
        assert repro.main([]) == 0
    assert (tmp_path / "params.yaml").read_text() == COMMITTED
    assert (tmp_path / "params.yaml").stat().st_mtime_ns == before
    (args, _), = fake_dvc
    assert args[-2:] == ["dvc", "repro"]
    assert any("profile smoke" in r.getMessage() and "wall time" in r.getMessage() for r in caplog.records)


def test_the_same_profile_by_name_writes_nothing_either(fake_dvc, tmp_path):
    assert repro.main(["--profile", "smoke"]) == 0
    assert (tmp_path / "params.yaml").read_text() == COMMITTED


def test_another_profile_rewrites_only_the_profile_line_and_says_so(fake_dvc, tmp_path, caplog):
    with caplog.at_level(logging.INFO, logger="stages.repro"):
        repro.main(["--profile", "medium", "train_dann"])
    assert (tmp_path / "params.yaml").read_text() == "# a comment kept as it is\nprofile: medium\n"
    assert any("rewrites a tracked file" in r.getMessage() for r in caplog.records)
    (args, _), = fake_dvc
    assert args[-3:] == ["dvc", "repro", "train_dann"]


def test_workers_go_to_the_environment_never_to_dvc(fake_dvc, monkeypatch):
    monkeypatch.delenv(repro.WORKERS_VARIABLE, raising=False)
    repro.main(["--workers", "2"])
    repro.main([])
    (first_args, first_env), (second_args, second_env) = fake_dvc
    assert first_env[repro.WORKERS_VARIABLE] == "2" and repro.WORKERS_VARIABLE not in second_env
    assert first_args == second_args
    with pytest.raises(SystemExit, match="--workers must be >= 1, got 0"):
        repro.main(["--workers", "0"])


def test_an_unknown_profile_is_refused_before_anything_runs(fake_dvc, tmp_path):
    with pytest.raises(SystemExit, match="profile 'papr' is not defined; choose one of"):
        repro.main(["--profile", "papr"])
    assert not fake_dvc
    assert (tmp_path / "params.yaml").read_text() == COMMITTED


def test_current_profile_and_set_profile(tmp_path):
    path = tmp_path / "params.yaml"
    assert repro.current_profile(path) is None
    assert repro.set_profile("paper", path)
    assert repro.current_profile(path) == "paper"
    assert not repro.set_profile("paper", path)
    path.write_text("profile: medium\nother: 1\n")
    assert repro.set_profile("smoke", path)
    assert path.read_text() == "profile: smoke\nother: 1\n"


def _lock(md5s: dict[str, str]) -> str:
    body = "".join(f"  {name}:\n    cmd: x\n    outs:\n    - path: data/{name}\n      md5: {md5}\n"
                   for name, md5 in md5s.items())
    return f"schema: '2.0'\nstages:\n{body}"


def test_lock_differences_name_the_stages_whose_outputs_changed():
    committed = _lock({"explore": "aaa", "train_dann": "bbb", "report": "ccc"})
    assert lock_differences(committed, committed) == []
    regenerated = _lock({"explore": "aaa", "train_dann": "bbd", "learn_target": "eee"})
    assert lock_differences(committed, regenerated) == [
        "learn_target: in the regenerated dvc.lock only",
        "report: in the committed dvc.lock only",
        "train_dann: data/train_dann (md5 bbb -> bbd)",
    ]


# -- the summary make repro ends with -----------------------------------------------------------

PAGE = ("# DATL_AN: this run beside the paper\n\n## Which of the paper's claims held\n\nOf 61 claim checks (a claim "
        "in one scenario), 18 held on the means over seeds (2 of them significantly), 43 did not.\n")


def test_the_summary_names_profile_wall_time_claims_and_the_report(tmp_path):
    reports = tmp_path / "reports"
    reports.mkdir()
    (reports / "README.md").write_text(PAGE)
    lines = repro.summary("smoke", 0, 125.4, reports)
    assert lines == ["make repro: profile smoke, dvc repro exited with 0; wall time 125 s (2 min 5 s)",
                     "claims: 18 of 61 claim checks held on the means over seeds",
                     f"report: {reports.resolve() / 'README.md'} (tables, figures, which claims held)"]
    made = (reports / "README.md").stat().st_mtime
    assert repro.summary("smoke", 0, 1, reports, since=made - 1)[1] == lines[1]  # this run's report
    assert repro.summary("smoke", 0, 1, reports, since=made + 1)[1] == (
        "claims: 18 of 61 claim checks held on the means over seeds (the report was not remade by this run: "
        "up to date, or not among its targets)")
    (reports / "metrics.json").write_text('{"S1": {"claims_held": 1}, "claims": {"held": 7, "checked": 60}}')
    assert repro.claims_held(reports) == (7, 60)  # the curated metrics first, when the report writes them


def test_the_summary_says_when_there_is_no_report(tmp_path):
    assert repro.summary("paper", 1, 3, tmp_path / "reports") == [
        "make repro: profile paper, dvc repro exited with 1; wall time 3 s (0 min 3 s)",
        f"claims: no report in {tmp_path / 'reports'}/ (the report stage did not run)"]


def test_make_repro_ends_with_the_summary_of_the_report_it_made(fake_dvc, tmp_path, caplog, monkeypatch):
    class MakesTheReport(repro.subprocess.Popen):  # the stand-in dvc repro, writing reports/ as it runs
        def wait(self):
            (tmp_path / "reports").mkdir()
            (tmp_path / "reports" / "README.md").write_text(PAGE)
            return 0

    monkeypatch.setattr(repro.subprocess, "Popen", MakesTheReport)
    with caplog.at_level(logging.INFO, logger="stages.repro"):
        assert repro.main([]) == 0
    messages = [r.getMessage() for r in caplog.records]
    assert messages[-2:] == ["claims: 18 of 61 claim checks held on the means over seeds",
                             f"report: {(tmp_path / 'reports' / 'README.md').resolve()} (tables, figures, which claims held)"]


def test_verify_clears_the_main_report_but_keeps_the_beyond_report(tmp_path):
    # make verify removes the report stage's outputs so that the stage must run, but
    # reports/beyond belongs to the beyond pipeline, which make repro never remakes: removing it
    # would leave the clone's tree dirty (every reports/beyond file deleted) and fail the check.
    from stages._common import FOREIGN_ENTRIES
    from stages.verify import clear_report

    reports = tmp_path / "reports"
    for rel in ("README.md", "metrics.json", "tables/t.csv", "figures/f.png", "plots/p.csv",
                "beyond/README.md", "beyond/tables/a.csv"):
        (reports / rel).parent.mkdir(parents=True, exist_ok=True)
        (reports / rel).write_text(rel)
    keep = FOREIGN_ENTRIES["reports"]
    assert keep == ("beyond",)
    assert clear_report(reports, keep) == ["README.md", "figures", "metrics.json", "plots", "tables"]
    assert sorted(p.relative_to(reports).as_posix() for p in reports.rglob("*")) == [
        "beyond", "beyond/README.md", "beyond/tables", "beyond/tables/a.csv"]
    assert (reports / "beyond" / "README.md").read_text() == "beyond/README.md"
