"""Episode runner: the agent protocol, learning records, greedy evaluation, random exploration.

Every agent (SARSA, GSL, SCL, DATL_AN) implements :class:`Agent`:

- ``name``: the agent id (``sarsa``, ``gsl``, ...), also the rng consumer name;
- ``learn(env, n_episodes, rng) -> LearningCurve``: learn for ``n_episodes`` episodes (the
  leading random episodes included) and return per-episode return, steps and cumulative
  interactions;
- ``evaluate(env, rng) -> Evaluation``: greedy (epsilon = 0) episodes with reward noise off, one
  from each of ``env.eval_starts``, capped at ``env.max_steps``.

:func:`run_seeds` runs one fresh agent per seed, with generators
``make_rng(seed, agent.name, env.name)`` for learning and ``make_rng(seed, agent.name, env.name,
"eval")`` for evaluation, and returns one :class:`LearningRecord` per seed. :func:`explore`
runs random episodes and returns their transitions (the explore stage; GSL's first episodes).

An agent that learns in phases (GSL, DATL_AN: explore, build skills or samples, DANN, learn)
draws each phase from its own generator, :class:`PhaseRngs` (docs/method.md, "Random
generators and phases"): a phase's draws never depend on how many draws an earlier phase made,
and the pipeline's stages, which run one phase each, use exactly the generators of the one-call
library path (``agent.learn(env, n, PhaseRngs.of(seed, agent.name, env.name))``).

Shapes: ``E`` episodes, ``K`` evaluation starts, ``T`` steps of an episode, ``N`` transitions,
``d`` state dims.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
import pandas as pd
from numba import njit

from datlan.envs.core import env_reset, env_step, env_success
from datlan.envs.world import World
from datlan.rng import make_rng

__all__ = [
    "Agent",
    "LearningCurve",
    "Trajectory",
    "Evaluation",
    "LearningRecord",
    "Transitions",
    "PhaseRngs",
    "phase_rng",
    "learning_rng",
    "EXPLORE",
    "SKILLS",
    "SAMPLES",
    "DANN",
    "LEARN",
    "run_seeds",
    "evaluate",
    "learning_table",
    "outcome_table",
    "explore",
    "explore_plain",
    "random_action",
    "random_episodes",
]


@dataclass(frozen=True)
class LearningCurve:
    """Per-episode results of learning.

    Attributes
    ----------
    returns : (E,) float64
        Undiscounted return of each episode.
    steps : (E,) int64
        Primitive steps of each episode.
    interactions : (E,) int64
        Cumulative primitive environment steps up to the end of each episode, including random
        exploration episodes and sample queries (``interactions[-1] >= steps.sum()``).
    success : (E,) bool or None
        The episode ended in success (``datlan.envs.core.env_success``: the goal, a victory);
        None when the learner does not record it.
    """

    returns: np.ndarray
    steps: np.ndarray
    interactions: np.ndarray
    success: np.ndarray | None = None

    @classmethod
    def from_steps(cls, returns: np.ndarray, steps: np.ndarray, offset: int = 0,
                   success: np.ndarray | None = None) -> "LearningCurve":
        """A curve whose interactions are ``offset`` plus the cumulative sum of ``steps``."""
        steps = np.asarray(steps, dtype=np.int64)
        return cls(
            returns=np.asarray(returns, dtype=np.float64),
            steps=steps,
            interactions=offset + np.cumsum(steps, dtype=np.int64),
            success=None if success is None else np.asarray(success, dtype=np.bool_),
        )


@dataclass(frozen=True)
class Trajectory:
    """One episode: ``states`` (T + 1, d) from the start, ``actions`` (T,), ``rewards`` (T,)."""

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    done: bool

    @property
    def steps(self) -> int:
        return int(self.actions.shape[0])

    @property
    def ret(self) -> float:
        return float(self.rewards.sum())


@dataclass(frozen=True)
class Evaluation:
    """Greedy evaluation from the fixed start states.

    Attributes
    ----------
    returns : (K,) float64
    steps : (K,) int64
    trajectories : list of Trajectory, one per start (for MCAP logging).
    """

    returns: np.ndarray
    steps: np.ndarray
    trajectories: list[Trajectory] = field(default_factory=list)

    @classmethod
    def from_trajectories(cls, trajectories: Sequence[Trajectory]) -> "Evaluation":
        return cls(
            returns=np.array([t.ret for t in trajectories], dtype=np.float64),
            steps=np.array([t.steps for t in trajectories], dtype=np.int64),
            trajectories=list(trajectories),
        )


@dataclass(frozen=True)
class LearningRecord:
    """Everything one (agent, env, seed) run produced: its learning curve and evaluation."""

    agent: str
    env: str
    seed: int
    curve: LearningCurve
    evaluation: Evaluation | None = None

    @property
    def returns(self) -> np.ndarray:
        return self.curve.returns

    @property
    def steps(self) -> np.ndarray:
        return self.curve.steps

    @property
    def interactions(self) -> np.ndarray:
        return self.curve.interactions


@runtime_checkable
class Agent(Protocol):
    """What the runner and the pipeline need from an agent (see the module docstring)."""

    name: str

    def learn(self, env: World, n_episodes: int, rng: np.random.Generator) -> LearningCurve: ...

    def evaluate(self, env: World, rng: np.random.Generator) -> Evaluation: ...


def evaluate(rollout: Callable[[np.ndarray, np.random.Generator], Trajectory], env: World,
             rng: np.random.Generator) -> Evaluation:
    """The one greedy evaluation of every agent: ``rollout(start, rng)`` from each
    ``env.eval_starts`` row in order, sharing ``rng`` (it draws only to break exact ties).

    ``rollout`` is the agent's greedy episode (epsilon = 0, reward noise off, capped at
    ``env.max_steps``), e.g. ``lambda start, rng: agent.rollout(env, start, rng)``.
    """
    return Evaluation.from_trajectories([rollout(np.asarray(start, dtype=np.float64), rng) for start in env.eval_starts])


def run_seeds(
    make_agent: Callable[[int], Agent],
    env: World,
    seeds: Sequence[int],
    n_episodes: int,
    evaluate: bool = True,
) -> list[LearningRecord]:
    """Learn ``env`` with a fresh ``make_agent(seed)`` for each seed; evaluate greedily.

    Parameters
    ----------
    make_agent : callable
        ``seed -> Agent``; a new, untrained agent.
    seeds : sequence of int
    n_episodes : int
        Learning episodes per seed (E).
    evaluate : bool
        Run ``agent.evaluate`` after learning.
    """
    records = []
    for seed in seeds:
        agent = make_agent(int(seed))
        curve = agent.learn(env, n_episodes, make_rng(int(seed), agent.name, env.name))
        evaluation = agent.evaluate(env, make_rng(int(seed), agent.name, env.name, "eval")) if evaluate else None
        records.append(LearningRecord(agent.name, env.name, int(seed), curve, evaluation))
    return records


def learning_table(records: Sequence[LearningRecord], scenario: str) -> pd.DataFrame:
    """Long format: one row per (seed, episode); ``episode`` counts from 1.

    Columns ``scenario, env, agent, seed, episode, return, steps, interactions``.
    """
    frames = []
    for rec in records:
        n = rec.returns.shape[0]
        frames.append(
            pd.DataFrame(
                {
                    "scenario": scenario,
                    "env": rec.env,
                    "agent": rec.agent,
                    "seed": np.full(n, rec.seed, dtype=np.int64),
                    "episode": np.arange(1, n + 1, dtype=np.int64),
                    "return": rec.returns,
                    "steps": rec.steps,
                    "interactions": rec.interactions,
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def outcome_table(records: Sequence[LearningRecord], scenario: str) -> pd.DataFrame:
    """Whether each learning episode ended in success, long format; ``episode`` counts from 1.

    Columns ``scenario, env, agent, seed, episode, success``. Records whose curve carries no
    ``success`` are left out. Beside ``learning_table`` rather than in it: the learning-curve
    columns are a contract of every stage (docs/developing.md).
    """
    columns = ["scenario", "env", "agent", "seed", "episode", "success"]
    frames = []
    for rec in records:
        if rec.curve.success is None:
            continue
        n = rec.returns.shape[0]
        frames.append(pd.DataFrame({
            "scenario": scenario,
            "env": rec.env,
            "agent": rec.agent,
            "seed": np.full(n, rec.seed, dtype=np.int64),
            "episode": np.arange(1, n + 1, dtype=np.int64),
            "success": np.asarray(rec.curve.success, dtype=np.bool_),
        }))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(
        {c: pd.Series(dtype=t) for c, t in zip(columns, ["str", "str", "str", "int64", "int64", "bool"], strict=True)})


# ----------------------------------------------------------------------------------------
# The generators of the phases
# ----------------------------------------------------------------------------------------


#: The phases whose generator every agent on an env (or scenario) shares, and the suffix of an
#: agent's own learning generator (:class:`PhaseRngs`).
EXPLORE, SKILLS, SAMPLES, DANN, LEARN = "explore", "skills", "samples", "dann", "learn"


def phase_rng(seed: int, phase: str, where: str) -> np.random.Generator:
    """The generator of a shared ``phase`` (:data:`EXPLORE`, ...) of seed ``seed`` on ``where``
    (an env, or the scenario for :data:`DANN`): ``make_rng(seed, phase, where)``."""
    return make_rng(seed, phase, where)


@dataclass(frozen=True)
class PhaseRngs:
    """One generator per phase of an agent's learning on one environment and seed.

    Attributes
    ----------
    explore : numpy.random.Generator
        The random episodes (:func:`explore`). ``make_rng(seed, "explore", env)``: shared by
        every agent that starts with them (GSL, DATL_AN-MF, DATL_AN-TF), so that they all see the
        same random episodes (common random numbers; docs/method.md).
    skills : numpy.random.Generator
        GSL's graph and regions (:func:`datlan.agents.gsl.build_skills`); ``(seed, "skills", env)``.
    samples : numpy.random.Generator
        DATL_AN's target sample queries (:func:`datlan.agents.datlan.target_samples`);
        ``(seed, "samples", env)``, shared by MF and TF.
    dann : numpy.random.Generator
        Draws the seed of the DANN; ``(seed, "dann", scenario)``, shared by MF and TF.
    learn : numpy.random.Generator
        The agent's own learning after the random episodes; ``(seed, agent, env, "learn")``.
    """

    explore: np.random.Generator
    skills: np.random.Generator
    samples: np.random.Generator
    dann: np.random.Generator
    learn: np.random.Generator

    @classmethod
    def of(cls, seed: int, agent: str, env: str, scenario: str | None = None) -> "PhaseRngs":
        """The generators of ``agent`` learning ``env`` with root ``seed``; ``scenario`` names the
        DANN's generator (the target env when None)."""
        return cls(explore=phase_rng(seed, EXPLORE, env), skills=phase_rng(seed, SKILLS, env),
                   samples=phase_rng(seed, SAMPLES, env), dann=phase_rng(seed, DANN, scenario or env),
                   learn=make_rng(seed, agent, env, LEARN))

    @classmethod
    def split(cls, rng: "np.random.Generator | PhaseRngs") -> "PhaseRngs":
        """``rng`` itself when it is a :class:`PhaseRngs`; else five independent children of it
        (``Generator.spawn``), so that one generator still gives every phase its own stream."""
        if isinstance(rng, PhaseRngs):
            return rng
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy Generator or PhaseRngs, got {type(rng).__name__}")
        return cls(*rng.spawn(5))


