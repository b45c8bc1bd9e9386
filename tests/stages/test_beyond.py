"""stages.beyond and stages.ablations: the beyond pipeline (beyond/dvc.yaml) generated from
conf/beyond/ablations.yaml, its checker, its variants against conf/, and one variant's generated
commands run on a tiny scenario (docs/ablations.md)."""

from __future__ import annotations

import hashlib
import logging
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from stages import beyond
from stages.ablations import check_variants, missing_main_outputs, stage_compositions

ROOT = Path(__file__).resolve().parents[2]


def _copy_repo(tmp_path: Path) -> Path:
    """The files the generator reads, copied (dvc.yaml, params.yaml, conf/, stages/, datlan/, beyond/)."""
    root = tmp_path / "repo"
    root.mkdir()
    for name in ("dvc.yaml", "params.yaml"):
        shutil.copy(ROOT / name, root / name)
    for name in ("conf", "stages", "datlan", "beyond"):
        shutil.copytree(ROOT / name, root / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return root


def _edit_plan(root: Path, edit) -> None:
    path = root / beyond.ABLATIONS
    data = yaml.safe_load(path.read_text())
    edit(data)
    path.write_text(yaml.safe_dump(data, sort_keys=False))


# -- the generated file ----------------------------------------------------------------------------


def test_the_committed_beyond_dvc_yaml_is_up_to_date(capsys):
    assert beyond.main(["--check"]) == 0, capsys.readouterr().out  # else: python -m stages.beyond --write


def test_the_checker_fails_on_a_stale_file_naming_the_stage(tmp_path, capsys):
    root = _copy_repo(tmp_path)
    assert beyond.check(root) == []
    _edit_plan(root, lambda d: d["variants"][1].update(overrides=["knn.rule=unanimity"]))  # knn_off
    problems = beyond.check(root)
    assert problems == ["stage knn_off--filter_knn: cmd differ", "stage knn_off--learn_target: cmd differ"]
    assert beyond.main(["--check", "--root", str(root)]) == 1
    assert "knn_off--filter_knn: cmd differ" in capsys.readouterr().out
    beyond.write(root)
    assert beyond.check(root) == []
    _edit_plan(root, lambda d: d["variants"].pop(1))  # knn_off removed: its stages are extra
    assert beyond.check(root) == ["stage knn_off--filter_knn: not in conf/beyond/ablations.yaml (extra)",
                                  "stage knn_off--learn_target: not in conf/beyond/ablations.yaml (extra)",
                                  "stage beyond_report: deps differ"]
    beyond.write(root)
    (root / beyond.BEYOND_DVC).write_text(beyond.render(root).replace("  # no_adversarial:", "  # edited:", 1))
    assert beyond.check(root) == ["comments or layout differ"]  # a hand edit is stale too


@pytest.mark.parametrize(("edit", "message"), [
    (lambda d: d["variants"][0].update(name="knn_off"), r"name 'knn_off' is used twice"),
    (lambda d: d["variants"][0].update(first_phase="train"), r"first_phase 'train' is not a stage of dvc.yaml"),
    (lambda d: d["variants"][0].update(name="no-adv"), r"name 'no-adv' must be letters, digits and '_'"),
    (lambda d: d["variants"][0].update(overrides=[]), r"a variant with overrides needs a first_phase"),
    (lambda d: d["variants"][0].pop("title"), r"expected the keys name, title, overrides, first_phase"),
    (lambda d: d.update(root="data/knn"), r"root 'data/knn' must be a folder inside the repository of its own"),
    (lambda d: d.update(extra=1), r"unknown key\(s\) \['extra'\]"),
])
def test_a_wrong_plan_is_refused_naming_the_value(tmp_path, edit, message):
    root = _copy_repo(tmp_path)
    _edit_plan(root, edit)
    with pytest.raises(beyond.PlanError, match=message):
        beyond.pipeline(root)


def test_the_variants_are_the_plan_of_issue_14():
    plan = beyond.load_plan()
    got = {v.name: (v.overrides, v.first_phase) for v in plan["variants"]}
    assert got == {
        "no_adversarial": (("dann.adversarial=false",), "train_dann"),
        "knn_off": (("knn.rule=none",), "filter_knn"),
        "unanimity": (("knn.rule=unanimity",), "filter_knn"),
        "no_gestation": (("agents.datlan_mf.gestation_episodes=0",), "learn_target"),
        "fitness_off": (("agents.datlan_mf.fitness.kind=none",), "learn_target"),
        "no_regression": (("agents.datlan_mf.regression=false",), "learn_target"),
        "include_q": (("agents.datlan_mf.samples.include_q=true", "agents.datlan_tf.samples.include_q=true"),
                      "learn_source"),
        "tf_fitness": ((), None),
    }
    assert plan["agents"] == ("datlan_mf",)


def test_each_chain_reruns_its_first_phase_and_what_leads_from_it_to_its_last():
    stages = beyond.main_pipeline()["stages"]
    assert beyond.chain_stages("learn_target", "learn_target", stages) == ["learn_target"]
    assert beyond.chain_stages("train_dann", "learn_target", stages) == ["train_dann", "filter_knn", "learn_target"]
    assert beyond.chain_stages("learn_source", "learn_target", stages) == [
        "learn_source", "export_samples", "train_dann", "filter_knn", "learn_target"]
    # learn_baselines does not read learn_source's output: the multi-source chain keeps the main baselines
    assert beyond.chain_stages("learn_source", "compute_metrics", stages) == [
        "learn_source", "export_samples", "train_dann", "filter_knn", "learn_target", "compute_metrics"]
    with pytest.raises(beyond.PlanError, match="compute_metrics does not lead to learn_target"):
        beyond.chain_stages("compute_metrics", "learn_target", stages)


def test_a_stage_writes_its_chain_folder_and_reads_the_rerun_phases_there_the_others_from_main():
    main = beyond.main_pipeline()["stages"]
    generated = beyond.pipeline()
    items = ",".join(beyond.main_items()["scenarios"])
    st = generated["no_adversarial--learn_target"]
    assert st["outs"] == ["data/beyond/no_adversarial/target"]
    assert st["deps"][-5:] == ["${paths.explore}", "${paths.source}", "${paths.samples}",
                               "data/beyond/no_adversarial/dann", "data/beyond/no_adversarial/knn"]
    assert st["cmd"] == (f"python -m stages.learn_target -m scenario={items} profile=${{profile}} hydra/launcher=basic "
                         "dann.adversarial=false '++scenario.agents=[datlan_mf]' "
                         "paths.target=data/beyond/no_adversarial/target paths.dann=data/beyond/no_adversarial/dann "
                         "paths.knn=data/beyond/no_adversarial/knn "
                         "'hydra.job.config.override_dirname.exclude_keys=[paths.target,paths.dann,paths.knn]'")
    for name, st in generated.items():
        chain, _, phase = name.partition(beyond.SEP)
        if not phase:
            continue
        code = [d for d in st["deps"] if not d.startswith(("${paths.", "data/"))]
        assert code == [d for d in main[phase]["deps"] if not d.startswith("${paths.")], name  # the main stage's
        assert st["params"] == main[phase]["params"], name
        for dep in st["deps"]:
            if dep.startswith("data/"):  # a folder of its own chain, made by one of its stages
                assert dep.startswith(f"data/beyond/{chain}/"), name
                assert any(g["outs"] == [dep] for g in generated.values()), (name, dep)
    learn_source = generated["include_q--learn_source"]["cmd"]
    assert f"env={','.join(beyond.main_items()['sources'])} " in learn_source  # every source of the main grid


def test_the_multi_source_chain_runs_the_beyond_scenarios_and_their_sources():
    scenarios = beyond.beyond_scenarios()
    assert scenarios and not set(scenarios) & set(beyond.main_items()["scenarios"])
    generated = beyond.pipeline()
    sources = {s for sc in scenarios for s in beyond.scenario_sources(ROOT, sc)}
    cmd = generated["multi--learn_source"]["cmd"]
    assert set(cmd.split(" -m env=")[1].split(" ")[0].split(",")) == sources
    assert f"scenario={','.join(scenarios)} " in generated["multi--compute_metrics"]["cmd"]
    assert "${paths.baselines}" in generated["multi--compute_metrics"]["deps"]  # the main grid's baselines


def _resolved_outs(stages: dict, paths: dict) -> list[str]:
    out = []
    for st in stages.values():
        for entry in [*st.get("outs", []), *st.get("metrics", [])]:
            path = next(iter(entry)) if isinstance(entry, dict) else entry
            for key, value in paths.items():
                path = path.replace(f"${{paths.{key}}}", value)
            out.append(path)
    return out


def test_no_output_overlaps_another_in_either_pipeline():
    paths = beyond._main_paths(ROOT)
    outs = _resolved_outs(beyond.main_pipeline()["stages"], paths)
    outs += _resolved_outs(yaml.safe_load((ROOT / beyond.BEYOND_DVC).read_text())["stages"], paths)
    assert len(outs) == len(set(outs))
    overlaps = [(a, b) for a in outs for b in outs if a != b and Path(b).is_relative_to(a)]
    assert overlaps == []
    beyond_outs = _resolved_outs(yaml.safe_load((ROOT / beyond.BEYOND_DVC).read_text())["stages"], paths)
    assert all(p.startswith(("data/beyond/", "reports/beyond/")) for p in beyond_outs)


def test_dvc_builds_one_graph_of_both_pipelines():
    """DVC's own checks (overlapping outputs, cycles, a dep made by two stages) on the whole repository."""
    from dvc.repo import Repo

    with Repo(str(ROOT)) as repo:
        stages = {s.addressing for s in repo.index.stages}
        repo.index.graph  # raises on overlapping outputs or a cycle
    generated = set(beyond.pipeline())
    assert {f"beyond/dvc.yaml:{n}" for n in generated} <= stages
    assert {n for n in stages if not n.startswith("beyond/")} == set(beyond.main_pipeline()["stages"])


# -- the variants against conf/ -----------------------------------------------------------------------


def _get(cfg, key: str):
    for part in key.split("."):
        cfg = getattr(cfg, part)
    return cfg


def test_every_variant_composes_and_changes_the_keys_it_names():
    from stages._common import compose

    base = compose(["scenario=S1", "profile=paper"])
    for chain in beyond.chains():
        cfg = compose(["scenario=S1", "profile=paper", *chain.overrides])
        for override in chain.overrides:
            key, value = override.split("=", 1)
            got, before = _get(cfg, key.lstrip("+")), _get(base, key.lstrip("+"))
            want = tuple(value.strip("[]").split(",")) if value.startswith("[") else value
            assert (got == want if isinstance(want, tuple) else str(got).lower() == want), (chain.name, key, got)
            assert got != before, (chain.name, key)  # no override is a no-op under the paper profile


def test_an_unknown_override_key_stops_before_any_stage_naming_it(tmp_path, monkeypatch):
    root = _copy_repo(tmp_path)
    _edit_plan(root, lambda d: d["variants"][0].update(overrides=["knn.rul=none"]))
    with pytest.raises(SystemExit, match=r"stage no_adversarial--train_dann of beyond/dvc.yaml .*'knn.rul'"):
        check_variants("smoke", root)


def test_every_generated_stage_composes_for_its_first_item():
    compositions = dict(stage_compositions())
    assert set(compositions) == set(beyond.pipeline())
    # a stage over environments carries no scenario override (a nameless scenario would fail it)
    assert compositions["include_q--learn_source"] == [
        "env=env1", "agents.datlan_mf.samples.include_q=true", "agents.datlan_tf.samples.include_q=true",
        "paths.source=data/beyond/include_q/source"]
    assert "++scenario.agents=[datlan_mf]" in compositions["include_q--export_samples"]
    check_variants("paper")


def test_missing_main_outputs_are_named_with_their_stage(tmp_path):
    root = _copy_repo(tmp_path)
    missing = missing_main_outputs(root)
    assert "data/dann (stage train_dann)" in missing and "data/baselines (stage learn_baselines)" in missing
    for folder in ("explore", "skills", "source", "samples", "dann", "knn", "target", "baselines", "metrics"):
        (root / "data" / folder).mkdir(parents=True)
    assert missing_main_outputs(root) == []


# -- one variant's generated commands on a tiny scenario ---------------------------------------------

TINY = ["profile.n_seeds=1", "profile.n_episodes=20", "dann.n_steps=60", "dann.eval_every=20",
        "agents.gsl.n_random_episodes=4", "agents.datlan_mf.n_random_episodes=4",
        "agents.datlan_tf.n_random_episodes=4", "agents.datlan_mf.gestation_episodes=2",
        "agents.datlan_tf.gestation_episodes=2", "+profile.env_overrides.combat.max_steps=60",
        "+profile.env_overrides.combat.explore_max_steps=60", "metrics.final_window=5"]


def _digests(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _run_generated(name: str, workdir: Path, extra: list[str] = (), replace: dict[str, str] = {}) -> None:
    """Run beyond/dvc.yaml's stage ``name`` as DVC would, on S5 alone and the tiny profile."""
    cmd = yaml.safe_load((ROOT / beyond.BEYOND_DVC).read_text())["stages"][name]["cmd"]
    args = []
    for arg in shlex.split(cmd.replace("${profile}", "smoke")):
        # a sweep of one scenario: Hydra composes a multirun's config before the scenario group
        # is chosen, as for dvc.yaml's `-m scenario=L1,...,S7` (a plain scenario=S5 would not)
        arg = "scenario=choice(S5)" if arg.startswith("scenario=") else replace.get(arg, arg)
        args.append(arg)
    assert args[:2] == ["python", "-m"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    subdir = "hydra.sweep.subdir=${hydra.job.num}"  # TINY's overrides would make too long a folder name
    done = subprocess.run([sys.executable, *args[1:], *TINY, *extra, subdir], cwd=workdir, env=env, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]


@pytest.fixture(scope="module")
def main_s5(tmp_path_factory):
    """The main chain of S5 (game1 -> game2) on the tiny profile, in process, in a fresh folder."""
    from stages import explore, export_samples, extract_skills, filter_knn, learn_source, learn_target, train_dann
    from stages._common import Stage, compose

    chain = [(explore, ("agents.gsl",), "env=game1"), (explore, ("agents.gsl",), "env=game2"),
             (extract_skills, ("agents.gsl",), "env=game1"), (extract_skills, ("agents.gsl",), "env=game2"),
             (learn_source, ("agents.gsl", "agents.datlan_mf"), "env=game1"),
             (export_samples, ("agents",), "scenario=S5"), (train_dann, ("dann",), "scenario=S5"),
             (filter_knn, ("knn",), "scenario=S5"), (learn_target, ("agents", "dann", "knn"), "scenario=S5")]
    root = tmp_path_factory.mktemp("beyond")
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(root)
        for module, reads, choice in chain:
            name = module.__name__.rsplit(".", 1)[1]
            module.run(Stage(name=name, cfg=compose([choice, "profile=smoke", *TINY], reads=reads),
                             log=logging.getLogger(f"stages.{name}")))
    return root


@pytest.mark.slow
def test_knn_off_runs_through_its_generated_commands_and_leaves_the_main_data_alone(main_s5):
    from datlan.io import read_frame

    data = main_s5 / "data"
    before = {p.name: _digests(p) for p in data.iterdir() if p.is_dir() and p.name not in (".tmp", "beyond")}
    for name in ("knn_off--filter_knn", "knn_off--learn_target"):
        _run_generated(name, main_s5)
    assert {p.name: _digests(p) for p in data.iterdir() if p.is_dir() and p.name not in (".tmp", "beyond")} == before
    assert sorted(p.name for p in (data / "beyond" / "knn_off").iterdir()) == ["knn", "target"]
    kept = read_frame(data / "beyond/knn_off/knn/S5/kept.parquet", "kept_samples")
    predictions = read_frame(data / "dann/S5/predictions.parquet", "dann_predictions")
    target = predictions[predictions["domain"] == "target"]
    assert len(kept) == len(target) and sorted(kept["index"]) == sorted(target["index"])  # every target sample
    # The job ran the override (on this tiny world the majority keeps every sample too; what `none`
    # changes elsewhere is tests/transfer/test_knn.py's): the config the stage used says so.
    recorded = sorted(main_s5.glob("logs/multirun/filter_knn/*/0/.hydra/config.yaml"))
    assert len(recorded) == 1 and yaml.safe_load(recorded[0].read_text())["knn"]["rule"] == "none"
    curves = read_frame(data / "beyond/knn_off/target/S5/curves.parquet", "learning_curves")
    assert set(curves["agent"]) == {"datlan_mf"}


@pytest.mark.slow
def test_a_variant_equal_to_the_main_settings_learns_the_main_runs_datlan_mf(main_s5):
    """The generated learn_target with an override that restates the main run's value: the same
    DATL_AN-MF curves as the main learn_target, so a variant differs from full DATL_AN-MF by its
    overrides alone (datlan_tf left out changes nothing of datlan_mf)."""
    from datlan.io import read_frame

    _run_generated("no_gestation--learn_target", main_s5,
                   replace={"agents.datlan_mf.gestation_episodes=0": "agents.datlan_mf.gestation_episodes=2"})
    data = main_s5 / "data"
    main = read_frame(data / "target/S5/curves.parquet", "learning_curves")
    variant = read_frame(data / "beyond/no_gestation/target/S5/curves.parquet", "learning_curves")
    main = main[main["agent"] == "datlan_mf"].reset_index(drop=True)
    assert len(main) and variant.equals(main)
