# @package _global_
# Where each stage writes, relative to the repository root. Each path is named here once:
# dvc.yaml loads this file as `vars` (for its outs and deps) and the stages compose it through
# Hydra (to write there). Plain strings only, no interpolation, so both read the same values.
paths:
  explore: data/explore      # per environment: random episodes
  skills: data/skills        # per environment: connectivity graph, regions, options
  source: data/source        # per source environment: the learned GSL agent
  samples: data/samples      # per scenario: source and target samples x (docs/method.md, DATL_AN)
  dann: data/dann            # per scenario: network, predictions, embeddings
  knn: data/knn              # per scenario: kept target samples and the mapping
  target: data/target        # per scenario: DATL_AN learning on the target
  baselines: data/baselines  # per target environment: SARSA, GSL, SCL
  metrics: data/metrics      # per scenario: Taylor & Stone metrics
  reports: reports           # tables, figures, metrics.json
  # Temporaries and per-output locks of the stages: a stage writes its output folder here and
  # renames it into place when done (docs/artifacts.md, "Paths, temporaries and locks"). Listed
  # in .dvcignore, so a leftover of a killed run never enters a hash.
  tmp: data/.tmp
  # Roots must lie inside the repository (relative, no '..'); true allows a root elsewhere
  # (a scratch disk). Source folders of the repository are refused either way.
  allow_outside_repo: false
  # Free space a stage needs before it computes, at least: the estimate is the larger of this and
  # twice the size of its previous output (old and new both exist during the swap).
  min_free_mb: 64
