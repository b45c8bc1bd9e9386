# Four Room env2: env1 with the four doorways moved, each by 2 or more cells along its wall, to (1,6), (8,6),
# (6,5), (7,11); target of S1. Of the 8 such doorway sets that keep four rooms, the one meeting both criteria
# with the highest fit reach (100%) and the doorways moved farthest (docs/worlds.md, "Choosing the layouts").
# Layout: '#' wall, '.' free, 'G' goal; (row, col) from 0 at the top-left character.
defaults:
  - fourroom_base
  - _self_

name: env2
layout: |
  #############
  #...........#
  #.....#.....#
  #.....#.....#
  #.....#.....#
  #.....#.....#
  #####.#.....#
  #.....#####.#
  #..........G#
  #.....#.....#
  #.....#.....#
  #.....#.....#
  #############
