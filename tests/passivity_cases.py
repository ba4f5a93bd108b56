"""Known-truth passivity cases shared by the tests of the exact tests (``tests/validate``) and
of the enforcement (``tests/identify``).

One coupling: K̂(s) with a zero at s = 0 whose Re K̂(jω)·|den(jω)|² = x·R1(x), x = ω², is built
for a prescribed polynomial R1 (:func:`model_with`), so the violation bands (roots of R1) are
known in closed form.

Two DOFs: couplings with one common denominator, whose Re-numerators are x·p_ij(x), so that
Φ(jω) = 2x/|den|² [p_ij(x)] and the violation band is where the 2×2 polynomial matrix [p_ij]
is indefinite — found from the roots of a polynomial, independently of the pencil used by
check_passivity (:func:`two_dof_fit`; ``two_dof_fit(P1, P1, Q)`` violates on 0.3 < ω < 0.9).
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import polynomial as npoly

from cummins.models import CouplingFit, RadiationFit
from cummins.realize import realize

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


def den_at(w0: float) -> np.ndarray:
    return np.real(np.poly(POLES * w0))


def third_order(c_sign: float, d_sign: float):
    """Order 3: Re-numerator x[(b0 a1 − b1 a0) + (b1 a2 − b0) x], so c, d set by b0, b1."""
    den = np.real(np.poly([-0.4, -0.2 + 0.8j, -0.2 - 0.8j]))
    a2, a1, a0 = den[1:]
    # choose α = b0 a1 − b1 a0 and β = b1 a2 − b0
    alpha, beta = c_sign * 0.3, d_sign * 0.5
    b1, b0 = np.linalg.solve([[-a0, a1], [a2, -1.0]], [alpha, beta])
    return np.array([b1, b0, 0.0]), den, alpha, beta


DOFS = ("Surge", "Pitch")


GAIN = {"Surge": 1e6, "Pitch": 1e10}  # SI-like magnitudes: kg/s against kg m²/s


def coupling(i: str, j: str, num: np.ndarray, den: np.ndarray) -> CouplingFit:
    A, B, C, D = realize(num, den)
    w = np.geomspace(0.05, 5.0, 60)
    return CouplingFit(
        influenced_dof=i, radiating_dof=j, order=den.size - 1, num=num, den=den,
        A=A, B=B, C=C, D=D, stable=True, passive=None, metrics={}, band=(0.05, 5.0), omega=w,
    )


def two_dof_fit(p1, p2, q, *, den=None) -> RadiationFit:
    """Symmetric 2-DOF fit with Re-numerators x·g_i p1, x·g_j p2 and x·√(g_i g_j) q."""
    den = np.real(np.poly(POLES)) if den is None else den
    g1, g2 = GAIN["Surge"], GAIN["Pitch"]
    cf = {
        ("Surge", "Surge"): coupling("Surge", "Surge", model_with(g1 * np.asarray(p1), den), den),
        ("Pitch", "Pitch"): coupling("Pitch", "Pitch", model_with(g2 * np.asarray(p2), den), den),
        ("Surge", "Pitch"): coupling(
            "Surge", "Pitch", model_with(np.sqrt(g1 * g2) * np.asarray(q), den), den
        ),
    }
    return RadiationFit(couplings=cf, dofs=DOFS, added_mass_inf=np.zeros((2, 2)), symmetric=True)


P1 = np.array([0.2, 0.5, 1.0])  # ascending in x; positive for x >= 0: passive diagonal


X1, X2 = 0.3**2, 0.9**2


KAPPA = 0.5


# q = p − κ (x − x1)(x − x2): p − q < 0 exactly on (x1, x2), p + q > 0 for x > 0
Q = P1 - KAPPA * np.array([X1 * X2, -(X1 + X2), 1.0])


def dense_min_eig(model, w):
    H = model.frequency_response(w)
    return np.linalg.eigvalsh(H + np.conj(np.swapaxes(H, 1, 2)))[:, 0]
