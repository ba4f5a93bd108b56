"""Irregular frequencies found from the damping matrix (prepare.irregular_frequencies): a
frequency where every diagonal damping is physical but the matrix of a coupled group is not
positive semidefinite is dropped, for that group's couplings only."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from cummins import fit_radiation
from cummins.hydro import build_hydro
from cummins.identify.prepare import irregular_frequencies

from ._truth import truth

W = np.linspace(0.1, 3.0, 59)
DOFS = ["Surge", "Heave", "Pitch", "Sway"]


def _four_dof(bad_index: int | None, excess: float):
    """Surge–Pitch coupled (B_sp = ρ sqrt(B_ss B_pp), ρ = 0.8), Heave and Sway alone; at
    ``bad_index`` the surge–pitch damping is raised to ``excess`` × sqrt(B_ss B_pp), so the
    2x2 block's smallest eigenvalue there is 1 − excess (of the scaled damping) while both
    diagonals stay positive."""
    num, den = truth(6)
    s = 1j * W
    k = np.polyval(num, s) / np.polyval(den, s)
    scale = np.array([1.0, 2.0, 50.0, 0.5])
    n = len(DOFS)
    A = np.zeros((W.size, n, n))
    B = np.zeros((W.size, n, n))
    ainf = np.diag(2e5 * scale)
    for q in range(n):
        B[:, q, q] = k.real * scale[q]
        A[:, q, q] = ainf[q, q] + k.imag / W * scale[q]
    c = 0.8 * np.sqrt(scale[0] * scale[2])
    B[:, 0, 2] = B[:, 2, 0] = c * k.real
    A[:, 0, 2] = A[:, 2, 0] = c * k.imag / W
    ainf[0, 2] = ainf[2, 0] = 0.0
    if bad_index is not None:
        B[bad_index, 0, 2] = B[bad_index, 2, 0] = excess * np.sqrt(
            B[bad_index, 0, 0] * B[bad_index, 2, 2]
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the data check reports the non-PSD point too
        return build_hydro(W, A, B, DOFS, added_mass_inf=ainf, validate=True)


def test_non_psd_point_flagged_for_its_group_only():
    m = 15  # B there is 42 % of its peak: λ_min = −0.2 × 0.42 of the scale
    ds = _four_dof(m, excess=1.2)
    cut, flagged = irregular_frequencies(ds)
    assert cut is None  # one isolated point: no sequence, nothing above it dropped
    assert [round(w, 9) for w, _ in flagged] == [round(W[m], 9)]
    why = flagged[0][1]
    assert "Surge–Pitch not positive semidefinite" in why and "irregular frequency" in why
    # the block there is (B(ω_m)/max B) [[1, 1.2], [1.2, 1]]: smallest eigenvalue −0.2 of that
    lam = -0.2 * ds.radiation_damping.values[m, 0, 0] / ds.radiation_damping.values[:, 0, 0].max()
    assert f"{lam:.1%}" in why and "mostly" in why
    assert irregular_frequencies(ds, coupling=("Heave", "Heave"))[1] == []
    assert irregular_frequencies(ds, coupling=("Surge", "Pitch"))[1] == flagged


@pytest.mark.parametrize("excess, dropped", [(1.0, False), (1.2, True)])
def test_fit_drops_the_point_in_the_group_not_elsewhere(excess, dropped):
    m = 15  # B there is 42 % of its peak: λ_min = −0.2 × 0.42 of the scale
    ds = _four_dof(m, excess=excess)
    fit = fit_radiation(ds, passivity="diagonal",
                        couplings=[("Surge", "Pitch"), ("Heave", "Heave"), ("Sway", "Sway")])
    for key, c in fit.couplings.items():
        where = [w for w, _ in c.dropped]
        if key == ("Surge", "Pitch") and dropped:
            assert where == [W[m]], key
            assert "not positive semidefinite" in c.dropped[0][1]
        else:
            # excess 1.0: a rank-one damping block (λ_min = 0) is passive, and kept
            assert where == [], (key, c.dropped)


def test_tolerance_separates_noise_from_errors():
    # at the damping peak each scaled diagonal is 1, so the block is [[1, 1.005], [1.005, 1]]
    # there, with λ_min = −0.5 % of the DOF scale: noise at the default 1 %
    # (prepare.NEGATIVE_DAMPING_TOLERANCE), an error at 0.1 %
    num, den = truth(6)
    k = np.polyval(num, 1j * W) / np.polyval(den, 1j * W)
    ds = _four_dof(int(np.argmax(k.real)), excess=1.005)
    assert irregular_frequencies(ds)[1] == []
    assert len(irregular_frequencies(ds, tolerance=1e-3)[1]) == 1
