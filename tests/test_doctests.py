"""The Examples of the main public functions run as doctests, on the bundled example data.

Each example prints names, shapes, orders and booleans only, never a float a library version
could round differently. Every one of these docstrings also cites the paper the method is
from (its References section).
"""

from __future__ import annotations

import doctest
import importlib

import pytest

#: (module, qualified name) of the functions whose Examples must run
DOCUMENTED = [
    ("cummins.io", "read_hydro"),
    ("cummins.identify.radiation", "fit_radiation"),
    ("cummins.identify.radiation", "fit_coupling"),
    ("cummins.validate.passivity", "check_passivity"),
    ("cummins.realize", "radiation_model"),
    ("cummins.models", "CumminsModel.state_space"),
    ("cummins.timedomain.integrate", "simulate"),
    ("cummins.io.wamit_write", "write_wamit"),
    ("cummins.io.hydrodyn", "write_hydrodyn_ss"),
    ("cummins.validate.check", "check_model"),
    ("cummins.kernels", "retardation_function"),
]

PAPER = ('T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of '
         'radiation-force models of ships and offshore structures", Modeling, Identification '
         "and Control 30(1):1-15")


def _object(module: str, qualname: str):
    obj = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


@pytest.mark.parametrize(("module", "qualname"), DOCUMENTED,
                         ids=[q for _, q in DOCUMENTED])
def test_examples_run(module, qualname):
    obj = _object(module, qualname)
    tests = doctest.DocTestFinder(recurse=False).find(obj, qualname, globs={})
    assert len(tests) == 1 and tests[0].examples, f"{module}.{qualname} has no Examples"
    doc = " ".join((obj.__doc__ or "").split())
    assert "Examples --------" in doc and "References ----------" in doc
    assert PAPER in doc
    runner = doctest.DocTestRunner(optionflags=doctest.REPORT_NDIFF)
    out: list[str] = []
    result = runner.run(tests[0], out=out.append)
    assert result.failed == 0, "".join(out)


def test_the_finder_sees_a_failing_example():
    # the runner above can fail: an example whose output differs is counted as failed
    def f():
        """
        >>> 1 + 1
        3
        """

    test = doctest.DocTestFinder(recurse=False).find(f, "f", globs={})[0]
    out: list[str] = []
    assert doctest.DocTestRunner().run(test, out=out.append).failed == 1
