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
    """Grouped bars of this run's shares per scenario (with error bars), the paper's shares as black markers.

    Parameters
    ----------
    shares : DataFrame
        Columns ``scenario, agent, share`` (percent), from :func:`datlan.metrics.interaction_shares`;
        with columns ``share_low, share_high`` (percent) the bars get those error bars.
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
    indexed = shares.set_index(["scenario", "agent"]) if not shares.empty else None
    with_bars = indexed is not None and {"share_low", "share_high"} <= set(shares.columns)

    def lookup(column: str, scenario: str, agent: str) -> float:
        return float(indexed[column].get((scenario, agent), np.nan)) if indexed is not None else np.nan

    for i, agent in enumerate(agents):
        offset = x - 0.4 + width * (i + 0.5)
        ours = np.array([lookup("share", s, agent) for s in scenarios])  # (S,)
        paper = np.array([paper_shares.get(s, {}).get(agent, np.nan) for s in scenarios])  # (S,)
        ax.bar(offset, np.nan_to_num(ours), width, color=color(agent), label=f"{label(agent)} (this run)")
        if with_bars:
            low = np.array([lookup("share_low", s, agent) for s in scenarios])  # (S,)
            high = np.array([lookup("share_high", s, agent) for s in scenarios])  # (S,)
            shown = np.isfinite(ours) & np.isfinite(low) & np.isfinite(high)
            ax.errorbar(offset[shown], ours[shown], yerr=[ours[shown] - low[shown], high[shown] - ours[shown]],
                        fmt="none", ecolor="dimgrey", elinewidth=1.0, capsize=2)
        ax.plot(offset, paper, "k_", markersize=14, markeredgewidth=2, label="paper" if i == 0 else None)
    ax.axhline(100.0, color="grey", linewidth=0.8, linestyle=":")
    ax.set_xticks(x, list(scenarios))
    ax.set_ylabel("interactions, % of SARSA's")
    ax.legend(fontsize="small")
    return figure
