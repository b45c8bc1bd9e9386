# L2: S2 on the large set (docs/worlds.md, "The large set"): large_env1 -> large_env3, the 23x23-27x27
# worlds where the order-5 fit of Q* reaches the goal from 21-38% of the starts; S2's agents. large_env3 adds obstacles inside large_env1's rooms.
defaults:
  - /env@source: large_env1
  - /env@target: large_env3
  - _self_

name: L2
kind: homogeneous
# paper Table 1 and Figure 4 compare SARSA, GSL and DATL_AN; TF is cheap to add
agents: [sarsa, gsl, datlan_mf, datlan_tf]
