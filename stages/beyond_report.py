"""Stage 10 of the beyond pipeline, beyond_report: which parts of DATL_AN matter (ablations) and multi-source transfer.

    python -m stages.beyond_report profile=paper

The last stage of the beyond-the-paper pipeline (beyond/dvc.yaml, ``make ablations``;
docs/ablations.md), which plain ``dvc repro`` does not run.

Reads
    conf/beyond/ablations.yaml (the variants: name, title, overrides, first phase) and
    conf/beyond/report.yaml (scenario groups, the multi-source layout, folders), both read by
    this stage alone; conf/metrics/, conf/report/ (the agents' display names), the scenarios'
    target envs (what success is there);
    ``<paths.target>/<scenario>/`` curves, evaluation and outcomes (full DATL_AN-MF, and the main
    grid's agents that stand for a variant: DATL_AN-TF for ``tf_fitness``);
    ``<root>/<variant>/target/<scenario>/`` the same of every rerun variant (agent datlan_mf;
    ``root`` of conf/beyond/ablations.yaml, data/beyond);
    ``<root>/multi/metrics/<scenario>/`` metrics and curves of the multi-source and beyond single-source
    scenarios, ``<paths.metrics>/<scenario>/`` of those of the main grid (S3).
Writes ``<output>/`` (reports/beyond, replaced as a whole)
    ``README.md`` (the page), ``tables/`` (CSV, markdown), ``figures/ablations.png``,
    ``metrics.json`` (headline numbers per variant and scenario, ``dvc exp show``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import pandas as pd
from omegaconf import OmegaConf

from datlan.envs import make_env
from datlan.io import read_frame, write_text
from datlan.io.figures import save_figure
from datlan.metrics import STEPS, VICTORY, SuccessTarget, metrics_wide, per_seed_metrics
from datlan.report.ablations import BeyondReportConfig, Variant, build_beyond_report, variants_from_mapping
from stages._common import CONF_DIR, CURVES, EVALUATION, METRICS, OUTCOMES, Stage, stage_main

__all__ = ["run", "main", "Layout", "load_config", "success_target", "learning_tables"]

#: The variants (PIPE's file, the beyond pipeline's one source of truth) and this report's settings.
ABLATIONS_FILE = CONF_DIR / "beyond" / "ablations.yaml"
REPORT_FILE = CONF_DIR / "beyond" / "report.yaml"
#: What the error of a missing beyond artifact tells the user to run.
BEYOND = "beyond/dvc.yaml"


@dataclass(frozen=True)
class Layout:
    """Where the beyond pipeline's runs are (conf/beyond/ablations.yaml: ``root``, ``multi_source.name``)."""

    root: str
    multi: str

    def variant_target(self, variant: str, scenario: str) -> str:
        return f"{self.root}/{variant}/target/{scenario}"

    def multi_metrics(self, scenario: str) -> str:
        return f"{self.root}/{self.multi}/metrics/{scenario}"


def load_config(report_file=REPORT_FILE, ablations_file=ABLATIONS_FILE
                ) -> tuple[BeyondReportConfig, tuple[Variant, ...], Layout]:
    """The report's settings, the variants and the runs' layout, checked (a wrong key fails naming
    the file and the key)."""
    from datlan.config import ConfigError

    try:
        config = BeyondReportConfig.from_mapping(OmegaConf.to_container(OmegaConf.load(report_file), resolve=True),
                                                 str(report_file))
        plan = OmegaConf.to_container(OmegaConf.load(ablations_file), resolve=True)
        variants = variants_from_mapping(plan, str(ablations_file))
    except (OSError, ValueError) as err:
        raise ConfigError(str(err)) from None
    root, multi = plan.get("root"), (plan.get("multi_source") or {}).get("name")
    if not isinstance(root, str) or not root or not isinstance(multi, str) or not multi:
        raise ConfigError(f"{ablations_file}: needs `root` (the beyond runs' folder, data/beyond) and "
                          f"`multi_source.name` (its multi-source folder), got root={root!r}, name={multi!r}")
    unknown = [v.name for v in variants if v.first_phase is None and v.name not in config.main_agents]
    if unknown:
        raise ConfigError(f"{ablations_file}: variants {unknown} rerun no phase (first_phase: null) but are not an "
                          f"agent of the main grid; add them to main_agents in {report_file}, or give a first_phase")
    return config, variants, Layout(root.rstrip("/"), multi)


def success_target(world) -> SuccessTarget:
    """What a successful final level is in ``world``, as compute_metrics judges it (docs/metrics.md,
    "Learned runs"): a short path over the learning and the evaluation starts (Four Room), a victory (Combat)."""
    if not world.discrete:
        return SuccessTarget(VICTORY)
    from datlan.envs.planning import optimal_mean_steps

    return SuccessTarget(STEPS, optimal_steps=optimal_mean_steps(world, world.start_states),
                         optimal_eval_steps=optimal_mean_steps(world, world.eval_starts))


