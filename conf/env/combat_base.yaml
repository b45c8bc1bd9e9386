# Shared by every Combat game (docs/method.md, Combat); each conf/env/game<k>.yaml adds name and enemies.
kind: combat
agent_start: [3.0, 3.0]   # paper section 5: the agent starts at [3, 3] in every game
arena_size: 13.0          # docs/method.md, Combat: arena [0, 13]^2
agent_hp: 10.0            # paper section 5: the agent has 10 hit points
enemy_hp: 3.0             # paper section 5: each enemy has 3 hit points
agent_range: 4.0          # docs/method.md, Combat default weapon range of the agent
enemy_range: 3.0          # docs/method.md, Combat default weapon range of the enemies
hit_prob: 0.7             # paper section 5: a bullet hits with probability 0.7
step_length: 1.0          # docs/method.md, Combat: unit step for move and retreat
damage_reward: 10.0       # eq. 9's factor 10 on hit-point differences
kill_bonus: 100.0         # docs/method.md, Combat reading of Table 2 (Return + Steps = 80 + 130 n)
victory_bonus: 80.0       # docs/method.md, Combat reading of Table 2
step_reward: -1.0         # eq. 9's "- 1"
noise_sigma: 1.0          # eq. 9's ra ~ N(0, 1) in learning; evaluation turns noise off
reward: table2            # table2 (default) or eq9 (the literal reading of the printed eq. 9)
max_steps: 200            # docs/method.md, Combat: an episode ends after 200 steps
explore_max_steps: 200    # random episodes are capped like learning episodes
n_eval_episodes: 10       # greedy evaluation episodes from the single start (ours)
# Actions that cannot act as named (docs/diagnosis_combat.md). With the old rules (keep, stay)
# such a fire changes nothing and the learner's greedy policies loop on it in S6 and S7.
dead_target: nearest      # move/fire at a dead enemy act on the nearest living one (paper section 5:
                          # a killed unit "should be eliminated"); old rule: keep
fire_out_of_range: approach  # fire at a living enemy out of range steps toward it (an attack
                             # order, paper: "if the enemy is within the weapon range ... the
                             # agent will fire at it"); old rule: stay (nothing happens)
wasted_fire_reward: 0.0   # added when a fire does nothing; eq. 9 has no such term (-9 was tried: worse)
world_set: main         # the set of worlds profile.max_seeds may cap (only the Four Room large set is capped)
