"""No resonance past the band, and K̂(t) against K(t) of the data with its tail (issue 19).

The order judge does not accept a candidate whose |K̂| rises again beyond ω_max by more than
RISE_PAST_BAND of max|K(jω_data)| (unless the data announce it at ω_max), and every coupling
reports K̂(t) against K(t) with the tail β/ω² of eq. (29), with its tolerance
(cummins.validate.metrics.kernel_agreement).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import cummins
from cummins.identify import order as order_mod
from cummins.identify.core import RationalFit
from cummins.identify.order import RISE_PAST_BAND, judge_order, rise_past_band
from cummins.identify.radiation import requirements_shortfalls
from cummins.kernels import impulse_response, retardation_function
from cummins.lti import evaluate
from cummins.realize import realize
from cummins.validate.metrics import kernel_agreement

from ._truth import dataset, truth


def _hump(c: float, w1: float, zeta: float) -> tuple[np.ndarray, np.ndarray]:
    """c s / (s² + 2ζω₁ s + ω₁²): positive real, peaks at c/(2ζω₁) at ω₁."""
    return np.array([c, 0.0]), np.array([1.0, 2.0 * zeta * w1, w1**2])


def _add(a, b):
    (n1, d1), (n2, d2) = a, b
    return np.polyadd(np.polymul(n1, d2), np.polymul(n2, d1)), np.polymul(d1, d2)


# known truth: truth(2) is one pair at 0.3 rad/s; on 0.05-3 rad/s |K| falls into ω_max
OMEGA = np.linspace(0.05, 3.0, 60)


def _with_hump(num, den, kmax, w1=4.5, zeta=0.1, height=0.3):
    """(num, den) plus a pair at w1 past the band peaking at ``height`` × kmax."""
    return _add((num, den), _hump(height * kmax * 2.0 * zeta * w1, w1, zeta))


def test_rise_past_band_known_truth():
    num, den = truth(2)
    K = evaluate(num, den, OMEGA)
    kmax = float(np.abs(K).max())
    assert np.abs(K[-1]) < np.abs(K[-2])  # the data fall into ω_max
    assert rise_past_band(num, den, OMEGA, K) == 0.0  # the truth decays beyond the band
    hn, hd = _with_hump(num, den, kmax)
    # the pair alone peaks at 0.3 kmax at 1.5 ω_max, far from the truth's own |K̂| there
    # (~0.02 kmax): the rise above the running minimum is 0.3 kmax less that minimum
    r = rise_past_band(hn, hd, OMEGA, K)
    assert 0.2 < r < 0.3 and r > RISE_PAST_BAND


def test_rise_past_band_lets_the_model_continue_a_rise_the_data_show():
    """Data that end on the flank of a resonance just past ω_max (truth pair at 3.3 rad/s,
    band to 3 rad/s): the model continuing to that peak is the data's trend, not a rise."""
    num, den = _add(truth(2), _hump(2e5, 3.3, 0.1))
    K = evaluate(num, den, OMEGA)
    assert np.abs(K[-1]) > np.abs(K[-2])
    assert rise_past_band(num, den, OMEGA, K) == 0.0


def test_judge_does_not_accept_a_resonance_past_the_band(monkeypatch):
    """judge_order with fit_rational replaced by the truth (accepted) or the truth plus a
    pair past the band (not accepted, on the rise alone: same data, relerrK within the
    tolerance of 0.2 given here, peak within the guard)."""
    num, den = truth(2)
    hydro, K = dataset(num, den, OMEGA)
    A = hydro["added_mass"].values[:, 0, 0]
    B = hydro["radiation_damping"].values[:, 0, 0]
    ainf = float(hydro["added_mass_inf"].values[0, 0])
    kmax = float(np.abs(K).max())

    def fake(model):
        n_, d_ = model
        p = np.roots(d_)
        r = np.polyval(n_, p) / np.polyval(np.polyder(d_), p)
        rf = RationalFit(np.asarray(n_, float), np.asarray(d_, float), 0, True, 0.0, p, r)
        return lambda *a, **k: rf

    rows = {}
    for name, model in (("truth", (num, den)), ("hump", _with_hump(num, den, kmax))):
        monkeypatch.setattr(order_mod, "fit_rational", fake(model))
        *_, row = judge_order(OMEGA, K, A, B, ainf, model[1].size - 1, tolerance=0.2)
        rows[name] = row
    assert rows["truth"]["accepted"] is True
    h = rows["hump"]
    assert h["stable"] and h["relerrK"] <= 0.2 and h["peak_ratio"] <= 1.1
    assert h["accepted"] is False


