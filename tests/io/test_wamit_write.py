"""WAMIT .1/.3/.hst writer: what cummins' own WAMIT reader reads back, and the limits it fills.

Round trips are exact to the 13 significant digits written (relative 1e-12 of each array's
largest entry). The model's low-frequency limit A(0) − A∞ = dK̂/ds(0) is checked against an
independent evaluation: Im K̂(jω)/ω of the model's frequency response at ω → 0.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import cummins
from cummins.errors import HydroDataError, HydroDataWarning
from cummins.io.wamit_write import hydrodyn_note, model_low_frequency_limit, write_wamit
from cummins.models import ss_frequency_response
from cummins.realize import radiation_model

ROUND_TRIP = 1e-12  # 13 significant digits written


def _read(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        return cummins.read_hydro(path, **kw)


def _close(a, b, tol=ROUND_TRIP):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    assert np.abs(a - b).max() <= tol * max(np.abs(b).max(), 1e-300)


@pytest.fixture(scope="module")
def semisub(data_dir):
    return _read(data_dir / "mss" / "semisub" / "semisub.1")


def test_round_trip_of_a_complete_wamit_case(semisub, tmp_path):
    files = write_wamit(semisub, tmp_path / "plat")
    assert set(files) == {"1", "3", "hst"}
    note = hydrodyn_note(semisub)
    assert "WAMITULEN = 1" in note and "A(0) from the data" in note
    back = cummins.read_wamit(files["1"], rho=semisub.attrs["rho"], g=semisub.attrs["g"], ulen=1)
    for name in ("added_mass", "radiation_damping", "added_mass_inf", "added_mass_zero",
                 "hydrostatic_stiffness"):
        _close(back[name].values, semisub[name].values)
    np.testing.assert_allclose(back.omega.values, semisub.omega.values, rtol=1e-12)
    # excitation: cummins' e^{-iωt} survives WAMIT's e^{+iωt} file (conjugated both ways)
    _close(back.excitation_force.values, semisub.excitation_force.values)
    np.testing.assert_allclose(back.wave_direction.values, semisub.wave_direction.values,
                               rtol=1e-12, atol=1e-14)


def test_lines_are_what_hydrodyn_reads(semisub, tmp_path):
    # no header line (HydroDyn's list-directed read of the .1 stops at text: "Bad real
    # number in item 1"), the ω = 0 and ω = ∞ blocks first, 4 values on their lines
    files = write_wamit(semisub, tmp_path / "plat.ss")  # a suffix given is replaced
    lines = files["1"].read_text().splitlines()
    assert files["1"].name == "plat.1"
    n = semisub.sizes["influenced_dof"]
    first = [float(line.split()[0]) for line in lines]
    assert first[: n * n] == [-1.0] * (n * n) and first[n * n : 2 * n * n] == [0.0] * (n * n)
    assert all(len(line.split()) == 4 for line in lines[: 2 * n * n])
    assert all(len(line.split()) == 5 for line in lines[2 * n * n :])
    periods = first[2 * n * n :: n * n]
    assert periods == sorted(periods)


def test_limits_from_the_model_when_the_data_lack_them(semisub, tmp_path):
    data = semisub.drop_vars(["added_mass_zero"])
    fit = cummins.fit_radiation(data)
    files = write_wamit(data, tmp_path / "plat", model=fit)
    assert "A(0) from the model" in hydrodyn_note(data, fit)
    back = cummins.read_wamit(files["1"], rho=data.attrs["rho"], g=data.attrs["g"], ulen=1)
    _close(back.added_mass_inf.values, fit.added_mass_inf)
    # A(0) − A∞ = dK̂/ds(0): against Im K̂(jω)/ω of the model's own response at small ω
    rad = radiation_model(fit)
    w = np.array([1e-5])
    slope = ss_frequency_response(rad.A, rad.B, rad.C, rad.D, w)[0].imag / w[0]
    np.testing.assert_allclose(model_low_frequency_limit(rad), slope, rtol=1e-6,
                               atol=1e-9 * np.abs(slope).max())
    _close(back.added_mass_zero.values, fit.added_mass_inf + model_low_frequency_limit(rad),
           tol=1e-11)
    # physics: the fitted model's A(0) is near the data's (semisub.1 has it: A(0) of WAMIT);
    # the heave diagonal is where the fit is best determined (relerrK < 1 %)
    k = list(fit.dofs).index("Heave")
    a0_data = semisub.added_mass_zero.values[k, k]
    assert abs(back.added_mass_zero.values[k, k] / a0_data - 1) < 0.05


def test_no_limits_and_no_model_is_refused(semisub, tmp_path):
    data = semisub.drop_vars(["added_mass_inf"])
    with pytest.raises(HydroDataError, match="needs A∞ and the data have none: pass the model"):
        write_wamit(data, tmp_path / "plat")
    assert not list(tmp_path.iterdir())  # nothing half-written
    with pytest.raises(HydroDataError, match="needs A\\(0\\)"):
        write_wamit(semisub.drop_vars(["added_mass_zero"]), tmp_path / "plat")


def test_existing_files_are_kept_without_overwrite(semisub, tmp_path):
    write_wamit(semisub, tmp_path / "plat")
    with pytest.raises(Exception, match="exists"):
        write_wamit(semisub, tmp_path / "plat")
    write_wamit(semisub, tmp_path / "plat", overwrite=True)


def test_a_subset_of_dofs_keeps_its_wamit_mode_numbers(data_dir, tmp_path):
    # Surge, Heave, Pitch only: WAMIT modes 1, 3, 5 (not 1, 2, 3); the other modes are zero
    data = _read(data_dir / "capytaine" / "cylinder_finite_depth.nc")
    dofs = [str(d) for d in data.influenced_dof.values]
    assert dofs == ["Surge", "Heave", "Pitch"]
    fit = cummins.fit_radiation(data)
    files = write_wamit(data, tmp_path / "cyl", model=fit)
    back = cummins.read_wamit(files["1"], rho=data.attrs["rho"], g=data.attrs["g"], ulen=1)
    sub = back.sel(influenced_dof=dofs, radiating_dof=dofs)
    for name in ("added_mass", "radiation_damping", "hydrostatic_stiffness"):
        _close(sub[name].values, data[name].values)
    _close(sub.excitation_force.sel(influenced_dof=dofs).values, data.excitation_force.values)
    others = [d for d in back.influenced_dof.values if str(d) not in dofs]
    assert not np.any(back.added_mass.sel(influenced_dof=others).values)
