# The DATL_AN pipeline: nine phases (README, "The pipeline"), each a DVC stage running one thin
# Hydra app. Stages over environments or scenarios use `foreach` over the dictionaries below,
# so that each instance is named after its item (explore@env1, train_dann@S3) and knows the
# environments it reads; the seeds of the profile run inside each stage.
#
# Which profile runs is `profile` in params.yaml (`python -m stages.repro --profile smoke` sets it
# and calls `dvc repro`). Output folders come from conf/paths/default.yaml, which the stages
# read too, so each path is named once.
vars:
  - conf/paths/default.yaml
  # Every environment, with its family: its conf/env/<family>_base.yaml holds the shared values.
  - envs:
      env1: fourroom
      env2: fourroom
      env3: fourroom
      env4: fourroom
      env5: fourroom
      # The large set (docs/worlds.md, "The large set"): the 23x23-27x27 worlds of before issue 16,
      # which the order-5 learner cannot represent; scenarios L1-L4 show where the method breaks.
      large_env1: fourroom
      large_env2: fourroom
      large_env3: fourroom
      large_env4: fourroom
      large_env5: fourroom
      game1: combat
      game2: combat
      game3: combat
      game4: combat
      game5: combat
      game6: combat
    # Source environments: learned once, shared by the scenarios that transfer from them (SPEC 1).
    sources:
      env1: fourroom
      large_env1: fourroom
      game1: combat
      game3: combat
      game5: combat
    # Target environments: the baselines learn them without transfer (SPEC 1).
    targets:
      env2: fourroom
      env3: fourroom
      env4: fourroom
      env5: fourroom
      large_env2: fourroom
      large_env3: fourroom
      large_env4: fourroom
      large_env5: fourroom
      game2: combat
      game4: combat
      game6: combat
    # The scenarios of conf/scenario/ (tests/pipeline/test_dvc.py checks they agree), in that
    # folder's (sorted) order: L1-L4 are S1-S4 on the large set.
    scenarios:
      L1: {source: large_env1, target: large_env2, family: fourroom}
      L2: {source: large_env1, target: large_env3, family: fourroom}
      L3: {source: large_env1, target: large_env4, family: fourroom}
      L4: {source: large_env1, target: large_env5, family: fourroom}
      S1: {source: env1, target: env2, family: fourroom}
      S2: {source: env1, target: env3, family: fourroom}
      S3: {source: env1, target: env4, family: fourroom}
      S4: {source: env1, target: env5, family: fourroom}
      S5: {source: game1, target: game2, family: combat}
      S6: {source: game3, target: game4, family: combat}
      S7: {source: game5, target: game6, family: combat}

