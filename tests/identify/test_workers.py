"""fit_radiation(workers=...): the couplings on several processes give the serial result,
the serial messages and the serial errors (cummins._parallel)."""

from __future__ import annotations

import threading
import warnings

import numpy as np
import pytest

from cummins import FitError, fit_radiation
from cummins import _parallel as par

pytestmark = pytest.mark.skipif(not par._fork_ok(),
                                reason="parallel fits need the fork start method")


@pytest.fixture(scope="module")
def semisub(data_dir):
    from cummins import read_hydro

    return read_hydro(data_dir / "mss" / "semisub" / "semisub.1")


def _same(a, b):
    assert list(a.couplings) == list(b.couplings)
    for k, ca in a.couplings.items():
        cb = b.couplings[k]
        # bit for bit: each worker runs the same code on the same data
        assert np.array_equal(ca.num, cb.num) and np.array_equal(ca.den, cb.den), k
        assert ca.metrics == cb.metrics and ca.dropped == cb.dropped, k
        assert ca.order_selection == cb.order_selection, k


def test_two_workers_give_the_serial_fit(semisub):
    _same(fit_radiation(semisub, passivity="diagonal", workers=1),
          fit_radiation(semisub, passivity="diagonal", workers=2))


def test_warnings_of_the_workers_reach_the_caller(semisub):
    # a weights callable that warns runs inside the workers; it is not picklable either
    # (a closure), which the fork start method does not need
    tag = object()

    def weights(w):
        warnings.warn(f"weights called on {w.size} points {id(tag)}", UserWarning, stacklevel=2)
        return np.ones_like(w)

    got = {}
    for n in (1, 2):
        with warnings.catch_warnings(record=True) as rec:
            warnings.simplefilter("always")
            fit_radiation(semisub, passivity="diagonal", workers=n, weights=weights)
        got[n] = [str(w.message) for w in rec if issubclass(w.category, UserWarning)
                  and str(id(tag)) in str(w.message)]
    assert got[1] and got[2] == got[1]  # the same messages, in the same order


def test_an_error_in_a_worker_is_the_serial_error(semisub):
    # an order the data cannot support, for one coupling: the caller gets the genuine FitError
    order = {("Roll", "Roll"): 500}
    with pytest.raises(FitError) as serial:
        fit_radiation(semisub, passivity="diagonal", order=order, workers=1)
    with pytest.raises(FitError) as parallel:
        fit_radiation(semisub, passivity="diagonal", order=order, workers=2)
    assert str(parallel.value) == str(serial.value)


@pytest.mark.parametrize("bad", [0, -2, 1.5, "many", True])
def test_bad_workers_value_names_the_option(semisub, bad):
    with pytest.raises(FitError, match="workers must be 'auto' or an int >= 1"):
        fit_radiation(semisub, passivity="diagonal", workers=bad)


def test_auto_rules():
    assert par.resolve_workers("auto", par.MIN_PARALLEL_ITEMS - 1) == 1
    assert par.resolve_workers(3, 2) == 2  # never more processes than items
    n = par.resolve_workers("auto", 64)
    if threading.active_count() > 1:
        assert n == 1  # another thread runs here (e.g. a test runner's): no fork by default
    else:
        assert n == min(par.available_cores(), 64)
    par._in_worker = True
    try:
        assert par.resolve_workers(4, 8) == 1  # no pools inside a worker
    finally:
        par._in_worker = False


def test_run_items_keeps_item_order():
    out = par.run_items(lambda x: x * x, list(range(9)), workers=2)
    assert out == [x * x for x in range(9)]


def test_the_thorough_mimo_step_takes_the_callers_workers(semisub, monkeypatch):
    # --workers 1 must hold in every step that can fork: the thorough MIMO enforcement ran its
    # groups on a pool whatever the caller asked (a real Nemoh file showed a fork pool under
    # --workers 1). Here the fast methods are made to fail so that the thorough one runs, and
    # every run_items call of the MIMO step records the workers it was given.
    from cummins.identify import enforce_mimo, mimo_step

    fit = fit_radiation(semisub, passivity="diagonal", workers=1)
    seen = []

    def recording(func, items, workers="auto", **kw):
        seen.append(workers)
        return [func(it) for it in items]

    monkeypatch.setattr(mimo_step, "_fast_mimo", lambda *a, **k: (None, ""))
    monkeypatch.setattr(mimo_step, "run_items", recording)
    monkeypatch.setattr(enforce_mimo, "run_items", recording)
    out = mimo_step.apply_mimo_passivity(fit, semisub, workers=1)
    assert "thorough" in out.options["mimo_method"].values()
    assert seen and all(w == 1 for w in seen), seen
