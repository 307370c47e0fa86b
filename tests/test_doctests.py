"""The examples in the docstrings run, against the installed package (whatever the install
mode), one test per module."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import waveabsorb

MODULES = sorted(
    info.name
    for info in pkgutil.walk_packages(waveabsorb.__path__, prefix="waveabsorb.")
    if not info.name.endswith("__main__")  # importing it runs the command line
)


@pytest.mark.parametrize("name", ["waveabsorb", *MODULES])
def test_docstring_examples(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, name):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} docstring example(s) of {name} failed"


def test_the_facade_examples_are_found():
    finder = doctest.DocTestFinder(exclude_empty=True)
    tests = finder.find(importlib.import_module("waveabsorb.loop.setup"))
    assert sum(len(t.examples) for t in tests) >= 4
