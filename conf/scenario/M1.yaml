# M1 (beyond the paper: multi-source transfer, issue 14; docs/transfer.md, "Several sources"): env1 and env2
# pooled into one source domain -> env4, S3's target. A pooled skill is a (source, skill) pair. The paper's
# conclusion names several sources as future work. The pooled source domain is one sample matrix, so the
# sources must share state variables and actions: Four Room worlds (the main grid's combat sources game1,
# game3, game5 have 1, 2 and 3 enemies, so no two of them pool). Not run by the main DAG (dvc.yaml's
# items.scenarios): the beyond pipeline (beyond/dvc.yaml) runs it, with learn_source on env2 as well.
defaults:
  - /env@source: env1
  - /env@extra_sources.env2: env2
  - /env@target: env4
  - _self_

name: M1
kind: homogeneous
pipeline: beyond
# against its single sources: S3 (env1 -> env4, main grid) and E24 (env2 -> env4); SARSA and GSL are
# the main grid's baselines on env4
agents: [sarsa, gsl, datlan_mf]
