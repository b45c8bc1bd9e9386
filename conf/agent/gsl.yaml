# GSL: graph-based skill learning (Shoeleh & Asadpour 2017, reconstructed; docs/method.md, GSL; docs/gsl.md).
# Keys are the fields of datlan.agents.gsl.GslConfig and its nested configs.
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
engine:
  gamma: 0.99             # docs/method.md, Learners (the paper gives no gamma)
  lam: 0.9                # paper section 5: lambda = 0.9 (kept after a 30-seed study of 0.5: docs/diagnosis_fourroom.md)
  epsilon: 0.05           # docs/method.md, Learners: epsilon after exploration
  alpha: 1.0              # docs/method.md, Learners: the Dabney & Barto (2012) adaptive step starts at 1 and only shrinks
  option_alpha: 1.0       # docs/method.md, Learners: the options' Dabney & Barto step starts at 1 too (their values are clipped: value_bounds)
  option_gamma: 0.95      # ours: 0.99 makes off-policy linear Q-learning of the options diverge on random-walk data (docs/gsl.md)
  subgoal_bonus: 100.0    # ours (docs/method.md, GSL "subgoal bonus (config)"): larger than any in-room path cost of env1
  max_option_steps: 50    # ours: an option still inside its region after 50 steps ends (env1's rooms are 10 x 10)
  interrupt: true         # ours: interrupt an option when another choice is worth more (Sutton, Precup & Singh 1999, sec. 5; docs/gsl.md)
  replay_passes: 5        # ours: passes of off-policy option learning over the exploration transitions
