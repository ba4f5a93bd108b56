"""Passivity screening and the passive refit with free poles (cummins.identify.core)."""

from __future__ import annotations

import numpy as np
import pytest

import cummins
from cummins.identify.core import (
    enforce_passive_numerator,
    fit_rational,
    grid_passive_numerator,
    passive_on_grid,
    refine_passive,
    stabilize,
)
from cummins.identify.prepare import prepare_coupling
from cummins.lti import evaluate
from cummins.validate.passivity import siso_passivity


@pytest.fixture(scope="module")
def semisub_heave(data_dir):
    ds = cummins.read_hydro(data_dir / "mss" / "semisub" / "semisub.1")
    i = [str(d) for d in ds["influenced_dof"].values].index("Heave")
    prep = prepare_coupling(ds, "Heave", "Heave",
                            added_mass_inf=float(ds["added_mass_inf"].values[i, i]))
    rf = fit_rational(prep.omega, prep.K, 12, start="both")
    num, den, _ = stabilize(prep.omega, prep.K, rf.num, rf.den)
    return prep.omega, prep.K, num, den


def _rel(K, Kh):
    return float(np.linalg.norm(K - Kh) / np.linalg.norm(K))


def test_screen_estimates_the_exact_enforcement(semisub_heave):
    w, K, num, den = semisub_heave
    assert not siso_passivity(num, den).passive  # the raw fit needs enforcement
    assert not passive_on_grid(num, den, w)
    num_g, changed = grid_passive_numerator(w, K, num, den)
    num_e, info = enforce_passive_numerator(w, K, num, den)
    assert changed and info["passive_after"]
    assert num_g[-1] == 0.0  # zero at s = 0 kept
    est, exact = _rel(K, evaluate(num_g, den, w)), _rel(K, evaluate(num_e, den, w))
    # same convex programme, constraints on a dense grid instead of adaptively placed points
    # (and slightly different margins): the order search relies on the two agreeing within
    # its 5 % slack (order.SCREEN_SLACK); measured here 4e-5 relative
    assert abs(est - exact) <= 0.05 * exact


def test_passive_refit_moves_poles_and_is_certified(semisub_heave):
    w, K, num, den = semisub_heave
    num_e, _ = enforce_passive_numerator(w, K, num, den)
    kept = _rel(K, evaluate(num_e, den, w))
    out = refine_passive(w, K, num, den)
    assert out is not None
    num_r, den_r = out
    assert np.all(np.roots(den_r).real < 0)
    num_c, info = enforce_passive_numerator(w, K, num_r, den_r)  # exact certification
    assert info["passive_after"] and siso_passivity(num_c, den_r).passive
    assert num_c[-1] == 0.0 and num_c[0] > 0  # K̂(0) = 0, relative degree 1 (C·B > 0)
    # it minimises the same objective over a larger set (the poles too), from the kept poles
    assert _rel(K, evaluate(num_c, den_r, w)) < kept
