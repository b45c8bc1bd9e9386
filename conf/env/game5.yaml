# Combat game5 (S7 source): enemy positions from docs/method.md, Scenarios / paper section 5.
defaults:
  - combat_base
  - _self_

name: game5
enemies: [[4.0, 8.0], [10.0, 10.0], [10.0, 3.0]]
