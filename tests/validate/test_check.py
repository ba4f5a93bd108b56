"""cummins.validate.check_model on its own, on known-truth models (tests/cli/synth_fits.py).

The synthetic "fit" is the exact rational K̂ the data were sampled from (Table 2 properties by
construction), so it must pass; each other case adds one known defect to it: a resonance
between two data frequencies, a non-passive second-order section, a constant term in the
numerator (K̂(0) != 0). The CLI tests (tests/cli) check what ``cummins check`` prints of it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from cli import synth_fits as S

from cummins.realize import realize
from cummins.validate import check_model
from cummins.validate.check import CouplingCheck, ModelCheck, Requirements

HH = ("Heave", "Heave")


def _with_heave(fit, num, den, *, metrics=None):
    """``fit`` with its heave-heave coupling replaced by num/den (realised here)."""
    c = fit.couplings[HH]
    A, B, C, D = realize(num, den)
    new = dataclasses.replace(c, order=den.size - 1, num=num, den=den, A=A, B=B, C=C, D=D,
                              metrics=dict(metrics if metrics is not None else c.metrics))
    return dataclasses.replace(fit, couplings={**fit.couplings, HH: new})


def _add_section(b, a1, a0):
    """The truth's heave-heave num/den plus the section b s / (s² + a1 s + a0)."""
    num, den = S.truth(HH)
    q = np.array([1.0, a1, a0])
    return (np.trim_zeros(np.polyadd(np.polymul(num, q), np.polymul([b, 0.0], den)), "f"),
            np.polymul(den, q))


def _relerr_on_fitted_grid(c, hydro):
    # relerrK of (28) computed here from the arrays, independently of check_model
    w = S.OMEGA
    keep = np.isin(w, c.omega)
    a = hydro["added_mass"].values[keep, 0, 0]
    b = hydro["radiation_damping"].values[keep, 0, 0]
    K = b + 1j * w[keep] * (a - S.AINF[0, 0])
    Kh = np.polyval(c.num, 1j * w[keep]) / np.polyval(c.den, 1j * w[keep])
    return float(np.linalg.norm(K - Kh) / np.linalg.norm(K))


def test_the_truth_passes():
    fit, hydro = S.radiation_fit(), S.hydro()
    res = check_model(fit, hydro)
    assert isinstance(res, ModelCheck) and res.ok and res.failures == ()
    assert [c.coupling for c in res.couplings] == [HH, ("Heave", "Pitch"), ("Pitch", "Pitch")]
    assert all(isinstance(c, CouplingCheck) and c.stable and c.ok for c in res.couplings)
    # the diagonal sections b s/(s² + a1 s + a0) with b, a1 > 0 are passive: decided exactly
    diag = {c.coupling: c for c in res.couplings if c.coupling[0] == c.coupling[1]}
    assert all(c.passive is True and c.passivity_test == "exact test" for c in diag.values())
    off = next(c for c in res.couplings if c.coupling == ("Heave", "Pitch"))
    assert off.passive is None and off.passivity_test == "not required"
    # the data are the truth on the fitted points: relerrK is roundoff (1e-16 in synth_fits)
    assert all(c.relerr_data is not None and c.relerr_data < 1e-12 for c in res.couplings)
    # the data sample the smooth truth every 0.05 rad/s, so the peak between points is
    # within the 1.1 guard (and at least the largest sample)
    assert all(1.0 <= c.peak_ratio <= 1.1 for c in res.couplings)
    assert res.data_checked and res.mimo is not None and res.mimo["checked"]
    assert res.requirements == Requirements()


def test_without_data_only_the_model_is_judged():
    res = check_model(S.radiation_fit(), mimo=False)
    assert res.ok and not res.data_checked and res.mimo is None and res.mimo_passive is None
    assert all(c.relerr_data is None and c.peak_ratio is None for c in res.couplings)


