# The KNN filter of negative target samples (docs/method.md, DATL_AN; paper section 4.3).
# Keys are the fields of datlan.transfer.knn.KnnConfig.
k: 5                # docs/method.md, DATL_AN: the 5 nearest target neighbours in the DANN feature space
rule: majority      # docs/method.md, DATL_AN: more than half must share the sample's skill id; `unanimity` (all k) is the alternative, `none` the ablation that keeps every target sample (docs/transfer.md, "KNN filter")
extra: 4            # ours: tree candidates beyond k per query (speed only; exact for any value; docs/transfer.md, "KNN filter")
leafsize: 16        # ours: cKDTree's leaf size, scipy's default (speed only)
