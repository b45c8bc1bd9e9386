# Four Room env1: four rooms joined by four one-cell doorways; source of S1-S4. Sutton, Precup & Singh's
# 13x13 walls and hallways (3,6), (6,2), (7,9), (10,6) (`classic`), the goal moved from the hallway (7,9)
# into the south-east room, at (8,11): the cell of that room whose order-5 fit reaches the goal from most
# starts (100%), and of those the longest optimal mean path (docs/worlds.md, "Choosing the layouts").
# Layout: '#' wall, '.' free, 'G' goal; (row, col) from 0 at the top-left character.
defaults:
  - fourroom_base
  - _self_

name: env1
layout: |
  #############
  #.....#.....#
  #.....#.....#
  #...........#
  #.....#.....#
  #.....#.....#
  ##.####.....#
  #.....###.###
  #.....#....G#
  #.....#.....#
  #...........#
  #.....#.....#
  #############
