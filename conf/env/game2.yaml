# Combat game2 (S5 target): enemy positions from docs/method.md, Scenarios / paper section 5.
defaults:
  - combat_base
  - _self_

name: game2
enemies: [[10.0, 10.0]]
