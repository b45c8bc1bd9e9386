# The report stage: tables beside the paper's numbers, figures, reports/README.md.
# Read by datlan.report.ReportConfig; the paper's numbers are in paper/datlan_an.yaml.
defaults:
  - paper: datlan_an
  - _self_

# Display name and colour per agent. Paper Figure 4: Sarsa orange, GSL green, DATL_AN blue;
# the others take free colours of the same palette.
agents:
  sarsa: {label: SARSA, color: "tab:orange"}
  gsl: {label: GSL, color: "tab:green"}
  scl: {label: SCL, color: "tab:purple"}
  datlan_mf: {label: DATL_AN-MF, color: "tab:blue"}
  datlan_tf: {label: DATL_AN-TF, color: "tab:red"}

# Which scenarios, agents and measures each table shows (paper Tables 1-3; docs/method.md, Learners: the tables'
# DATL_AN is DATL_AN-MF). return/steps are the measure metrics.performance names; return_other and
# steps_other the other one (final window or greedy), shown beside it. learned: "learned in k/n
# seeds" (docs/metrics.md, "Learned runs"); interactions to convergence exist for learned runs only.
# total_interactions is ours only (docs/method.md, Metrics: "also report total steps").
tables:
  table1:
    title: "Table 1: Four Room (S1-S4), Return and Steps, learned runs, interactions to convergence"
    scenarios: [S1, S2, S3, S4]
    agents: [datlan_mf, gsl, sarsa]
    measures: [return, steps, return_other, steps_other, learned, learned_greedy, interactions, total_interactions]
  table2:
    title: "Table 2: combat (S5-S7), Return and Steps, learned runs, interactions to convergence"
    scenarios: [S5, S6, S7]
    agents: [datlan_mf, gsl, scl, sarsa]
    measures: [return, steps, return_other, steps_other, victory_rate, learned, interactions, total_interactions]
  # The large set (docs/worlds.md): S1-S4 on the 23x23-27x27 worlds that the order-5 learner cannot
  # represent; the paper has no such table, so its columns stay empty and its claims are ours to check.
  table1_large:
    title: "Table 1, large set (L1-L4: S1-S4 on the worlds the order-5 learner cannot represent)"
    scenarios: [L1, L2, L3, L4]
    agents: [datlan_mf, gsl, sarsa]
    measures: [return, steps, return_other, steps_other, learned, learned_greedy, interactions, total_interactions]
  table3:
    title: "Table 3: Taylor & Stone transfer metrics of DATL_AN-MF against GSL"
    scenarios: [S1, S2, S3, S4, S5, S6, S7]
    agents: [datlan_mf]
    measures: [jumpstart, asymptotic_performance, transfer_ratio, time_to_threshold]

