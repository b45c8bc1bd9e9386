"""The docstring examples of datlan.transfer run and hold."""

import doctest
import importlib

import pytest

MODULES = ["grl", "schedules", "dann", "knn", "mapping", "fitness", "samples", "algorithm1", "gestation"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(f"datlan.transfer.{name}")
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0, f"datlan.transfer.{name} has no docstring example"
    assert result.failed == 0
