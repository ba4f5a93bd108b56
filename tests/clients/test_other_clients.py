"""The other exports read by their clients: the MSS .mat in GNU Octave, the BEMIO .h5 by an
independent reader that follows WEC-Sim's readBEMIOH5.m and bodyClass, and ``to_control`` by
python-control's own frequency response.

Tolerance 1e-8 relative to each coupling's peak |K̂|: every path evaluates the same doubles
(17 significant digits in the .mat and .h5), so only the round-off of solving
(jωI − A) x = B remains (measured on the semisub: 4e-15 Octave, 7e-15 BEMIO and control).
"""

from __future__ import annotations

import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

import cummins
from cummins.errors import HydroDataWarning

DATA = Path(__file__).resolve().parents[1] / "data"
W = np.logspace(-2, 1, 60)
TOL = 1e-8
SIGNS = np.array([1, -1, -1, 1, -1, -1])  # cummins (z up, y port) -> MSS (z down, y starboard)


@pytest.fixture(scope="module")
def semisub():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        ds = cummins.read_hydro(DATA / "mss" / "semisub" / "semisub.1")
        return ds, cummins.fit_radiation(ds)


def _rel(H, K):
    """Worst |H − K| per coupling relative to that coupling's peak |K| (zero ones: absolute)."""
    peak = np.abs(K).max(axis=0)
    err = np.abs(H - K).max(axis=0)
    return np.where(peak > 0, err / np.where(peak > 0, peak, 1.0), err)


# ----------------------------------------------------------------------------- GNU Octave

_OCTAVE_SCRIPT = r"""
s = load('vesselABC.mat');
v = s.vesselABC;
w = load('w.txt');
K = zeros(numel(w), 72);
for i = 1:6
  for j = 1:6
    A = v.Ar{i, j}; B = v.Br{i, j}; C = v.Cr{i, j}; D = v.Dr{i, j};
    for k = 1:numel(w)
      H = C * ((1i * w(k) * eye(size(A, 1)) - A) \ B) + D;
      K(k, 2 * (6 * (i - 1) + j) - 1) = real(H);
      K(k, 2 * (6 * (i - 1) + j)) = imag(H);
    end
  end
end
fid = fopen('K.txt', 'w');
fprintf(fid, [repmat('%.17g ', 1, 72) '\n'], K.');
fclose(fid);
fid = fopen('M.txt', 'w');
fprintf(fid, [repmat('%.17g ', 1, 6) '\n'], v.MA.', v.MRB.', v.G.');
fclose(fid);
"""


