"""docs/PYTHON.md's examples run as written and print what the page shows (doctest).

The page's numbers are checked against independent values in test_examples.py."""
import doctest
import os

import pytest

DOC = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "docs", "PYTHON.md"))


def test_python_md_examples():
    np = pytest.importorskip("numpy")
    np.set_printoptions(legacy=False)
    r = doctest.testfile(DOC, module_relative=False, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert r.attempted >= 15, r
    assert r.failed == 0, r
