"""The same vessel read from two formats gives the same data.

* WAMIT text files vs the MSS ``vessel`` .mat made from them (semisub, FPSO): only the axis
  convention differs (MSS z down, y starboard), so after T M T the numbers must agree.
* Capytaine NetCDF vs its WAMIT export (barge): agreement to the precision of the text files
  (7 significant digits, README of tests/data/wamit_from_capytaine: 6e-7).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import cummins
from cummins.conventions import MSS_AXIS_SIGNS
from cummins.errors import HydroDataWarning


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| per coupling, relative to sqrt(max|a_ii| max|a_jj|) (units differ by DOF).

    Couplings of a DOF whose diagonal is zero (e.g. surge of the restoring matrix) are
    compared with the largest entry instead.
    """
    a = np.asarray(a)
    b = np.asarray(b)
    stack = a if a.ndim == 3 else a[None]
    other = b if b.ndim == 3 else b[None]
    d = np.abs(np.diagonal(stack, axis1=1, axis2=2)).max(axis=0)
    scale = np.sqrt(np.outer(d, d))
    scale = np.where(scale > 0, scale, np.abs(stack).max())
    err = np.abs(stack - other).max(axis=0)
    return float((err / scale).max())


def _read_fpso(reader, path: Path, **kw):
    # FPSO: WAMIT without irregular-frequency removal (tests/data/mss/README.md): negative
    # damping (B22 -19 % at 3.16 rad/s, B66 -27 % at 3.93 rad/s) and asymmetric spikes.
    with pytest.warns(HydroDataWarning) as rec:
        ds = reader(path, **kw)
    msgs = [str(r.message) for r in rec]
    assert any(re.search(r"radiation_damping\[Sway, Sway\] is negative .*3\.157", m) for m in msgs)
    assert any(re.search(r"radiation_damping\[Yaw, Yaw\] is negative .*3\.927", m) for m in msgs)
    return ds


@pytest.fixture(scope="module")
def pairs(data_dir: Path):
    mss = data_dir / "mss"
    out = {
        "semisub": (
            cummins.read_wamit(mss / "semisub" / "semisub.1"),
            cummins.read_mss(mss / "semisub" / "semisub.mat"),
        ),
        # fpso.out prints no water density: rho = 1025 (vessel.main.rho, README)
        "fpso": (
            _read_fpso(cummins.read_wamit, mss / "fpso" / "fpso.1", rho=1025.0),
            _read_fpso(cummins.read_mss, mss / "fpso" / "fpso.mat"),
        ),
    }
    return out


@pytest.mark.parametrize("vessel", ["semisub", "fpso"])
def test_wamit_and_mss_agree_after_axes(pairs, vessel: str):
    w, m = pairs[vessel]
    # Frequencies: MSS stores 2π/PER in double precision, as the reader computes it.
    np.testing.assert_allclose(m["omega"].values, w["omega"].values, rtol=1e-12)
    for var in ("added_mass", "radiation_damping", "added_mass_inf", "added_mass_zero"):
        assert rel_err(w[var].values, m[var].values) <= 1e-6, var  # issue 2: 1e-6 relative
    # Without the axis change the coupled terms would disagree by 2x their size: the
    # agreement above is not a coincidence of zeros.
    T = MSS_AXIS_SIGNS
    flipped = m["added_mass_inf"].values * np.outer(T, T)
    assert rel_err(w["added_mass_inf"].values, flipped) > 1e-3
    # The restoring matrix of MSS is recomputed from its own hydrostatics (vessel.main GM,
    # nabla), not copied from .hst: agreement to the 5 digits of .out's hydrostatics.
    assert rel_err(w["hydrostatic_stiffness"].values[None],
                   m["hydrostatic_stiffness"].values[None]) <= 3e-5


def test_semisub_mass_matrix_agrees(pairs):
    w, m = pairs["semisub"]
    # semisub.frc (form 2) mass matrix vs MSS MRB after T M T
    np.testing.assert_array_equal(w["inertia_matrix"].values, m["inertia_matrix"].values)


#: The barge's B_24 and B_42 differ by up to 2 % of sqrt(max B22 max B44) near 2.1 rad/s: mesh
#: error of the BEM run (its README: B within 1.3-3.9 % of max B at 2.5 rad/s on mesh
#: refinement), which validation reports. Both files carry it.
BARGE_ASYMMETRY = r"radiation_damping is not symmetric: worst pair \((Sway, Roll|Roll, Sway)\)"