def test_requirements_give_the_rise_with_its_number():
    num, den = truth(2)
    A_, B_, C_, D_ = realize(num, den)
    c = cummins.models.CouplingFit(
        "Heave", "Heave", 2, num, den, A_, B_, C_, D_, stable=True, passive=True,
        metrics={"R2A": 0.999, "R2B": 0.999, "relerrK": 0.001}, band=(0.05, 3.0), omega=OMEGA,
        added_mass_inf=2e5, info={"rise_past_band": 0.174})
    why = requirements_shortfalls(c)
    assert why == [f"|K̂(jω)| rises again past the band by 0.174 max|K(jω_data)| > "
                   f"{RISE_PAST_BAND} (a resonance beyond the data)"]
    assert requirements_shortfalls(dataclasses.replace(c, info={"rise_past_band": 0.0})) == []


# ------------------------------------------------------------------------------ K(t)


def test_kernel_agreement_numbers_are_what_they_say(data_dir):
    """The reported errors recomputed independently (K(t) of the data by the package's
    quadrature, K̂(t) = C e^{At} B) on the default model of the Capytaine cylinder."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        h = cummins.read_hydro(data_dir / "capytaine" / "cylinder_heave_deep.nc")
        c = cummins.fit_radiation(h, passivity="diagonal").couplings[("Heave", "Heave")]
    kt = c.info["kernel_time"]
    B = h["radiation_damping"].sel(influenced_dof="Heave", radiating_dof="Heave")
    B = B.sel(omega=c.omega).values
    t = np.linspace(0.0, 2 * np.pi / c.omega.min(), 1001)
    K = retardation_function((c.omega, B), t, tail=True)
    Kh = impulse_response(c, t)
    assert kt["max_error"] == pytest.approx(np.abs(K - Kh).max() / np.abs(K).max(), rel=1e-9)
    assert kt["K_hat0_over_K0"] == pytest.approx(Kh[0] / K[0], rel=1e-9)
    assert kt["agrees"] == (kt["max_error"] <= kt["tolerance"])
    assert kt["tolerance"] == pytest.approx(
        kt["misfit_share"] + kt["tail_share"] + kt["tail_difference_share"], rel=1e-12)


def _check_vessel(fit, *, diagonal_only=False):
    for key, c in fit.couplings.items():
        assert c.info["rise_past_band"] <= RISE_PAST_BAND, key
        kt = c.info["kernel_time"]
        if c.is_diagonal or not diagonal_only:
            assert kt["agrees"] and kt["error_t0"] <= kt["max_error"] <= kt["tolerance"], (key, kt)


def test_semisub_no_resonance_past_the_band_and_kernel_in_time(data_dir):
    """Bundled semisub (issue 19 item 5: surge had K̂(0) ≈ 2 K(0) of the data without the
    tail): every default coupling has no rise past the band beyond the margin and K̂(t)
    within the documented tolerance of K(t) with its tail, t = 0 included. Surge's K̂(0) is
    within 5 % of K(0) with the tail (measured 0.972)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = cummins.fit_radiation(cummins.read_hydro(data_dir / "mss" / "semisub" / "semisub.1"),
                                    passivity="diagonal")
    _check_vessel(fit)
    surge = fit.couplings[("Surge", "Surge")].info["kernel_time"]
    assert abs(surge["K_hat0_over_K0"] - 1.0) <= surge["tolerance"]


def test_capytaine_barge_no_resonance_past_the_band_and_kernel_in_time(data_dir):
    """Capytaine barge: no coupling rises past the band; every diagonal agrees in time. (Its
    surge–pitch does not: 6.8 % at t = 0 against a tolerance of 1.7 %, reported, not
    required.)"""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(data_dir / "capytaine" / "barge_6dof_deep.nc")
        fit = cummins.fit_radiation(hydro, passivity="diagonal")
    _check_vessel(fit, diagonal_only=True)


def test_capytaine_cylinder_hump_past_the_band_is_caught(data_dir):
    """Capytaine cylinder, heave: the default model plus a pair past the band (ζ = 0.05 at
    1.5 ω_max, peaking at 0.3 max|K|) rises past the band and its K̂(t) leaves the
    tolerance."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        h = cummins.read_hydro(data_dir / "capytaine" / "cylinder_heave_deep.nc")
        fit = cummins.fit_radiation(h, passivity="diagonal")
    c = fit.couplings[("Heave", "Heave")]
    from cummins.kernels import kernel_response

    sel = dict(influenced_dof="Heave", radiating_dof="Heave")
    A = h["added_mass"].sel(**sel).sel(omega=c.omega).values
    B = h["radiation_damping"].sel(**sel).sel(omega=c.omega).values
    K = kernel_response(c.omega, A, B, c.added_mass_inf)
    wmax = float(c.omega.max())
    num, den = _with_hump(c.num, c.den, float(np.abs(K).max()), w1=1.5 * wmax, zeta=0.05)
    A_, B_, C_, D_ = realize(num, den)
    bad = dataclasses.replace(c, order=den.size - 1, num=num, den=den, A=A_, B=B_, C=C_, D=D_)
    assert rise_past_band(num, den, c.omega, K) > RISE_PAST_BAND
    kt = kernel_agreement(bad, c.omega, B)
    assert kt["agrees"] is False and kt["max_error"] > kt["tolerance"]
