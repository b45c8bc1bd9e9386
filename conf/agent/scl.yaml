# SCL: autonomous skill chaining (Konidaris & Barto 2009), the baseline of Table 2 (docs/method.md, SCL; docs/scl.md).
name: scl
alpha: 1.0              # docs/method.md, Learners: the Dabney & Barto (2012) adaptive step starts at 1 and only shrinks
lam: 0.9                # paper section 5: lambda = 0.9 (kept after a 30-seed study of 0.5: docs/diagnosis_fourroom.md)
gamma: 0.99             # docs/method.md, Learners (the paper gives no gamma)
epsilon: 0.05           # docs/method.md, Learners: epsilon of the top level
agent_order: 5          # paper section 5: learner Fourier order 5
option_order: 3         # paper section 5: option Fourier order 3
basis: auto             # docs/method.md, Learners: full basis up to max_full_features, else at most 2 coupled dims
max_full_features: 5000 # docs/method.md, Learners
gestation_hits: 3       # docs/method.md, SCL: an option gestates until it has reached its target 3 times
positive_window: 20     # docs/method.md, SCL: the last 20 states before each hit are positive examples
negative_window: 40     # ours: the 40 states before those are negative examples (2 per positive)
max_negatives: 200      # ours: negative slots per option; the oldest go first
option_timeout: 100     # docs/method.md, SCL: an execution that has not reached the target after 100 steps failed
max_options: 8          # ours: the chain's cap; classic needs about 5 to span its four rooms
coverage: 1.0           # docs/method.md, SCL: chaining stops when the start states are covered (all of them)
subgoal_bonus: 100.0    # ours, as GSL's (conf/agent/gsl.yaml): pseudo-reward on reaching an intermediate target
intra_option: true      # ours, as GSL's engine: intra-option value learning of the top level (Sutton, Precup & Singh 1999)
initiation:             # initiation classifiers: L2 logistic regression on Fourier features (datlan/agents/initiation.py)
  order: 3              # the option order: 16 features in Four Room, 154 in game5 (6 scaled dims)
  max_nonzero: 2        # at most 2 dims coupled per feature, so that the fit stays cheap in 6-d games
  l2: 1.0e-4            # ours: separates a room's quadrant of a 10 x 10 grid exactly (tests/agents/test_initiation.py)
  max_iter: 50          # Newton steps per fit; fits converge in about 10
  tol: 1.0e-10          # Newton decrement at which a fit stops
