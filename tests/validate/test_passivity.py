"""Exact SISO passivity test (8.3.5, A.5).

Known truth: K̂(s) with a zero at s = 0 whose Re K̂(jω)·|den(jω)|² = x·R1(x), x = ω², is built
for a prescribed polynomial R1 (``passivity_cases.model_with``), so the violation bands (roots
of R1) are known in closed form. The enforcement is tested in tests/identify/test_enforce_siso.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from passivity_cases import (
    den_at,
    model_with,
    third_order,
)

from cummins.errors import ModelError
from cummins.realize import realize
from cummins.validate.passivity import (
    siso_passivity,
)


@pytest.fixture(params=[(1.0, 1.0), (1e7, 0.2), (3e10, 4.0)], ids=["unit", "SI-heave", "SI-roll"])
def scaled(request):
    """(gain, ω0): SI-like magnitudes and frequency scales."""
    return request.param


def test_known_violation_band(scaled):
    gain, w0 = scaled
    den = den_at(w0)
    lo, hi = 0.3 * w0, 0.9 * w0
    x1, x2 = lo**2, hi**2
    num = model_with(gain * w0**6 * np.array([x1 * x2, -(x1 + x2), 1.0]) / w0**4, den)
    r = siso_passivity(num, den)
    assert not r.passive
    assert len(r.bands) == 1
    # band edges are the roots of R1: exact up to the eigenvalue solver's accuracy
    np.testing.assert_allclose(r.bands[0], (lo, hi), rtol=1e-8)
    # depth: compare with a dense evaluation of Re K̂ inside the band
    wg = np.linspace(lo, hi, 20001)
    re = np.real(np.polyval(num, 1j * wg) / np.polyval(den, 1j * wg))
    assert r.min_value == pytest.approx(re.min(), rel=1e-6)
    assert lo < r.min_omega < hi
    assert r.low_coef > 0 and r.high_coef > 0


@pytest.mark.parametrize(
    "eps, passive",
    [(0.0, True), (1e-6, True), (-1e-6, False)],
    ids=["tangent", "inside", "just-past"],
)
def test_boundary_tangency(scaled, eps, passive):
    """R1 = (x − x0)² + ε: passive at ε = 0 (Re K̂ touches 0 at ω = √x0), not passive just past."""
    gain, w0 = scaled
    den = den_at(w0)
    x0 = (0.6 * w0) ** 2
    R1 = gain * np.array([x0**2 + eps * w0**4, -2 * x0, 1.0]) / w0**2
    num = model_with(R1, den)
    r = siso_passivity(num, den)
    assert r.passive is passive
    if not passive:
        d = np.sqrt(-eps) * w0**2
        np.testing.assert_allclose(r.bands[0], (np.sqrt(x0 - d), np.sqrt(x0 + d)), rtol=1e-8)


def test_low_frequency_band_starts_at_zero():
    num, den, alpha, beta = third_order(-1.0, 1.0)
    r = siso_passivity(num, den)
    assert not r.passive
    assert r.bands[0][0] == 0.0
    assert r.bands[0][1] == pytest.approx(np.sqrt(-alpha / beta), rel=1e-10)
    # c = C A^-3 B is the ω² coefficient of Re K̂ at ω → 0: α / a0²
    assert r.low_coef == pytest.approx(alpha / den[-1] ** 2, rel=1e-10)


def test_high_frequency_band_ends_at_infinity():
    num, den, alpha, beta = third_order(1.0, -1.0)
    r = siso_passivity(num, den)
    assert not r.passive
    assert np.isinf(r.bands[-1][1])
    assert r.bands[-1][0] == pytest.approx(np.sqrt(-alpha / beta), rel=1e-10)
    assert r.high_coef == pytest.approx(beta, rel=1e-10)


def test_zero_low_coefficient_is_boundary():
    """c = 0 exactly: Re K̂ = β ω⁴/|den|² ≥ 0 — passive; c slightly negative — not passive."""
    den = np.real(np.poly([-0.4, -0.2 + 0.8j, -0.2 - 0.8j]))
    a2, a1, a0 = den[1:]
    b1 = 1.0
    num0 = np.array([b1, b1 * a0 / a1, 0.0])  # α = 0
    assert siso_passivity(num0, den).passive
    num1 = np.array([b1, b1 * a0 / a1 * (1 - 1e-6), 0.0])
    r = siso_passivity(num1, den)
    assert not r.passive and r.bands[0][0] == 0.0


def _random_model(rng: np.random.Generator, n: int, w0: float, gain: float):
    """Stable order-n K̂ with a zero at s = 0 as a modal realisation with SI-like scales."""
    k = n // 2
    wn = w0 * np.geomspace(0.2, 8.0, k) * rng.uniform(0.9, 1.1, k)
    zeta = rng.uniform(0.05, 0.6, k)
    p = -zeta * wn + 1j * wn * np.sqrt(1 - zeta**2)
    den = np.real(np.poly(np.concatenate([p, p.conj()])))
    num = rng.normal(size=n) * gain
    num[-1] = 0.0
    # scale num's coefficients to the frequency scale so every term matters
    num[:-1] *= w0 ** np.arange(1, n)
    return num, den


@pytest.mark.parametrize("seed", range(6))
def test_high_order_agrees_with_dense_grid(seed):
    """Orders 12–20 with SI magnitudes: the exact bands agree with a dense scan of Re K̂."""
    rng = np.random.default_rng(seed)
    n = int(rng.choice([12, 16, 20]))
    num, den = _random_model(rng, n, w0=rng.uniform(0.3, 3.0), gain=10 ** rng.uniform(4, 9))
    r = siso_passivity(num, den)
    A, B, C, _ = realize(num, den)
    wg = np.geomspace(1e-4, 1e3, 8001)
    re = np.real((C @ np.linalg.solve(1j * wg[:, None, None] * np.eye(n) - A, B))[:, 0, 0])
    tol = 1e-9 * r.peak
    inband = np.zeros(wg.size, dtype=bool)
    for lo, hi in r.bands:
        inband |= (wg > lo) & (wg < hi)
    # every clearly negative grid point lies in a reported band, every band is negative
    assert not np.any((re < -tol) & ~inband)
    assert np.all(re[inband] < tol)
    assert r.passive == (not np.any(re < -tol))


def test_unstable_model_is_refused():
    with pytest.raises(ModelError, match="stable"):
        siso_passivity([1.0, 0.0], [1.0, -0.1, 1.0])
