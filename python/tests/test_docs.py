"""The package's documented examples run."""

import doctest

import itpms
import itpms.fleet


@__import__("pytest").mark.parametrize("module", [itpms, itpms.fleet])
def test_docstring_examples(module):
    failed, tried = doctest.testmod(module)
    assert tried > 0 and failed == 0
