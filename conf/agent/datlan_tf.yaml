# DATL_AN-TF: trajectory-based fitness (named in the paper's Figure 5; defined in docs/method.md, DATL_AN).
# Keys are the fields of datlan.agents.datlan.DatlanConfig and its nested configs; docs/transfer.md.
defaults:
  - engine@engine: option   # the option engine, shared with GSL (conf/agent/engine/option.yaml)
  - _self_

name: datlan_tf
n_random_episodes: 10     # paper section 5 / docs/method.md, DATL_AN: the first 10 episodes act at random; their states are the target samples
gestation_episodes: 10    # paper section 4.3 / docs/method.md, DATL_AN: transferred skills gestate 10 episodes
order: 5                  # paper section 5: learner Fourier order 5
option_order: 3           # paper section 5: option Fourier order 3
basis: auto               # docs/method.md, Learners: full basis up to max_full_features, else at most 2 coupled dims
max_full_features: 5000   # docs/method.md, Learners
n_nearest: 5              # ours: unsampled target states take the majority skill id of their 5 nearest kept samples (as GSL's vote)
ridge: 1.0e-3             # ours: ridge of Algorithm 1's offline regression (keeps it well posed in a small region)
initial_value: top        # ours (docs/transfer.md): the border maximum of the top level's Q; `option` reads the option's own Q
initial_border: exit      # docs/diagnosis_transfer.md: the maximum over the states where option i -> j enters j; `region`: every border state of i
regression: true          # paper Algorithm 1 (a): regress the options onto the mapped source values; false is the ablation that starts them at zero
observed_pairs_only: true # ours, GSL's rule: only options i -> j whose crossing the target exploration saw
fitness:
  kind: trajectory        # paper Figure 5 / docs/transfer.md, "Fitness": `matching` is DATL_AN-MF; `none` is the ablation that admits every skill
  theta: 0.5              # docs/method.md, DATL_AN: admissible when fitness >= 0.5
samples:
  include_q: false        # docs/method.md, DATL_AN: target Q-values do not exist before target learning; true is the ablation
  noise: true             # queries see the learning-time reward noise (Combat; Four Room has none)
  gamma: 0.99             # docs/method.md, Learners: discount of the Monte-Carlo target Q-values (include_q only)
