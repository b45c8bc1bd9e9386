# M2 (beyond the paper: multi-source transfer, issue 14; docs/transfer.md, "Several sources"): env1, env2 and
# env3 pooled into one source domain -> env4, S3's target; M1 with a third source (env3: env1 with an
# obstacle in each room). Not run by the main DAG (dvc.yaml's items.scenarios): the beyond pipeline
# (beyond/dvc.yaml) runs it, with learn_source on env2 and env3 as well.
defaults:
  - /env@source: env1
  - /env@extra_sources.env2: env2
  - /env@extra_sources.env3: env3
  - /env@target: env4
  - _self_

name: M2
kind: homogeneous
pipeline: beyond
# against its single sources: S3 (env1 -> env4, main grid), E24 and E34
agents: [sarsa, gsl, datlan_mf]