def test_a_resonance_between_two_data_points_is_found():
    fit, hydro = S.radiation_fit(), S.hydro()
    # a passive (b, a1 > 0), stable spike at ω0 midway between two grid frequencies, of
    # height b/a1 = 5e6 (twice max|K| of heave), half-power width a1 = 2.5e-4 rad/s
    k = 20
    w0 = 0.5 * (S.OMEGA[k] + S.OMEGA[k + 1])
    b, a1 = 1250.0, 2.5e-4
    num, den = _add_section(b, a1, w0**2)
    spiky = _with_heave(fit, num, den)
    c = spiky.couplings[HH]
    # the stored relerrK is that of the spiky model on the data, so only the peak may fail
    spiky = _with_heave(fit, num, den, metrics={**c.metrics,
                                                "relerrK": _relerr_on_fitted_grid(c, hydro)})
    res = check_model(spiky, hydro)
    hh = res.couplings[0]
    assert hh.stable and hh.passive is True
    # on the grid the spike is a 1 % change (b/(ω - ω0) ≈ 1250/0.025 against |K| ~ 2e6) ...
    assert hh.relerr_data < 0.02
    # ... near ω0 the section b s/(s² + a1 s + ω0²) traces a circle through 0 and b/a1 (centre
    # r = b/(2 a1), radius r) while the smooth part stays at K_truth(jω0) to < 1e-3 over the
    # spike's width, so the peak is |K_truth(jω0) + r| + r
    Kd = np.abs(S.kernel(HH, c.omega)).max()
    r = b / (2 * a1)
    want = (abs(S.kernel(HH, w0) + r) + r) / Kd
    assert hh.peak_ratio == pytest.approx(want, rel=1e-3)
    assert want > 2.0
    assert hh.failed == (f"max|K̂| = {hh.peak_ratio:.3g} × max|K data| > 1.1",)
    assert not res.ok and res.failures == (f"Heave–Heave: {hh.failed[0]}",)
    # the requirement is the caller's: a looser guard lets it pass
    assert check_model(spiky, hydro, max_peak_ratio=want * 1.01, mimo=False).ok


def test_a_non_passive_diagonal_fails_and_so_does_the_mimo_model():
    fit = S.radiation_fit()
    # b < 0: Re of the section is b a1 ω²/|Q(jω)|² < 0 for every ω; at ω = 2 rad/s it is
    # -5e6, against +8.9e5 of the truth's two sections there: Re K̂(2j) < 0
    num, den = _add_section(-1.0e6, 0.2, 4.0)
    bad = _with_heave(fit, num, den)
    assert np.real(np.polyval(num, 2j) / np.polyval(den, 2j)) < 0
    res = check_model(bad)
    hh = res.couplings[0]
    assert hh.stable and hh.passive is False and hh.passivity_test == "exact test"
    assert hh.failed == ("not passive",)
    # a MIMO K̂ + K̂ᴴ ⪰ 0 needs every diagonal entry Re K̂_ii ≥ 0, so the MIMO test must fail
    assert res.mimo_passive is False
    assert res.failures == ("Heave–Heave: not passive",)
    strict = check_model(bad, require_mimo=True)
    assert strict.failures == ("Heave–Heave: not passive", "MIMO model: not passive")
    # passivity not required: the same model passes
    assert check_model(bad, passive=False).ok


def test_passivity_is_decided_on_the_realisation_every_export_uses():
    # A coupling's num/den is a record of the model; its realisation (A, B, C) is what the MIMO
    # assembly, the simulation and the exports use, and at high orders the polynomial form is
    # the worse-conditioned of the two (a real order-34 fit: num/den 3e-4 of the peak off,
    # dipping below zero where A, B, C stays positive). Here the stored num/den is made
    # non-passive (the section above) while A, B, C stay those of the passive truth: the
    # verdict is the realisation's; and the other way round.
    fit = S.radiation_fit()
    good = fit.couplings[HH]
    num, den = _add_section(-1.0e6, 0.2, 4.0)
    Ab, Bb, Cb, Db = realize(num, den)
    paper_only = dataclasses.replace(
        fit, couplings={**fit.couplings, HH: dataclasses.replace(
            good, order=den.size - 1, num=num, den=den, A=scipy_block(good.A),
            B=np.vstack([good.B, np.zeros((2, 1))]), C=np.hstack([good.C, np.zeros((1, 2))]))})
    assert check_model(paper_only).couplings[0].passive is True
    realised_bad = dataclasses.replace(
        fit, couplings={**fit.couplings, HH: dataclasses.replace(
            good, order=den.size - 1, num=np.r_[0.0, 0.0, good.num], den=den, A=Ab, B=Bb,
            C=Cb)})
    assert check_model(realised_bad).couplings[0].passive is False


def scipy_block(A):
    """A with two decoupled stable states appended (zero input and output): the same K̂."""
    import scipy.linalg

    return scipy.linalg.block_diag(A, [[0.0, 1.0], [-4.0, -0.2]])


def test_a_constant_term_breaks_table_2():
    fit = S.radiation_fit()
    num, den = S.truth(HH)
    bad = _with_heave(fit, num + np.array([0.0] * (num.size - 1) + [1.0e3]), den)
    res = check_model(bad, mimo=False)
    assert res.couplings[0].failed[0] == "K̂(0) != 0 (no zero at s = 0)"


def test_thresholds_are_checked():
    fit = S.radiation_fit()
    res = check_model(fit, mimo=False, min_r2=1.0, max_relerr=1e-30)
    # the truth's R² are 1 - O(1e-16) and relerrK O(1e-16): both thresholds are missed
    assert all("relerrK > 1e-30" in c.failed for c in res.couplings)
    with pytest.raises(ValueError, match="min_r2"):
        check_model(fit, min_r2=1.5)
    with pytest.raises(ValueError, match="max_peak_ratio"):
        check_model(fit, max_peak_ratio=0.0)
