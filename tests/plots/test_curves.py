"""Learning-curve figures: per-seed smoothing, t or bootstrap bands, return and steps panels, IQM, shares."""

import numpy as np
import pandas as pd
import pytest

from datlan.plots.curves import iqm_figure, iqm_scores, learning_curves_figure, smooth, smoothed_bands
from datlan.plots.shares import interaction_shares_figure


def curves(agents=("sarsa", "gsl"), seeds=3, episodes=30) -> pd.DataFrame:
    rows = []
    for agent in agents:
        for seed in range(seeds):
            for e in range(episodes):
                # return e + seed; steps 1 on even seeds, 9 on odd seeds (a wide band near zero)
                rows.append({"scenario": "S1", "env": "env2", "agent": agent, "seed": seed, "episode": e,
                             "return": float(e + seed), "steps": 1 if seed % 2 == 0 else 9, "interactions": e})
    return pd.DataFrame(rows)


def test_smooth_is_a_trailing_average():
    np.testing.assert_allclose(smooth(np.array([1.0, 3.0, 5.0, 7.0]), 2), [2.0, 4.0, 6.0])
    np.testing.assert_array_equal(smooth(np.array([1.0, 3.0]), 1), [1.0, 3.0])
    np.testing.assert_allclose(smooth(np.array([[1.0, 3.0, 5.0], [0.0, 0.0, 2.0]]), 2), [[2.0, 4.0], [0.0, 1.0]])


def test_smoothed_bands_t_below_the_bootstrap_threshold():
    bands = smoothed_bands(curves(), window=5, confidence=0.95, bootstrap_min_seeds=30, bootstrap_resamples=100)
    sarsa = bands[bands["agent"] == "sarsa"]
    assert sarsa["episode"].tolist() == list(range(5, 31))  # episode of the window's last entry, 1-based
    assert set(sarsa["interval"]) == {"t"} and set(sarsa["n_seeds"]) == {3}
    # seed s smoothed over episodes 0..4: mean(0..4) + s = 2 + s; mean over seeds 0, 1, 2 = 3
    assert sarsa["return_mean"].iloc[0] == 3.0
    # steps 1, 9, 1: mean 11/3, t band reaches below zero and is cut at zero
    assert sarsa["steps_mean"].iloc[0] == pytest.approx(11.0 / 3.0)
    assert (sarsa["steps_low"] == 0.0).all() and (sarsa["steps_high"] > sarsa["steps_mean"]).all()


def test_smoothed_bands_bootstrap_from_the_threshold_and_deterministic():
    frame = curves(seeds=4)
    a = smoothed_bands(frame, 3, 0.95, bootstrap_min_seeds=4, bootstrap_resamples=200, seed=7)
    b = smoothed_bands(frame, 3, 0.95, bootstrap_min_seeds=4, bootstrap_resamples=200, seed=7)
    pd.testing.assert_frame_equal(a, b)
    assert set(a["interval"]) == {"bootstrap"}
    # bootstrap means of the seed curves stay within the seeds' range (t bands would not)
    assert (a["steps_low"] >= 1.0).all() and (a["steps_high"] <= 9.0).all()
    assert (a["return_low"] <= a["return_mean"]).all() and (a["return_mean"] <= a["return_high"]).all()


def test_figure_has_separate_return_and_steps_panels():
    bands = smoothed_bands(curves(), 5, 0.95, 30, 100)
    figure = learning_curves_figure(bands, ["S1", "S2"], ["sarsa", "gsl", "scl"], str.upper, lambda a: None,
                                    panel_size=(3.0, 2.0), dpi=72, title="Figure 4")
    assert len(figure.axes) == 4  # 2 rows x 2 scenarios, no twin axes
    return_ax, s2_return, steps_ax, s2_steps = figure.axes
    assert return_ax.get_ylabel() == "return" and steps_ax.get_ylabel() == "steps"
    assert steps_ax.get_xlabel() == "episode"
    assert len(return_ax.get_lines()) == 2 and len(steps_ax.get_lines()) == 2  # scl has no data: skipped
    x, y = return_ax.get_lines()[0].get_data()
    assert x[0] == 5 and y[0] == 3.0
    assert any(t.get_text() == "no data in this run" for t in s2_return.texts)
    assert [t.get_text() for t in figure.legends[0].get_texts()] == ["SARSA", "GSL"]


def test_iqm_scores_and_figure():
    per_seed = pd.DataFrame({"scenario": ["S1"] * 4 + ["S2"] * 4, "agent": ["a", "a", "b", "b"] * 2,
                             "final_return": [0.0, 10.0, 5.0, 5.0, -4.0, -2.0, -3.0, -3.0]})
    scores = iqm_scores(per_seed, "final_return", ["S1", "S2", "S3"], ["a", "b", "c"])
    assert set(scores) == {"a", "b"} and set(scores["a"]) == {"S1", "S2"}
    np.testing.assert_allclose(scores["a"]["S1"], [0.0, 1.0])
    np.testing.assert_allclose(scores["b"]["S2"], [0.5, 0.5])
    figure = iqm_figure({"Four Room": scores, "combat": {}}, ["a", "b"], str, lambda a: None, 0.95, 100,
                        (3.0, 2.0), 72, title="IQM")
    assert len(figure.axes) == 2
    ax = figure.axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["a", "b"]
    assert len(ax.patches) == 2  # one interval bar per agent
    assert any(t.get_text() == "no data in this run" for t in figure.axes[1].texts)


def test_shares_figure_marks_the_paper_and_draws_error_bars():
    shares = pd.DataFrame({"scenario": ["S1", "S1"], "agent": ["gsl", "datlan_mf"], "share": [60.0, 30.0],
                           "share_low": [50.0, 20.0], "share_high": [70.0, 45.0]})
    figure = interaction_shares_figure(shares, {"S1": {"gsl": 69.0, "datlan_mf": 22.0}}, ["S1", "S2"],
                                       ["datlan_mf", "gsl"], str, lambda a: None, (3.0, 2.0), 72)
    ax = figure.axes[0]
    heights = [p.get_height() for p in ax.patches]
    assert heights == [30.0, 0.0, 60.0, 0.0]  # S2 has no data: empty bars
    marks = [line for line in ax.get_lines() if line.get_marker() == "_" and line.get_color() == "k"]
    assert [list(m.get_ydata()[:1]) for m in marks] == [[22.0], [69.0]]
    segments = [c.get_segments() for c in ax.collections]  # error bars: one vertical segment per finite bar
    ends = sorted((float(s[0][1]), float(s[1][1])) for group in segments for s in group)
    assert ends == [(20.0, 45.0), (50.0, 70.0)]
