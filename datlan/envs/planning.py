"""Exact planning in the discrete (Four Room) worlds, and how well a Fourier basis represents it.

Everything here is computed from the world's own deterministic ``step`` over
``world.all_states()``, so it holds for the oriented world (env5) too, where a turn is a step.

- :func:`transition_model`: the world as tables ``(next_index, reward, done)`` over the state
  index space of ``world.state_index`` (``S = world.n_states``, walls included);
- :func:`shortest_steps`, :func:`optimal_mean_steps`: breadth-first fewest steps to the goal;
- :func:`value_iteration`: ``Q*`` (deterministic moves, the goal terminal);
- :func:`fit_reach`: the greedy policy of the least-squares fit of ``Q*`` on the learner's
  Fourier basis (same ``[0, 1]`` scaling as the learners, ``world.scale``), and from how many
  start states it reaches the goal (docs/worlds.md, docs/diagnosis_fourroom.md experiment 1).

Conventions: rows of indices that are not valid states (walls) and the goal's rows are
absorbing (``next_index`` = the row itself, reward 0, ``done`` True), so their ``Q*`` is 0 and
no path passes through them; a move that enters the goal has ``done`` True.

Shapes: ``S`` state indices, ``A`` actions, ``K`` start states, ``N`` valid non-goal states,
``F`` features.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from datlan.features import FourierBasis

__all__ = [
    "transition_model",
    "valid_indices",
    "goal_indices",
    "shortest_steps",
    "optimal_mean_steps",
    "value_iteration",
    "FitReach",
    "greedy_rollout_steps",
    "fit_reach",
]


def _check_discrete(world) -> None:
    if not getattr(world, "discrete", False):
        raise ValueError(f"planning needs a discrete (Four Room) world; {world.name!r} is continuous")


def _is_goal(world, state: np.ndarray) -> bool:
    return (int(state[0]), int(state[1])) == tuple(world.layout.goal)


def valid_indices(world) -> np.ndarray:
    """State indices of ``world.all_states()`` (free cells, goal included; times headings): (n_valid,)."""
    _check_discrete(world)
    return np.array([world.state_index(s) for s in world.all_states()], dtype=np.int64)


def goal_indices(world) -> np.ndarray:
    """State indices of the goal cell (one per heading in the oriented world)."""
    _check_discrete(world)
    return np.array([world.state_index(s) for s in world.all_states() if _is_goal(world, s)], dtype=np.int64)


def transition_model(world) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The deterministic world as tables over its state indices.

    Returns
    -------
    next_index : (S, A) int64
        ``world.state_index`` of the next state.
    reward : (S, A) float64
    done : (S, A) bool
        True where the move enters the goal; non-valid and goal rows are absorbing (module doc).
    """
    _check_discrete(world)
    n_states, n_actions = int(world.n_states), int(world.n_actions)
    next_index = np.repeat(np.arange(n_states, dtype=np.int64)[:, None], n_actions, axis=1)
    reward = np.zeros((n_states, n_actions), dtype=np.float64)
    done = np.ones((n_states, n_actions), dtype=bool)
    for state in world.all_states():
        if _is_goal(world, state):
            continue
        i = world.state_index(state)
        for a in range(n_actions):
            nxt, r, d = world.step(state, a, None, noise=False)
            next_index[i, a] = world.state_index(nxt)
            reward[i, a] = r
            done[i, a] = d
    return next_index, reward, done


def _steps_to_goal(world, model) -> np.ndarray:
    """Fewest steps to the goal from every state index (S,), -1 if it cannot be reached."""
    next_index, _, done = model
    n_states, n_actions = next_index.shape
    goals = goal_indices(world)
    predecessors: list[list[int]] = [[] for _ in range(n_states)]
    valid = valid_indices(world)
    goal_set = set(goals.tolist())
    for i in valid.tolist():
        if i in goal_set:
            continue
        for a in range(n_actions):
            j = int(next_index[i, a])
            if j != i:
                predecessors[j].append(i)
    dist = np.full(n_states, -1, dtype=np.int64)
    dist[goals] = 0
    queue = deque(goals.tolist())
    while queue:
        j = queue.popleft()
        for i in predecessors[j]:
            if dist[i] < 0:
                dist[i] = dist[j] + 1
                queue.append(i)
    return dist


def shortest_steps(world, starts: np.ndarray | None = None) -> np.ndarray:
    """Breadth-first fewest steps to the goal from each start state: (K,) int64, -1 if unreachable.

    ``starts`` (K, d) defaults to ``world.start_states``. In the oriented world a turn counts
    as a step, so the figure includes the turns a path needs.
    """
    dist = _steps_to_goal(world, transition_model(world))
    starts = world.start_states if starts is None else np.asarray(starts, dtype=np.float64)
    return np.array([dist[world.state_index(s)] for s in starts], dtype=np.int64)


