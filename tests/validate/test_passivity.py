"""Exact SISO passivity test and enforcement (8.3.5, A.5).

Known truth: K̂(s) with a zero at s = 0 whose Re K̂(jω)·|den(jω)|² = x·R1(x), x = ω², is built
for a prescribed polynomial R1, so the violation bands (roots of R1) are known in closed form.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import polynomial as npoly

from cummins.errors import ModelError, PassivityWarning
from cummins.realize import realize
from cummins.validate.passivity import (
    enforce_siso_passivity,
    siso_passivity,
    siso_passivity_ss,
)

POLES = np.array([-0.1 + 0.5j, -0.1 - 0.5j, -0.3 + 1.2j, -0.3 - 1.2j])


def re_numerator(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Ascending coefficients in x = ω² of Re[num(jω)·conj(den(jω))]."""
    p = npoly.polymul(num[::-1], den[::-1] * (-1.0) ** np.arange(den.size))
    return p[0::2] * (-1.0) ** np.arange(p[0::2].size)


def model_with(R1: np.ndarray, den: np.ndarray) -> np.ndarray:
    """num (deg n−1, num(0) = 0) with Re-numerator x·R1(x); R1 ascending, deg n−2."""
    n = den.size - 1
    cols = []
    for k in range(n - 1):
        num = np.zeros(n)
        num[n - 2 - k] = 1.0  # s^(k+1)
        cols.append(np.pad(re_numerator(num, den), (0, n))[1:n])
    sol = np.linalg.solve(np.array(cols).T, R1)
    return np.concatenate([sol[::-1], [0.0]])


@pytest.fixture(params=[(1.0, 1.0), (1e7, 0.2), (3e10, 4.0)], ids=["unit", "SI-heave", "SI-roll"])
def scaled(request):
    """(gain, ω0): SI-like magnitudes and frequency scales."""
    return request.param


def _den(w0: float) -> np.ndarray:
    return np.real(np.poly(POLES * w0))


def test_known_violation_band(scaled):
    gain, w0 = scaled
    den = _den(w0)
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
    den = _den(w0)
    x0 = (0.6 * w0) ** 2
    R1 = gain * np.array([x0**2 + eps * w0**4, -2 * x0, 1.0]) / w0**2
    num = model_with(R1, den)
    r = siso_passivity(num, den)
    assert r.passive is passive
    if not passive:
        d = np.sqrt(-eps) * w0**2
        np.testing.assert_allclose(r.bands[0], (np.sqrt(x0 - d), np.sqrt(x0 + d)), rtol=1e-8)


def _third_order(c_sign: float, d_sign: float):
    """Order 3: Re-numerator x[(b0 a1 − b1 a0) + (b1 a2 − b0) x], so c, d set by b0, b1."""
    den = np.real(np.poly([-0.4, -0.2 + 0.8j, -0.2 - 0.8j]))
    a2, a1, a0 = den[1:]
    # choose α = b0 a1 − b1 a0 and β = b1 a2 − b0
    alpha, beta = c_sign * 0.3, d_sign * 0.5
    b1, b0 = np.linalg.solve([[-a0, a1], [a2, -1.0]], [alpha, beta])
    return np.array([b1, b0, 0.0]), den, alpha, beta


def test_low_frequency_band_starts_at_zero():
    num, den, alpha, beta = _third_order(-1.0, 1.0)
    r = siso_passivity(num, den)
    assert not r.passive
    assert r.bands[0][0] == 0.0
    assert r.bands[0][1] == pytest.approx(np.sqrt(-alpha / beta), rel=1e-10)
    # c = C A^-3 B is the ω² coefficient of Re K̂ at ω → 0: α / a0²
    assert r.low_coef == pytest.approx(alpha / den[-1] ** 2, rel=1e-10)


def test_high_frequency_band_ends_at_infinity():
    num, den, alpha, beta = _third_order(1.0, -1.0)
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


def test_enforcement_certified_with_small_cost():
    """Data slightly non-passive (min Re K = −0.2 % of the peak): the enforced model is certified,
    keeps K̂(0) = 0 and C·B > 0, and costs no more than the tangent model (a feasible point)."""
    den = _den(1.0)
    x0 = 0.36
    w = np.geomspace(0.05, 5.0, 80)
    Kdata = lambda num: np.polyval(num, 1j * w) / np.polyval(den, 1j * w)  # noqa: E731
    num_data = model_with(1e7 * np.array([x0**2 - 0.002, -2 * x0, 1.0]), den)
    K = Kdata(num_data)
    A, B, C, _ = realize(num_data, den)
    assert not siso_passivity_ss(A, B, C).passive
    Cn, info = enforce_siso_passivity(A, B, C, w, K)
    r = siso_passivity_ss(A, B, Cn)
    assert r.passive and info["passive"] and info["changed"]
    # zero at s = 0: |K̂(0)| tiny relative to the peak
    assert abs((Cn @ np.linalg.solve(A, B))[0, 0]) < 1e-12 * r.peak
    assert (Cn @ B)[0, 0] > 0
    num_tangent = model_with(1e7 * np.array([x0**2, -2 * x0, 1.0]), den)
    bound = np.linalg.norm(Kdata(num_tangent) - K) / np.linalg.norm(K)
    assert info["relerrK_before"] < 1e-12
    assert 0 < info["relerrK_after"] <= bound * (1 + 1e-3)


