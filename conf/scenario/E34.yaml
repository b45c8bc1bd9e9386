# E34 (beyond the paper: the single-source comparison of the multi-source scenarios M1/M2, issue 14):
# env3 -> env4, one of their sources alone (S3 is env1 -> env4 in the main grid). Not run by the main DAG
# (dvc.yaml's items.scenarios): the beyond pipeline (beyond/dvc.yaml) runs it, with learn_source on env3.
defaults:
  - /env@source: env3
  - /env@target: env4
  - _self_

name: E34
kind: homogeneous
pipeline: beyond
# as M1 and M2; SARSA and GSL are the main grid's baselines on env4
agents: [sarsa, gsl, datlan_mf]
