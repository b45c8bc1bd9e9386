# Shared by every Four Room world (docs/method.md, Four Room); each conf/env/<name>.yaml adds name and layout.
kind: fourroom
oriented: false
step_reward: -1.0
wall_reward: -10.0      # docs/method.md, Four Room: a wall hit gives -10 for that step instead of -1
goal_bonus: 1000.0      # docs/method.md, Four Room: Table 1's Return + Steps = 1000; the text's +100 is `goal_bonus: 100`
max_steps: 10000        # docs/method.md, Four Room: episode cap
explore_max_steps: 1000 # cap of each random episode (docs/method.md, GSL: "capped (config)"); ours, see docs/worlds.md
n_eval_starts: 0        # greedy evaluation from every free non-goal cell (docs/method.md, Metrics: fixed start set)
world_set: main         # the set of worlds profile.max_seeds may cap (conf/env/large_env*.yaml: large)
