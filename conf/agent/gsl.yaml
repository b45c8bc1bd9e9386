# GSL: graph-based skill learning (Shoeleh & Asadpour 2017, reconstructed; docs/method.md, GSL; docs/gsl.md).
# Keys are the fields of datlan.agents.gsl.GslConfig and its nested configs.
defaults:
  - engine@engine: option   # the option engine, shared with the DATL_AN agents (conf/agent/engine/option.yaml)
  - _self_

name: gsl
n_random_episodes: 10     # paper section 5 / docs/method.md, GSL: the first 10 episodes act at random and build the graph
order: 5                  # paper section 5: learner Fourier order 5
option_order: 3           # paper section 5: option Fourier order 3 (docs/gsl.md: order 5 options reach their targets more often)
basis: auto               # docs/method.md, Learners: full basis up to max_full_features, else at most 2 coupled dims
max_full_features: 5000   # docs/method.md, Learners
observed_pairs_only: true # ours: options only for the region pairs the exploration crossed (none out of the goal's region)
connectivity:
  max_nodes: 2000         # docs/method.md, GSL: continuous worlds keep at most 2,000 subsampled states as nodes
  n_neighbors: 10         # docs/method.md, GSL: k-nearest-neighbour edges, k = 10
regions:
  resolution: 0.5         # docs/method.md, GSL: Louvain resolution; 0.5 recovers the four rooms of classic (tests/skills/test_regions.py)
  min_region_size: 8      # ours: smaller communities merge into their best-connected neighbour (a room of classic has 20-30 cells)
  n_nearest: 5            # ours: k of the nearest-node vote that gives unseen states their skill id
