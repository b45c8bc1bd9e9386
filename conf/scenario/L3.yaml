# L3: S3 on the large set (docs/worlds.md, "The large set"): large_env1 -> large_env4, the 23x23-27x27
# worlds where the order-5 fit of Q* reaches the goal from 21-38% of the starts; S3's agents. large_env4 has another grid size, so another state range.
defaults:
  - /env@source: large_env1
  - /env@target: large_env4
  - _self_

name: L3
kind: homogeneous
# paper Table 1 and Figure 4 compare SARSA, GSL and DATL_AN; TF is cheap to add
agents: [sarsa, gsl, datlan_mf, datlan_tf]
