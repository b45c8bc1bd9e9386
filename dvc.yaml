# The DATL_AN pipeline: nine phases in ten DVC stages (README, "The pipeline"; phase 7 is two), each one
# thin Hydra app as a multirun over the phase's environments or scenarios (`-m env=env1,env2,...`,
# Hydra's basic launcher: one item after the other in one process, the seeds of each item on the
# stage's worker processes). One stage per phase, not one per item: DVC parses dvc.yaml and
# dvc.lock in pure Python several times per stage, about 10 s per stage instance at the 104
# instances a stage per item made (docs/developing.md, "Where the paper profile's time goes").
#
# Which profile runs is `profile` in params.yaml (`python -m stages.repro --profile smoke` sets it
# and calls `dvc repro`). Output folders come from conf/paths/default.yaml, which the stages
# read too, so each path is named once.
vars:
  - conf/paths/default.yaml
  # The items each phase runs over (tests/pipeline/test_dvc.py checks them against conf/scenario/).
  - items:
      # The scenarios of conf/scenario/, in that folder's (sorted) order: L1-L4 are S1-S4 on the
      # large set (docs/worlds.md, "The large set"), the 23x23-27x27 worlds of before issue 16,
      # which the order-5 learner cannot represent; they show where the method breaks.
      scenarios: L1,L2,L3,L4,S1,S2,S3,S4,S5,S6,S7
      # Source environments: learned once, shared by the scenarios that transfer from them.
      sources: env1,large_env1,game1,game3,game5
      # Target environments: the baselines learn them without transfer.
      targets: env2,env3,env4,env5,large_env2,large_env3,large_env4,large_env5,game2,game4,game6
      # Every environment: the sources, then the targets.
      envs: env1,large_env1,game1,game3,game5,env2,env3,env4,env5,large_env2,large_env3,large_env4,large_env5,game2,game4,game6

