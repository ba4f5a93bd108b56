"""Known truth (STYLE.md): rational K(s) with the Table 2 properties must be recovered."""

from __future__ import annotations

import numpy as np
import pytest

from cummins import fit_radiation
from cummins.identify.core import fit_rational, refit_numerator, stabilize

from ._truth import dataset, truth

ORDERS = range(2, 9)


def _match(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Indices j so that b[j] is the element nearest each a[i] (one-to-one)."""
    left = list(range(b.size))
    out = []
    for x in a:
        j = min(left, key=lambda m: abs(b[m] - x))
        left.remove(j)
        out.append(j)
    return np.array(out)


@pytest.mark.parametrize("n", ORDERS)
def test_truth_has_table2_properties(n):
    num, den = truth(n)
    assert den.size == n + 1 and num.size == n and num[-1] == 0.0 and num[0] != 0.0
    assert np.all(np.roots(den).real < 0)
    w = np.logspace(-4, 3, 4000)
    assert np.all(np.real(np.polyval(num, 1j * w) / np.polyval(den, 1j * w)) >= 0)


@pytest.mark.parametrize("n", ORDERS)
@pytest.mark.parametrize("npts", [30, 80])
def test_rational_fit_recovers_poles_and_residues(n, npts):
    num, den = truth(n)
    w = np.linspace(0.05, 4.0, npts)
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    f = fit_rational(w, K, n)
    p_true = np.roots(den)
    r_true = np.polyval(num, p_true) / np.polyval(np.polyder(den), p_true)
    j = _match(p_true, f.poles)
    # 1e-8 relative (issue 3): noiseless data determine the model exactly
    assert np.max(np.abs(f.poles[j] - p_true)) <= 1e-8 * np.abs(p_true).max()
    assert np.max(np.abs(f.residues[j] - r_true)) <= 1e-8 * np.abs(r_true).max()
    assert f.num[-1] == 0.0 and f.den[0] == 1.0 and f.num.size == n
    assert f.cost < 1e-9


@pytest.mark.parametrize("n", ORDERS)
def test_fit_radiation_chooses_true_order(n):
    num, den = truth(n)
    ds, _ = dataset(num, den, np.linspace(0.05, 4.0, 60))
    fit = fit_radiation(ds, passivity="diagonal")
    c = fit.couplings[("Heave", "Heave")]
    assert c.order == n
    assert c.stable and c.passive
    assert c.metrics["relerrK"] < 1e-8
    assert c.order_selection["order"] == list(range(2, n + 1))  # every order judged, none skipped
    assert c.order_selection["accepted"][-1] and not any(c.order_selection["accepted"][:-1])


@pytest.mark.parametrize("n", ORDERS)
def test_noisy_truth_order_and_error_within_noise(n):
    num, den = truth(n)
    w = np.linspace(0.05, 4.0, 80)
    noise = 0.01  # 1 % complex noise on each K(jω_l)
    ds, Knoisy = dataset(num, den, w, noise=noise, seed=n)
    # The tolerance is the user's knowledge of the noise: its RMS level plus 20 % (the RMS of
    # 80 complex noise samples varies by ~8 %; an order too low adds >= 1.1 % of misfit, below).
    fit = fit_radiation(ds, passivity="diagonal", tolerance=1.2 * noise)
    c = fit.couplings[("Heave", "Heave")]
    assert c.order == n
    assert c.stable and c.passive
    K_true = np.polyval(num, 1j * c.omega) / np.polyval(den, 1j * c.omega)
    Khat = c.frequency_response(c.omega)
    # error against the truth below the noise level (least squares averages the noise out)
    assert np.linalg.norm(Khat - K_true) / np.linalg.norm(K_true) < noise
    # error against the data is the noise itself, not more
    assert c.metrics["relerrK"] < 1.5 * noise


def test_reflect_then_refit_beats_reflect_only():
    # 8.3.4: an unstable pole reflected with the old numerator vs re-fitted numerator
    num, den = truth(6)
    w = np.linspace(0.05, 4.0, 60)
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    p = np.roots(den)
    k = int(np.argmax(p.imag))
    p_bad = p.copy()
    p_bad[k] = -np.conj(p[k])
    p_bad[np.argmin(np.abs(p - np.conj(p[k])))] = -p[k]
    den_bad = np.real(np.poly(p_bad))  # unstable pair
    num_bad = refit_numerator(w, K, den_bad)
    num2, den2, changed = stabilize(w, K, num_bad, den_bad)
    assert changed and np.all(np.roots(den2).real < 0)
    err_refit = np.linalg.norm(np.polyval(num2, 1j * w) / np.polyval(den2, 1j * w) - K)
    err_keep = np.linalg.norm(np.polyval(num_bad, 1j * w) / np.polyval(den2, 1j * w) - K)
    assert err_refit < 1e-6 * np.linalg.norm(K) < err_keep
    assert num2[-1] == 0.0


def test_refit_numerator_exact_for_true_denominator():
    num, den = truth(5)
    w = np.linspace(0.05, 4.0, 40)
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    got = refit_numerator(w, K, den)
    assert np.allclose(got, num, rtol=1e-9, atol=1e-9 * np.abs(num).max())
    assert got[-1] == 0.0


def test_causality_check_finds_an_anti_causal_part():
    """Known truth: a stable order-4 K plus an antistable section a·s/((s − p)(s − p̄))
    (p = 0.3 + 2j, 5 % of max|K|). No stable model can fit it (the two parts are L²-orthogonal
    on the axis); the free-pole fit of order 6 recovers p, so the check calls the data not
    causal. The clean K is called consistent."""
    from cummins.identify.order import causality_check

    num, den = truth(4)
    w = np.linspace(0.05, 4.0, 80)
    s = 1j * w
    K = np.polyval(num, s) / np.polyval(den, s)
    p = 0.3 + 2.0j
    # antistable section a s / ((s − p)(s − p̄)): zero at 0, relative degree 1, as a K̂ term
    sec = s / ((s - p) * (s - np.conj(p)))
    Kb = K + 0.05 * np.abs(K).max() / np.abs(sec).max() * sec
    stable = fit_rational(w, Kb, 6, stable=True, start="both")
    res = causality_check(w, Kb, 6, stable.cost)
    assert res["consistent"] is False
    found = np.array([complex(a, b) for a, b in res["unstable_poles"]])
    assert found.size and np.min(np.abs(found - p)) < 1e-6 * abs(p)
    assert res["cost_free_poles"] < 1e-8 < 0.01 < res["cost_stable"]
    clean = causality_check(w, K, 6, fit_rational(w, K, 6, start="both").cost)
    assert clean["consistent"] is True and clean["unstable_poles"] == []
