# Taylor & Stone (2009) metrics as docs/method.md (Metrics) defines them; read by datlan.metrics.MetricsConfig.
# Episode numbers are 1-based positions in a run; for GSL and DATL_AN episodes 1-10 are the
# random exploration episodes (paper section 5).

# docs/method.md, Metrics: convergence = first episode at which the 20-episode moving average of episode length
# is within 5% of its final level. The moving average exists from episode 20 on (full windows).
convergence_window: 20
convergence_tolerance: 0.05
# docs/method.md, Metrics: the final level of episode length and the asymptotic performance are means over the
# last 100 learning episodes.
final_window: 100
# docs/method.md, Metrics: jumpstart = mean return over episodes 11-20, the first ten after exploration.
jumpstart_first: 11
jumpstart_last: 20
# docs/method.md, Metrics: time to threshold uses the 10-episode moving average of return.
threshold_window: 10
# docs/method.md, Metrics: learning curves with 95% intervals over seeds; tables use the same level.
confidence: 0.95
# "t": Student t interval of the seed mean; "bootstrap": percentile bootstrap (seeded).
interval: t
bootstrap_resamples: 10000
# docs/method.md, Learners: DATL_AN-MF and -TF transfer; GSL is the same learner without transfer (paper Table 3
# measures DATL_AN against GSL; "the asymptotic performance of GSL is defined as threshold").
transfer_agents: [datlan_mf, datlan_tf]
baseline_agent: gsl
# Paper section 5: interactions are compared as shares of SARSA's.
reference_agent: sarsa

# Tables 1-2's Return and Steps: final_window = mean over the last final_window learning episodes
# (the learner's own epsilon-greedy policy, reward noise on); greedy = mean over the greedy
# evaluation episodes. The other is shown beside it. final_window is the default because the
# greedy mean of a learned Four Room policy is set by the episode cap: on classic (5 seeds x 300
# episodes, cap 2,000) SARSA's final window is 8-13 steps and greedy 27-241, because 1-12 of 103
# starts walk into a wall until the cap (docs/metrics.md, "Return and Steps").
performance: final_window
# Learned runs (docs/metrics.md, "Learned runs"). Four Room: final-window mean steps at most this
# many times the optimal mean path (BFS over the learning starts). Learned runs on classic come to
# 1.05-2.2x (GSL's option paths the most), a random walk to 75x (classic) and 150-180x (env1, env2).
learned_factor: 3.0
# Combat: at least this share of victories over the final window. A random policy wins 85% of
# game1's episodes and 75% of game2's, learned SARSA 99-100% on game1/2/4/6; 0.95 is above the
# random rate by 3 binomial std over a 100-episode window.
victory_level: 0.95
