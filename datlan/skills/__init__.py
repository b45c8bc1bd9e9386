"""Skills from experience: GSL's connectivity graph and accessible regions (docs/method.md, GSL).

Glossary (paper section 4.1, Shoeleh & Asadpour 2017):

- ``ConnectivityGraph``, ``connectivity_graph``: the *connectivity graph* of the agent's
  random experience ("captures the agent's experiences and the environment's dynamics");
- ``accessible_regions``, ``AccessibleRegions``: its communities, the *accessible regions*;
  one skill per region;
- ``region_adjacency``, ``border_states``: the region graph and the states on region borders
  (DATL_AN's initial option values come from border states, paper section 4.3);
- ``skill_id``: the *skill id* of any state (eq. 3's label ``y``).
"""

from datlan.skills.connectivity import ConnectivityConfig, ConnectivityGraph, connectivity_graph
from datlan.skills.nearest import k_nearest, nearest_vote, nearest_vote_many
from datlan.skills.regions import (
    AccessibleRegions,
    RegionConfig,
    accessible_regions,
    border_states,
    merge_small_regions,
    region_adjacency,
    regions_from_labels,
    skill_id,
)

__all__ = [
    "ConnectivityConfig",
    "ConnectivityGraph",
    "connectivity_graph",
    "k_nearest",
    "nearest_vote",
    "nearest_vote_many",
    "AccessibleRegions",
    "RegionConfig",
    "accessible_regions",
    "border_states",
    "merge_small_regions",
    "region_adjacency",
    "regions_from_labels",
    "skill_id",
]
