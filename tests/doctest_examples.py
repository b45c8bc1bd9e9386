"""The check of the packages' doctest wrappers (tests/<package>/test_*_doctests.py).

A module either has examples, all of which pass, or is listed in the wrapper's ``NO_EXAMPLES``
with the reason; a listed module that gains an example fails, so that it is moved out of the
list and run.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil
from collections.abc import Mapping
from types import ModuleType

__all__ = ["package_modules", "check_examples"]


def package_modules(package: ModuleType) -> list[str]:
    """The dotted names of ``package``'s modules, sorted."""
    return sorted(m.name for m in pkgutil.iter_modules(package.__path__, package.__name__ + "."))


def check_examples(name: str, no_examples: Mapping[str, str], optionflags: int = doctest.NORMALIZE_WHITESPACE) -> None:
    """Run module ``name``'s docstring examples; fail if one fails, if it has none and is not in
    ``no_examples``, or if it has some and is."""
    result = doctest.testmod(importlib.import_module(name), optionflags=optionflags)
    if name in no_examples:
        assert result.attempted == 0, f"{name} has examples now: remove it from NO_EXAMPLES"
    else:
        assert result.attempted > 0, f"{name} has no docstring example: add one or list it in NO_EXAMPLES"
        assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} examples failed"
