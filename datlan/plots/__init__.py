"""Matplotlib figures from arrays and DataFrames; every function returns a Figure.

Saving is ``datlan.io``'s job (:func:`datlan.io.figures.save_figure`, byte-reproducible).

- :mod:`~datlan.plots.curves`: learning curves, paper Figures 4 and 5, and the IQM aggregate;
- :mod:`~datlan.plots.shares`: interactions as a share of SARSA's against the paper's (section 5);
- :mod:`~datlan.plots.maps`: accessible regions over layouts, target cells by DANN skill;
- :mod:`~datlan.plots.embedding`: the DANN embedding projected to 2-D, by domain and by skill.
"""

from datlan.plots.curves import iqm_figure, iqm_scores, learning_curves_figure, smooth, smoothed_bands
from datlan.plots.embedding import embedding_figure, principal_components
from datlan.plots.maps import RegionMap, RegionScatter, hp_bins, label_grid, region_maps_figure, region_scatter_figure
from datlan.plots.shares import interaction_shares_figure
from datlan.plots.style import new_figure, skill_color

__all__ = [
    "learning_curves_figure",
    "smooth",
    "smoothed_bands",
    "iqm_scores",
    "iqm_figure",
    "hp_bins",
    "region_scatter_figure",
    "embedding_figure",
    "principal_components",
    "RegionMap",
    "RegionScatter",
    "label_grid",
    "region_maps_figure",
    "interaction_shares_figure",
    "new_figure",
    "skill_color",
]
