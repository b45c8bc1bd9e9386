# Four Room large_env5 (the large set, docs/worlds.md): env5 until issue 16: oriented agent (row, col, heading; forward/backward/turn left/turn right) on a 21x25 layout of its own; target of L4.
# Layout: '#' wall, '.' free, 'G' goal; (row, col) from 0 at the top-left character.
defaults:
  - fourroom_base
  - _self_

name: large_env5
world_set: large        # the large set: profile.max_seeds.large caps its seeds (docs/worlds.md, "The large set")
# The large set's cost bound (docs/worlds.md, "The large set"): an agent that cannot represent
# these worlds runs capped episodes, so the cap and the evaluation starts bound its cost.
max_steps: 2000         # ours: the medium profile's Four Room cap (conf/profile/medium.yaml), not the paper's 10,000
n_eval_starts: 50       # ours: 50 greedy evaluation starts spread over the free cells, as the medium profile
oriented: true
layout: |
  #########################
  #...........#...........#
  #...........#...........#
  #...........#...........#
  #.......................#
  #...........#...........#
  #...........#...........#
  #...........#...........#
  #...........#...........#
  #####.#######...........#
  #...........#...........#
  #...........######.######
  #...........#...........#
  #...........#...........#
  #...........#...........#
  #.......................#
  #...........#.......G...#
  #...........#...........#
  #...........#...........#
  #...........#...........#
  #########################
