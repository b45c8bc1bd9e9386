"""Sample efficiency: interactions to convergence as a share of SARSA's, beside the paper's (section 5)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from datlan.plots.style import new_figure

__all__ = ["interaction_shares_figure"]


def interaction_shares_figure(
    shares: pd.DataFrame,
    paper_shares: Mapping[str, Mapping[str, float]],
    scenarios: Sequence[str],
    agents: Sequence[str],
    label: Callable[[str], str],
    color: Callable[[str], str | None],
    panel_size: tuple[float, float],
    dpi: int,
) -> Figure:
    """Grouped bars of this run's shares per scenario, the paper's shares as black markers.

    Parameters
    ----------
    shares : DataFrame
        Columns ``scenario, agent, share`` (percent), from :func:`datlan.metrics.interaction_shares`.
    paper_shares : mapping
        ``{scenario: {agent: percent}}``.
    scenarios : sequence of str
        Groups on the x axis.
    agents : sequence of str
        Bars within a group.
    label, color : callable
        Display name and colour of an agent.
    panel_size : (float, float)
        Inches of the (single) panel.
    dpi : int

    Returns
    -------
    Figure
    """
    figure, axes = new_figure(1, 1, (panel_size[0] * 2, panel_size[1]), dpi)
    ax = axes[0, 0]
    x = np.arange(len(scenarios), dtype=np.float64)  # (S,)
    width = 0.8 / max(len(agents), 1)
    table = shares.set_index(["scenario", "agent"])["share"] if not shares.empty else pd.Series(dtype=float)
    for i, agent in enumerate(agents):
        offset = x - 0.4 + width * (i + 0.5)
        ours = np.array([table.get((s, agent), np.nan) for s in scenarios])  # (S,)
        paper = np.array([paper_shares.get(s, {}).get(agent, np.nan) for s in scenarios])  # (S,)
        ax.bar(offset, np.nan_to_num(ours), width, color=color(agent), label=f"{label(agent)} (this run)")
        ax.plot(offset, paper, "k_", markersize=14, markeredgewidth=2, label="paper" if i == 0 else None)
    ax.axhline(100.0, color="grey", linewidth=0.8, linestyle=":")
    ax.set_xticks(x, list(scenarios))
    ax.set_ylabel("interactions, % of SARSA's")
    ax.legend(fontsize="small")
    return figure
