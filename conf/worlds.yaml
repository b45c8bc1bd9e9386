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
# The families `python -m stages.worlds --search TARGET` ranks (docs/worlds.md, "Choosing the layouts").
search:
  classic: [13, 13, 6, 6, 7, 3, 10, 2, 9]  # Sutton, Precup & Singh's plan: grid, wall col, west/east wall rows, doorways N, S (rows), W, E (cols)
  goal_room: 3              # env1: the goal in the south-east room, as large_env1's (18, 18)
  min_door_move: 2          # env2: every doorway moves by >= 2 cells, as large_env2's (2-3 cells), so none is next to env1's
  obstacle_cells: 2         # env3: one obstacle of 2 cells (either orientation) per room, 8-neighbour clear of walls, doorways, goal
  square_sizes: [9, 11, 15, 17]  # env4: the plan on other square grids (13 is env1's)
  side_range: [11, 15]      # env5: the plan on non-square grids with both sides in this range