def optimal_mean_steps(world, starts: np.ndarray | None = None) -> float:
    """Mean fewest steps to the goal over ``starts`` (default ``world.eval_starts``).

    Raises ``ValueError`` naming a start that cannot reach the goal (fix the layout).
    """
    starts = world.eval_starts if starts is None else np.asarray(starts, dtype=np.float64)
    steps = shortest_steps(world, starts)
    bad = np.flatnonzero(steps < 0)
    if bad.size:
        raise ValueError(f"{world.name}: start {starts[bad[0]].tolist()} cannot reach the goal; "
                         "every start of a Four Room layout must be connected to 'G'")
    return float(steps.mean())


def value_iteration(world, gamma: float, tol: float = 1e-12, max_iter: int = 100_000) -> np.ndarray:
    """``Q*`` (S, A) of the deterministic world with discount ``gamma``, the goal terminal.

    Iterates ``Q <- r + gamma (1 - done) max_a' Q[next]`` from 0 until no entry moves by more
    than ``tol`` (deterministic shortest paths settle exactly after as many sweeps as the
    longest optimal path); raises ``ValueError`` if ``max_iter`` sweeps do not get there.
    """
    if not 0.0 <= gamma < 1.0:
        raise ValueError(f"gamma must be in [0, 1), got {gamma}")
    next_index, reward, done = transition_model(world)
    q = np.zeros_like(reward)
    keep = gamma * (~done)
    for _ in range(max_iter):
        new = reward + keep * q.max(axis=1)[next_index]
        if np.max(np.abs(new - q)) <= tol:
            return new
        q = new
    raise ValueError(f"{world.name}: value iteration did not settle in {max_iter} sweeps (tol {tol}); "
                     "raise max_iter or tol")


@dataclass(frozen=True)
class FitReach:
    """How well the least-squares fit of ``Q*`` on a Fourier basis serves as a greedy policy.

    Attributes
    ----------
    reach : float
        Share of start states from which the fit's greedy policy reaches the goal.
    mean_steps : float
        Mean steps to the goal of those starts (nan if none).
    greedy_optimal : float
        Share of valid non-goal states whose greedy action is optimal under ``Q*``.
    rmse : float
        Root mean squared error of the fit over every valid non-goal state and action.
    n_starts, n_reached : int
    order : int
    kind : str
        The basis kind (``full``, ``coupled``, ...).
    """

    reach: float
    mean_steps: float
    greedy_optimal: float
    rmse: float
    n_starts: int
    n_reached: int
    order: int
    kind: str


def greedy_rollout_steps(next_index: np.ndarray, done: np.ndarray, greedy: np.ndarray,
                         starts: np.ndarray) -> np.ndarray:
    """Steps to the goal of the deterministic greedy policy from each start index: (K,), -1 if it loops.

    ``greedy`` (S,) is the action of each state index; a rollout that revisits a state never
    reaches the goal (the world is deterministic) and gets -1.
    """
    out = np.full(len(starts), -1, dtype=np.int64)
    for k, start in enumerate(np.asarray(starts, dtype=np.int64).tolist()):
        seen, i, steps = set(), start, 0
        while i not in seen:
            seen.add(i)
            a = int(greedy[i])
            steps += 1
            if done[i, a]:
                out[k] = steps
                break
            i = int(next_index[i, a])
    return out


def fit_reach(world, basis_order: int, gamma: float, kind: str = "full") -> FitReach:
    """Reach of the greedy policy of the least-squares fit of ``Q*`` on the world's Fourier basis.

    ``Q*`` by :func:`value_iteration`; each action's weights by ordinary least squares over the
    features (``FourierBasis(world.n_features_in, basis_order, kind)`` of ``world.scale``, as
    the learners compute them) of every valid non-goal state; the greedy action is the first
    largest fitted value (as the learners' argmax); rollouts from every ``world.start_states``.
    """
    model = transition_model(world)
    next_index, _, done = model
    q_star = value_iteration(world, gamma)
    states = np.array([s for s in world.all_states() if not _is_goal(world, s)])  # (N, d)
    rows = np.array([world.state_index(s) for s in states], dtype=np.int64)  # (N,)
    basis = FourierBasis(world.n_features_in, basis_order, kind)
    phi = basis.table(world.scale(states))  # (N, F)
    target = q_star[rows]  # (N, A)
    weights, *_ = np.linalg.lstsq(phi, target, rcond=None)  # (F, A)
    fitted = phi @ weights  # (N, A)
    greedy = np.zeros(world.n_states, dtype=np.int64)
    greedy[rows] = np.argmax(fitted, axis=1)
    best = target.max(axis=1)
    optimal = target[np.arange(len(rows)), greedy[rows]] >= best - 1e-9 * np.maximum(1.0, np.abs(best))
    starts = np.array([world.state_index(s) for s in world.start_states], dtype=np.int64)
    steps = greedy_rollout_steps(next_index, done, greedy, starts)
    reached = steps >= 0
    return FitReach(
        reach=float(reached.mean()),
        mean_steps=float(steps[reached].mean()) if reached.any() else float("nan"),
        greedy_optimal=float(optimal.mean()),
        rmse=float(np.sqrt(np.mean((fitted - target) ** 2))),
        n_starts=int(len(starts)),
        n_reached=int(reached.sum()),
        order=int(basis_order),
        kind=basis.kind_,
    )
