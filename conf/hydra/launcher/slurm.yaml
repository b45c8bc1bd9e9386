# @package hydra.launcher
# The same multirun on a SLURM cluster (hydra-submitit-launcher):
#   python -m stages.learn_target -m scenario=S1,S2,S3,S4,S5,S6,S7 hydra/launcher=slurm
# Adjust partition/account to your cluster; artifacts land at the same paths as a local run,
# so the working tree must be on a shared file system.
defaults:
  - submitit_slurm

# Not the plugin's .submitit/%j, which leaves an empty folder named `%j`: submitit names its files
# by the job id, so one folder per sweep keeps the jobs apart (as in submitit.yaml).
submitit_folder: ${hydra.sweep.dir}/.submitit
timeout_min: 120
cpus_per_task: 1
mem_gb: 4
nodes: 1
tasks_per_node: 1
partition: null
account: null
