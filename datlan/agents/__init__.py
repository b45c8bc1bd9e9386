"""Agents and the episode runner.

The protocol every agent implements (:class:`Agent`), the records it returns
(:class:`LearningCurve`, :class:`Evaluation`, :class:`LearningRecord`), random exploration
(:func:`explore`), the one greedy evaluation (:func:`evaluate`) and the plain SARSA(lambda)
learner (:class:`SarsaLambda`), which is the option engine of :mod:`datlan.agents.options`
with no options. The plain per-step references of every kernel are in
:mod:`datlan.agents.reference`. See :mod:`datlan.agents.runner` and :mod:`datlan.agents.sarsa`.
"""

from datlan.agents.runner import (
    Agent,
    Evaluation,
    LearningCurve,
    LearningRecord,
    Trajectory,
    Transitions,
    evaluate,
    explore,
    explore_plain,
    learning_table,
    random_action,
    random_episodes,
    run_seeds,
)
from datlan.agents.sarsa import SarsaConfig, SarsaLambda, feature_table

__all__ = [
    "Agent",
    "Evaluation",
    "LearningCurve",
    "LearningRecord",
    "Trajectory",
    "Transitions",
    "evaluate",
    "explore",
    "explore_plain",
    "learning_table",
    "random_action",
    "random_episodes",
    "run_seeds",
    "SarsaConfig",
    "SarsaLambda",
    "feature_table",
]
