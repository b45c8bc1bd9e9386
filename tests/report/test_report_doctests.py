"""The examples in datlan.report's docstrings run and give what they show.

A module either has examples, all of which pass, or is listed in NO_EXAMPLES with the reason;
a listed module that gains an example fails here, so that it is moved out of the list and run.
"""

import doctest
import importlib
import pkgutil

import pytest

import datlan.report as package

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
MODULES = sorted(m.name for m in pkgutil.iter_modules(package.__path__, package.__name__ + "."))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.NORMALIZE_WHITESPACE)
    if name in NO_EXAMPLES:
        assert result.attempted == 0, f"{name} has examples now: remove it from NO_EXAMPLES"
    else:
        assert result.attempted > 0, f"{name} has no docstring example: add one or list it in NO_EXAMPLES"
        assert result.failed == 0
