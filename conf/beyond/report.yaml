# The beyond-the-paper report (python -m stages.beyond_report; docs/ablations.md), read by that stage
# alone (datlan.report.ablations.BeyondReportConfig): conf/config.yaml does not compose it. The
# variants themselves are conf/beyond/ablations.yaml's.

# The ablation table's scenarios, by group (the figure's columns): the main grid's scenario
# groups of conf/report/default.yaml (the paper's Tables 1-2 and the large set).
groups:
  Four Room: [S1, S2, S3, S4]
  Combat: [S5, S6, S7]
  Large Four Room: [L1, L2, L3, L4]
# Full DATL_AN-MF, the agent of the main grid every variant is compared with (issue 14).
reference: datlan_mf
# Variants that are an agent of the main grid, not a rerun: MF against TF fitness is the main
# grid's DATL_AN-TF (docs/method.md, Learners: they differ only in the fitness rule).
main_agents:
  tf_fitness: datlan_tf

# Multi-source transfer (issue 14, Build 2; docs/transfer.md, "Several sources"): the pooled
# scenarios beside their single sources into the same target (conf/scenario/M1, M2: env1 + env2
# (+ env3) -> env4; S3 = env1 -> env4 is in the main grid, E24 and E34 are env2 and env3 alone).
multi_source:
  target: env4
  pooled: [M1, M2]
  single: [S3, E24, E34]
  # read from the main grid's paths.metrics; the others from <root>/<multi_source.name>/metrics of
  # conf/beyond/ablations.yaml (the beyond pipeline's compute_metrics)
  in_main_grid: [S3]
  # the agent shown, and the baseline of its jumpstart and transfer ratio (paper section 5
  # measures interactions against SARSA)
  agent: datlan_mf
  baseline: sarsa

# The report's folder, directly inside paths.reports: the main report keeps it when it replaces
# reports/ (stages/_common.py, FOREIGN_ENTRIES). The variants' and multi-source runs' folders are
# conf/beyond/ablations.yaml's (root, multi_source.name).
paths:
  output: reports/beyond

# Resamples of the bootstrap interval of the interactions ratio (conf/metrics/default.yaml's
# bootstrap_resamples) and their root seed (make_rng(seed, "beyond", scenario, variant)).
bootstrap_resamples: 10000
seed: 0
# The figure: PNG resolution (conf/report/default.yaml's dpi) and inches per panel.
dpi: 120
panel_size: [4.2, 3.6]