stages:
  # 1. Random episodes in every environment: connectivity-graph data and DANN target samples.
  explore:
    foreach: ${envs}
    do:
      cmd: python -m stages.explore env=${key} profile=${profile}
      params:
        - profile
      deps:
        - stages/explore.py
        - stages/__init__.py
        - stages/_common.py
        - stages/_parallel.py
        - datlan/__init__.py
        - datlan/agents
        - datlan/config.py
        - datlan/envs
        - datlan/features
        - datlan/io
        - datlan/rng.py
        - datlan/skills
        - datlan/transfer
        - conf/config.yaml
        - conf/profile
        - conf/agent/gsl.yaml
        - conf/env/${key}.yaml
        - conf/env/${item}_base.yaml
      outs:
        - ${paths.explore}/${key}

  # 2. Connectivity graph, accessible regions and options of every environment (SPEC 5).
  #    Before source learning, because GSL learns with these skills.
  extract_skills:
    foreach: ${envs}
    do:
      cmd: python -m stages.extract_skills env=${key} profile=${profile}
      params:
        - profile
      deps:
        - stages/extract_skills.py
        - stages/__init__.py
        - stages/_common.py
        - stages/_parallel.py
        - datlan/__init__.py
        - datlan/agents
        - datlan/config.py
        - datlan/envs
        - datlan/features
        - datlan/io
        - datlan/rng.py
        - datlan/skills
        - datlan/transfer
        - conf/config.yaml
        - conf/profile
        - conf/agent/gsl.yaml
        - conf/env/${key}.yaml
        - conf/env/${item}_base.yaml
        - ${paths.explore}/${key}
      outs:
        - ${paths.skills}/${key}

  # 3. GSL learns each source environment; top-level and option weights are saved.
  learn_source:
    foreach: ${sources}
    do:
      cmd: python -m stages.learn_source env=${key} profile=${profile}
      params:
        - profile
      deps:
        - stages/learn_source.py
        - stages/__init__.py
        - stages/_common.py
        - stages/_parallel.py
        - stages/extract_skills.py
        - datlan/__init__.py
        - datlan/agents
        - datlan/config.py
        - datlan/envs
        - datlan/features
        - datlan/io
        - datlan/rng.py
        - datlan/skills
        - datlan/transfer
        - conf/config.yaml
        - conf/profile
        - conf/agent/datlan_mf.yaml
        - conf/agent/gsl.yaml
        - conf/env/${key}.yaml
        - conf/env/${item}_base.yaml
        - ${paths.explore}/${key}
        - ${paths.skills}/${key}
      outs:
        - ${paths.source}/${key}

  # 4. Source and target samples x of paper eq. 3-4, source samples labelled by skill id.
  export_samples:
    foreach: ${scenarios}
    do:
      cmd: python -m stages.export_samples scenario=${key} profile=${profile}
      params:
        - profile
      deps:
        - stages/export_samples.py
        - stages/__init__.py
        - stages/_common.py
        - stages/_parallel.py
        - datlan/__init__.py
        - datlan/agents
        - datlan/config.py
        - datlan/envs
        - datlan/features
        - datlan/io
        - datlan/rng.py
        - datlan/skills
        - datlan/transfer
        - conf/config.yaml
        - conf/profile
        - conf/agent
        - conf/scenario/${key}.yaml
        - conf/env/${item.source}.yaml
        - conf/env/${item.target}.yaml
        - conf/env/${item.family}_base.yaml
        - ${paths.source}/${item.source}
        - ${paths.skills}/${item.source}
        - ${paths.explore}/${item.target}
      outs:
        - ${paths.samples}/${key}

  # 5. The domain-adversarial network: target skill ids and embeddings (SPEC 7).
  train_dann:
    foreach: ${scenarios}
    do:
      cmd: python -m stages.train_dann scenario=${key} profile=${profile}
      params:
        - profile
      deps:
        - stages/train_dann.py
        - stages/__init__.py
        - stages/_common.py
        - stages/_parallel.py
        - datlan/__init__.py
        - datlan/agents
        - datlan/config.py
        - datlan/envs
        - datlan/features
        - datlan/io
        - datlan/rng.py
        - datlan/skills
        - datlan/transfer
        - conf/config.yaml
        - conf/profile
        - conf/dann
        - conf/scenario/${key}.yaml
        - conf/env/${item.source}.yaml
        - conf/env/${item.target}.yaml
        - conf/env/${item.family}_base.yaml
        - ${paths.samples}/${key}
      outs:
        - ${paths.dann}/${key}

  # 6. The KNN filter and the inter-task mapping M.
  filter_knn:
    foreach: ${scenarios}
    do:
      cmd: python -m stages.filter_knn scenario=${key} profile=${profile}
      params:
        - profile
      deps:
        - stages/filter_knn.py
        - stages/__init__.py
        - stages/_common.py
        - stages/_parallel.py
        - datlan/__init__.py
        - datlan/agents
        - datlan/config.py
        - datlan/envs
        - datlan/features
        - datlan/io
        - datlan/rng.py
        - datlan/skills
        - datlan/transfer
        - conf/config.yaml
        - conf/profile
        - conf/knn
        - conf/scenario/${key}.yaml
        - conf/env/${item.source}.yaml
        - conf/env/${item.target}.yaml
        - conf/env/${item.family}_base.yaml
        - ${paths.samples}/${key}
        - ${paths.dann}/${key}
      outs:
        - ${paths.knn}/${key}

  # 7a. SARSA, GSL and SCL learn each target without transfer.
  learn_baselines:
    foreach: ${targets}
    do:
      cmd: python -m stages.learn_baselines env=${key} profile=${profile}
      params:
        - profile
      deps:
        - stages/learn_baselines.py
        - stages/__init__.py
        - stages/_common.py
        - stages/_parallel.py
        - stages/extract_skills.py
        - datlan/__init__.py
        - datlan/agents
        - datlan/config.py
        - datlan/envs
        - datlan/features
        - datlan/io
        - datlan/rng.py
        - datlan/skills
        - datlan/transfer
        - conf/config.yaml
        - conf/profile
        - conf/agent/gsl.yaml
        - conf/agent/sarsa.yaml
        - conf/agent/scl.yaml
        - conf/env
        - conf/scenario
        - ${paths.skills}/${key}
      outs:
        - ${paths.baselines}/${key}

  # 7b. DATL_AN-MF and -TF: fitness, Algorithm 1, gestation, target learning.
  learn_target:
    foreach: ${scenarios}
    do:
      cmd: python -m stages.learn_target scenario=${key} profile=${profile}
      params:
        - profile
      deps:
        - stages/learn_target.py
        - stages/__init__.py
        - stages/_common.py
        - stages/_parallel.py
        - stages/export_samples.py
        - datlan/__init__.py
        - datlan/agents
        - datlan/config.py
        - datlan/envs
        - datlan/features
        - datlan/io
        - datlan/rng.py
        - datlan/skills
        - datlan/transfer
        - conf/config.yaml
        - conf/profile
        - conf/agent
        - conf/scenario/${key}.yaml
        - conf/env/${item.source}.yaml
        - conf/env/${item.target}.yaml
        - conf/env/${item.family}_base.yaml
        - ${paths.explore}/${item.target}
        - ${paths.skills}/${item.source}
        - ${paths.source}/${item.source}
        - ${paths.samples}/${key}
        - ${paths.dann}/${key}
        - ${paths.knn}/${key}
      outs:
        - ${paths.target}/${key}

  # 8. Taylor & Stone metrics for every agent and seed of a scenario (SPEC 8).
  compute_metrics:
    foreach: ${scenarios}
    do:
      cmd: python -m stages.compute_metrics scenario=${key} profile=${profile}
      params:
        - profile
      deps:
        - stages/compute_metrics.py
        - stages/__init__.py
        - stages/_common.py
        - datlan/__init__.py
        - datlan/agents
        - datlan/config.py
        - datlan/envs
        - datlan/features
        - datlan/io
        - datlan/metrics
        - datlan/rng.py
        - datlan/skills
        - datlan/transfer
        - conf/config.yaml
        - conf/profile
        - conf/metrics
        - conf/scenario/${key}.yaml
        - conf/env/${item.source}.yaml
        - conf/env/${item.target}.yaml
        - conf/env/${item.family}_base.yaml
        - ${paths.target}/${key}
        - ${paths.baselines}/${item.target}
      outs:
        - ${paths.metrics}/${key}

  # 9. Tables and figures beside the paper's numbers. The report is small and meant to be read
  #    on the forge: git tracks it (cache: false); reports/ is replaced as a whole.
  report:
    cmd: python -m stages.report profile=${profile}
    params:
      - profile
    deps:
      - stages/report.py
      - stages/__init__.py
      - stages/_common.py
      - datlan/__init__.py
      - datlan/agents
      - datlan/config.py
      - datlan/envs
      - datlan/features
      - datlan/io
      - datlan/metrics
      - datlan/plots
      - datlan/report
      - datlan/rng.py
      - datlan/skills
      - datlan/transfer
      - conf/config.yaml
      - conf/profile
      - conf/env
      - conf/metrics
      - conf/report
      - conf/scenario
      - ${paths.metrics}
      - ${paths.skills}
      - ${paths.samples}
      - ${paths.dann}
      - ${paths.knn}
    outs:
      - ${paths.reports}/README.md:
          cache: false
      - ${paths.reports}/tables:
          cache: false
      - ${paths.reports}/plots:
          cache: false
      - ${paths.reports}/figures:
          cache: false
    metrics:
      - ${paths.reports}/metrics.json:
          cache: false

