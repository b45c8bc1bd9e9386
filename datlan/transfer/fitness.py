"""Which transferred skills are admissible: matching- and trajectory-based fitness (paper 4.3, docs/method.md, DATL_AN).

- Matching-based fitness of skill i: ``(n_T / N_T) / (n_S / N_S)``, its share of the target
  samples (labelled i by the DANN, after the KNN filter) over its share of the source samples:
  the paper's "ratio of its region size in the target task to its region size in source task",
  made independent of how many samples each domain has.
- Trajectory-based fitness (named in the paper's Figure 5, never defined there; this is ours):
  among the target exploration transitions that cross from region i into another region j,
  the fraction for which (i, j) is an edge of the source region graph. A skill whose region is
  never left in the target exploration has no evidence and gets fitness 0.
- A skill is admissible when its fitness is ``>= theta`` (docs/method.md, DATL_AN: 0.5).
- Kind ``none`` is the ablation with the fitness off: no score is computed and every source
  skill is admissible (:func:`admit_all`); the options still need their target regions and,
  with ``observed_pairs_only``, an observed crossing (docs/transfer.md, "Fitness").

Shapes: ``N_S``/``N_T`` labelled samples, ``M`` transitions, ``K`` skills, ``E`` source edges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["FitnessConfig", "matching_fitness", "trajectory_fitness", "admissible", "admit_all"]

_KINDS = ("matching", "trajectory", "none")


@dataclass(frozen=True)
class FitnessConfig:
    """Fitness settings; defaults equal ``conf/agent/datlan_mf.yaml``.

    Attributes
    ----------
    kind : str
        ``matching`` (DATL_AN-MF), ``trajectory`` (DATL_AN-TF) or ``none`` (the ablation:
        fitness off, every skill admissible).
    theta : float
        Admissibility threshold (docs/method.md, DATL_AN: 0.5); unused with ``none``.
    """

    kind: str = "matching"
    theta: float = 0.5

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ValueError(f"fitness kind must be one of {_KINDS}, got {self.kind!r}")
        if self.theta < 0:
            raise ValueError(f"theta must be >= 0, got {self.theta}")
        if self.kind == "trajectory" and self.theta > 1:  # a share of transitions: above 1 admits nothing
            raise ValueError(f"theta must be in [0, 1] for the trajectory fitness (a share), got {self.theta}")


def matching_fitness(source_labels, target_labels, skill_ids) -> np.ndarray:
    """``(n_T / N_T) / (n_S / N_S)`` per skill.

    Parameters
    ----------
    source_labels : int array (N_S,)
    target_labels : int array (N_T,)
    skill_ids : int array (K,)
        Source skills to score; each must label at least one source sample.

    Returns
    -------
    float array (K,)

    Examples
    --------
    >>> matching_fitness([0, 0, 1, 1], [0, 0, 0, 1, 1, 1, 1, 1], [0, 1]).tolist()
    [0.75, 1.25]
    """
    source_labels, target_labels = np.asarray(source_labels), np.asarray(target_labels)
    skill_ids = np.asarray(skill_ids)
    if len(source_labels) == 0:
        raise ValueError("no source samples: matching fitness needs labelled source samples")
    n_source = (source_labels[None, :] == skill_ids[:, None]).sum(axis=1)   # (K,)
    if (n_source == 0).any():
        raise ValueError(f"skills {skill_ids[n_source == 0].tolist()} label no source sample; "
                         "score only skills of the source")
    n_target = (target_labels[None, :] == skill_ids[:, None]).sum(axis=1)   # (K,)
    target_share = n_target / len(target_labels) if len(target_labels) else np.zeros(len(skill_ids))
    return target_share / (n_source / len(source_labels))


def trajectory_fitness(region_from, region_to, source_edges, skill_ids) -> np.ndarray:
    """Share of the target region crossings out of each skill's region that the source graph allows.

    Parameters
    ----------
    region_from, region_to : int arrays (M,)
        Skill ids of the state before and after each target exploration transition.
    source_edges : int array (E, 2)
        Edges (i, j) of the source region graph, undirected.
    skill_ids : int array (K,)

    Returns
    -------
    float array (K,)
        0 for a skill with no crossing.

    Examples
    --------
    >>> trajectory_fitness([0, 0, 0, 1, 1], [0, 1, 2, 2, 0], [[0, 1]], [0, 1]).tolist()
    [0.5, 0.5]
    """
    region_from, region_to = np.asarray(region_from), np.asarray(region_to)
    if region_from.shape != region_to.shape:
        raise ValueError(f"region_from and region_to must match, got {region_from.shape} and {region_to.shape}")
    edges = {(int(i), int(j)) for i, j in np.asarray(source_edges).reshape(-1, 2)}
    edges |= {(j, i) for i, j in edges}
    crossing = region_from != region_to
    allowed = np.array([(int(i), int(j)) in edges for i, j in zip(region_from, region_to)], dtype=bool)
    fitness = np.zeros(len(skill_ids))
    for k, skill in enumerate(np.asarray(skill_ids)):
        leaving = crossing & (region_from == skill)
        if leaving.any():
            fitness[k] = allowed[leaving].mean()
    return fitness


def admissible(fitness, theta: float) -> np.ndarray:
    """Skills whose fitness reaches ``theta``: bool array (K,)."""
    return np.asarray(fitness) >= theta


def admit_all(n_skills: int) -> tuple[np.ndarray, np.ndarray]:
    """Fitness kind ``none``: ``(fitness, admissible)`` of ``n_skills`` skills with no score.

    The fitness is NaN (no score was computed: a NaN reaches no ``theta``, so it cannot be
    mistaken for a matching ratio of 1), and every skill is admissible.

    >>> fitness, ok = admit_all(3)
    >>> bool(np.isnan(fitness).all()), ok.tolist()
    (True, [True, True, True])
    """
    if n_skills < 0:
        raise ValueError(f"n_skills must be >= 0, got {n_skills}")
    return np.full(n_skills, np.nan), np.ones(n_skills, dtype=bool)
