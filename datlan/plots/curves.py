"""Learning curves (paper Figures 4 and 5) and the aggregate IQM figure.

:func:`smoothed_bands` smooths every seed's curve (a trailing moving average over a stated
window) and then takes the mean over seeds with a band: a Student t interval below
``bootstrap_min_seeds`` seeds, a percentile bootstrap over seeds from that many on. Steps are
never negative, so their band is cut at zero.

:func:`learning_curves_figure` draws one column per scenario, return in the top row and steps in
the bottom row (separate panels, not twin axes). :func:`iqm_figure` draws the interquartile mean
over every run of a group of scenarios with stratified bootstrap intervals.

Shapes: ``B`` seeds, ``E`` episodes.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from datlan.metrics import bootstrap_curve_band, curve_batch, stratified_bootstrap_iqm, t_interval
from datlan.metrics.learning import moving_average
from datlan.plots.style import new_figure
from datlan.rng import make_rng

__all__ = ["smooth", "smoothed_bands", "learning_curves_figure", "iqm_scores", "iqm_figure"]

BAND_COLUMNS = ("scenario", "agent", "episode", "n_seeds", "interval", "return_mean", "return_low", "return_high",
                "steps_mean", "steps_low", "steps_high")


def smooth(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average over full windows along the last axis; ``window = 1`` returns the values.

    Parameters
    ----------
    values : array (..., E)
    window : int

    Returns
    -------
    array (..., E - window + 1)
        Entry ``j`` belongs to episode ``j + window`` (1-based).
    """
    return moving_average(values, window) if window > 1 else np.asarray(values, dtype=np.float64)


def smoothed_bands(
    curves: pd.DataFrame,
    window: int,
    confidence: float,
    bootstrap_min_seeds: int,
    bootstrap_resamples: int,
    seed: int = 0,
) -> pd.DataFrame:
    """Per (scenario, agent) and episode: the mean over seeds of the smoothed curves, with a band.

    Parameters
    ----------
    curves : DataFrame
        Learning curves (long format: ``scenario, agent, seed, episode, return, steps, ...``).
    window : int
        Moving-average window applied to each seed's curve before the statistics.
    confidence : float
        Level of the band.
    bootstrap_min_seeds : int
        From this many seeds on, the band is a percentile bootstrap over seeds
        (``make_rng(seed, "curve_band", scenario, agent, quantity)``); below, a t interval.
    bootstrap_resamples : int
    seed : int
        Root seed of the bootstrap generators.

    Returns
    -------
    DataFrame
        Columns :data:`BAND_COLUMNS`; ``episode`` is the last episode of the window (1-based),
        ``interval`` is ``"t"`` or ``"bootstrap"``; ``steps_low >= 0``.
    """
    frames = []
    for (scenario, agent), _ in curves.groupby(["scenario", "agent"], sort=True):
        batch = curve_batch(curves, scenario, agent)
        n_seeds, n_episodes = batch.returns.shape
        if n_episodes < window:
            continue
        method = "bootstrap" if n_seeds >= bootstrap_min_seeds else "t"
        frame = pd.DataFrame({"scenario": scenario, "agent": agent,
                              "episode": np.arange(window, n_episodes + 1, dtype=np.int64),
                              "n_seeds": n_seeds, "interval": method})
        for name, values in (("return", batch.returns), ("steps", batch.steps)):
            smoothed = smooth(values, window)  # (B, E - window + 1)
            if method == "bootstrap":
                rng = make_rng(seed, "curve_band", scenario, agent, name)
                mean, low, high = bootstrap_curve_band(smoothed, rng, confidence, bootstrap_resamples)
            else:
                stat = t_interval(smoothed, confidence)
                mean, low, high = stat.mean, stat.low, stat.high
            if name == "steps":
                low = np.maximum(low, 0.0)
            frame[f"{name}_mean"], frame[f"{name}_low"], frame[f"{name}_high"] = mean, low, high
        frames.append(frame)
    if not frames:
        return pd.DataFrame(columns=list(BAND_COLUMNS))
    return pd.concat(frames, ignore_index=True)[list(BAND_COLUMNS)]