def test_mss_abc_evaluated_in_octave(semisub, tmp_path):
    octave = shutil.which("octave") or shutil.which("octave-cli")
    if octave is None:
        pytest.skip("GNU Octave is not installed (Debian package 'octave')")
    ds, fit = semisub
    cummins.write_mss_abc(fit, ds, tmp_path / "vesselABC.mat")
    np.savetxt(tmp_path / "w.txt", W, fmt="%.17g")
    (tmp_path / "check.m").write_text(_OCTAVE_SCRIPT)
    proc = subprocess.run([octave, "--no-gui", "--no-window-system", "--quiet", "check.m"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    raw = np.loadtxt(tmp_path / "K.txt").reshape(W.size, 36, 2)
    H = (raw[..., 0] + 1j * raw[..., 1]).reshape(W.size, 6, 6)
    K = cummins.radiation_model(fit).frequency_response(W) * np.outer(SIGNS, SIGNS)
    assert _rel(H, K).max() <= TOL
    M = np.loadtxt(tmp_path / "M.txt").reshape(3, 6, 6)
    T = np.diag(SIGNS)
    assert np.allclose(M[0], T @ fit.added_mass_inf @ T, rtol=1e-12, atol=0)
    assert np.allclose(M[1], T @ ds.inertia_matrix.values @ T, rtol=1e-12, atol=0)
    assert np.allclose(M[2], T @ ds.hydrostatic_stiffness.values @ T, rtol=1e-12, atol=0)


# ----------------------------------------------------------------------------- WEC-Sim BEMIO


def read_bemio_like_wecsim(path: Path) -> dict:
    """The fields WEC-Sim's readBEMIOH5.m and bodyClass take from a BEMIO .h5, SI units.

    Written from the layout (not from cummins' writer): MATLAB-written HDF5 appears in h5py
    with the MATLAB dimensions reversed, so the coefficients are [i, j, f] with frequency
    last; values are normalised (A/ρ, B/(ρω), C/(ρg), state-space C/ρ) and bodyClass
    multiplies back. The radiation state space is assembled as bodyClass does: for each
    (i, j) with order it(i, j) > 0, A(i, j, 1:it, 1:it) goes on the block diagonal (i outer,
    j inner), B(i, j, 1:it, 1) into column j, C(i, j, 1, 1:it)·ρ into row i.
    """
    import h5py

    with h5py.File(path, "r") as f:
        rho = float(np.asarray(f["simulation_parameters/rho"][()]).ravel()[0])
        g = float(np.asarray(f["simulation_parameters/g"][()]).ravel()[0])
        w = np.asarray(f["simulation_parameters/w"][()], dtype=float).ravel()
        bodies = sorted((k for k in f if k.startswith("body")), key=lambda k: int(k[4:]))
        assert len(bodies) == 1, "single-body reader"
        hc = f[bodies[0]]["hydro_coeffs"]
        am = np.asarray(hc["added_mass/all"][()])
        rd = np.asarray(hc["radiation_damping/all"][()])
        assert am.shape == (6, 6, w.size) and rd.shape == am.shape
        ss = hc["radiation_damping/state_space"]
        it = np.rint(np.asarray(ss["it"][()])).astype(int)
        A4, B4, C4 = (np.asarray(ss[k]["all"][()]) for k in ("A", "B", "C"))
        blocks_a, rows, cols = [], [], []
        for i in range(6):
            for j in range(6):
                k = it[i, j]
                if k == 0:
                    continue
                blocks_a.append(A4[i, j, :k, :k])
                rows.append((i, C4[i, j, 0, :k] * rho))
                cols.append((j, B4[i, j, :k, 0]))
        n = sum(b.shape[0] for b in blocks_a)
        Af = np.zeros((n, n))
        Bf = np.zeros((n, 6))
        Cf = np.zeros((6, n))
        at = 0
        for a, (i, c), (j, b) in zip(blocks_a, rows, cols, strict=True):
            k = a.shape[0]
            Af[at:at + k, at:at + k] = a
            Bf[at:at + k, j] = b
            Cf[i, at:at + k] = c
            at += k
        return {
            "rho": rho, "g": g, "w": w,
            "A": am * rho, "B": rd * rho * w[None, None, :],
            "Ainf": np.asarray(hc["added_mass/inf_freq"][()]) * rho,
            "ss": (Af, Bf, Cf),
        }


def test_bemio_h5_read_back_like_wecsim(semisub, tmp_path):
    ds, fit = semisub
    path = cummins.write_bemio_h5(ds, fit, tmp_path / "semisub.h5")
    h = read_bemio_like_wecsim(path)
    assert h["rho"] == ds.attrs["rho"] and h["g"] == ds.attrs["g"]
    np.testing.assert_allclose(h["w"], ds.omega.values, rtol=1e-15)
    A = np.moveaxis(ds.added_mass.values, 0, -1)
    B = np.moveaxis(ds.radiation_damping.values, 0, -1)
    assert np.abs(h["A"] - A).max() <= 1e-12 * np.abs(A).max()
    assert np.abs(h["B"] - B).max() <= 1e-12 * np.abs(B).max()
    Af, Bf, Cf = h["ss"]
    H = np.stack([Cf @ np.linalg.solve(1j * w * np.eye(Af.shape[0]) - Af, Bf) for w in W])
    K = cummins.radiation_model(fit).frequency_response(W)
    assert _rel(H, K).max() <= TOL


# ----------------------------------------------------------------------------- python-control


def test_to_control_frequency_response(semisub):
    control = pytest.importorskip("control")
    _, fit = semisub
    sysc = cummins.to_control(fit)
    assert isinstance(sysc, control.StateSpace)
    resp = sysc.frequency_response(W)
    # eval at the response's own frequencies: the stored values, in every control 0.10.x
    # (.complex is 0.10.2's name, .fresp deprecated there)
    H = np.moveaxis(np.asarray(resp.eval(W)).reshape(6, 6, W.size), -1, 0)
    K = cummins.radiation_model(fit).frequency_response(W)
    assert _rel(H, K).max() <= TOL
    np.testing.assert_array_equal(np.asarray(resp.omega), W)