def learning_tables(stage: Stage, folder: str, producer: str, scenario: str, agent: str, label: str
                    ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``agent``'s curves (with each episode's ``success``) and evaluation in ``folder``, relabelled ``label``."""
    frames = []
    for name, schema in ((CURVES, "learning_curves"), (EVALUATION, "evaluation_episodes"),
                         (OUTCOMES, "episode_outcomes")):
        frame = stage.read(read_frame, f"{folder}/{name}", producer, schema=schema)
        frame = frame[frame["agent"] == agent].reset_index(drop=True)
        if frame.empty:
            raise ValueError(f"{folder}/{name} holds no runs of agent {agent!r}; it is made by {producer}")
        frame["scenario"], frame["agent"] = scenario, label
        frames.append(frame)
    curves, evaluation, outcomes = frames
    keys = ["scenario", "agent", "seed", "episode"]
    curves = curves.merge(outcomes[[*keys, "success"]], on=keys, how="left", validate="one_to_one")
    if curves["success"].isna().any():
        raise ValueError(f"{folder}: episode outcomes are missing for some episodes of {agent}; rerun {producer}")
    return curves.astype({"success": bool}), evaluation


def _ablation_runs(stage: Stage, config: BeyondReportConfig, variants: Sequence[Variant], layout: Layout,
                   scenarios: Mapping[str, Any]) -> tuple[pd.DataFrame, pd.DataFrame]:
    curves, per_seed = [], []
    for name in config.scenarios:
        scenario = scenarios[name]
        at = stage.for_scenario(scenario)  # its seeds: the scenario's world set may run fewer
        main = f"{stage.cfg.paths.target}/{name}"
        runs = [learning_tables(at, main, "learn_target", name, config.reference, config.reference)]
        for v in variants:
            if v.first_phase is None:
                runs.append(learning_tables(at, main, "learn_target", name, config.main_agents[v.name], v.name))
            else:
                folder = layout.variant_target(v.name, name)
                runs.append(learning_tables(at, folder, BEYOND, name, config.reference, v.name))
        scenario_curves = pd.concat([c for c, _ in runs], ignore_index=True)
        evaluation = pd.concat([e for _, e in runs], ignore_index=True)
        target = make_env(scenario.target)
        per_seed.append(per_seed_metrics(scenario_curves, evaluation, stage.cfg.metrics,
                                         {target.name: success_target(target)}))
        curves.append(scenario_curves)
    return pd.concat(curves, ignore_index=True), pd.concat(per_seed, ignore_index=True)


def _multi_runs(stage: Stage, config: BeyondReportConfig, layout: Layout, scenarios: Mapping[str, Any]
                ) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    spec = config.multi_source
    curves, metrics, sources = [], [], {}
    for name in spec.scenarios:
        scenario = scenarios[name]
        if scenario.target.name != spec.target:
            raise ValueError(f"multi_source lists {name}, whose target is {scenario.target.name}, not {spec.target}; "
                             f"list only scenarios into {spec.target} ({REPORT_FILE})")
        at = stage.for_scenario(scenario)
        main = name in spec.in_main_grid
        folder = f"{stage.cfg.paths.metrics}/{name}" if main else layout.multi_metrics(name)
        producer = "compute_metrics" if main else BEYOND
        metrics.append(at.read(read_frame, f"{folder}/{METRICS}", producer, schema="metrics"))
        curves.append(at.read(read_frame, f"{folder}/{CURVES}", producer, schema="learning_curves"))
        sources[name] = [s.name for s in getattr(scenario, "sources", (scenario.source,))]
    return pd.concat(curves, ignore_index=True), metrics_wide(pd.concat(metrics, ignore_index=True)), sources


def run(stage: Stage, loaded: tuple[BeyondReportConfig, Sequence[Variant], Layout] | None = None) -> None:
    """The report; ``loaded`` (settings, variants, layout) defaults to conf/beyond/'s files (:func:`load_config`)."""
    config, variants, layout = loaded or load_config()
    # each scenario's config once (a composition takes about a second)
    names = dict.fromkeys([*config.scenarios, *config.multi_source.scenarios])
    scenarios = {name: stage.scenario_config(name) for name in names}
    curves, per_seed = _ablation_runs(stage, config, variants, layout, scenarios)
    for row in per_seed.itertuples(index=False):
        stage.log_run(row.scenario, row.agent, row.seed, learned=float(row.learned),
                      interactions=float(row.interactions))
    multi = _multi_runs(stage, config, layout, scenarios) if config.multi_source.scenarios else (None, None, None)
    profile = stage.cfg.profile
    line = (f"Profile `{profile.name}`: {len(profile.seeds)} seeds x {profile.n_episodes} episodes (fewer seeds where "
            "the profile caps a world set, profile.max_seeds: the tables give each scenario's count).")
    report = build_beyond_report(curves, per_seed, variants, config, stage.cfg.metrics, *multi, run_line=line,
                                 label=stage.cfg.report.label)
    stage.log.info("beyond report: %d scenarios x %d variants, %d multi-source scenarios", len(config.scenarios),
                   len(variants), len(config.multi_source.scenarios))
    from stages.provenance import metrics_json

    with stage.output(config.paths["output"]) as out:
        for relative, text in report.texts.items():
            if relative == "metrics.json":  # its "provenance" entry: docs/artifacts.md, "Provenance"
                text = metrics_json(text, stage.metadata())
            write_text(out / relative, text)
        for relative, figure in report.figures.items():
            save_figure(figure, out / relative, dpi=report.dpi)


main = stage_main("beyond_report", run, needs="none", reads=("metrics", "report"))

if __name__ == "__main__":
    main()