def learning_rng(rng: "np.random.Generator | PhaseRngs") -> np.random.Generator:
    """The generator a continued ``learn`` call draws from: ``rng.learn`` of a :class:`PhaseRngs`."""
    return rng.learn if isinstance(rng, PhaseRngs) else rng


# ----------------------------------------------------------------------------------------
# Random exploration
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Transitions:
    """Transitions of random episodes, one row each (time-ordered).

    Attributes
    ----------
    seed, episode, t, action : (N,) int64
    state, next_state : (N, d) float64
    reward : (N,) float64
    done : (N,) bool
        Termination (not the cap).
    """

    seed: np.ndarray
    episode: np.ndarray
    t: np.ndarray
    state: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    next_state: np.ndarray
    done: np.ndarray

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @classmethod
    def from_frame(cls, frame: pd.DataFrame, seed: int) -> "Transitions":
        """Seed ``seed``'s rows of an ``exploration_transitions`` table, in their order (the
        inverse of the explore stage's table: the same arrays, bit for bit)."""
        rows = frame[frame["seed"] == seed]
        if rows.empty:
            raise ValueError(f"no transitions of seed {seed} in the table (seeds {sorted(set(frame['seed']))})")
        return cls(seed=rows["seed"].to_numpy(dtype=np.int64, copy=True),
                   episode=rows["episode"].to_numpy(dtype=np.int64, copy=True),
                   t=rows["t"].to_numpy(dtype=np.int64, copy=True),
                   state=np.stack(rows["state"].to_numpy()).astype(np.float64),
                   action=rows["action"].to_numpy(dtype=np.int64, copy=True),
                   reward=rows["reward"].to_numpy(dtype=np.float64, copy=True),
                   next_state=np.stack(rows["next_state"].to_numpy()).astype(np.float64),
                   done=rows["done"].to_numpy(dtype=np.bool_, copy=True))

    def episode_steps(self) -> np.ndarray:
        """Steps of each episode (E,)."""
        return np.bincount(self.episode).astype(np.int64)

    def episode_returns(self) -> np.ndarray:
        """Undiscounted return of each episode (E,)."""
        return np.bincount(self.episode, weights=self.reward)

    def episode_success(self, params) -> np.ndarray:
        """Whether each episode (E,) ended in success: terminated in a state ``env_success`` accepts."""
        last = np.flatnonzero(np.r_[self.episode[1:] != self.episode[:-1], True]) if len(self) else np.zeros(0, int)
        return np.array([bool(self.done[i]) and bool(env_success(params, self.next_state[i])) for i in last],
                        dtype=np.bool_)


