# The option engine of GSL and both DATL_AN agents (datlan.agents.options.EngineConfig): one file,
# composed into conf/agent/gsl.yaml, datlan_mf.yaml and datlan_tf.yaml (`engine@engine: option`),
# so that DATL_AN and GSL differ only by the transfer.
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
