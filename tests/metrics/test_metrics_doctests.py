"""The examples in datlan.metrics's docstrings run and give what they show.

A module either has examples, all of which pass, or is listed in NO_EXAMPLES with the reason
(tests/doctest_examples.py).
"""

import pytest

import datlan.metrics as package
from tests.doctest_examples import check_examples, package_modules

NO_EXAMPLES = {
    # the MetricsConfig dataclass: its defaults and range checks are tested in test_metrics_config.py
    "datlan.metrics.config": "config dataclass",
}
MODULES = package_modules(package)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    check_examples(name, NO_EXAMPLES)
