# @package hydra.launcher
# Multirun jobs as local submitit processes (hydra-submitit-launcher's `submitit_local`):
#   python -m stages.train_dann -m scenario=S1,S2 hydra/launcher=submitit
# The plugin's own `hydra/launcher=submitit_local` works too, but its folder
# `${hydra.sweep.dir}/.submitit/%j` makes submitit leave an empty folder literally named `%j`
# beside the per-job ones. submitit names every file it writes by the job id
# (`<id>_submitted.pkl`, `<id>_0_log.out`), so one folder per sweep keeps the jobs apart.
defaults:
  - submitit_local

submitit_folder: ${hydra.sweep.dir}/.submitit
