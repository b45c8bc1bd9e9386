# @package _global_
# The paper's grid (Table 3's caption: 30 independent runs; section 5: 1000 learning episodes).
profile:
  name: paper
  n_seeds: 30
  first_seed: 0
  n_episodes: 1000
  # Every seed's evaluation returns and steps are in evaluation.parquet; the MCAP replay log
  # holds the full trajectories of the first seed only (30 x 404 Four Room trajectories per
  # agent would be hundreds of megabytes of JSON for no extra insight).
  replay_seeds: 1
  env_overrides: {}
  # Ours: the large set (L1-L4, docs/worlds.md "The large set") is not the paper's grid but its
  # worlds cost the most (the learner cannot represent them, so episodes run to the cap): about
  # 210 s of CPU per seed for L1-L4. Five seeds (the medium profile's) keep it near a third of
  # the 30-minute budget and still show whether each agent learns there.
  max_seeds:
    large: 5
