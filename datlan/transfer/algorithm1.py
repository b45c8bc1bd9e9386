"""Algorithm 1 of the paper, with its bugs fixed (docs/method.md, DATL_AN): the transferred options' policies.

(a) Offline regression (listing lines 7-13). For each kept target sample ``s_t`` with skill
    id ``i`` and each target action ``a_t``, the inter-task mapping gives a source sample
    ``s_s`` (of the same skill) and a source action ``a_s``; every transferred option ``o``
    of skill ``i`` regresses its ``Q_o(s_t, a_t)`` toward the source option's
    ``Q_S(s_s, a_s)``. The listing runs a TD update with a zero next value and an
    eligibility trace carried across unrelated samples, and its trace line ``z = theta +
    gamma lambda z`` adds weights to a trace; what it aims at is a regression of ``Q_o`` onto
    the mapped source values, so we solve that least-squares problem exactly (ridge
    ``ridge``, per option and action, on the option's own order-3 features of the *target's*
    scaled state). A region often holds fewer samples ``M`` than an option has features
    ``G`` (Combat game5/6: ``G = 4^6 = 4096``, ``M`` a few dozen), so the solver works in
    whichever space is smaller (:func:`regress_option_weights`).
(b) Off-policy replay of the target exploration (lines 14-21), split by active skill: every
    transition inside an option's initiation region updates it by off-policy TD on the observed
    target reward (plus the subgoal bonus). This is the option engine's replay
    (:meth:`datlan.agents.options.Engine.replay`), which uses the corrected trace-free
    Q-learning step; the listing's ``phi[net_S(s)]`` is read as the target's own features.

Shapes: ``M`` kept target samples, ``G`` option features, ``O`` target options, ``O_S``
source options, ``A``/``A_S`` target/source actions.
"""

from __future__ import annotations

import numpy as np

__all__ = ["regression_targets", "regress_option_weights"]


def regression_targets(source_q, source_index, action_map, source_option) -> np.ndarray:
    """``Q_S(s_s, a_s)`` of every (kept target sample, target action) for one source option.

    Parameters
    ----------
    source_q : (N_S, O_S, A_S)
        Source options' Q-values at the source samples.
    source_index : (M,) int
        Mapped source sample of each target sample.
    action_map : (M, A) int
        Mapped source action of each target action at each target sample.
    source_option : int
        The source option whose values are transferred.

    Returns
    -------
    (M, A) float64

    Examples
    --------
    >>> q = np.arange(8.0).reshape(2, 1, 4)            # 2 source samples, 1 option, 4 actions
    >>> regression_targets(q, np.array([1]), np.array([[3, 0]]), 0).tolist()
    [[7.0, 4.0]]
    """
    source_q = np.asarray(source_q, dtype=np.float64)
    rows = np.asarray(source_index)[:, None]
    return source_q[rows, source_option, np.asarray(action_map)]


def regress_option_weights(psi, targets, ridge: float) -> np.ndarray:
    """Ridge least squares ``w_a = argmin sum_m (psi_m . w_a - y_{m,a})^2 + ridge |w_a|^2``.

    With ``Psi (M, G)`` and ``Y (M, A)`` the minimiser is ``(Psi^T Psi + ridge I_G)^-1 Psi^T Y
    = Psi^T (Psi Psi^T + ridge I_M)^-1 Y`` (push-through identity). The first form solves a
    ``(G, G)`` system, the second an ``(M, M)`` one; we solve the smaller, in
    ``O(M G min(M, G) + min(M, G)^3)``: for Combat game6 (``G = 4096``, ``M`` up to about
    100) 0.03-0.2 s instead of about 4 s of CPU per option. When ``M < G`` the ``(M, M)``
    matrix is never worse conditioned: its condition number is ``(s_1^2 + ridge) / (s_M^2 +
    ridge)`` against ``(s_1^2 + ridge) / ridge`` for the ``(G, G)`` one, which has ``G - M``
    eigenvalues equal to ``ridge`` (``s_1 >= ... >= s_M`` the singular values of ``Psi``).
    The two forms round differently: on game6 they agree to about ``1e-9`` relative, as each
    does with an SVD solution.

    Parameters
    ----------
    psi : (M, G)
        Option features of the target samples of the option's skill.
    targets : (M, A)
        Regression targets (:func:`regression_targets`).
    ridge : float
        > 0 keeps the problem well posed when the samples do not span the features.

    Returns
    -------
    (A, G) float64
        The option's weights, ``Q_o(s, a) = w[a] . psi(s)``.

    Examples
    --------
    >>> psi = np.array([[1.0, 0.0], [1.0, 1.0]])
    >>> np.round(regress_option_weights(psi, np.array([[1.0], [3.0]]), 1e-9), 6).tolist()
    [[1.0, 2.0]]
    """
    psi = np.asarray(psi, dtype=np.float64)
    targets = np.asarray(targets, dtype=np.float64)
    if ridge <= 0:
        raise ValueError(f"ridge must be > 0, got {ridge}")
    if psi.shape[0] != targets.shape[0]:
        raise ValueError(f"psi has {psi.shape[0]} samples but targets has {targets.shape[0]}")
    n_samples, n_features = psi.shape
    if n_samples < n_features:
        kernel = psi @ psi.T + ridge * np.eye(n_samples)    # (M, M)
        return (psi.T @ np.linalg.solve(kernel, targets)).T  # (A, G)
    gram = psi.T @ psi + ridge * np.eye(n_features)  # (G, G)
    return np.linalg.solve(gram, psi.T @ targets).T   # (A, G)
