"""MSS vesselABC export of the FPSO.

Checked against the struct MSS's vessel2ss saves and MSS axes.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io
from known_fits import known_fit, read_quietly, real_fit, transfer

from cummins.errors import HydroDataError, ModelError
from cummins.io.mss_abc import write_mss_abc
from cummins.timedomain import cummins_model

SIGNS = np.array([1, -1, -1, 1, -1, -1])  # T = diag(1,-1,-1,1,-1,-1): z-up/y-port -> MSS
W = np.logspace(-2, 2, 200)


@pytest.fixture(scope="module")
def fpso_path(data_dir):
    return data_dir / "mss" / "fpso" / "fpso.mat"


@pytest.fixture(scope="module")
def hydro(fpso_path):
    # MSS's own vessel struct of the paper's FPSO (MSS axes; the reader converts to z-up)
    return read_quietly(fpso_path)


@pytest.fixture(scope="module")
def fit(fpso_path):
    # A port-starboard symmetric ship: couplings 11 13 15 22 24 26 33 35 44 46 55 66. A fixed
    # order keeps this test about the export (the worst couplings at 8 are 13 and 35, which jump
    # between 0.8 and 2 rad/s: ~20-30 % error, DESIGN.md says no method got below ~15 % there).
    return real_fit(fpso_path, order=8)


@pytest.fixture(scope="module")
def abc(fit, hydro, tmp_path_factory):
    path = write_mss_abc(fit, hydro, tmp_path_factory.mktemp("mss") / "fpsoABC.mat")
    v = scipy.io.loadmat(path)["vesselABC"][0, 0]
    return {k: v[k] for k in v.dtype.names}


def _cell_response(s, i, j):
    A, B, C, D = s["Ar"][i, j], s["Br"][i, j], s["Cr"][i, j], s["Dr"][i, j]
    n = A.shape[0]
    return np.array([(C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D)[0, 0] for w in W])


def test_struct_layout(abc):
    assert {"Ar", "Br", "Cr", "Dr", "MA", "MRB", "G", "Minv"} <= set(abc)
    for name in ("Ar", "Br", "Cr", "Dr"):
        assert abc[name].shape == (6, 6) and abc[name].dtype == object
    for name in ("MA", "MRB", "G", "Minv"):
        assert abc[name].shape == (6, 6)
    # an absent coupling (surge-sway of a symmetric ship) is the scalar 0, as vessel2ss writes it
    for name in ("Ar", "Br", "Cr", "Dr"):
        assert abc[name][0, 1].shape == (1, 1) and abc[name][0, 1][0, 0] == 0


def test_cells_reproduce_K_in_mss_axes(abc, fit):
    K = transfer(fit, W)
    worst = 0.0
    for i in range(6):
        for j in range(6):
            H = _cell_response(abc, i, j)
            expect = SIGNS[i] * SIGNS[j] * K[:, i, j]
            peak = np.abs(K[:, i, j]).max()
            worst = max(worst, np.abs(H - expect).max() / peak if peak else np.abs(H).max())
    # 17-digit doubles in the .mat file: only evaluation round-off remains
    assert worst < 1e-10
    for i, j in [(0, 2), (0, 4), (1, 3), (3, 5), (2, 0), (4, 0), (3, 1), (5, 3)]:
        assert np.abs(K[:, i, j]).max() > 0
        assert np.allclose(_cell_response(abc, i, j), -K[:, i, j], rtol=1e-10, atol=0)
    for i, j in [(2, 4), (1, 5), (0, 0), (5, 5)]:
        assert np.allclose(_cell_response(abc, i, j), K[:, i, j], rtol=1e-10, atol=0)


def test_signs_agree_with_mss_own_data(abc, fit, fpso_path):
    """The cells against K = B + jω(A − A∞) built from MSS's raw vessel struct (MSS axes)."""
    v = scipy.io.loadmat(fpso_path)["vessel"][0, 0]
    freqs = v["freqs"][0]  # freqs(1) = 0 and freqs(end) = 10 (placeholder for ∞)
    Ainf = v["A"][:, :, -1]
    dofs = list(fit.dofs)
    for i, j in [(0, 0), (0, 2), (0, 4), (1, 3), (1, 5), (2, 4), (3, 5), (5, 5), (2, 0), (3, 1)]:
        # the frequencies the fit used (irregular-frequency spikes above ~2.5 rad/s dropped)
        used = fit.get(dofs[i], dofs[j]).omega
        k = np.searchsorted(freqs, used)
        assert np.allclose(freqs[k], used)
        Kd = v["B"][i, j, k] + 1j * used * (v["A"][i, j, k] - Ainf[i, j])
        An, Bn, Cn = abc["Ar"][i, j], abc["Br"][i, j], abc["Cr"][i, j]
        H = np.array(
            [(Cn @ np.linalg.solve(1j * x * np.eye(An.shape[0]) - An, Bn))[0, 0] for x in used]
        )
        # same sign and shape: a fit with relative error e has a correlation of about
        # sqrt(1 - e^2) (e = 30 %: 0.95); a sign error in the axis change would give about -1
        corr = np.real(np.vdot(Kd, H)) / (np.linalg.norm(Kd) * np.linalg.norm(H))
        assert corr > 0.9, (i + 1, j + 1, corr)
    # MA is the fit's A∞ in MSS axes; the fit symmetrises the data's A∞ (mean of ij and ji), so
    # against MSS's A(:,:,end) it may differ by half the data's own asymmetry, and no more
    T = np.diag(SIGNS)
    np.testing.assert_array_equal(abc["MA"], T @ fit.added_mass_inf @ T)
    slack = np.abs(Ainf - Ainf.T) / 2 + 1e-12 * np.abs(Ainf).max()
    assert np.all(np.abs(abc["MA"] - Ainf) <= slack)
    np.testing.assert_allclose(
        abc["MRB"], v["MRB"], rtol=1e-12, atol=1e-12 * np.abs(v["MRB"]).max()
    )
    G = v["C"][:, :, -1]
    np.testing.assert_allclose(abc["G"], G, rtol=1e-12, atol=1e-12 * np.abs(G).max())
    np.testing.assert_allclose(abc["Minv"] @ (abc["MRB"] + abc["MA"]), np.eye(6), atol=1e-10)


def test_cummins_model_needs_no_data(fit, hydro, abc, tmp_path):
    model = cummins_model(fit, hydro)
    path = write_mss_abc(model, None, tmp_path / "m.mat")
    v = scipy.io.loadmat(path)["vesselABC"][0, 0]
    a = {k: v[k] for k in v.dtype.names}
    for name in ("MRB", "MA", "G", "Minv"):
        np.testing.assert_array_equal(a[name], abc[name])
    K = transfer(fit, W)
    H = _cell_response(a, 0, 4)  # from the MIMO model's structural SISO extraction
    assert np.abs(H + K[:, 0, 4]).max() <= 1e-10 * np.abs(K[:, 0, 4]).max()


def test_errors_and_no_partial_file(fit, tmp_path):
    with pytest.raises(HydroDataError, match="inertia_matrix"):
        write_mss_abc(fit, None, tmp_path / "x.mat")
    small = known_fit(["Heave"], [("Heave", "Heave")], np.ones(1))
    with pytest.raises(ModelError, match="6 DOFs"):
        write_mss_abc(small, None, tmp_path / "y.mat")
    assert list(tmp_path.iterdir()) == []
