# Four Room env4: env1's plan (walls, doorways, goal at the same relative places) on an 11x11 grid, so a
# different state range; target of S3. Of the square grids 9-17 that keep four rooms, the one with the
# highest fit reach (100%; 15x15: 20%) (docs/worlds.md, "Choosing the layouts").
# Layout: '#' wall, '.' free, 'G' goal; (row, col) from 0 at the top-left character.
defaults:
  - fourroom_base
  - _self_

name: env4
layout: |
  ###########
  #....#....#
  #.........#
  #....#....#
  #....#....#
  ##.###....#
  #....###.##
  #....#...G#
  #.........#
  #....#....#
  ###########
