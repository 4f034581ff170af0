"""The examples in the docstrings run as tests (as freud's test_doctests.py)."""

from __future__ import annotations

import doctest

import pytest

import lmpnet.ensemble
import lmpnet.generate
import lmpnet.rigidity.pebble
import lmpnet.rigidity.report
import lmpnet.statistics
import lmpnet.sweep

MODULES = [
    lmpnet.ensemble,
    lmpnet.generate,
    lmpnet.rigidity.pebble,
    lmpnet.rigidity.report,
    lmpnet.statistics,
    lmpnet.sweep,
]


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.__name__)
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS, raise_on_error=False)
    assert result.attempted > 0, f"{module.__name__} has no docstring example"
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed"
