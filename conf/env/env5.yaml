# Four Room env5: the oriented agent (row, col, heading; forward/backward/turn left/turn right) on env1's plan
# stretched to a 12x11 grid, a layout of its own; target of S4. Of the non-square grids 11-15 a side, the
# one meeting both criteria with the highest fit reach (docs/worlds.md, "Choosing the layouts").
# Layout: '#' wall, '.' free, 'G' goal; (row, col) from 0 at the top-left character.
defaults:
  - fourroom_base
  - _self_

name: env5
oriented: true
layout: |
  ###########
  #....#....#
  #....#....#
  #.........#
  #....#....#
  #....#....#
  ##.#####.##
  #....#...G#
  #....#....#
  #.........#
  #....#....#
  ###########
