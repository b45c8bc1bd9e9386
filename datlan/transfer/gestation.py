"""Gestating skills (paper section 4.3, docs/method.md, DATL_AN).

A transferred skill is not added to the agent's choices at once: for ``gestation_episodes``
episodes it cannot be selected but its policy keeps learning off policy from every target
transition inside its initiation set (the option engine does this for every option whose
``selectable_from`` lies ahead). It then joins the choices with a top-level value equal to
the maximum of Q over its border states, as estimated at the end of gestation:
``max_{s in border(o)} max_a Q(s, a)``.

Border states here are target sample states, read off the samples' outcomes (no extra
interaction). Which of them are an option's own is a choice (docs/diagnosis_transfer.md):

- ``exit`` (:func:`exit_mask`): the states of the option's region ``i`` from which some action
  enters its target region ``j``, the states where the option ``i -> j`` succeeds. The paper
  makes one skill per region; our options are one per pair ``(i, j)``, and this is that
  skill's border toward the region the option aims at.
- ``region`` (:func:`border_mask`): every state of region ``i`` from which some action leads into
  any other region. Every option out of ``i`` then gets the same value, the best exit of ``i``,
  whatever region it aims at: in a goal's region, options that leave it are valued as the
  cells next to the goal.

Shapes: ``N`` states, ``A`` actions, ``O`` options, ``d`` state dims.
"""

from __future__ import annotations

import numpy as np

__all__ = ["border_mask", "exit_mask", "border_initial_values"]


def border_mask(regions, next_regions) -> np.ndarray:
    """States with an action leading out of their region: bool (N,).

    Parameters
    ----------
    regions : (N,) int
        Region of each state.
    next_regions : (N, A) int
        Region after each action.

    Examples
    --------
    >>> border_mask([0, 0, 1], [[0, 0], [0, 1], [1, 1]]).tolist()
    [False, True, False]
    """
    regions, next_regions = np.asarray(regions), np.asarray(next_regions)
    return (next_regions != regions[:, None]).any(axis=1)


def exit_mask(regions, next_regions, option_source, option_target) -> np.ndarray:
    """States of each option's region with an action into its target region: bool (N, O).

    Parameters
    ----------
    regions : (N,) int
        Region of each state.
    next_regions : (N, A) int
        Region after each action.
    option_source, option_target : (O,) int
        Region ``i`` and target region ``j`` of each option ``i -> j``.

    Examples
    --------
    >>> exit_mask([0, 0, 1], [[0, 1], [2, 0], [0, 1]], [0, 0], [1, 2]).tolist()
    [[True, False], [False, True], [False, False]]
    """
    regions, next_regions = np.asarray(regions), np.asarray(next_regions)
    source, target = np.asarray(option_source), np.asarray(option_target)
    inside = regions[:, None] == source[None, :]                                     # (N, O)
    enters = (next_regions[:, :, None] == target[None, None, :]).any(axis=1)         # (N, O)
    return inside & enters


def border_initial_values(option_q, regions, border, option_source) -> np.ndarray:
    """Initial top-level value of each option: its best Q over the border states of its region.

    Parameters
    ----------
    option_q : (N, O, A)
        Options' Q at the states.
    regions : (N,) int
        Region of each state.
    border : (N,) or (N, O) bool
        Border states: of the regions (:func:`border_mask`, ``region`` reading) or of each
        option (:func:`exit_mask`, ``exit`` reading).
    option_source : (O,) int
        Initiation region of each option.

    Returns
    -------
    (O,) float64
        NaN for an option whose region has no border state among the states (the engine then
        keeps the value the top level learned).

    Examples
    --------
    >>> q = np.array([[[1.0, 5.0]], [[7.0, 2.0]], [[9.0, 9.0]]])  # 3 states, 1 option
    >>> border_initial_values(q, [0, 0, 1], [True, True, True], [0]).tolist()
    [7.0]
    >>> border_initial_values(q, [0, 0, 1], [[True], [False], [False]], [0]).tolist()
    [5.0]
    """
    option_q = np.asarray(option_q, dtype=np.float64)
    regions, border = np.asarray(regions), np.asarray(border, dtype=bool)
    values = np.full(len(option_source), np.nan)
    for o, region in enumerate(np.asarray(option_source)):
        members = (border[:, o] if border.ndim == 2 else border) & (regions == region)
        if members.any():
            values[o] = option_q[members, o, :].max()
    return values
