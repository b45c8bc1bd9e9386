# Combat game6 (S7 target): enemy positions from docs/method.md, Scenarios / paper section 5.
defaults:
  - combat_base
  - _self_

name: game6
enemies: [[3.0, 10.0], [10.0, 3.0], [10.0, 10.0]]
