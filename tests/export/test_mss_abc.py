"""MSS vesselABC export, checked against the struct MSS's vessel2ss saves and its axes."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.io

from cummins import read_hydro
from cummins.errors import HydroDataError, HydroDataWarning, ModelError
from cummins.io.mss_abc import write_mss_abc
from cummins.simulate import cummins_model

from . import known_fit, transfer

DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
# vessel2ss's couplings of a port-starboard symmetric ship (idx_M, idx_N).
SHIP_PAIRS = [(DOFS[i - 1], DOFS[j - 1]) for i, j in
              [(1, 1), (1, 3), (1, 5), (2, 2), (2, 4), (2, 6), (3, 3), (3, 5), (4, 4), (4, 6),
               (5, 5), (6, 6)]]
SIGNS = np.array([1, -1, -1, 1, -1, -1])  # T = diag(1,-1,-1,1,-1,-1): z-up/y-port -> MSS
W = np.logspace(-2, 2, 200)


@pytest.fixture(scope="module")
def barge(data_dir):
    with warnings.catch_warnings():
        # The barge's 2 % Sway-Roll damping asymmetry is a property of the data (README).
        warnings.simplefilter("ignore", HydroDataWarning)
        return read_hydro(data_dir / "capytaine" / "barge_6dof_deep.nc")


@pytest.fixture(scope="module")
def fit():
    return known_fit(DOFS, SHIP_PAIRS, np.array([1e6, 1e6, 1e6, 1e9, 1e9, 1e9]), seed=7)


def _load(path):
    v = scipy.io.loadmat(path)["vesselABC"][0, 0]
    return {k: v[k] for k in v.dtype.names}


def _cell_response(s, i, j):
    A, B, C, D = s["Ar"][i, j], s["Br"][i, j], s["Cr"][i, j], s["Dr"][i, j]
    n = A.shape[0]
    return np.array([(C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D)[0, 0] for w in W])


def test_cells_reproduce_K_in_mss_axes(fit, barge, tmp_path):
    path = write_mss_abc(fit, barge, tmp_path / "bargeABC.mat")
    s = _load(path)
    assert {"Ar", "Br", "Cr", "Dr", "MA", "MRB", "G", "Minv"} <= set(s)
    for name in ("Ar", "Br", "Cr", "Dr"):
        assert s[name].shape == (6, 6) and s[name].dtype == object
    K = transfer(fit, W)
    for i in range(6):
        for j in range(6):
            H = _cell_response(s, i, j)
            expect = SIGNS[i] * SIGNS[j] * K[:, i, j]
            # 17-digit doubles in the .mat file: only evaluation round-off remains.
            assert np.abs(H - expect).max() <= 1e-10 * max(np.abs(K[:, i, j]).max(), 1e-300)
    # the sign changes named in the MSS docs, against the cummins (z-up) K̂
    for i, j in [(0, 2), (0, 4), (1, 3), (3, 5)]:
        H = _cell_response(s, i, j)
        assert np.allclose(H, -K[:, i, j], rtol=1e-10, atol=0) and np.abs(K[:, i, j]).max() > 0
    for i, j in [(2, 4), (1, 5), (0, 0)]:
        assert np.allclose(_cell_response(s, i, j), K[:, i, j], rtol=1e-10, atol=0)
    # an absent coupling is the scalar 0 in every cell, as vessel2ss writes it
    for name in ("Ar", "Br", "Cr", "Dr"):
        assert s[name][0, 1].shape == (1, 1) and s[name][0, 1][0, 0] == 0


def test_matrices_in_mss_axes(fit, barge, tmp_path):
    s = _load(write_mss_abc(fit, barge, tmp_path / "b.mat"))
    T = np.diag(SIGNS)
    M = barge["inertia_matrix"].values
    G = barge["hydrostatic_stiffness"].values
    np.testing.assert_array_equal(s["MRB"], T @ M @ T)
    np.testing.assert_array_equal(s["G"], T @ G @ T)
    np.testing.assert_array_equal(s["MA"], T @ fit.added_mass_inf @ T)
    np.testing.assert_allclose(s["Minv"] @ (s["MRB"] + s["MA"]), np.eye(6), atol=1e-12)


def test_cummins_model_needs_no_data(fit, barge, tmp_path):
    model = cummins_model(fit, barge)
    a = _load(write_mss_abc(model, None, tmp_path / "m.mat"))
    b = _load(write_mss_abc(fit, barge, tmp_path / "f.mat"))
    for name in ("MRB", "MA", "G", "Minv"):
        np.testing.assert_array_equal(a[name], b[name])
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
