"""The data model: build_hydro sorting, limits, validation errors and findings."""

from __future__ import annotations

import numpy as np
import pytest

from cummins import HydroDataError, HydroDataWarning, build_hydro, nonzero_couplings
from cummins.hydro import check_hydro


def _stack(w, n=2):
    A = np.tile(np.eye(n), (w.size, 1, 1)) * (1.0 + 1.0 / (1.0 + w[:, None, None]))
    B = np.tile(np.eye(n), (w.size, 1, 1)) * (w / (1 + w**2))[:, None, None]
    return A, B


def test_build_sorts_and_extracts_limits():
    w = np.array([np.inf, 2.0, 0.0, 0.5, 1.0])
    A, B = _stack(np.array([1e9, 2.0, 0.0, 0.5, 1.0]))
    A[0] = 7 * np.eye(2)
    A[2] = 9 * np.eye(2)
    ds = build_hydro(w, A, B, ["Heave", "Pitch"])
    assert list(ds.omega.values) == [0.5, 1.0, 2.0]
    np.testing.assert_array_equal(ds.added_mass_inf.values, 7 * np.eye(2))
    np.testing.assert_array_equal(ds.added_mass_zero.values, 9 * np.eye(2))
    assert nonzero_couplings(ds) == [("Heave", "Heave"), ("Pitch", "Pitch")]


def test_duplicate_frequency_is_an_error():
    w = np.array([0.5, 1.0, 1.0])
    A, B = _stack(w)
    with pytest.raises(HydroDataError, match="strictly ascending and unique"):
        build_hydro(w, A, B, ["Heave", "Pitch"])


def test_nan_names_frequency_and_dofs():
    w = np.array([0.5, 1.0, 2.0])
    A, B = _stack(w)
    B[1, 0, 1] = np.nan
    with pytest.raises(HydroDataError, match=r"omega = 1 rad/s, \(Heave, Pitch\)"):
        build_hydro(w, A, B, ["Heave", "Pitch"])


def test_wrong_shape_is_an_error():
    w = np.array([0.5, 1.0])
    A, B = _stack(w)
    with pytest.raises(HydroDataError, match="expected shape"):
        build_hydro(w, A[:, :1], B, ["Heave", "Pitch"])


def test_negative_damping_warning_names_frequencies():
    w = np.linspace(0.2, 3, 15)
    A, B = _stack(w)
    B[10, 0, 0] = -0.05 * B[:, 0, 0].max()
    with pytest.warns(HydroDataWarning, match=r"Heave, Heave\] is negative at 1 frequencies"):
        build_hydro(w, A, B, ["Heave", "Pitch"])


def test_damping_not_psd_warning_names_frequencies_and_dofs():
    # B11, B22 > 0 everywhere; |B12| = 1.05 sqrt(B11 B22) at one frequency (det < 0 there)
    w = np.linspace(0.2, 3, 15)
    A, B = _stack(w)
    B[6, 0, 1] = B[6, 1, 0] = 1.05 * np.sqrt(B[6, 0, 0] * B[6, 1, 1])
    B[9, 0, 1] = B[9, 1, 0] = 0.99 * np.sqrt(B[9, 0, 0] * B[9, 1, 1])  # PSD: not flagged
    with pytest.warns(HydroDataWarning, match="not positive semidefinite") as rec:
        ds = build_hydro(w, A, B, ["Heave", "Pitch"])
    msg = str(rec[0].message)
    assert f"omega = {w[6]:.4g} rad/s;" in msg
    assert "Heave and Pitch" in msg or "Pitch and Heave" in msg
    found = [f for f in check_hydro(ds) if f.kind == "damping_not_psd"]
    assert len(found) == 1 and found[0].details["omega"] == [w[6]]
    # the scaled eigenvalue: (1 - 1.05) * B11(ω6) / max B11 for equal diagonals
    lam = -0.05 * B[6, 0, 0] / B[:, 0, 0].max()
    assert found[0].details["worst_eigenvalue"] == pytest.approx(lam, rel=1e-9)


def test_asymmetry_warning_names_worst_pair():
    w = np.linspace(0.2, 3, 15)
    A, B = _stack(w)
    A[:, 0, 1] = 0.1
    A[:, 1, 0] = 0.2
    with pytest.warns(HydroDataWarning, match=r"worst pair \((Heave, Pitch|Pitch, Heave)\)"):
        build_hydro(w, A, B, ["Heave", "Pitch"])


def test_functions_named_like_their_modules_stay_functions():
    import subprocess
    import sys

    code = (
        "import cummins, cummins.timedomain, cummins.realize\n"
        "from cummins.timedomain import cummins_model\n"
        "import types\n"
        "assert not isinstance(cummins.simulate, types.ModuleType)\n"
        "assert not isinstance(cummins.realize, types.ModuleType)\n"
        "assert callable(cummins.simulate) and callable(cummins.realize)\n"
        "import sys; assert 'matplotlib' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_findings_survive_subnormal_damping():
    # found by the NetCDF round-trip property test: B of subnormal numbers (5e-324) and one 1.0
    # made the DOF scaling overflow and eigh fail; the checks must not crash on legal floats
    import warnings

    w = np.array([1.0, 2.0, 3.0])
    B = np.full((3, 3, 3), 5e-324)
    B[2, 2, 0] = 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)  # asymmetry: the point is no crash
        ds = build_hydro(w, np.zeros((3, 3, 3)), B, ["Surge", "Heave", "Pitch"])
    assert all(f.kind != "damping_not_psd" or np.isfinite(f.details["worst_eigenvalue"])
               for f in check_hydro(ds))
