# Plain SARSA(lambda) with a linear Fourier basis (docs/method.md, Learners; paper section 5).
name: sarsa
alpha: 1.0              # docs/method.md, Learners: the Dabney & Barto (2012) adaptive step starts at 1 and only shrinks
lam: 0.9                # paper section 5: lambda = 0.9 (kept after a 30-seed study of 0.5: docs/diagnosis_fourroom.md)
gamma: 0.99             # docs/method.md, Learners (the paper gives no gamma)
epsilon: 0.05           # docs/method.md, Learners: epsilon after exploration
n_random_episodes: 0    # the plain agent does not explore at random first (GSL and DATL_AN: 10)
order: 5                # paper section 5: learner Fourier order 5
basis: auto             # docs/method.md, Learners: full basis up to max_full_features, else at most 2 coupled dims
max_full_features: 5000 # docs/method.md, Learners
