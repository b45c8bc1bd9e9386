"""The examples in datlan.plots's docstrings run and give what they show.

A module either has examples, all of which pass, or is listed in NO_EXAMPLES with the reason
(tests/doctest_examples.py).
"""

import pytest

import datlan.plots as package
from tests.doctest_examples import check_examples, package_modules

NO_EXAMPLES = {
    # belongs to the GSL part; its pictures are tested in tests/plots/test_region_pictures.py
    "datlan.plots.regions": "GSL region pictures",
    # figure builders: a doctest could only show a Figure's repr; tested in tests/plots/test_curves.py
    "datlan.plots.curves": "figure builder",
    # figure builder; tested in tests/plots/test_curves.py
    "datlan.plots.shares": "figure builder",
    # shared figure settings and the skill palette; tested in tests/plots/test_style.py
    "datlan.plots.style": "figure settings",
}
MODULES = package_modules(package)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    check_examples(name, NO_EXAMPLES)
