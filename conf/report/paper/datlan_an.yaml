# The numbers the paper prints, typed here once and only here: reference values that the report
# sets beside this run's results. The paper's "DATL_AN" column is DATL_AN-MF (docs/method.md, Learners: "Tables use
# DATL_AN-MF"). A cell is either a number (mean) or {mean, std}; std is over 30 runs.

# Paper Table 1 (Four Room, S1-S4): Return, # Steps, # Interactions of DATL_AN, GSL and SARSA.
# The paper prints means only (no std) for this table.
table1:
  S1:
    return: {datlan_mf: 916.72, gsl: 916.6, sarsa: 916.11}
    steps: {datlan_mf: 83.28, gsl: 83.4, sarsa: 83.89}
    interactions: {datlan_mf: 141095, gsl: 448255, sarsa: 653243}
  S2:
    return: {datlan_mf: 906.8, gsl: 906.41, sarsa: 906.3}
    steps: {datlan_mf: 93.2, gsl: 93.59, sarsa: 93.7}
    interactions: {datlan_mf: 206715, gsl: 509037, sarsa: 758677}
  S3:
    return: {datlan_mf: 916.7, gsl: 916.64, sarsa: 916.15}
    steps: {datlan_mf: 83.3, gsl: 83.36, sarsa: 83.85}
    interactions: {datlan_mf: 210309, gsl: 449078, sarsa: 653615}
  S4:
    return: {datlan_mf: 890.3, gsl: 862.4, sarsa: 836.9}
    steps: {datlan_mf: 109.7, gsl: 137.6, sarsa: 163.1}
    interactions: {datlan_mf: 482422, gsl: 761848, sarsa: 857893}

# Paper Table 2 (combat, S5-S7): mean (std) of DATL_AN, GSL, SCL and SARSA.
table2:
  S5:
    return:
      datlan_mf: {mean: 199, std: 0.89}
      gsl: {mean: 199, std: 1.05}
      scl: {mean: 199, std: 2.31}
      sarsa: {mean: 197, std: 4.07}
    steps:
      datlan_mf: {mean: 11, std: 0.96}
      gsl: {mean: 11, std: 1.06}
      scl: {mean: 11, std: 0.23}
      sarsa: {mean: 13, std: 1.63}
    interactions:
      datlan_mf: {mean: 1719, std: 314}
      gsl: {mean: 3822, std: 518}
      scl: {mean: 3958, std: 892}
      sarsa: {mean: 5046, std: 1161}
  S6:
    return:
      datlan_mf: {mean: 322, std: 1.76}
      gsl: {mean: 320, std: 3.86}
      scl: {mean: 319, std: 5.08}
      sarsa: {mean: 317, std: 7.15}
    steps:
      datlan_mf: {mean: 18, std: 1.04}
      gsl: {mean: 20, std: 1.76}
      scl: {mean: 21, std: 4.01}
      sarsa: {mean: 23, std: 9.11}
    interactions:
      datlan_mf: {mean: 6569, std: 481}
      gsl: {mean: 11248, std: 2491}
      scl: {mean: 12622, std: 2703}
      sarsa: {mean: 14572, std: 2975}
  S7:
    return:
      datlan_mf: {mean: 442, std: 5.91}
      gsl: {mean: 430, std: 10.4}
      scl: {mean: 432, std: 18.76}
      sarsa: {mean: 423, std: 24.91}
    steps:
      datlan_mf: {mean: 28, std: 1.21}
      gsl: {mean: 31, std: 3.11}
      scl: {mean: 36, std: 7.19}
      sarsa: {mean: 47, std: 13.89}
    interactions:
      datlan_mf: {mean: 13512, std: 1078}
      gsl: {mean: 52466, std: 7520}
      scl: {mean: 65059, std: 8178}
      sarsa: {mean: 79168, std: 10621}

# Paper Table 3: mean (std) over 30 runs of the four Taylor & Stone metrics of DATL_AN.
# Transfer ratio in percent (the paper prints "%" for S1-S4 only; S5-S7 read as percent too).
table3:
  S1:
    jumpstart: {datlan_mf: {mean: 1286, std: 208}}
    asymptotic_performance: {datlan_mf: {mean: 817.55, std: 11}}
    transfer_ratio: {datlan_mf: {mean: 13.98, std: 0.01}}
    time_to_threshold: {datlan_mf: {mean: 232, std: 19}}
  S2:
    jumpstart: {datlan_mf: {mean: 2976, std: 231}}
    asymptotic_performance: {datlan_mf: {mean: 697.38, std: 15}}
    transfer_ratio: {datlan_mf: {mean: 16.95, std: 0.02}}
    time_to_threshold: {datlan_mf: {mean: 441, std: 31}}
  S3:
    jumpstart: {datlan_mf: {mean: 679, std: 357}}
    asymptotic_performance: {datlan_mf: {mean: 808.39, std: 19}}
    transfer_ratio: {datlan_mf: {mean: 13.86, std: 0.02}}
    time_to_threshold: {datlan_mf: {mean: 528, std: 56}}
  S4:
    jumpstart: {datlan_mf: {mean: 1264, std: 392}}
    asymptotic_performance: {datlan_mf: {mean: 483.37, std: 21}}
    transfer_ratio: {datlan_mf: {mean: 15.37, std: 0.01}}
    time_to_threshold: {datlan_mf: {mean: 631, std: 71}}
  S5:
    jumpstart: {datlan_mf: {mean: 118, std: 41}}
    asymptotic_performance: {datlan_mf: {mean: 190.4, std: 10}}
    transfer_ratio: {datlan_mf: {mean: 7.06, std: 0.02}}
    time_to_threshold: {datlan_mf: {mean: 238, std: 31}}
  S6:
    jumpstart: {datlan_mf: {mean: 567, std: 37}}
    asymptotic_performance: {datlan_mf: {mean: 281.8, std: 19}}
    transfer_ratio: {datlan_mf: {mean: 12.01, std: 0.01}}
    time_to_threshold: {datlan_mf: {mean: 231, std: 34}}
  S7:
    jumpstart: {datlan_mf: {mean: 183, std: 49}}
    asymptotic_performance: {datlan_mf: {mean: 348.1, std: 29}}
    transfer_ratio: {datlan_mf: {mean: 9.46, std: 0.02}}
    time_to_threshold: {datlan_mf: {mean: 447, std: 29}}

# Paper section 5's text (its interaction shares, rounded by the paper): interactions as % of SARSA's.
interaction_shares:
  S1: {datlan_mf: 22, gsl: 69}
  S2: {datlan_mf: 27, gsl: 67}
  S3: {datlan_mf: 32, gsl: 69}
  S4: {datlan_mf: 56, gsl: 89}
  S5: {datlan_mf: 34, gsl: 76}
  S6: {datlan_mf: 45, gsl: 77}
  S7: {datlan_mf: 17, gsl: 66}
