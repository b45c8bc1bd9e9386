"""Settings of the report (``conf/report/default.yaml``) and the paper's reference numbers
(``conf/report/paper/datlan_an.yaml``).

The structured parts (agents, tables, claims, the paper's numbers) have no defaults here: they
live in ``conf/`` only, so that the paper's numbers are typed exactly once. Scalar settings have
defaults equal to the YAML values.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "AgentStyle",
    "TableSpec",
    "ClaimSpec",
    "FigureSpec",
    "FigureSettings",
    "HeadlineSpec",
    "PaperValues",
    "ReportConfig",
    "CLAIM_KINDS",
    "RELATIONS",
]

#: Kinds of claim: ``chain`` a1 r a2 r a3 ...; ``best`` a1 r every other; ``positive`` value > 0;
#: ``reached`` every seed reaches the threshold.
CLAIM_KINDS = ("chain", "best", "positive", "reached")
RELATIONS = ("<", "<=", ">", ">=")


def _check_keys(values: Mapping[str, Any], known: Sequence[str], where: str) -> None:
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ValueError(f"unknown keys {unknown} in {where}; known keys are {sorted(known)}")


@dataclass(frozen=True)
class AgentStyle:
    """Display name and matplotlib colour of one agent."""

    label: str
    color: str


@dataclass(frozen=True)
class TableSpec:
    """Which scenarios (row groups), measures (rows) and agents (columns) a table shows."""

    title: str
    scenarios: tuple[str, ...]
    agents: tuple[str, ...]
    measures: tuple[str, ...]


@dataclass(frozen=True)
class ClaimSpec:
    """One qualitative claim of the paper, checked per scenario of its table.

    Attributes
    ----------
    table : str
        ``table1``, ``table2`` or ``table3``.
    measure : str
        A metric name (``interactions``, ``return``, ``jumpstart``, ...).
    kind : str
        One of :data:`CLAIM_KINDS`.
    relation : str or None
        One of :data:`RELATIONS`, for ``chain`` and ``best``.
    agents : tuple of str
        Compared agents, for ``chain`` and ``best``; the first is the claimed winner. ``positive``
        and ``reached`` claims are about the first agent of their table (DATL_AN-MF in Table 3).
    """

    table: str
    measure: str
    kind: str
    relation: str | None = None
    agents: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in CLAIM_KINDS:
            raise ValueError(f"claim kind must be one of {CLAIM_KINDS}, got {self.kind!r}")
        if self.kind in ("chain", "best"):
            if self.relation not in RELATIONS:
                raise ValueError(f"a {self.kind} claim needs relation in {RELATIONS}, got {self.relation!r}")
            if len(self.agents) < 2:
                raise ValueError(f"a {self.kind} claim compares at least two agents, got {list(self.agents)}")
        object.__setattr__(self, "agents", tuple(self.agents))


@dataclass(frozen=True)
class FigureSpec:
    """Scenarios (panels) and agents (lines) of a learning-curve figure."""

    scenarios: tuple[str, ...]
    agents: tuple[str, ...]


@dataclass(frozen=True)
class FigureSettings:
    """Learning-curve figures and the common look of every figure."""

    figure4: FigureSpec
    figure5: FigureSpec
    smoothing_window: int = 10
    y_scale: str = "linear"
    panel_size: tuple[float, float] = (4.5, 3.2)
    dpi: int = 120
    formats: tuple[str, ...] = ("png", "svg")
    bootstrap_min_seeds: int = 30
    bootstrap_resamples: int = 2000
    bootstrap_seed: int = 0
    aggregate_metric: str = "final_return"
    region_hp_panels: int = 3

    def __post_init__(self) -> None:
        if self.smoothing_window < 1:
            raise ValueError(f"report.figures.smoothing_window must be >= 1, got {self.smoothing_window}")
        for key in ("bootstrap_min_seeds", "bootstrap_resamples", "region_hp_panels"):
            if getattr(self, key) < 1:
                raise ValueError(f"report.figures.{key} must be >= 1, got {getattr(self, key)}")
        if self.bootstrap_seed < 0:
            raise ValueError(f"report.figures.bootstrap_seed must be >= 0, got {self.bootstrap_seed}")
        if self.y_scale not in ("linear", "symlog"):
            raise ValueError(f"report.figures.y_scale must be 'linear' or 'symlog', got {self.y_scale!r}")
        object.__setattr__(self, "panel_size", tuple(float(x) for x in self.panel_size))
        object.__setattr__(self, "formats", tuple(self.formats))


@dataclass(frozen=True)
class PaperValues:
    """The paper's numbers, as typed in ``conf/report/paper/``.

    Attributes
    ----------
    tables : mapping
        ``{table: {scenario: {measure: {agent: (mean, std)}}}}``; std is NaN where the paper
        prints none.
    interaction_shares : mapping
        ``{scenario: {agent: percent of SARSA's interactions}}`` (paper section 5).
    """

    tables: Mapping[str, Mapping[str, Mapping[str, Mapping[str, tuple[float, float]]]]]
    interaction_shares: Mapping[str, Mapping[str, float]]

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> PaperValues:
        """Parse the YAML layout: a cell is a number (mean) or ``{mean, std}``."""

        def cell(value: Any, where: str) -> tuple[float, float]:
            if isinstance(value, Mapping):
                _check_keys(value, ("mean", "std"), where)
                return float(value["mean"]), float(value.get("std", math.nan))
            if isinstance(value, (int, float)):
                return float(value), math.nan
            raise ValueError(f"{where} must be a number or {{mean, std}}, got {value!r}")

        tables = {}
        for table, scenarios in values.items():
            if table == "interaction_shares":
                continue
            tables[table] = {
                scenario: {
                    measure: {
                        agent: cell(v, f"paper.{table}.{scenario}.{measure}.{agent}") for agent, v in agents.items()
                    }
                    for measure, agents in measures.items()
                }
                for scenario, measures in scenarios.items()
            }
        shares = {
            scenario: {agent: float(v) for agent, v in agents.items()}
            for scenario, agents in values.get("interaction_shares", {}).items()
        }
        return cls(tables=tables, interaction_shares=shares)

    def value(self, table: str, scenario: str, measure: str, agent: str) -> tuple[float, float]:
        """``(mean, std)`` of one cell; ``(nan, nan)`` where the paper has no such cell."""
        try:
            return self.tables[table][scenario][measure][agent]
        except KeyError:
            return math.nan, math.nan


@dataclass(frozen=True)
class HeadlineSpec:
    """What the curated ``reports/metrics.json`` lists per scenario (``dvc metrics show``).

    Attributes
    ----------
    share_agents : tuple of str
        Agents whose interactions to convergence are given as a share of the reference agent's.
    learned_agents : tuple of str
        Agents whose share of learned seeds is given.
    transfer_agent : str
        The agent whose jumpstart is given.
    scenarios : tuple of str
        The scenarios listed (empty: every scenario of the run); the others' numbers stay in
        the tables.
    """

    share_agents: tuple[str, ...] = ("gsl", "datlan_mf")
    learned_agents: tuple[str, ...] = ("datlan_mf",)
    transfer_agent: str = "datlan_mf"
    scenarios: tuple[str, ...] = ()

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> HeadlineSpec:
        _check_keys(values, ("share_agents", "learned_agents", "transfer_agent", "scenarios"), "report.headline")
        return cls(**{k: (tuple(v) if isinstance(v, (list, tuple)) else str(v)) for k, v in values.items()})


@dataclass(frozen=True)
class ReportConfig:
    """Everything the report builder needs besides the data.

    Attributes
    ----------
    agents : mapping of str to AgentStyle
    tables : mapping of str to TableSpec
        Keys ``table1``, ``table2``, ``table3``.
    claims : tuple of ClaimSpec
    figures : FigureSettings
    paper : PaperValues
    significance_level : float
        Level of the one-sided Welch tests behind the "significant" column.
    figure_dir, table_dir, curve_dir : str
        Folders of the figures, the tables and the ``dvc plots`` CSV curves, relative to the
        report page.
    """

    agents: Mapping[str, AgentStyle]
    tables: Mapping[str, TableSpec]
    claims: tuple[ClaimSpec, ...]
    figures: FigureSettings
    paper: PaperValues
    significance_level: float = 0.05
    headline: HeadlineSpec = field(default_factory=lambda: HeadlineSpec())
    figure_dir: str = "figures"
    table_dir: str = "tables"
    curve_dir: str = "plots"

    def __post_init__(self) -> None:
        if not 0.0 < self.significance_level < 1.0:
            raise ValueError(f"report.significance_level must be in (0, 1), got {self.significance_level}")
        for claim in self.claims:
            if claim.table not in self.tables:
                raise ValueError(f"claim on {claim.table!r}, which is not among tables {sorted(self.tables)}")

    def label(self, agent: str) -> str:
        """Display name of ``agent`` (the agent id itself when it has no style)."""
        style = self.agents.get(agent)
        return style.label if style is not None else agent

    def color(self, agent: str) -> str | None:
        style = self.agents.get(agent)
        return style.color if style is not None else None

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> ReportConfig:
        """Build from the resolved ``report`` node of the Hydra config (plain dicts and lists)."""
        known = ("agents", "tables", "claims", "figures", "paper", "significance_level", "figure_dir", "table_dir",
                 "curve_dir", "defaults", "headline")
        _check_keys(values, known, "report")
        figures = dict(values["figures"])
        _check_keys(figures, ("figure4", "figure5", "smoothing_window", "y_scale", "panel_size", "dpi", "formats",
                              "bootstrap_min_seeds", "bootstrap_resamples", "bootstrap_seed", "aggregate_metric",
                              "region_hp_panels"), "report.figures")
        settings = FigureSettings(
            figure4=FigureSpec(**{k: tuple(v) for k, v in figures.pop("figure4").items()}),
            figure5=FigureSpec(**{k: tuple(v) for k, v in figures.pop("figure5").items()}),
            **figures,
        )
        tables = {}
        for name, spec in values["tables"].items():
            _check_keys(spec, ("title", "scenarios", "agents", "measures"), f"report.tables.{name}")
            tables[name] = TableSpec(
                title=str(spec["title"]),
                scenarios=tuple(spec["scenarios"]),
                agents=tuple(spec["agents"]),
                measures=tuple(spec["measures"]),
            )
        return cls(
            agents={name: AgentStyle(**style) for name, style in values["agents"].items()},
            tables=tables,
            claims=tuple(ClaimSpec(**claim) for claim in values["claims"]),
            figures=settings,
            paper=PaperValues.from_mapping(values["paper"]),
            headline=HeadlineSpec.from_mapping(values.get("headline", {})),
            **{k: values[k] for k in ("significance_level", "figure_dir", "table_dir", "curve_dir") if k in values},
        )