stages:
  # 1. Random episodes in every environment: connectivity-graph data and DANN target samples.
  explore:
    cmd: python -m stages.explore -m env=${items.envs} profile=${profile} hydra/launcher=basic
    params:
      - profile
      - agents.gsl
    deps:
      - stages/explore.py
      - stages/__init__.py
      - stages/_common.py
      - stages/_parallel.py
      - stages/deps.py
      - stages/params.py
      - stages/provenance.py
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
      - conf/agent/engine
      - conf/agent/gsl.yaml
      - conf/env
    outs:
      - ${paths.explore}

  # 2. Connectivity graph, accessible regions and options of every environment.
  #    Before source learning, because GSL learns with these skills.
  extract_skills:
    cmd: python -m stages.extract_skills -m env=${items.envs} profile=${profile} hydra/launcher=basic
    params:
      - profile
      - agents.gsl
    deps:
      - stages/extract_skills.py
      - stages/__init__.py
      - stages/_common.py
      - stages/_parallel.py
      - stages/_upstream.py
      - stages/deps.py
      - stages/params.py
      - stages/provenance.py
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
      - conf/agent/engine
      - conf/agent/gsl.yaml
      - conf/env
      - ${paths.explore}
    outs:
      - ${paths.skills}

  # 3. GSL learns each source environment; top-level and option weights are saved.
  learn_source:
    cmd: python -m stages.learn_source -m env=${items.sources} profile=${profile} hydra/launcher=basic
    params:
      - profile
      - agents.datlan_mf
      - agents.gsl
    deps:
      - stages/learn_source.py
      - stages/__init__.py
      - stages/_common.py
      - stages/_parallel.py
      - stages/_upstream.py
      - stages/deps.py
      - stages/params.py
      - stages/provenance.py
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
      - conf/agent/engine
      - conf/agent/gsl.yaml
      - conf/env
      - ${paths.explore}
      - ${paths.skills}
    outs:
      - ${paths.source}

  # 4. Source and target samples x of paper eq. 3-4, source samples labelled by skill id.
  export_samples:
    cmd: python -m stages.export_samples -m scenario=${items.scenarios} profile=${profile} hydra/launcher=basic
    params:
      - profile
      - agents
    deps:
      - stages/export_samples.py
      - stages/__init__.py
      - stages/_common.py
      - stages/_parallel.py
      - stages/_upstream.py
      - stages/deps.py
      - stages/params.py
      - stages/provenance.py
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
      - conf/env
      - conf/scenario
      - ${paths.explore}
      - ${paths.source}
    outs:
      - ${paths.samples}

  # 5. The domain-adversarial network: target skill ids and embeddings.
  train_dann:
    cmd: python -m stages.train_dann -m scenario=${items.scenarios} profile=${profile} hydra/launcher=basic
    params:
      - profile
      - dann
    deps:
      - stages/train_dann.py
      - stages/__init__.py
      - stages/_common.py
      - stages/_parallel.py
      - stages/deps.py
      - stages/params.py
      - stages/provenance.py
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
      - conf/env
      - conf/scenario
      - ${paths.samples}
    outs:
      - ${paths.dann}

  # 6. The KNN filter and the inter-task mapping M.
  filter_knn:
    cmd: python -m stages.filter_knn -m scenario=${items.scenarios} profile=${profile} hydra/launcher=basic
    params:
      - profile
      - knn
    deps:
      - stages/filter_knn.py
      - stages/__init__.py
      - stages/_common.py
      - stages/_parallel.py
      - stages/deps.py
      - stages/params.py
      - stages/provenance.py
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
      - conf/env
      - conf/knn
      - conf/scenario
      - ${paths.samples}
      - ${paths.dann}
    outs:
      - ${paths.knn}

  # 7a. SARSA, GSL and SCL learn each target without transfer.
  learn_baselines:
    cmd: python -m stages.learn_baselines -m env=${items.targets} profile=${profile} hydra/launcher=basic
    params:
      - profile
      - agents.gsl
      - agents.sarsa
      - agents.scl
    deps:
      - stages/learn_baselines.py
      - stages/__init__.py
      - stages/_common.py
      - stages/_parallel.py
      - stages/_upstream.py
      - stages/deps.py
      - stages/params.py
      - stages/provenance.py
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
      - conf/agent/engine
      - conf/agent/gsl.yaml
      - conf/agent/sarsa.yaml
      - conf/agent/scl.yaml
      - conf/env
      - conf/scenario
      - ${paths.explore}
      - ${paths.skills}
    outs:
      - ${paths.baselines}

  # 7b. DATL_AN-MF and -TF: fitness, Algorithm 1, gestation, target learning.
  learn_target:
    cmd: python -m stages.learn_target -m scenario=${items.scenarios} profile=${profile} hydra/launcher=basic
    params:
      - profile
      - agents
    deps:
      - stages/learn_target.py
      - stages/__init__.py
      - stages/_common.py
      - stages/_parallel.py
      - stages/_upstream.py
      - stages/deps.py
      - stages/params.py
      - stages/provenance.py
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
      - conf/env
      - conf/scenario
      - ${paths.explore}
      - ${paths.source}
      - ${paths.samples}
      - ${paths.dann}
      - ${paths.knn}
    outs:
      - ${paths.target}

  # 8. Taylor & Stone metrics for every agent and seed of a scenario.
  compute_metrics:
    cmd: python -m stages.compute_metrics -m scenario=${items.scenarios} profile=${profile} hydra/launcher=basic
    params:
      - profile
      - metrics
    deps:
      - stages/compute_metrics.py
      - stages/__init__.py
      - stages/_common.py
      - stages/deps.py
      - stages/params.py
      - stages/provenance.py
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
      - conf/env
      - conf/metrics
      - conf/scenario
      - ${paths.baselines}
      - ${paths.target}
    outs:
      - ${paths.metrics}

  # 9. Tables and figures beside the paper's numbers. The report is small and meant to be read
  #    on the forge: git tracks it (cache: false); reports/ is replaced as a whole.
  report:
    cmd: python -m stages.report profile=${profile}
    params:
      - profile
      - metrics
      - report
    deps:
      - stages/report.py
      - stages/__init__.py
      - stages/_common.py
      - stages/deps.py
      - stages/params.py
      - stages/provenance.py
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
      - ${paths.skills}
      - ${paths.samples}
      - ${paths.dann}
      - ${paths.knn}
      - ${paths.metrics}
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
