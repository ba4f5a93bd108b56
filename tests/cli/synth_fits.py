"""Known-truth datasets and fits for the CLI, plot and report tests.

The truth is a rational K(s) with the properties of Table 2 (zero at s = 0, relative degree 1,
stable; diagonal terms a sum of passive second-order sections b s / (s² + a1 s + a0), whose real
part b a1 ω² / |Q(jω)|² is ≥ 0), sampled into A(ω), B(ω) by (10): B = Re K, A = A∞ + Im K / ω.
The "fits" are the truth itself, so every figure and table has an exactly known content.
"""

from __future__ import annotations

import numpy as np

import cummins
from cummins.models import CouplingFit, RadiationFit
from cummins.realize import realize

DOFS = ("Heave", "Pitch")
AINF = np.array([[5.0e6, -2.0e6], [-2.0e6, 8.0e8]])
MASS = np.array([[1.0e7, 0.0], [0.0, 2.0e9]])
STIFF = np.array([[3.0e6, 0.0], [0.0, 4.0e8]])
# (b, a1, a0) of each second-order section, SI
SECTIONS = {
    ("Heave", "Heave"): [(2.0e6, 0.8, 0.5), (1.0e6, 1.5, 2.0)],
    ("Pitch", "Pitch"): [(3.0e8, 0.6, 0.4), (2.0e8, 1.2, 1.6)],
    ("Heave", "Pitch"): [(-4.0e6, 0.7, 0.45)],
}


def truth(key):
    """num, den (descending powers) of the true K̂ of coupling ``key``."""
    num = np.zeros(1)
    den = np.ones(1)
    for b, a1, a0 in SECTIONS[key]:
        q = np.array([1.0, a1, a0])
        num = np.polyadd(np.polymul(num, q), np.polymul(np.array([b, 0.0]), den))
        den = np.polymul(den, q)
    return np.trim_zeros(num, "f"), den


def kernel(key, omega):
    num, den = truth(key)
    s = 1j * np.asarray(omega)
    return np.polyval(num, s) / np.polyval(den, s)


OMEGA = np.linspace(0.05, 3.0, 60)
WILD = 25  # index of the data point spoiled as a wild point (and dropped by the "fit")


def hydro():
    n = len(DOFS)
    A = np.empty((OMEGA.size, n, n))
    B = np.empty((OMEGA.size, n, n))
    for a in range(n):
        for b in range(n):
            key = (DOFS[min(a, b)], DOFS[max(a, b)])
            K = kernel(key, OMEGA)
            B[:, a, b] = K.real
            A[:, a, b] = AINF[a, b] + K.imag / OMEGA
    B[WILD, 0, 0] *= 1.5  # a wild point in heave damping
    return cummins.build_hydro(
        OMEGA, A, B, DOFS, added_mass_inf=AINF, inertia_matrix=MASS,
        hydrostatic_stiffness=STIFF, rho=1025.0, source_format="arrays",
        source_file="synthetic",
    )


def _metrics(key, keep):
    """The section-6 metrics of the truth against the data it was sampled from, on the kept
    points (DESIGN.md definitions); ~1e-16 errors, since the data are the truth there."""
    a, b = DOFS.index(key[0]), DOFS.index(key[1])
    ds = hydro()
    w = OMEGA[keep]
    A = ds["added_mass"].values[keep, a, b]
    B = ds["radiation_damping"].values[keep, a, b]
    K = B + 1j * w * (A - AINF[a, b])
    Kh = kernel(key, w)
    Ah, Bh = AINF[a, b] + Kh.imag / w, Kh.real

    def r2(x, xh):
        return float(1 - np.sum((x - xh) ** 2) / np.sum((x - x.mean()) ** 2))

    return {"R2A": r2(A, Ah), "R2B": r2(B, Bh),
            "relerrK": float(np.linalg.norm(K - Kh) / np.linalg.norm(K)),
            "relerrA": float(np.linalg.norm(A - Ah) / np.linalg.norm(A)),
            "relerrB": float(np.linalg.norm(B - Bh) / np.linalg.norm(B))}


def coupling_fit(key):
    num, den = truth(key)
    A, B, C, D = realize(num, den)
    i, j = key
    a, b = DOFS.index(i), DOFS.index(j)
    keep = np.ones(OMEGA.size, bool)
    dropped = ()
    if key == ("Heave", "Heave"):
        keep[WILD] = False
        dropped = ((float(OMEGA[WILD]), "wild point: 50 % above its neighbours"),)
    n = den.size - 1
    return CouplingFit(
        influenced_dof=i, radiating_dof=j, order=n, num=num, den=den, A=A, B=B, C=C, D=D,
        stable=bool(np.all(np.roots(den).real < 0)), passive=True if i == j else None,
        metrics=_metrics(key, keep), band=(float(OMEGA[0]), float(OMEGA[-1])),
        omega=OMEGA[keep], dropped=dropped,
        order_selection={"order": list(range(2, n + 3)),
                         "relerrK": [0.3 / k**3 for k in range(2, n + 3)],
                         "R2A": [1 - 0.1 / k**3 for k in range(2, n + 3)],
                         "R2B": [1 - 0.2 / k**3 for k in range(2, n + 3)],
                         "accepted": [k >= n for k in range(2, n + 3)]},
        added_mass_inf=float(AINF[a, b]),
    )


def radiation_fit():
    couplings = {k: coupling_fit(k) for k in SECTIONS}
    return RadiationFit(
        couplings=couplings, dofs=DOFS, added_mass_inf=AINF, ainf_mode="data", symmetric=True,
        options={"order": "auto", "band": None, "max_order": 12},
        source={"file": "synthetic", "format": "arrays", "sha256": "0" * 64},
        version=cummins.__version__,
    )