# The paper's qualitative claims, checked on the paper's own numbers and on ours (means over
# seeds). kind: chain (each agent beats the next), best (the first beats every other),
# positive (the value is > 0), reached (every seed reaches the threshold).
claims:
  # Section 5: skills (GSL, DATL_AN) need fewer experiences than SARSA, and "DATL_AN agent needs
  # less interaction with the environment since it benefits TL". Interactions claims compare
  # every run, one that did not learn ranked as needing more than any that did (docs/metrics.md).
  - {table: table1, measure: interactions, kind: chain, relation: "<", agents: [datlan_mf, gsl, sarsa]}
  # Section 5: "DATL_AN agent outperforms GSL ... in terms of mentioned metrics"; Table 1 orders
  # Return and Steps DATL_AN, GSL, SARSA in every scenario.
  - {table: table1, measure: return, kind: chain, relation: ">=", agents: [datlan_mf, gsl, sarsa]}
  - {table: table1, measure: steps, kind: chain, relation: "<=", agents: [datlan_mf, gsl, sarsa]}
  # The same three claims on the large set.
  - {table: table1_large, measure: interactions, kind: chain, relation: "<", agents: [datlan_mf, gsl, sarsa]}
  - {table: table1_large, measure: return, kind: chain, relation: ">=", agents: [datlan_mf, gsl, sarsa]}
  - {table: table1_large, measure: steps, kind: chain, relation: "<=", agents: [datlan_mf, gsl, sarsa]}
  # Section 5 on Table 2: "TL helps the agent to learn the problem with less number of
  # interactions ... DATL_AN agent can outperform other agents".
  - {table: table2, measure: interactions, kind: best, relation: "<", agents: [datlan_mf, gsl, scl, sarsa]}
  - {table: table2, measure: return, kind: best, relation: ">=", agents: [datlan_mf, gsl, scl, sarsa]}
  - {table: table2, measure: steps, kind: best, relation: "<=", agents: [datlan_mf, gsl, scl, sarsa]}
  # Section 5 on Table 3: "DATL_AN agent outperforms GSL ... in terms of these metrics": a
  # positive jumpstart and transfer ratio, a higher asymptote, and GSL's asymptote reached.
  - {table: table3, measure: jumpstart, kind: positive}
  - {table: table3, measure: transfer_ratio, kind: positive}
  - {table: table3, measure: asymptotic_performance, kind: chain, relation: ">", agents: [datlan_mf, gsl]}
  - {table: table3, measure: time_to_threshold, kind: reached}

# A claim that holds on the means is also called significant when every compared pair differs
# by a one-sided Welch t-test (a one-sample t-test for "positive") at this level.
significance_level: 0.05

figures:
  # Paper Figure 4: S1-S4, SARSA, GSL, DATL_AN; Figure 5: S5-S7 with all five agents.
  figure4: {scenarios: [S1, S2, S3, S4], agents: [sarsa, gsl, datlan_mf]}
  figure5: {scenarios: [S5, S6, S7], agents: [sarsa, gsl, scl, datlan_mf, datlan_tf]}
  # Each seed's curve is a trailing moving average over this many episodes (1 = raw) before the
  # mean and band over seeds; the figure titles state it.
  smoothing_window: 10
  # Bands: a Student t interval of the seed mean below this many seeds, a percentile bootstrap over
  # seeds from it on (the paper's 30 seeds, section 5). The IQM figure and the share error bars are
  # always bootstrapped. Resamples and the root seed of their make_rng generators.
  bootstrap_min_seeds: 30
  bootstrap_resamples: 2000
  bootstrap_seed: 0
  # Aggregate figure (interquartile mean over every run of a scenario group with stratified
  # bootstrap intervals, Agarwal et al. 2021): the per-seed metric, min-max normalised per scenario.
  aggregate_metric: final_return
  # Combat region figures: the agent's HP (10 at the start) split into this many equal ranges,
  # one panel each.
  region_hp_panels: 3
  # linear or symlog: early Four Room returns reach -10 per step over up to 10,000 steps.
  y_scale: linear
  # Inches per panel (width, height) and raster resolution; fixed so figures are byte-stable.
  panel_size: [4.5, 3.2]
  dpi: 120
  formats: [png, svg]

# The curated reports/metrics.json (`dvc metrics show`), per scenario: interactions to convergence
# as a % of the reference agent's (metrics.reference_agent, SARSA, paper section 5) for
# share_agents, the share of seeds that learned for learned_agents (docs/metrics.md, "Learned
# runs"), transfer_agent's jumpstart (paper Table 3), and how many claims held. Every other
# number is in tables/.
headline:
  share_agents: [gsl, datlan_mf]
  learned_agents: [datlan_mf]
  transfer_agent: datlan_mf
  # The paper's grid: 7 x 5 + 2 values; the large set's numbers (L1-L4) stay in the tables.
  scenarios: [S1, S2, S3, S4, S5, S6, S7]

# Folders inside reports/, as README.md links them: figures (PNG, SVG), tables (markdown, CSV,
# LaTeX), and the small CSV curves that `dvc plots show` renders.
figure_dir: figures
table_dir: tables
curve_dir: plots
