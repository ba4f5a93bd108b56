"""Fits shared by the tests of the writers (``tests/io/test_hydrodyn.py``, ``test_bemio_write``,
``test_mss_abc``, ``test_outputs``) and of :mod:`cummins.interop` (``tests/test_interop.py``).

The exporters are tested on real fits (``cummins.fit_radiation`` on the semisub, the FPSO and
the Capytaine barge) and, where a layout needs a case the data do not have (several bodies,
non-rigid DOFs), on fits of known rational K̂(s) built here.
"""

from __future__ import annotations

import functools
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from cummins import fit_radiation, read_hydro
from cummins.errors import HydroDataWarning
from cummins.models import CouplingFit, RadiationFit, RadiationModel
from cummins.realize import radiation_model, realize


def known_coupling(i: str, j: str, modes: list[tuple[float, float, float]]) -> CouplingFit:
    """CouplingFit of K̂(s) = Σ r s / (s² + 2ζω₀ s + ω₀²) over ``modes`` = [(r, ω₀, ζ), ...].

    Each term is zero at s = 0 and has relative degree one, as the paper's K̂ must; with r > 0
    the real part r·2ζω₀ω²/|ω₀² − ω² + 2jζω₀ω|² is positive, so diagonal terms are passive.
    """
    num = np.zeros(1)
    den = np.ones(1)
    for r, w0, z in modes:
        d = np.array([1.0, 2 * z * w0, w0**2])
        num = np.polyadd(np.polymul(num, d), np.polymul([r, 0.0], den))
        den = np.polymul(den, d)
    num = np.trim_zeros(num, "f")
    A, B, C, D = realize(num, den)
    n = den.size - 1
    return CouplingFit(
        influenced_dof=i,
        radiating_dof=j,
        order=n,
        num=num,
        den=den,
        A=A,
        B=B,
        C=C,
        D=D,
        stable=True,
        passive=(True if i == j else None),
        metrics={},
        band=(0.05, 3.0),
        omega=np.linspace(0.05, 3.0, 10),
    )


def known_fit(
    dofs: list[str], pairs: list[tuple[str, str]], scale: np.ndarray, seed: int = 0
) -> RadiationFit:
    """RadiationFit of known K̂ for the upper-triangle ``pairs`` (symmetric), magnitudes ~ scale."""
    rng = np.random.default_rng(seed)
    couplings = {}
    for i, j in pairs:
        a, b = dofs.index(i), dofs.index(j)
        mag = np.sqrt(scale[a] * scale[b])
        sign = 1.0 if i == j else rng.choice([-1.0, 1.0])
        modes = [
            (sign * mag * rng.uniform(0.5, 1.5), rng.uniform(0.3, 0.8), rng.uniform(0.2, 0.6)),
            (mag * rng.uniform(0.1, 0.5), rng.uniform(1.0, 2.0), rng.uniform(0.3, 0.8)),
        ]
        couplings[(i, j)] = known_coupling(i, j, modes)
    ainf = np.diag(scale) * 2.0
    return RadiationFit(couplings=couplings, dofs=tuple(dofs), added_mass_inf=ainf, symmetric=True)


def assemble(fit: RadiationFit) -> RadiationModel:
    """The MIMO model of ``fit``, states grouped by radiating DOF.

    (cummins.realize.radiation_model)
    """
    return radiation_model(fit)


def transfer(fit: RadiationFit, omega: np.ndarray) -> np.ndarray:
    """K̂(jω) (n_ω, n, n) from each coupling's own SISO realisation (not the MIMO assembly)."""
    dofs = list(fit.dofs)
    K = np.zeros((omega.size, len(dofs), len(dofs)), dtype=complex)
    for a, i in enumerate(dofs):
        for b, j in enumerate(dofs):
            f = fit.get(i, j)
            if f is not None:
                K[:, a, b] = f.frequency_response(omega)
    return K


@functools.cache
def read_quietly(path: Path):
    """read_hydro, with the data-quality warnings of the shared data sets silenced (cached).

    They are facts of the data documented in their READMEs (barge: 2 % Sway-Roll damping
    asymmetry; FPSO: negative damping spikes above ~2.5 rad/s), not of the exporters.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        return read_hydro(path)


@functools.cache
def real_fit(path: Path, order: Any = "auto") -> RadiationFit:
    """cummins.fit_radiation of the data in ``path``, the per-coupling step (cached: several test
    modules share it)."""
    return fit_radiation(read_quietly(path), order=order, passivity="diagonal")
