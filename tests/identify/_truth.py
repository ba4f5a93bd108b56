"""Known-truth fluid-memory transfer functions with the properties of Table 2."""

from __future__ import annotations

import numpy as np

from cummins.hydro import build_hydro


def truth(n: int) -> tuple[np.ndarray, np.ndarray]:
    """num, den of a passive K(s) of order n: zero at 0, relative degree 1, stable.

    A sum of terms a s/(s² + 2ζω₀ s + ω₀²) (each positive real), well separated in ω₀ so that
    no lower order can stand in for it; odd orders add a s (s+z)/((s+p)(s+q)(s+r)) (checked
    passive in the tests).
    """
    npair = n // 2 if n % 2 == 0 else (n - 3) // 2
    w0 = np.geomspace(0.3 if n % 2 == 0 else 1.2, 2.4 if n % 2 == 0 else 3.2, max(npair, 1))[:npair]
    if n % 2 and npair == 1:
        w0 = np.array([1.6])
    zeta = np.linspace(0.25, 0.12, max(npair, 1))[:npair]
    gain = np.linspace(1.0, 0.6, max(npair, 1))[:npair] * 1e6
    num = np.zeros(1)
    den = np.ones(1)
    terms = [
        (a * np.array([1.0, 0.0]), np.array([1.0, 2 * z * w, w * w]))
        for a, z, w in zip(gain, zeta, w0, strict=True)
    ]
    if n % 2:
        terms.append((np.array([1.5e6, 1.5e6 * 0.3, 0.0]), np.real(np.poly([-0.1, -0.8, -3.0]))))
    for tn, td in terms:
        num = np.polyadd(np.polymul(num, td), np.polymul(tn, den))
        den = np.polymul(den, td)
    num = np.concatenate([np.zeros(n - num.size), num]) if num.size < n else num[-n:]
    return num, den


def dataset(num: np.ndarray, den: np.ndarray, omega: np.ndarray, *, noise: float = 0.0,
            seed: int = 0, ainf: float = 2.0e5):
    """A 1-DOF hydro dataset whose K(jω) is num/den (plus complex noise of relative size)."""
    s = 1j * omega
    K = np.polyval(num, s) / np.polyval(den, s)
    if noise:
        rng = np.random.default_rng(seed)
        K = K + noise * np.abs(K) * (
            rng.standard_normal(K.size) + 1j * rng.standard_normal(K.size)
        ) / np.sqrt(2)
    B = K.real
    A = ainf + K.imag / omega
    return build_hydro(omega, A[:, None, None], B[:, None, None], ["Heave"],
                       added_mass_inf=np.array([[ainf]]), validate=True), K
