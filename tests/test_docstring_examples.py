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


@pytest.mark.parametrize("wrapper", ["tests.metrics.test_metrics_doctests", "tests.plots.test_plots_doctests",
                                     "tests.report.test_report_doctests"])
def test_every_module_a_wrapper_exempts_is_one_of_its_package(wrapper):
    # a NO_EXAMPLES entry naming no module of the package (a typo, a renamed or removed module)
    # would exempt nothing and hide that the list is stale
    module = importlib.import_module(wrapper)
    assert module.NO_EXAMPLES, wrapper
    unknown = sorted(set(module.NO_EXAMPLES) - set(module.MODULES))
    assert not unknown, f"{wrapper}: NO_EXAMPLES names {unknown}, which are not modules of its package"
