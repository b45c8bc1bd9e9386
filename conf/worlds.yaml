# The representability check of the Four Room worlds: `python -m stages.worlds` prints it, and
# tests/envs/test_worlds.py asserts its criteria (docs/worlds.md, "Choosing the layouts").
# The learner's basis (order, kind) and gamma are conf/agent/sarsa.yaml's; GSL's regions use
# conf/agent/gsl.yaml and each world's own exploration cap, exactly as extract_skills does.
worlds: [classic, env1, env2, env3, env4, env5, large_env1, large_env2, large_env3, large_env4, large_env5]
source: env1              # paper section 5: env1 is the source of S1-S4, every transfer depends on it
min_source_reach: 0.95    # issue 16: the order-5 least-squares fit of Q* reaches the goal from >= 95% of env1's starts
min_region_nmi: 0.8       # issue 16: GSL's random-episode regions match the rooms (NMI >= 0.8) ...
min_region_success: 0.9   # issue 16: ... in at least 90% of seeds
region_seeds: 30          # issue 16: "check 30 seeds or more" (seeds 0-29, as the paper profile's)
