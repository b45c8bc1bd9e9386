# Four Room env3: env1 plus one two-cell obstacle inside each room, clear of walls, doorways and the goal
# (no obstacle cell has one among its 8 neighbours), so the four doorways stay the only cells that separate
# rooms (a one-cell gap beside an obstacle leads around it); target of S2. Of the 12,240 such placements,
# one meeting both criteria with the highest fit reach (100%), every greedy action optimal, and the longest
# optimal mean path (docs/worlds.md, "Choosing the layouts").
# Layout: '#' wall, '.' free, 'G' goal; (row, col) from 0 at the top-left character.
defaults:
  - fourroom_base
  - _self_

name: env3
layout: |
  #############
  #.....#.....#
  #..#..#.....#
  #..#........#
  #.....#.....#
  #.....#.##..#
  ##.####.....#
  #.....###.###
  #...#.#....G#
  #...#.#.....#
  #........##.#
  #.....#.....#
  #############
