"""The docstring examples of the modules outside datlan.io, metrics, plots, report and transfer
(those packages have their own wrapper in their test folder) run and give what they show."""

import doctest
import importlib

import pytest

MODULES = [
    "datlan.agents.initiation",
    "datlan.agents.options",
    "datlan.agents.scl",
    "datlan.config",
    "datlan.envs.layout",
    "datlan.features.fourier",
    "datlan.rng",
    "datlan.skills.connectivity",
    "datlan.skills.regions",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} has no docstring example: drop it from this list or add one"
    assert result.failed == 0
