"""The examples in datlan.report's docstrings run and give what they show.

A module either has examples, all of which pass, or is listed in NO_EXAMPLES with the reason
(tests/doctest_examples.py).
"""

import pytest

import datlan.report as package
from tests.doctest_examples import check_examples, package_modules

NO_EXAMPLES = {
    # assembles the report from whole metric tables; tested in tests/report/test_build.py
    "datlan.report.build": "report assembly",
    # claims are judged on per-seed tables; tested in tests/report/test_claims.py
    "datlan.report.claims": "claim evaluation",
    # config dataclasses of conf/report; tested in tests/report/test_report_config.py
    "datlan.report.config": "config dataclasses",
    # the Markdown page of a whole run, made by build_report; tested through it in tests/report/test_build.py
    "datlan.report.page": "report page",
}
MODULES = package_modules(package)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    check_examples(name, NO_EXAMPLES)
