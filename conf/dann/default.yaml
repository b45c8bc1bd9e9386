# The domain-adversarial network (docs/method.md, DATL_AN; Ganin et al. 2016; docs/transfer.md).
# Keys are the fields of datlan.transfer.dann.DannConfig.
common_width: 32          # ours: width of the linear domain adapters (docs/method.md, DATL_AN: "to a common width")
feature_widths: [64, 32]  # ours: shared feature extractor; the last width is the embedding the KNN filter uses
predictor_width: 32       # ours: hidden width of the skill predictor
classifier_width: 32      # ours: hidden width of the domain classifier
n_steps: 2000             # ours: SGD steps; a few hundred samples per domain converge well before
batch_size: 64            # ours; docs/method.md, DATL_AN: half source, half target
mu_0: 0.05                # ours: Ganin's 0.01 needs far more steps than a few hundred samples warrant (tests/transfer/test_dann.py)
momentum: 0.9             # docs/method.md, DATL_AN / Ganin et al. 2016: SGD with momentum 0.9
weight_decay: 0.0         # ours: none
grl_gamma: 10.0           # Ganin et al. 2016: lambda_p = 2 / (1 + exp(-10 p)) - 1
lr_alpha: 10.0            # Ganin et al. 2016: mu_p = mu_0 / (1 + 10 p)^0.75
lr_beta: 0.75             # Ganin et al. 2016
adversarial: true         # false trains the same network without the reversal (the source-only ablation)
tie_adapters: true        # ours: one shared adapter when both domains have the same width (S1-S3, S5-S7)
validation_fraction: 0.2  # ours: source samples held out for model selection (no target label is used)
eval_every: 100           # ours: checkpoint interval (training curve, model selection)
selection: source_validation  # docs/method.md, DATL_AN: source validation accuracy; reverse_validation or last as alternatives
reverse_n_steps: 500      # ours: steps of each reverse network when selection is reverse_validation
n_threads: 1              # ours: tiny matrices; more torch threads only add contention (docs/transfer.md)
