"""Passivity enforcement of one coupling with its poles kept (8.3.5, beyond the paper).

Known truth: the constructions of ``passivity_cases`` (violation bands known in closed form),
and for order 3 the constrained optimum in closed form; every result is certified by the exact
test (tests/validate/test_passivity.py tests the test).
"""

from __future__ import annotations

import numpy as np
import pytest
from passivity_cases import (
    den_at,
    model_with,
    third_order,
)

from cummins.errors import PassivityWarning
from cummins.identify.enforce_siso import enforce_siso_passivity
from cummins.realize import realize
from cummins.validate.passivity import (
    siso_passivity_ss,
)


def test_enforcement_certified_with_small_cost():
    """Data slightly non-passive (min Re K = −0.2 % of the peak): the enforced model is certified,
    keeps K̂(0) = 0 and C·B > 0, and costs no more than the tangent model (a feasible point)."""
    den = den_at(1.0)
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
    num, den, *_ = third_order(-1.0, 1.0) if which == "low" else third_order(1.0, -1.0)
    w = np.geomspace(0.05, 5.0, 60)
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    A, B, C, _ = realize(num, den)
    Cn, info = enforce_siso_passivity(A, B, C, w, K)
    r = siso_passivity_ss(A, B, Cn)
    assert r.passive and r.low_coef > 0 and r.high_coef > 0
    # the margins (1e-7 of the peak) move the optimum by far less than 1e-4
    assert info["relerrK_after"] == pytest.approx(_cone_optimum(num, den, w, K), rel=1e-4)


def test_passive_model_is_left_alone():
    den = den_at(1.0)
    num = model_with(np.array([0.36**2 + 0.01, -0.72, 1.0]), den)
    A, B, C, _ = realize(num, den)
    w = np.geomspace(0.05, 5.0, 40)
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    Cn, info = enforce_siso_passivity(A, B, C, w, K)
    assert not info["changed"] and info["iterations"] == 0
    np.testing.assert_array_equal(Cn, C)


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

    from cummins.identify.enforce_siso import least_distance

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
