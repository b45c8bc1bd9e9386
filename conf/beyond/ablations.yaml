# The ablations of DATL_AN (issue 14; docs/ablations.md): each variant is Hydra overrides against
# the profile params.yaml names (the paper's settings), run for DATL_AN-MF over every scenario of
# the main grid (dvc.yaml's items.scenarios) with the profile's seeds. The one source of truth of
# the beyond pipeline: `python -m stages.beyond --write` generates beyond/dvc.yaml from this file
# (`--check` says whether it is stale). conf/config.yaml does not compose this file; the stages
# read the overrides on their command lines, stages.beyond_report the list (names and titles).
#
# Each variant reruns the main stages from `first_phase` (a stage of dvc.yaml) to learn_target,
# writing <root>/<name>/<phase>/ for each phase it reruns and reading the main data/ for the
# others; its learn_target runs DATL_AN-MF alone (`++scenario.agents=[datlan_mf]`). first_phase is
# the first stage whose output the overrides change: the earliest stage that reads the key.
# null: no rerun, the variant is an agent of the main grid (conf/beyond/report.yaml, main_agents).
#
# To add a variant: an entry here (a new name, letters, digits and '_'), then
# `python -m stages.beyond --write` and `make ablations` (only the new variant's stages run).

# Where the variants and the multi-source scenarios write (one folder per variant, `multi` for
# the multi-source chain): inside data/, beside the main phases' folders, never one of them.
root: data/beyond
# The agents a variant's learn_target runs (`++scenario.agents=[...]`): the ablations take DATL_AN-MF
# apart, and full DATL_AN-MF, the reference, is the main grid's data/target/<scenario>/.
agents: [datlan_mf]

variants:
  - name: no_adversarial
    title: source-only network (no gradient reversal, no domain classifier's pull)
    overrides: [dann.adversarial=false]      # conf/dann/default.yaml: the network trains without the reversal
    first_phase: train_dann
  - name: knn_off
    title: KNN filter off (every target sample kept)
    overrides: [knn.rule=none]               # conf/knn/default.yaml: `none` keeps every target sample
    first_phase: filter_knn
  - name: unanimity
    title: KNN unanimity (all 5 neighbours) instead of a majority
    overrides: [knn.rule=unanimity]          # conf/knn/default.yaml: the paper's alternative rule
    first_phase: filter_knn
  - name: no_gestation
    title: no gestation (transferred options learn from the first episode on)
    overrides: [agents.datlan_mf.gestation_episodes=0]  # paper section 4.3: 10 episodes
    first_phase: learn_target
  - name: fitness_off
    title: fitness off (every skill admitted)
    overrides: [agents.datlan_mf.fitness.kind=none]     # conf/agent/datlan_mf.yaml: `none` admits every skill
    first_phase: learn_target
  - name: no_regression
    title: no offline regression (options start at zero, Algorithm 1 (a) off)
    overrides: [agents.datlan_mf.regression=false]
    first_phase: learn_target
  - name: include_q
    title: Q-values in the samples x (paper eq. 3-4 with Q)
    # Both agents: datlan.config requires datlan_mf and datlan_tf to share the samples. learn_source
    # builds the source samples' Q (SourceKnowledge.from_gsl, with datlan_mf's samples config),
    # export_samples the target's Monte-Carlo Q; GSL's learning itself does not change.
    overrides: [agents.datlan_mf.samples.include_q=true, agents.datlan_tf.samples.include_q=true]
    first_phase: learn_source
  - name: tf_fitness
    title: trajectory fitness (DATL_AN-TF) instead of matching
    overrides: []                            # the main grid's datlan_tf: conf/agent/datlan_tf.yaml
    first_phase: null

# Multi-source transfer (issue 14, Build 2; docs/transfer.md, "Several sources"): the scenarios of
# conf/scenario/ with `pipeline: beyond` (the pooled ones and their single-source comparisons). They
# run learn_source on every source they name, then export_samples, train_dann, filter_knn,
# learn_target and compute_metrics, all under <root>/multi/<phase>; explore, extract_skills and
# the baselines are the main DAG's.
multi_source:
  name: multi
  first_phase: learn_source
  last_phase: compute_metrics
