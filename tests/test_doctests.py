"""The docstring examples of the public modules run and print what they say."""

import doctest
import importlib

import pytest

MODULES = ["lexfilter.core._chains", "lexfilter.core._reduction", "lexfilter.core._lexmincut",
           "lexfilter.core._cotree", "lexfilter.geometry._order",
           "lexfilter.reconstruction._reconstructor"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
