"""MIMO passivity (issue 8): the exact test of K̂ + K̂^H ⪰ 0.

Known truth: couplings with one common denominator, whose Re-numerators are x·p_ij(x)
(x = ω², ``passivity_cases.two_dof_fit``), so that Φ(jω) = 2x/|den|² [p_ij(x)] and the
violation band is where the 2×2 polynomial matrix [p_ij] is indefinite — found here from the
roots of a polynomial, independently of the pencil used by check_passivity. The enforcement is
tested in tests/identify/test_enforce_mimo.py and test_perturb.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from passivity_cases import (
    DOFS,
    P1,
    Q,
    coupling,
    dense_min_eig,
    model_with,
    two_dof_fit,
)

from cummins.models import RadiationFit
from cummins.realize import radiation_model
from cummins.validate.passivity import (
    check_passivity,
    siso_passivity,
)


def test_known_band_equal_diagonals():
    fit = two_dof_fit(P1, P1, Q)
    for key in (("Surge", "Surge"), ("Pitch", "Pitch")):
        assert siso_passivity(fit[key].num, fit[key].den).passive  # each diagonal is passive
    rep = check_passivity(fit)
    assert not rep.passive
    np.testing.assert_allclose(rep.bands, [(0.3, 0.9)], rtol=1e-8)
    assert rep.band_dofs == (DOFS,)
    assert 0.3 < rep.worst_omega < 0.9 and rep.worst_value < 0


def test_known_band_against_polynomial_roots_and_dense_scan():
    p2 = np.array([0.3, 1.0, 0.5])
    q = np.array([0.24, 0.8, 0.7])
    # det [p1 q; q p2] = p1 p2 − q² (ascending): negative between its positive real roots
    det = np.polynomial.polynomial.polysub(
        np.polynomial.polynomial.polymul(P1, p2), np.polynomial.polynomial.polymul(q, q)
    )
    r = np.polynomial.polynomial.polyroots(det)
    r = np.sort(r[(np.abs(r.imag) < 1e-12) & (r.real > 0)].real)
    assert r.size == 2  # the construction has one violation band
    fit = two_dof_fit(P1, p2, q)
    rep = check_passivity(fit)
    assert not rep.passive
    np.testing.assert_allclose(rep.bands, [np.sqrt(r)], rtol=1e-8)
    model = radiation_model(fit)
    w = np.geomspace(1e-3, 1e2, 20001)
    lam = dense_min_eig(model, w)
    inside = (w > rep.bands[0][0]) & (w < rep.bands[0][1])
    # DOF-scaled depth: eigenvalue relative to the diagonal peaks, here ~1e-2…1e-1
    assert np.all(lam[inside] < 0) and np.all(lam[~inside] > -1e-9 * np.abs(lam).max())
    # worst point: minimum of the DOF-scaled eigenvalue; its SI value is reported
    assert rep.worst_value == pytest.approx(dense_min_eig(model, [rep.worst_omega])[0], rel=1e-10)
    assert lam.min() <= rep.worst_value < 0


@pytest.mark.parametrize("delta, passive", [(0.0, True), (-1e-8, True), (1e-8, False)])
def test_boundary_tangency(delta, passive):
    """q = p − ε(x − x0)² + δ: λ_min ∝ p − q = ε(x − x0)² − δ touches 0 at ω = √x0 for δ = 0
    (passive at the boundary) and dips below it on |x − x0| < √(δ/ε) just past it."""
    eps, x0 = 1e-2, 0.36
    q = P1 - eps * np.array([x0**2, -2 * x0, 1.0]) + np.array([delta, 0.0, 0.0])
    rep = check_passivity(two_dof_fit(P1, P1, q))
    assert rep.passive is passive
    if not passive:
        d = np.sqrt(delta / eps)
        # edges of a band only 1e-8 deep are ill-conditioned: a backward error η ~ 1e-12 of
        # ||Φ|| moves them by η / |dλ/dx| = η / (2√(εδ)) ~ 1e-7 relative; 1e-5 leaves headroom
        np.testing.assert_allclose(rep.bands, [(np.sqrt(x0 - d), np.sqrt(x0 + d))], rtol=1e-5)


def test_singular_but_passive():
    """q = p: Φ(jω) is singular at every ω (λ_min ≡ 0), det Φ(s) ≡ 0 — still passive."""
    assert check_passivity(two_dof_fit(P1, P1, P1)).passive
    assert check_passivity(two_dof_fit(P1, P1, 0.9 * P1)).passive


def test_decoupled_components_are_tested_apart():
    fit = two_dof_fit(P1, P1, Q)
    c = dict(fit.couplings)
    den = c[("Surge", "Surge")].den
    c[("Heave", "Heave")] = coupling("Heave", "Heave", model_with(1e6 * P1, den), den)
    fit3 = RadiationFit(couplings=c, dofs=("Surge", "Heave", "Pitch"), added_mass_inf=np.zeros((3, 3)))
    rep = check_passivity(fit3)
    assert sorted(rep.components) == sorted([("Surge", "Pitch"), ("Heave",)])
    np.testing.assert_allclose(rep.bands, [(0.3, 0.9)], rtol=1e-8)


def test_grid_scan_verdict_agrees_with_the_exact_test(data_dir):
    """violated_groups skips the exact test where a grid point is below −SCREEN_DEPTH: the
    groups it names and the exact test's must be the same, on the semisub's per-coupling
    model (two groups not passive) and on a passive construction (none)."""
    import warnings

    from cummins import read_hydro
    from cummins.identify import fit_radiation
    from cummins.validate.passivity import violated_groups

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = read_hydro(data_dir / "mss" / "semisub" / "semisub.1")
        fit = fit_radiation(hydro, passivity="diagonal")
    exact = check_passivity(fit)
    named = violated_groups(fit)
    assert {g for g, _ in named} == {tuple(b) for b in exact.band_dofs}
    assert len(named) == 2
    # each band the scan reports holds a point where the exact test's bands say "violated"
    for _, bands in named:
        for b in bands:
            assert b.depth < -1e-8
            assert any(lo <= b.omega <= hi for lo, hi in exact.bands), b
    assert violated_groups(two_dof_fit(P1, P1, 0.9 * P1)) == []
