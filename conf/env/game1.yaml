# Combat game1 (S5 source): enemy positions from docs/method.md, Scenarios / paper section 5.
defaults:
  - combat_base
  - _self_

name: game1
enemies: [[3.0, 10.0]]
