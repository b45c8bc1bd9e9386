# @package _global_
# CI-sized: the whole DAG in a few minutes on 2 cores. Every number here is chosen for speed
# only; smoke results say nothing about the method.
profile:
  name: smoke
  n_seeds: 2
  first_seed: 0
  n_episodes: 30     # the 10 random episodes of GSL and DATL_AN plus 20 learning ones
  replay_seeds: 1
  max_seeds:
    large: 1           # the large set (L1-L4) on one seed: the cap's path through the DAG, at the least cost
  env_overrides:
    fourroom:
      max_steps: 500           # a barely trained policy must not wander 10,000 steps
      explore_max_steps: 300   # random episodes: enough transitions to reach most rooms
      n_eval_starts: 8         # 8 greedy evaluation starts instead of every free cell
    combat:
      n_eval_episodes: 3       # 3 greedy evaluation episodes instead of 10
dann:
  n_steps: 300       # a tenth of the paper profile's DANN training
  eval_every: 50
metrics:
  convergence_window: 5   # the docs/method.md (Metrics) 20- and 100-episode windows need more than 30 episodes
  final_window: 10
