"""Matching- and trajectory-based fitness on hand-made counts; kind none (the ablation: every skill admitted)."""

import numpy as np
import pytest

from datlan.transfer.fitness import FitnessConfig, admissible, admit_all, matching_fitness, trajectory_fitness


def test_matching_fitness_by_hand():
    # Source: 10 samples, skills 0/1/2 hold 5/3/2. Target: 8 samples, 2/6/0.
    source = [0] * 5 + [1] * 3 + [2] * 2
    target = [0] * 2 + [1] * 6
    fitness = matching_fitness(source, target, [0, 1, 2])
    assert fitness == pytest.approx([(2 / 8) / (5 / 10), (6 / 8) / (3 / 10), 0.0])
    assert admissible(fitness, 0.5).tolist() == [True, True, False]


def test_identical_distributions_give_one():
    labels = np.array([0, 1, 1, 2, 2, 2])
    assert matching_fitness(labels, np.tile(labels, 3), [0, 1, 2]) == pytest.approx([1, 1, 1])


def test_matching_fitness_refuses_skills_without_source_samples():
    with pytest.raises(ValueError, match=r"skills \[3\]"):
        matching_fitness([0, 1], [0], [0, 3])


def test_trajectory_fitness_by_hand():
    # Source region graph: 0-1, 1-2 (undirected). Target crossings out of 0: 0->1 (ok) x2,
    # 0->2 (not an edge) x1; out of 1: 1->0 (ok), 1->2 (ok); out of 2: none. Staying moves ignored.
    frm = [0, 0, 0, 0, 1, 1, 2, 2]
    to = [1, 1, 2, 0, 0, 2, 2, 2]
    fitness = trajectory_fitness(frm, to, [[0, 1], [1, 2]], [0, 1, 2])
    assert fitness == pytest.approx([2 / 3, 1.0, 0.0])
    assert admissible(fitness, 0.5).tolist() == [True, True, False]


def test_config_checks():
    with pytest.raises(ValueError, match="fitness kind"):
        FitnessConfig(kind="reward")
    with pytest.raises(ValueError, match="theta"):
        FitnessConfig(theta=-1)
    with pytest.raises(ValueError, match=r"\('matching', 'trajectory', 'none'\)"):
        FitnessConfig(kind="off")


def test_kind_none_scores_nothing_and_admits_every_skill():
    assert FitnessConfig(kind="none").theta == 0.5
    fitness, ok = admit_all(4)
    assert fitness.shape == (4,) and np.isnan(fitness).all()
    assert ok.dtype == np.bool_ and ok.tolist() == [True] * 4
    # NaN reaches no threshold: a recorded fitness of kind none is never read as an admission
    assert not admissible(fitness, 0.0).any()
    assert admit_all(0)[1].shape == (0,)
    with pytest.raises(ValueError, match="n_skills must be >= 0, got -1"):
        admit_all(-1)


def test_matching_and_trajectory_fitness_admit_different_skills():
    # Four rooms in a 2 x 2 grid; the source region graph is the ring 0-1, 0-2, 1-3, 2-3.
    # The target rewires the rooms: room 0 joins only the diagonal room 3 and room 1 also joins
    # room 2 (0-3 and 1-2 are no source edges); its room 3 is small, 4 of 40 samples where the
    # source had a quarter.
    source_labels = np.repeat([0, 1, 2, 3], 10)
    target_labels = np.repeat([0, 1, 2, 3], [12, 12, 12, 4])
    edges = [[0, 1], [0, 2], [1, 3], [2, 3]]
    frm = [0, 0, 0, 1, 1, 2, 3, 3, 3]
    to = [3, 3, 3, 3, 2, 3, 1, 2, 0]
    mf = matching_fitness(source_labels, target_labels, [0, 1, 2, 3])
    tf = trajectory_fitness(frm, to, edges, [0, 1, 2, 3])
    assert mf == pytest.approx([1.2, 1.2, 1.2, 0.4])
    assert tf == pytest.approx([0.0, 1 / 2, 1.0, 2 / 3])
    # Matching admits room 0 (big enough) and refuses room 3 (too small); trajectory does the
    # opposite (room 0's crossings contradict the source graph, room 3's mostly follow it).
    assert admissible(mf, 0.5).tolist() == [True, True, True, False]
    assert admissible(tf, 0.5).tolist() == [False, True, True, True]


def test_both_fitness_rules_admit_every_skill_when_the_target_keeps_the_rooms_and_their_graph():
    # S1's situation (docs/diagnosis_transfer.md): moving doorways keeps each room's size and
    # which rooms are joined, so both ratios stay near 1 and theta = 0.5 admits every skill.
    labels = np.repeat([0, 1, 2, 3], [25, 34, 31, 13])
    target = np.repeat([0, 1, 2, 3], [24, 34, 31, 11])
    edges = [[0, 1], [0, 2], [1, 3], [2, 3]]
    frm, to = [0, 0, 1, 1, 2, 2, 3, 3], [1, 2, 0, 3, 0, 3, 1, 2]
    mf = matching_fitness(labels, target, [0, 1, 2, 3])
    tf = trajectory_fitness(frm, to, edges, [0, 1, 2, 3])
    assert not np.allclose(mf, tf)
    assert admissible(mf, 0.5).all() and admissible(tf, 0.5).all()
