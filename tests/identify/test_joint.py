"""Joint A∞ identification (section 9) against known truth: rational K(s) with a known A∞.

A(ω) = A∞ + Im K(jω)/ω and B(ω) = Re K(jω) (the inverse of (52)-(53)) are sampled without
noise, so the estimate must come back to rounding, whatever the starting value.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cummins.errors import CumminsWarning, FitError, ModelError
from cummins.hydro import build_hydro
from cummins.identify.joint import (
    added_mass_inf_matrix,
    ainf_sensitivity,
    check_added_mass_inf,
    estimate_ainf,
    fit_coupling_joint,
    trend_start,
)
from cummins.lti import evaluate


def _sections(wk, zeta, gain):
    """K(s) = Σ g s/(s² + 2ζω s + ω²): zero at 0, relative degree 1, stable, passive if g > 0."""
    num, den = np.zeros(1), np.ones(1)
    for w0, z, g in zip(wk, zeta, gain, strict=True):
        n2, d2 = np.array([g, 0.0]), np.array([1.0, 2 * z * w0, w0**2])
        num = np.polyadd(np.polymul(num, d2), np.polymul(n2, den))
        den = np.polymul(den, d2)
    return num, den


TRUE_NUM, TRUE_DEN = _sections((0.5, 1.2, 2.0), (0.3, 0.2, 0.4), (2.0e6, 1.5e6, 1.0e6))
TRUE_AINF = 3.3e6
OMEGA = np.linspace(0.05, 3.0, 50)


def _data(omega=OMEGA, ainf=TRUE_AINF, num=TRUE_NUM, den=TRUE_DEN):
    K = np.polyval(num, 1j * omega) / np.polyval(den, 1j * omega)
    return ainf + K.imag / omega, K.real


def test_known_truth_recovered_to_rounding():
    A, B = _data()
    est = estimate_ainf(OMEGA, A, B, 6)
    # noise-free data of an order-6 model: the fixed point is the truth (tolerance 1e-10 of
    # max|A| in the search, so 1e-8 relative is a safe margin)
    assert est.converged
    assert abs(est.ainf - TRUE_AINF) / TRUE_AINF < 1e-8
    got = np.sort_complex(np.roots(est.fit.den))
    want = np.sort_complex(np.roots(TRUE_DEN))
    assert np.max(np.abs(got - want) / np.abs(want)) < 1e-7
    # the fit carries the constraints of 8.3.2 by construction
    assert est.fit.num.size == 6 and est.fit.num[-1] == 0.0 and est.fit.den[0] == 1.0


@pytest.mark.parametrize("start", [0.0, -5 * TRUE_AINF, 10 * TRUE_AINF])
def test_known_truth_from_far_starts(start):
    # The cost has a narrow valley next to a flat plateau (DESIGN.md); the variable-projection
    # steps must reach it from anywhere, without a scan.
    A, B = _data()
    est = estimate_ainf(OMEGA, A, B, 6, starts=[start])
    assert abs(est.ainf - TRUE_AINF) / TRUE_AINF < 1e-8


def test_negative_offdiagonal_ainf_and_paper_weights():
    # an off-diagonal-like coupling: negative A∞, a non-passive K (one negative gain)
    num, den = _sections((0.4, 1.5), (0.25, 0.3), (-1.0e6, 2.5e5))
    A, B = _data(ainf=-7.5e5, num=num, den=den)
    for weights in (None, 1.0 / OMEGA**2):
        est = estimate_ainf(OMEGA, A, B, 4, weights=weights)
        assert abs(est.ainf + 7.5e5) / 7.5e5 < 1e-8


def test_too_low_order_is_not_exact_but_close():
    # Below the true order the estimate cannot be exact; it must still be a sensible number
    # (the heave-like tail is well inside the band): within 5 % here.
    A, B = _data()
    est = estimate_ainf(OMEGA, A, B, 4)
    assert abs(est.ainf - TRUE_AINF) / TRUE_AINF < 0.05
    assert abs(est.ainf - TRUE_AINF) / TRUE_AINF > 1e-8


def test_trend_start_follows_omega_minus_two():
    w = np.linspace(1.0, 5.0, 20)
    A = 2.0 - 3.0 / w**2
    assert trend_start(w, A) == pytest.approx(2.0, rel=1e-12)


def test_sensitivity_of_exact_data_is_tiny():
    A, B = _data()
    est = estimate_ainf(OMEGA, A, B, 6)
    sens = ainf_sensitivity(OMEGA, A, B, 6, est.ainf)
    assert sens["ainf_well_determined"]
    # orders 7, 8 and bands cut by 10-30 % all give back the truth (over-parametrised models
    # of exact data stay exact)
    assert len(sens["ainf_variants"]) == 6
    assert sens["ainf_relative_spread"] < 1e-6


@pytest.mark.parametrize("p", [1.0, 2.0, 4.0])
def test_tail_sensitivity_bounds_the_kramers_kronig_tail(p):
    """Known truth: B(x) = B(X)(X/x)^p beyond the band top X changes A∞ by exactly
    (2/π)∫_X^∞ B(x)/x² dx = (2/π) B(X) / ((p + 1) X) at ω ≪ X (Kramers–Kronig); the
    sensitivity is the slowest admissible tail, p = 1, so it equals the p = 1 value and bounds
    the others (K(0⁺) finite needs p > 1)."""
    from scipy.integrate import quad

    from cummins.identify.joint import tail_sensitivity

    X, bX, ainf = 3.0, 2.5e5, 4.0e6
    w = np.linspace(0.1, X, 30)
    B = bX * np.exp(-((w - X) ** 2))  # any shape inside the band; only B(X) matters
    exact = 2 / np.pi * quad(lambda x: bX * (X / x) ** p / x**2, X, np.inf)[0] / ainf
    sens = tail_sensitivity(w, B, ainf)
    assert exact == pytest.approx(2 / np.pi * bX / ((p + 1) * X) / ainf, rel=1e-9)
    assert sens >= exact * (1 - 1e-12)
    if p == 1.0:
        assert sens == pytest.approx(exact, rel=1e-9)
    assert tail_sensitivity(w, B, -ainf) == sens  # relative to |A∞|
    assert tail_sensitivity(w, B, 0.0) == float("inf")


def _hydro(ainf=TRUE_AINF):
    A, B = _data(ainf=ainf)
    n = OMEGA.size
    dofs = ["Surge", "Heave"]
    AA = np.zeros((n, 2, 2))
    BB = np.zeros((n, 2, 2))
    AA[:, 1, 1], BB[:, 1, 1] = A, B
    AA[:, 0, 0], BB[:, 0, 0] = A / 3.0, B / 3.0
    return build_hydro(OMEGA, AA, BB, dofs)


def test_fit_coupling_joint_known_truth_whole_path():
    hydro = _hydro()
    assert "added_mass_inf" not in hydro
    fit = fit_coupling_joint(hydro, "Heave", "Heave", order=6)
    assert fit.ainf_estimated
    assert fit.added_mass_inf == pytest.approx(TRUE_AINF, rel=1e-8)
    assert fit.stable and fit.passive
    # every constraint of issue 3, exactly: zero at s = 0, relative degree one, D = 0
    assert fit.num[-1] == 0.0 and fit.num.size == fit.order and fit.num[0] != 0.0
    assert fit.D[0, 0] == 0.0
    Ktrue = np.polyval(TRUE_NUM, 1j * OMEGA) / np.polyval(TRUE_DEN, 1j * OMEGA)
    rel = np.linalg.norm(fit.frequency_response(OMEGA) - Ktrue) / np.linalg.norm(Ktrue)
    assert rel < 1e-7
    assert fit.info["ainf_well_determined"] is True
    assert fit.info["ainf_estimate"] == fit.added_mass_inf
    # Â(ω) from the fit reproduces the data, eq. (52)
    A, _ = _data()
    np.testing.assert_allclose(fit.added_mass(OMEGA), A, rtol=1e-7)


def test_fit_coupling_joint_auto_order_known_truth():
    fit = fit_coupling_joint(_hydro(), "Heave", "Heave")
    # the order rule accepts the first order with relerrK <= 1 % and R² >= 0.99; the curve
    # records Â∞ at every judged order
    assert fit.order_selection["order"][-1] == fit.order
    assert len(fit.order_selection["ainf"]) == len(fit.order_selection["order"])
    assert abs(fit.added_mass_inf - TRUE_AINF) / TRUE_AINF < 0.01
    assert fit.stable and fit.passive


def test_joint_errors():
    hydro = _hydro()
    with pytest.raises(FitError, match="unknown coupling"):
        fit_coupling_joint(hydro, "Heave", "Pitch")
    with pytest.raises(FitError, match="joint A∞ identification at order"):
        estimate_ainf(OMEGA[:5], *_data(OMEGA[:5]), 5)
    with pytest.raises(FitError, match="equal length"):
        estimate_ainf(OMEGA, np.zeros(3), np.zeros(3), 4)
    with pytest.raises(FitError, match="identically zero"):
        fit_coupling_joint(hydro, "Surge", "Heave")
    # A∞ is one more unknown than in the A∞-known fit: 2n < 2N real equations
    with pytest.raises(FitError, match="too high for joint A∞ identification with 50 frequencies"):
        fit_coupling_joint(hydro, "Heave", "Heave", order=50)
    with pytest.raises(FitError, match="order must be an integer >= 2"):
        fit_coupling_joint(hydro, "Heave", "Heave", order=1)
    with pytest.raises(FitError, match="passivity must be"):
        fit_coupling_joint(hydro, "Heave", "Heave", passivity="always")


def _fits():
    base = fit_coupling_joint(_hydro(), "Heave", "Heave", order=6)

    def at(a, b, value):
        return replace(base, influenced_dof=a, radiating_dof=b, added_mass_inf=value)

    return base, at


def test_ainf_matrix_mirrors_and_is_positive_definite():
    _, at = _fits()
    dofs = ["Surge", "Heave", "Pitch"]
    fits = {
        ("Surge", "Surge"): at("Surge", "Surge", 2.0),
        ("Heave", "Heave"): at("Heave", "Heave", 3.0),
        ("Pitch", "Pitch"): at("Pitch", "Pitch", 50.0),
        ("Surge", "Pitch"): at("Surge", "Pitch", -4.0),
    }
    M = added_mass_inf_matrix(fits, dofs=dofs)
    want = np.array([[2.0, 0.0, -4.0], [0.0, 3.0, 0.0], [-4.0, 0.0, 50.0]])
    np.testing.assert_array_equal(M, want)
    chk = check_added_mass_inf(M, dofs)
    assert chk["positive_definite"]
    # normalised: 1 − |−4|/sqrt(2·50) = 0.6
    assert chk["min_normalised_eigenvalue"] == pytest.approx(0.6, rel=1e-12)
    assert chk["min_eigenvalue"] == pytest.approx(np.linalg.eigvalsh(want).min(), rel=1e-12)


def test_ainf_matrix_not_positive_definite_warns():
    _, at = _fits()
    dofs = ["Surge", "Pitch"]
    # |A15| > sqrt(A11 A55): just past the boundary (at the boundary the normalised eigenvalue
    # is exactly 0)
    fits = {
        ("Surge", "Surge"): at("Surge", "Surge", 1.0),
        ("Pitch", "Pitch"): at("Pitch", "Pitch", 4.0),
        ("Surge", "Pitch"): at("Surge", "Pitch", 2.0 * (1 + 1e-6)),
    }
    with pytest.warns(CumminsWarning, match="not positive definite"):
        M = added_mass_inf_matrix(fits, dofs=dofs)
    assert not check_added_mass_inf(M, dofs)["positive_definite"]
    fits[("Surge", "Pitch")] = at("Surge", "Pitch", 2.0 * (1 - 1e-6))
    assert check_added_mass_inf(added_mass_inf_matrix(fits, dofs=dofs), dofs)["positive_definite"]


def test_ainf_matrix_averages_both_triangles_and_skips_null_dofs():
    _, at = _fits()
    dofs = ["Sway", "Roll", "Yaw"]
    fits = {
        ("Sway", "Sway"): at("Sway", "Sway", 2.0),
        ("Roll", "Roll"): at("Roll", "Roll", 3.0),
        ("Sway", "Roll"): at("Sway", "Roll", 1.0),
        ("Roll", "Sway"): at("Roll", "Sway", 1.2),
    }
    M = added_mass_inf_matrix(fits, dofs=dofs)
    assert M[0, 1] == M[1, 0] == pytest.approx(1.1)
    chk = check_added_mass_inf(M, dofs)
    assert chk["null_dofs"] == ["Yaw"] and chk["positive_definite"]
    with pytest.raises(ModelError, match="dofs are required"):
        added_mass_inf_matrix(fits)


def test_constraint_exact_not_truncated():
    # The MATLAB toolbox drops the s^n coefficient of R − Â∞S; here R − Â∞S = s P' has degree
    # n − 1 with P' of degree n − 2 *by construction*: Ã(s) − Â∞ = K̂(s)/s → 0 like 1/s.
    A, B = _data()
    est = estimate_ainf(OMEGA, A, B, 6)
    w = np.array([1e3, 1e4, 1e5])
    tail = evaluate(est.fit.num, est.fit.den, w) / (1j * w)
    # |K̂/(jω)| ~ num[0]/ω² at high frequency: relative degree exactly one
    np.testing.assert_allclose(np.abs(tail) * w**2, abs(est.fit.num[0]), rtol=1e-3)


def test_wild_added_mass_at_the_lowest_frequency_is_dropped():
    # ShipX-like: A at the lowest frequency 40 % off. It must be found (in K or in Ã, where it
    # is not scaled down by ω) and dropped, and the truth comes back.
    A, B = _data()
    A = A.copy()
    A[0] *= 0.6
    n = OMEGA.size
    AA, BB = np.zeros((n, 1, 1)), np.zeros((n, 1, 1))
    AA[:, 0, 0], BB[:, 0, 0] = A, B
    hydro = build_hydro(OMEGA, AA, BB, ["Heave"])
    # at the true order the model cannot bend to the wild point, which then stands out
    fit = fit_coupling_joint(hydro, "Heave", "Heave", order=6)
    assert [w for w, _ in fit.dropped] == [OMEGA[0]]
    assert "wild point" in fit.dropped[0][1]
    assert fit.added_mass_inf == pytest.approx(TRUE_AINF, rel=1e-8)
    assert fit.metrics["R2A"] >= 0.99 and fit.passive
    # with the order free, extra poles may absorb it instead; A∞ must not suffer either way
    free = fit_coupling_joint(hydro, "Heave", "Heave")
    assert free.added_mass_inf == pytest.approx(TRUE_AINF, rel=1e-6)


def test_joint_fit_round_trips_through_the_model_file(tmp_path):
    from cummins.identify import fit_radiation
    from cummins.io.model import read_model, write_model

    # no A∞ in the data: ainf="auto" estimates it
    rfit = fit_radiation(_hydro(), order=6, passivity="diagonal")
    assert rfit.ainf_mode == "estimate"
    np.testing.assert_allclose(np.diag(rfit.added_mass_inf), [TRUE_AINF / 3, TRUE_AINF], rtol=1e-8)
    back = read_model(write_model(rfit, tmp_path / "joint.nc"))
    for key, fit in rfit.couplings.items():
        other = back.couplings[key]
        assert other.ainf_estimated and other.added_mass_inf == fit.added_mass_inf
        assert other.info["ainf_well_determined"] == fit.info["ainf_well_determined"]
        np.testing.assert_array_equal(other.num, fit.num)


def _hydro_band(omega, num, den, ainf=TRUE_AINF):
    K = np.polyval(num, 1j * omega) / np.polyval(den, 1j * omega)
    A, B = ainf + K.imag / omega, K.real
    return build_hydro(omega, A[:, None, None], B[:, None, None], ["Heave"])


def test_flag_says_when_the_band_hides_a_mode():
    # A mode at 6 rad/s: seen by a band to 10 rad/s (A∞ exact, well determined), invisible to a
    # band to 1.5 rad/s, where A is still 59 % from A∞: the estimate is then off by a few
    # percent and the sensitivity must say that it is poorly determined.
    num, den = _sections((0.5, 1.2, 6.0), (0.3, 0.2, 0.5), (2.0e6, 1.5e6, 3.0e6))
    wide = fit_coupling_joint(_hydro_band(np.linspace(0.05, 10.0, 50), num, den), "Heave", "Heave")
    assert wide.added_mass_inf == pytest.approx(TRUE_AINF, rel=1e-8)
    assert wide.info["ainf_well_determined"]
    narrow = fit_coupling_joint(_hydro_band(np.linspace(0.05, 1.5, 50), num, den), "Heave", "Heave")
    err = abs(narrow.added_mass_inf / TRUE_AINF - 1)
    assert err > 0.005
    assert not narrow.info["ainf_well_determined"]
    assert narrow.info["ainf_relative_spread"] > err  # the spread covers the error here
    lo, hi = narrow.info["ainf_range"]
    assert lo <= TRUE_AINF <= hi and lo <= narrow.added_mass_inf <= hi
    assert narrow.info["ainf_extrapolation"] > 0.5
    assert narrow.stable and narrow.passive


def test_forced_estimate_ignores_the_data_ainf():
    from cummins.identify import fit_radiation

    A, B = _data()
    with_ainf = build_hydro(OMEGA, A[:, None, None], B[:, None, None], ["Heave"],
                            added_mass_inf=np.array([[1.0e9]]))  # a wrong value, to be ignored
    rfit = fit_radiation(with_ainf, passivity="diagonal", ainf="estimate", order=6)
    assert rfit.ainf_mode == "estimate"
    assert rfit.added_mass_inf[0, 0] == pytest.approx(TRUE_AINF, rel=1e-8)


@settings(max_examples=12, deadline=None, derandomize=True)
@given(
    freqs=st.lists(st.floats(0.2, 2.5), min_size=1, max_size=3, unique=True),
    zeta=st.floats(0.1, 0.5),
    ainf_scale=st.floats(-3.0, 3.0),
)
def test_property_any_passive_section_model_is_recovered(freqs, zeta, ainf_scale):
    # well-separated modes inside the band, each Σ g s/(s² + 2ζω s + ω²) with g > 0
    freqs = sorted(freqs)
    # consecutive pairs: freqs[1:] is one shorter by design
    if any(b / a < 1.3 for a, b in zip(freqs, freqs[1:], strict=False)):
        return
    num, den = _sections(freqs, [zeta] * len(freqs), [1.0e6] * len(freqs))
    ainf = ainf_scale * 1.0e6
    A, B = _data(ainf=ainf, num=num, den=den)
    est = estimate_ainf(OMEGA, A, B, 2 * len(freqs))
    assert abs(est.ainf - ainf) <= 1e-7 * np.abs(A).max()


def test_dense_grid_search_on_a_subset_is_refined_on_all_points():
    # 400 frequencies (Nemoh-like): the search while judging runs on a subset of them, the
    # returned estimate on all of them, so the truth still comes back to rounding
    w = np.linspace(0.02, 3.0, 400)
    fit = fit_coupling_joint(_hydro_band(w, TRUE_NUM, TRUE_DEN), "Heave", "Heave")
    assert fit.omega.size == 400
    assert fit.added_mass_inf == pytest.approx(TRUE_AINF, rel=1e-6)
    assert fit.info["ainf_well_determined"]