@njit(cache=True)
def random_action(n_actions, rng):
    """The epsilon = 1 branch of epsilon-greedy, with its draws: ``random()`` then ``integers``.

    Kept identical to :func:`datlan.agents.sarsa.epsilon_greedy` with ``epsilon = 1`` so that
    random episodes here and an agent's leading random episodes consume the same numbers.
    """
    rng.random()
    return rng.integers(0, n_actions)


@njit(cache=True)
def random_episodes(params, n_episodes, max_steps, rng, out_state, out_action, out_reward, out_next, out_done, out_steps):
    """Run ``n_episodes`` random episodes, each capped at ``max_steps``; fill the out arrays.

    Draw order per episode: ``env_reset``, a random action, then per step ``env_step`` and,
    unless terminal, the next random action (drawn even at the cap, as SARSA does).
    ``out_*`` have room for ``n_episodes * max_steps`` rows; returns the number of rows used.
    """
    d = params.state_dim
    state = np.empty(d)
    row = 0
    for ep in range(n_episodes):
        env_reset(params, rng, state)
        action = random_action(params.n_actions, rng)
        t = 0
        while t < max_steps:
            reward, done = env_step(params, state, action, rng, True, out_next[row])
            out_state[row] = state
            out_action[row] = action
            out_reward[row] = reward
            out_done[row] = done
            row += 1
            t += 1
            if done:
                break
            action = random_action(params.n_actions, rng)
            state[:] = out_next[row - 1]
        out_steps[ep] = t
    return row


