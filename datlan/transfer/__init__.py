"""DATL_AN transfer (paper section 4; docs/method.md, DATL_AN): from source skills to target options.

Glossary (name -> paper):

- :class:`~datlan.transfer.samples.Samples`, ``query_samples`` -- eq. 3-4, the samples ``x^S``, ``x^T``.
- :class:`~datlan.transfer.grl.GradientReversalFunction` -- Figure 2's gradient reversal layer
  (eq. 6-8; Ganin & Lempitsky 2015).
- ``grl_coefficient``, ``learning_rate`` (:mod:`~datlan.transfer.schedules`) -- ``lambda_p`` and
  ``mu_p`` of Ganin et al. (2016).
- :class:`~datlan.transfer.dann.DANN` -- section 4.2, the domain-adversarial network ("GANN" in
  Algorithm 1): ``fit``, ``predict`` (``Skill_ID``), ``embed`` (the shared feature space).
- ``knn_filter`` (:mod:`~datlan.transfer.knn`) -- section 4.3, elimination of negative samples.
- :class:`~datlan.transfer.mapping.InterTaskMapping` -- Algorithm 1's ``M``.
- ``matching_fitness``, ``trajectory_fitness`` (:mod:`~datlan.transfer.fitness`) -- section 4.3 and
  Figure 5 (MF and TF), threshold ``theta``.
- ``regress_option_weights`` (:mod:`~datlan.transfer.algorithm1`) -- Algorithm 1 lines 7-13, fixed.
- ``border_initial_values`` (:mod:`~datlan.transfer.gestation`) -- section 4.3, gestating skills.

The agents that use them are in :mod:`datlan.agents.datlan`; docs/transfer.md explains every
choice. Submodules are imported explicitly (``from datlan.transfer.dann import DANN``) so that
the numba-only modules do not pull in torch.
"""

__all__: list[str] = []
