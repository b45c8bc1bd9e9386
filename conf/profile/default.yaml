# @package _global_
# What plain `make repro` and `dvc repro` run, and what the committed reports/ and dvc.lock
# hold: the paper's grid (30 seeds x 1000 episodes; the large set at 5 seeds). Its measured wall
# time on the reference machine (2 cores) is in README, "Profiles and wall times"; `make repro
# PROFILE=medium` (5 x 300) is the quick look.
defaults:
  - paper
