"""The examples in datlan.metrics's docstrings run and give what they show.

A module either has examples, all of which pass, or is listed in NO_EXAMPLES with the reason;
a listed module that gains an example fails here, so that it is moved out of the list and run.
"""

import doctest
import importlib
import pkgutil

import pytest

import datlan.metrics as package

NO_EXAMPLES = {
    # the MetricsConfig dataclass: its defaults and range checks are tested in test_metrics_config.py
    "datlan.metrics.config": "config dataclass",
}
MODULES = sorted(m.name for m in pkgutil.iter_modules(package.__path__, package.__name__ + "."))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.NORMALIZE_WHITESPACE)
    if name in NO_EXAMPLES:
        assert result.attempted == 0, f"{name} has examples now: remove it from NO_EXAMPLES"
    else:
        assert result.attempted > 0, f"{name} has no docstring example: add one or list it in NO_EXAMPLES"
        assert result.failed == 0
