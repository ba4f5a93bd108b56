"""Minimal WAMIT .1/.3/.hst writer for the HydroDyn deck (test side; cummins reads WAMIT only).

Layouts (WAMIT v7 manual, as HydroDyn reads them), non-dimensional with ULEN = L = 1 m:
- ``.1``: ``PER I J Ā B̄`` with Ā = A/ρ, B̄ = B/(ρω); ``PER = −1`` is ω = 0 and ``PER = 0``
  is ω = ∞, both with Ā only.
- ``.3``: ``PER BETA I |X̄| phase Re(X̄) Im(X̄)``, X̄ = X/(ρg), BETA and phase in degrees.
- ``.hst``: ``I J C̄`` with C̄ = C/(ρg).
(With L = 1 the powers of L of the translation/rotation entries are all 1.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_wamit(ds, root: Path) -> dict[str, Path]:
    """Write ``root``.1/.3/.hst from a cummins hydro data set; returns {ext: path}."""
    rho, g = float(ds.attrs["rho"]), float(ds.attrs["g"])
    w = ds.omega.values
    n = ds.sizes["influenced_dof"]
    A = ds.added_mass.values
    B = ds.radiation_damping.values
    rows = []
    if "added_mass_zero" in ds:
        rows += [f"{-1.0: .6E} {i + 1:5d} {j + 1:5d} {ds.added_mass_zero.values[i, j] / rho: .6E}"
                 for i in range(n) for j in range(n)]
    rows += [f"{0.0: .6E} {i + 1:5d} {j + 1:5d} {ds.added_mass_inf.values[i, j] / rho: .6E}"
             for i in range(n) for j in range(n)]
    for k in np.argsort(-w):  # increasing period
        per = 2 * np.pi / w[k]
        rows += [f"{per: .6E} {i + 1:5d} {j + 1:5d} {A[k, i, j] / rho: .6E} "
                 f"{B[k, i, j] / (rho * w[k]): .6E}" for i in range(n) for j in range(n)]
    out = {"1": root.with_suffix(".1"), "3": root.with_suffix(".3"),
           "hst": root.with_suffix(".hst")}
    out["1"].write_text("\n".join(rows) + "\n")
    # excitation: only read by HydroDyn here (still water, ExctnMod = 0)
    X = ds.excitation_force.values / (rho * g)  # (omega, heading, dof)
    beta = np.degrees(ds.wave_direction.values)
    rows = []
    for k in np.argsort(-w):
        per = 2 * np.pi / w[k]
        for h, b in enumerate(beta):
            for i in range(n):
                x = X[k, h, i]
                rows.append(f"{per: .6E} {b: .6E} {i + 1:5d} {abs(x): .6E} "
                            f"{np.degrees(np.angle(x)): .6E} {x.real: .6E} {x.imag: .6E}")
    out["3"].write_text("\n".join(rows) + "\n")
    C = ds.hydrostatic_stiffness.values / (rho * g)
    out["hst"].write_text("\n".join(f"{i + 1:5d} {j + 1:5d} {C[i, j]: .6E}"
                                    for i in range(n) for j in range(n)) + "\n")
    return out