# `dvc plots show` (DVC 3 top-level plots): one plot per scenario and quantity with a line per
# agent (the report's CSV curves: mean over seeds per episode, unsmoothed), then the report's
# PNG figures as image plots. Paths are literal (`reports` is paths.reports of
# conf/paths/default.yaml); the agents are those conf/report/default.yaml styles.
plots:
  - return_S1:
      title: "S1: return per episode, mean over seeds"
      template: linear
      x: episode
      y_label: return
      y:
        reports/plots/return_S1.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - return_S2:
      title: "S2: return per episode, mean over seeds"
      template: linear
      x: episode
      y_label: return
      y:
        reports/plots/return_S2.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - return_S3:
      title: "S3: return per episode, mean over seeds"
      template: linear
      x: episode
      y_label: return
      y:
        reports/plots/return_S3.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - return_S4:
      title: "S4: return per episode, mean over seeds"
      template: linear
      x: episode
      y_label: return
      y:
        reports/plots/return_S4.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - return_S5:
      title: "S5: return per episode, mean over seeds"
      template: linear
      x: episode
      y_label: return
      y:
        reports/plots/return_S5.csv: [sarsa, gsl, scl, datlan_mf, datlan_tf]
  - return_S6:
      title: "S6: return per episode, mean over seeds"
      template: linear
      x: episode
      y_label: return
      y:
        reports/plots/return_S6.csv: [sarsa, gsl, scl, datlan_mf, datlan_tf]
  - return_S7:
      title: "S7: return per episode, mean over seeds"
      template: linear
      x: episode
      y_label: return
      y:
        reports/plots/return_S7.csv: [sarsa, gsl, scl, datlan_mf, datlan_tf]
  - return_L1:
      title: "L1: return per episode, mean over seeds"
      template: linear
      x: episode
      y_label: return
      y:
        reports/plots/return_L1.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - return_L2:
      title: "L2: return per episode, mean over seeds"
      template: linear
      x: episode
      y_label: return
      y:
        reports/plots/return_L2.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - return_L3:
      title: "L3: return per episode, mean over seeds"
      template: linear
      x: episode
      y_label: return
      y:
        reports/plots/return_L3.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - return_L4:
      title: "L4: return per episode, mean over seeds"
      template: linear
      x: episode
      y_label: return
      y:
        reports/plots/return_L4.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - steps_S1:
      title: "S1: steps per episode, mean over seeds"
      template: linear
      x: episode
      y_label: steps per episode
      y:
        reports/plots/steps_S1.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - steps_S2:
      title: "S2: steps per episode, mean over seeds"
      template: linear
      x: episode
      y_label: steps per episode
      y:
        reports/plots/steps_S2.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - steps_S3:
      title: "S3: steps per episode, mean over seeds"
      template: linear
      x: episode
      y_label: steps per episode
      y:
        reports/plots/steps_S3.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - steps_S4:
      title: "S4: steps per episode, mean over seeds"
      template: linear
      x: episode
      y_label: steps per episode
      y:
        reports/plots/steps_S4.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - steps_S5:
      title: "S5: steps per episode, mean over seeds"
      template: linear
      x: episode
      y_label: steps per episode
      y:
        reports/plots/steps_S5.csv: [sarsa, gsl, scl, datlan_mf, datlan_tf]
  - steps_S6:
      title: "S6: steps per episode, mean over seeds"
      template: linear
      x: episode
      y_label: steps per episode
      y:
        reports/plots/steps_S6.csv: [sarsa, gsl, scl, datlan_mf, datlan_tf]
  - steps_S7:
      title: "S7: steps per episode, mean over seeds"
      template: linear
      x: episode
      y_label: steps per episode
      y:
        reports/plots/steps_S7.csv: [sarsa, gsl, scl, datlan_mf, datlan_tf]
  - steps_L1:
      title: "L1: steps per episode, mean over seeds"
      template: linear
      x: episode
      y_label: steps per episode
      y:
        reports/plots/steps_L1.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - steps_L2:
      title: "L2: steps per episode, mean over seeds"
      template: linear
      x: episode
      y_label: steps per episode
      y:
        reports/plots/steps_L2.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - steps_L3:
      title: "L3: steps per episode, mean over seeds"
      template: linear
      x: episode
      y_label: steps per episode
      y:
        reports/plots/steps_L3.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - steps_L4:
      title: "L4: steps per episode, mean over seeds"
      template: linear
      x: episode
      y_label: steps per episode
      y:
        reports/plots/steps_L4.csv: [sarsa, gsl, datlan_mf, datlan_tf]
  - reports/figures/figure4.png
  - reports/figures/figure5.png
  - reports/figures/aggregate_iqm.png
  - reports/figures/interaction_shares.png
  - reports/figures/regions_S1.png
  - reports/figures/regions_S2.png
  - reports/figures/regions_S3.png
  - reports/figures/regions_S4.png
  - reports/figures/regions_S5.png
  - reports/figures/regions_S6.png
  - reports/figures/regions_S7.png
  - reports/figures/regions_L1.png
  - reports/figures/regions_L2.png
  - reports/figures/regions_L3.png
  - reports/figures/regions_L4.png
  - reports/figures/embedding_S1.png
  - reports/figures/embedding_S2.png
  - reports/figures/embedding_S3.png
  - reports/figures/embedding_S4.png
  - reports/figures/embedding_S5.png
  - reports/figures/embedding_S6.png
  - reports/figures/embedding_S7.png
  - reports/figures/embedding_L1.png
  - reports/figures/embedding_L2.png
  - reports/figures/embedding_L3.png
  - reports/figures/embedding_L4.png
