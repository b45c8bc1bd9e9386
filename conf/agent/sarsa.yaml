# Plain SARSA(lambda) with a linear Fourier basis (SPEC 4; paper section 5).
name: sarsa
alpha: 1.0              # SPEC 4: the Dabney & Barto (2012) adaptive step starts at 1 and only shrinks
lam: 0.9                # paper section 5: lambda = 0.9 (kept after a 30-seed study of 0.5: docs/diagnosis_fourroom.md)
gamma: 0.99             # SPEC 4 (the paper gives no gamma)
epsilon: 0.05           # SPEC 4: epsilon after exploration
n_random_episodes: 0    # the plain agent does not explore at random first (GSL and DATL_AN: 10)
order: 5                # paper section 5: learner Fourier order 5
basis: auto             # SPEC 4: full basis up to max_full_features, else at most 2 coupled dims
max_full_features: 5000 # SPEC 4
