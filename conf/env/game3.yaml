# Combat game3 (S6 source): enemy positions from docs/method.md, Scenarios / paper section 5.
defaults:
  - combat_base
  - _self_

name: game3
enemies: [[4.0, 8.0], [10.0, 10.0]]