@pytest.fixture(scope="module")
def barge(data_dir: Path):
    with pytest.warns(HydroDataWarning, match=BARGE_ASYMMETRY):
        capy = cummins.read_capytaine(data_dir / "capytaine" / "barge_6dof_deep.nc")
    with pytest.warns(HydroDataWarning, match=BARGE_ASYMMETRY):
        wam = cummins.read_wamit(
            data_dir / "wamit_from_capytaine" / "barge.1", rho=1025.0, g=9.81, ulen=1.0
        )
    return capy, wam


def test_capytaine_and_its_wamit_export_agree(barge):
    capy, wam = barge
    # Periods are written with 7 digits: ω agrees to rounding of the period (5e-7).
    np.testing.assert_allclose(wam["omega"].values, capy["omega"].values, rtol=6e-7)
    # Capytaine 3.0.0's exporter writes I = radiating, J = influenced (formats.md §1.4), the
    # transpose of WAMIT's meaning, which the reader follows: compare with the transpose.
    tol = 1e-6  # 7 significant digits in the text; README measured 6e-7
    for var in ("added_mass", "radiation_damping", "added_mass_inf", "added_mass_zero"):
        t = np.swapaxes(wam[var].values, -1, -2)
        assert rel_err(capy[var].values, t) <= tol, var
    # ... and that is visible: untransposed the asymmetry of the BEM data (9e-5) shows.
    assert rel_err(capy["added_mass"].values, wam["added_mass"].values) > 10 * tol
    assert rel_err(capy["hydrostatic_stiffness"].values[None],
                   wam["hydrostatic_stiffness"].values[None]) <= tol


def test_barge_excitation_after_time_convention(barge):
    capy, wam = barge
    np.testing.assert_allclose(wam["wave_direction"].values, capy["wave_direction"].values,
                               rtol=1e-12)
    X, Y = capy["excitation_force"].values, wam["excitation_force"].values
    scale = np.abs(X).max(axis=(0, 1))  # per DOF (N vs N m)
    err = (np.abs(X - Y).max(axis=(0, 1)) / scale).max()
    assert err <= 1e-6  # README: 4e-7 after conjugation
    # WAMIT's e^{+iωt} would be off by the full imaginary part without the conjugate.
    err_no_conj = (np.abs(X - np.conj(Y)).max(axis=(0, 1)) / scale).max()
    assert err_no_conj > 0.1


def _force_rao(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MSS forceRAO as complex (ω, heading, DOF), e^{+iωt}, MSS axes; headings [deg]."""
    import scipy.io

    v = scipy.io.loadmat(str(path), simplify_cells=True)["vessel"]
    rao = v["forceRAO"]
    X = np.stack([rao["amp"][k][:, :, 0] * np.exp(1j * rao["phase"][k][:, :, 0])
                  for k in range(6)], axis=-1)
    return np.asarray(rao["w"], float).ravel(), np.rad2deg(np.ravel(v["headings"])), X


def test_mss_force_rao_has_no_single_convention(pairs, data_dir: Path):
    """Why read_mss leaves excitation out (its Notes): checked against the WAMIT .3 files."""
    worst = {}
    for vessel in ("semisub", "fpso"):
        w, _ = pairs[vessel]
        omega, heads, Xm = _force_rao(data_dir / "mss" / vessel / f"{vessel}.mat")
        np.testing.assert_allclose(omega, w["omega"].values, rtol=1e-12)
        Xw = w["excitation_force"].values  # e^{-iωt}, WAMIT axes
        scale = np.abs(Xw).max(axis=(0, 1))
        err = 0.0
        for ib, beta in enumerate(np.rad2deg(w["wave_direction"].values)):
            # hypothesis: MSS heading = -β, force = T X, WAMIT's e^{+iωt} phase
            ih = int(np.argmin(np.abs(heads - (-beta) % 360)))
            cand = np.conj(MSS_AXIS_SIGNS * Xm[:, ih, :])
            err = max(err, float((np.abs(cand - Xw[:, ib, :]).max(axis=0) / scale).max()))
        worst[vessel] = err
    # MSS rebuilt X from |X| and phase, the reader from Re and Im: each has 7 digits in the
    # .3 file, so the two agree to ~1e-6 (measured 8.5e-7)
    assert worst["semisub"] <= 2e-6
    assert worst["fpso"] > 0.5  # fails: fpso.mat's headings 180-350 repeat 0-170
