# Combat game4 (S6 target): enemy positions from docs/method.md, Scenarios / paper section 5.
defaults:
  - combat_base
  - _self_

name: game4
enemies: [[3.0, 10.0], [10.0, 10.0]]