def learning_curves_figure(
    bands: pd.DataFrame,
    scenarios: Sequence[str],
    agents: Sequence[str],
    label: Callable[[str], str],
    color: Callable[[str], str | None],
    panel_size: tuple[float, float],
    dpi: int,
    y_scale: str = "linear",
    title: str = "",
) -> Figure:
    """Return (top row) and steps (bottom row) per scenario (columns), one line and band per agent.

    Parameters
    ----------
    bands : DataFrame
        :func:`smoothed_bands` output.
    scenarios : sequence of str
        Columns, left to right.
    agents : sequence of str
        Lines; agents without data in a scenario are skipped, a scenario without data says so.
    label, color : callable
        Display name and colour of an agent.
    panel_size : (float, float)
        Inches per panel.
    dpi : int
    y_scale : str
        ``linear`` or ``symlog`` for the return and steps axes.
    title : str

    Returns
    -------
    Figure
        ``2 x len(scenarios)`` panels; y labels ``return`` and ``steps``.
    """
    figure, axes = new_figure(2, len(scenarios), panel_size, dpi, sharex="col")
    for column, scenario in enumerate(scenarios):
        return_ax, steps_ax = axes[0, column], axes[1, column]
        drawn = False
        for agent in agents:
            rows = bands[(bands["scenario"] == scenario) & (bands["agent"] == agent)].sort_values("episode")
            if rows.empty:
                continue
            episode = rows["episode"].to_numpy()
            tint = color(agent)
            for ax, name in ((return_ax, "return"), (steps_ax, "steps")):
                ax.plot(episode, rows[f"{name}_mean"].to_numpy(), color=tint, linewidth=1.2,
                        label=label(agent) if name == "return" else None)
                low, high = rows[f"{name}_low"].to_numpy(), rows[f"{name}_high"].to_numpy()
                if np.isfinite(low).any():
                    ax.fill_between(episode, low, high, color=tint, alpha=0.2, linewidth=0)
            drawn = True
        return_ax.set_title(scenario)
        steps_ax.set_xlabel("episode")
        if column == 0:
            return_ax.set_ylabel("return")
            steps_ax.set_ylabel("steps")
        if y_scale == "symlog":
            return_ax.set_yscale("symlog")
            steps_ax.set_yscale("symlog")
        if not drawn:
            for ax in (return_ax, steps_ax):
                ax.text(0.5, 0.5, "no data in this run", transform=ax.transAxes, ha="center", va="center")
    handles, labels = [], []
    for ax in axes[0]:
        for handle, text in zip(*ax.get_legend_handles_labels(), strict=True):
            if text not in labels:
                handles.append(handle)
                labels.append(text)
    if handles:
        figure.legend(handles, labels, loc="outside lower center", ncols=len(handles), fontsize="small")
    if title:
        figure.suptitle(title)
    return figure


def iqm_scores(per_seed: pd.DataFrame, metric: str, scenarios: Sequence[str], agents: Sequence[str]
               ) -> dict[str, dict[str, np.ndarray]]:
    """Per agent and scenario, the per-seed ``metric`` min-max normalised within the scenario.

    Scores of different scenarios have different scales (Four Room returns in the thousands of
    negative units, combat returns of a few hundred), so each scenario's runs of every listed agent
    are mapped to [0, 1] by that scenario's lowest and highest value; a scenario whose runs all
    have one value maps to 0.

    Returns
    -------
    dict
        ``{agent: {scenario: array (B,)}}``, only pairs with data.
    """
    out: dict[str, dict[str, np.ndarray]] = {agent: {} for agent in agents}
    for scenario in scenarios:
        rows = per_seed[(per_seed["scenario"] == scenario) & per_seed["agent"].isin(agents)]
        values = rows[metric].to_numpy(dtype=np.float64)
        if not np.isfinite(values).any():
            continue
        low, high = np.nanmin(values), np.nanmax(values)
        span = high - low if high > low else 1.0
        for agent, group in rows.groupby("agent", sort=True):
            out[agent][scenario] = (group[metric].to_numpy(dtype=np.float64) - low) / span
    return {agent: tasks for agent, tasks in out.items() if tasks}


def iqm_figure(
    groups: Mapping[str, Mapping[str, Mapping[str, np.ndarray]]],
    agents: Sequence[str],
    label: Callable[[str], str],
    color: Callable[[str], str | None],
    confidence: float,
    n_resamples: int,
    panel_size: tuple[float, float],
    dpi: int,
    seed: int = 0,
    x_label: str = "IQM of normalised score",
    title: str = "",
) -> Figure:
    """One panel per group of scenarios: each agent's IQM over every run, stratified bootstrap interval.

    Parameters
    ----------
    groups : mapping
        Panel title -> :func:`iqm_scores` output ``{agent: {scenario: scores (B,)}}``.
    agents : sequence of str
        Rows, top to bottom; agents without scores in a panel are left out of it.
    confidence, n_resamples : float, int
        Interval level and bootstrap resamples (``make_rng(seed, "iqm", panel, agent)``).

    Returns
    -------
    Figure
    """
    figure, axes = new_figure(1, len(groups), panel_size, dpi)
    for ax, (name, scores) in zip(axes[0], groups.items(), strict=True):
        shown = [a for a in agents if a in scores]
        for row, agent in enumerate(shown):
            point, low, high = stratified_bootstrap_iqm(scores[agent], make_rng(seed, "iqm", name, agent),
                                                        confidence, n_resamples)
            y = len(shown) - 1 - row
            if np.isfinite(low):
                ax.barh(y, high - low, left=low, height=0.6, color=color(agent), alpha=0.45)
            ax.plot([point, point], [y - 0.3, y + 0.3], color="black", linewidth=1.5)
        ax.set_yticks([len(shown) - 1 - r for r in range(len(shown))], [label(a) for a in shown])
        runs = sorted({int(v.size) for tasks in scores.values() for v in tasks.values()})
        ax.set_title(f"{name} ({len(next(iter(scores.values()), {}))} scenarios, {'/'.join(map(str, runs))} seeds)"
                     if scores else name, fontsize="medium")
        ax.set_xlabel(x_label)
        ax.set_xlim(-0.02, 1.02)
        if not shown:
            ax.text(0.5, 0.5, "no data in this run", transform=ax.transAxes, ha="center", va="center")
    if title:
        figure.suptitle(title)
    return figure
