# The primary config every stage composes (`python -m stages.NAME scenario=S3`).
# Per-environment stages (explore, extract_skills, learn_source, learn_baselines) take `env=envX`;
# per-scenario stages take `scenario=SX`, whose file pulls its source and target environments.
defaults:
  - env: null
  - scenario: null
  - agent@agents.sarsa: sarsa
  - agent@agents.gsl: gsl
  - agent@agents.scl: scl
  - agent@agents.datlan_mf: datlan_mf
  - agent@agents.datlan_tf: datlan_tf
  - dann: default
  - knn: default
  - metrics: default
  - report: default
  - paths: default
  - workers: default
  # Last, so that a profile may shrink any group's numbers (episodes, epochs) for a quick run.
  - profile: default
  # Multiruns run their jobs in parallel on this machine; `hydra/launcher=slurm` for a cluster.
  - override hydra/launcher: local
  # `--help` opens with the stage's own description (conf/hydra/help/stage.yaml).
  - override hydra/help: stage
  - _self_

hydra:
  # Hydra's own files (config snapshots, job logs) live under the git-ignored logs/, never in
  # a DVC output. The time stamp keeps runs apart; artifacts do not depend on it.
  run:
    dir: logs/runs/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S-%f}
  sweep:
    dir: logs/multirun/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S-%f}
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}
  job:
    chdir: false
  # At the start of every job, one log line: the git commit and whether tracked files differ
  # from it (stages/provenance.py). Artifacts never record the commit (docs/artifacts.md, "Provenance").
  callbacks:
    log_commit:
      _target_: stages.provenance.LogCommit
