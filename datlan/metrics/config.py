"""Settings of the Taylor & Stone metrics (docs/method.md, Metrics); defaults equal ``conf/metrics/default.yaml``.

Episode numbers in this package are 1-based positions in a learning run: episode 1 is the
first learning episode, and for GSL and DATL_AN episodes 1-10 are the random exploration
episodes (docs/method.md, GSL).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["MetricsConfig", "PERFORMANCE_MEASURES"]

#: Where the tables' Return and Steps come from: the last learning episodes, or greedy evaluation.
PERFORMANCE_MEASURES = ("final_window", "greedy")


@dataclass(frozen=True)
class MetricsConfig:
    """Windows, tolerances and agent roles of docs/method.md, Metrics.

    Attributes
    ----------
    convergence_window : int
        Episodes in the moving average of episode length whose approach to the final level
        marks convergence (docs/method.md, Metrics: 20).
    convergence_tolerance : float
        Relative distance to the final level that counts as converged (docs/method.md, Metrics: 5%).
    final_window : int
        Last episodes whose mean length is the final level, and whose mean return is the
        asymptotic performance (docs/method.md, Metrics: 100).
    jumpstart_first, jumpstart_last : int
        1-based, inclusive episode range of the jumpstart (docs/method.md, Metrics: 11-20, the first episodes
        after the 10 exploration episodes).
    threshold_window : int
        Episodes in the moving average of return compared with the threshold (docs/method.md, Metrics: 10).
    confidence : float
        Level of the intervals over seeds.
    interval : str
        ``"t"`` (Student t interval of the seed mean) or ``"bootstrap"`` (percentile bootstrap).
    bootstrap_resamples : int
        Resamples of the bootstrap interval.
    transfer_agents : tuple of str
        Agents that transfer; they get jumpstart, transfer ratio and time to threshold.
    baseline_agent : str
        The agent without transfer that transfer is measured against (the paper: GSL).
    reference_agent : str
        The agent whose interactions are 100% in the sample-efficiency shares (paper section 5: SARSA).
    performance : str
        Which measure is the tables' Return and Steps: ``"final_window"`` (mean over the last
        ``final_window`` learning episodes) or ``"greedy"`` (mean over the greedy evaluation
        episodes); the other is shown beside it (docs/metrics.md, "Return and Steps").
    learned_factor : float
        Four Room: a run has learned when its final-window mean steps are at most this many times
        the optimal mean path (docs/metrics.md, "Learned runs").
    victory_level : float
        Combat: a run has learned when at least this share of its final-window episodes are
        victories.
    """

    convergence_window: int = 20
    convergence_tolerance: float = 0.05
    final_window: int = 100
    jumpstart_first: int = 11
    jumpstart_last: int = 20
    threshold_window: int = 10
    confidence: float = 0.95
    interval: str = "t"
    bootstrap_resamples: int = 10_000
    transfer_agents: tuple[str, ...] = ("datlan_mf", "datlan_tf")
    baseline_agent: str = "gsl"
    reference_agent: str = "sarsa"
    performance: str = "final_window"
    learned_factor: float = 3.0
    victory_level: float = 0.95

    def __post_init__(self) -> None:
        for name in ("convergence_window", "final_window", "threshold_window", "bootstrap_resamples"):
            if getattr(self, name) < 1:
                raise ValueError(f"metrics.{name} must be >= 1, got {getattr(self, name)}")
        if not 1 <= self.jumpstart_first <= self.jumpstart_last:
            raise ValueError(
                "metrics.jumpstart_first and jumpstart_last must satisfy 1 <= first <= last, got "
                f"{self.jumpstart_first}..{self.jumpstart_last}"
            )
        if not 0.0 <= self.convergence_tolerance:
            raise ValueError(f"metrics.convergence_tolerance must be >= 0, got {self.convergence_tolerance}")
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"metrics.confidence must be in (0, 1), got {self.confidence}")
        if self.interval not in ("t", "bootstrap"):
            raise ValueError(f"metrics.interval must be 't' or 'bootstrap', got {self.interval!r}")
        if self.performance not in PERFORMANCE_MEASURES:
            raise ValueError(
                f"metrics.performance must be one of {PERFORMANCE_MEASURES}, got {self.performance!r}"
            )
        if not self.learned_factor >= 1.0:
            raise ValueError(
                f"metrics.learned_factor must be >= 1 (a multiple of the optimal path), got {self.learned_factor}"
            )
        if not 0.0 < self.victory_level <= 1.0:
            raise ValueError(f"metrics.victory_level must be in (0, 1], got {self.victory_level}")
        object.__setattr__(self, "transfer_agents", tuple(self.transfer_agents))

    def check_run_length(self, n_episodes: int, where: str) -> None:
        """Raise unless runs of ``n_episodes`` episodes fit every window, naming the key to change."""
        needs = {
            "final_window": self.final_window,
            "convergence_window": self.convergence_window,
            "threshold_window": self.threshold_window,
            "jumpstart_last": self.jumpstart_last,
        }
        for key, need in needs.items():
            if n_episodes < need:
                raise ValueError(
                    f"runs of {where} have {n_episodes} episodes, but metrics.{key} = {need} needs at least "
                    f"{need}; lower metrics.{key} (conf/metrics, or the profile) or run more episodes"
                )