def _cone_optimum(num: np.ndarray, den: np.ndarray, w: np.ndarray, K: np.ndarray) -> float:
    """Best relerrK of an order-3 K̂ = (b1 s² + b0 s)/den with α ≥ 0, β ≥ 0 (closed form).

    For order 3 passivity is exactly α = b0 a1 − b1 a0 ≥ 0 and β = b1 a2 − b0 ≥ 0, a cone in
    (b1, b0): the optimum is the unconstrained LS point, or the LS point on one of the two edge
    rays, or 0.
    """
    a2, a1, a0 = den[1:]
    D = np.polyval(den, 1j * w)
    G = np.stack([(1j * w) ** 2 / D, 1j * w / D], axis=1)
    M = np.vstack([G.real, G.imag])
    y = np.concatenate([K.real, K.imag])
    cands = [np.zeros(2), np.linalg.lstsq(M, y, rcond=None)[0]]
    for ray in (np.array([a1, a0]), np.array([1.0, a2])):  # α = 0 and β = 0 edges
        t = max(0.0, float(M @ ray @ y) / float((M @ ray) @ (M @ ray)))
        cands.append(t * ray)
    best = np.inf
    for b in cands:
        if b[1] * a1 - b[0] * a0 >= -1e-14 and b[0] * a2 - b[1] >= -1e-14:
            best = min(best, np.linalg.norm(M @ b - y) / np.linalg.norm(y))
    return best


@pytest.mark.parametrize("which", ["low", "high"])
def test_enforcement_of_asymptotic_violations(which):
    """Bands (0, ω₁) and (ω₁, ∞) are removed, and the cost is the true constrained optimum."""
    num, den, *_ = _third_order(-1.0, 1.0) if which == "low" else _third_order(1.0, -1.0)
    w = np.geomspace(0.05, 5.0, 60)
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    A, B, C, _ = realize(num, den)
    Cn, info = enforce_siso_passivity(A, B, C, w, K)
    r = siso_passivity_ss(A, B, Cn)
    assert r.passive and r.low_coef > 0 and r.high_coef > 0
    # the margins (1e-7 of the peak) move the optimum by far less than 1e-4
    assert info["relerrK_after"] == pytest.approx(_cone_optimum(num, den, w, K), rel=1e-4)


def test_passive_model_is_left_alone():
    den = _den(1.0)
    num = model_with(np.array([0.36**2 + 0.01, -0.72, 1.0]), den)
    A, B, C, _ = realize(num, den)
    w = np.geomspace(0.05, 5.0, 40)
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    Cn, info = enforce_siso_passivity(A, B, C, w, K)
    assert not info["changed"] and info["iterations"] == 0
    np.testing.assert_array_equal(Cn, C)


def test_unstable_model_is_refused():
    with pytest.raises(ModelError, match="stable"):
        siso_passivity([1.0, 0.0], [1.0, -0.1, 1.0])


def test_infeasible_enforcement_warns():
    """Order 1 cannot have a zero at s = 0 and be non-zero: no passive model with these poles."""
    A = np.array([[-1.0]])
    B = np.array([[1.0]])
    C = np.array([[-1.0]])
    w = np.geomspace(0.1, 10, 20)
    K = (C @ np.linalg.solve(1j * w[:, None, None] - A, B))[:, 0, 0]
    with pytest.warns(PassivityWarning, match="no passive model exists"):
        Cn, info = enforce_siso_passivity(A, B, C, w, K)
    assert not info["passive"]


def test_least_distance_when_nnls_stops_at_its_iteration_limit(monkeypatch):
    # scipy 1.12-1.14's NNLS can raise "Maximum number of iterations reached" on a degenerate
    # programme (the hemisphere's heave under scipy 1.13 did); the fallback solves the same
    # least-distance programme and must give its optimum: checked against NNLS itself on
    # random feasible problems (the optimum is unique: a strictly convex cost)
    import scipy.optimize

    from cummins.validate.passivity import least_distance

    rng = np.random.default_rng(7)
    cases = []
    for _ in range(5):
        E = rng.normal(size=(12, 6))
        f = E @ rng.normal(size=6) - rng.random(12)  # feasible: that point satisfies E z >= f
        cases.append((E, f, least_distance(E, f)))

    def stops(*args, **kwargs):
        raise RuntimeError("Maximum number of iterations reached.")

    monkeypatch.setattr(scipy.optimize, "nnls", stops)
    for E, f, z_nnls in cases:
        z = least_distance(E, f)
        assert z is not None and np.all(E @ z >= f - 1e-9 * np.abs(f).max())
        assert np.linalg.norm(z - z_nnls) <= 1e-8 * max(np.linalg.norm(z_nnls), 1.0)
