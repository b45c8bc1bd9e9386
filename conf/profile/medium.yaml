# @package _global_
# A sixth of the paper's seeds and under a third of its episodes: every phase at a size where
# the curves mean something, in 33 to 42 minutes on 2 cores shared with other runs (README, "Profiles").
profile:
  name: medium
  n_seeds: 5
  first_seed: 0
  n_episodes: 300    # enough for the 100-episode final window and the 11-20 jumpstart of docs/method.md, Metrics
  replay_seeds: 1
  env_overrides:
    fourroom:
      max_steps: 2000        # early episodes of an untrained agent are cut at 2,000 steps, not 10,000
      n_eval_starts: 50      # 50 greedy evaluation starts spread over the free cells
dann:
  n_steps: 1000      # half the paper profile's DANN training