def explore(env: World, n_episodes: int, rng: np.random.Generator, max_steps: int | None = None, seed: int = 0) -> Transitions:
    """``n_episodes`` random episodes (epsilon = 1) with learning reward noise; all transitions.

    Parameters
    ----------
    max_steps : int, optional
        Cap of each episode; ``env.explore_max_steps`` by default.
    seed : int
        Value of the ``seed`` column (the generator is ``rng``).
    """
    if n_episodes < 0:
        raise ValueError(f"n_episodes must be >= 0, got {n_episodes}")
    cap = env.explore_max_steps if max_steps is None else int(max_steps)
    rows, d = n_episodes * cap, env.state_dim
    state = np.empty((rows, d))  # (N, d)
    next_state = np.empty((rows, d))  # (N, d)
    action = np.empty(rows, dtype=np.int64)
    reward = np.empty(rows)
    done = np.empty(rows, dtype=np.bool_)
    steps = np.empty(n_episodes, dtype=np.int64)  # (E,)
    n = random_episodes(env.params, n_episodes, cap, rng, state, action, reward, next_state, done, steps)
    episode = np.repeat(np.arange(n_episodes, dtype=np.int64), steps)
    t = np.concatenate([np.arange(k, dtype=np.int64) for k in steps]) if n_episodes else np.empty(0, np.int64)
    return Transitions(
        seed=np.full(n, seed, dtype=np.int64),
        episode=episode,
        t=t,
        state=state[:n],
        action=action[:n],
        reward=reward[:n],
        next_state=next_state[:n],
        done=done[:n],
    )


def explore_plain(env: World, n_episodes: int, rng: np.random.Generator, max_steps: int | None = None, seed: int = 0) -> Transitions:
    """Plain per-step reference of :func:`explore` (same draws, same transitions)."""
    cap = env.explore_max_steps if max_steps is None else int(max_steps)
    rows: dict[str, list] = {k: [] for k in ("episode", "t", "state", "action", "reward", "next_state", "done")}
    for ep in range(n_episodes):
        state = env.reset(rng)
        rng.random()
        action = int(rng.integers(0, env.n_actions))
        for t in range(cap):
            next_state, reward, done = env.step(state, action, rng, True)
            for key, value in zip(rows, (ep, t, state, action, reward, next_state, done)):
                rows[key].append(value)
            if done:
                break
            rng.random()
            action = int(rng.integers(0, env.n_actions))
            state = next_state
    n = len(rows["t"])
    d = env.state_dim
    return Transitions(
        seed=np.full(n, seed, dtype=np.int64),
        episode=np.array(rows["episode"], dtype=np.int64),
        t=np.array(rows["t"], dtype=np.int64),
        state=np.array(rows["state"], dtype=np.float64).reshape(n, d),
        action=np.array(rows["action"], dtype=np.int64),
        reward=np.array(rows["reward"], dtype=np.float64),
        next_state=np.array(rows["next_state"], dtype=np.float64).reshape(n, d),
        done=np.array(rows["done"], dtype=np.bool_),
    )
