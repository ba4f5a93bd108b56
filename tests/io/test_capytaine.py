"""Capytaine NetCDF reader: the real files, layout variants made from them, bad input."""

from __future__ import annotations

import inspect
import warnings

import numpy as np
import pytest
import xarray as xr

from cummins import FileFormatError, HydroDataWarning, read_capytaine, read_hydro
from cummins.conventions import RIGID_DOFS

try:  # tests/io is a package, but its name can clash with the stdlib io under some import modes
    from ._expect import expect_format_error, read_expecting
except ImportError:
    from _expect import expect_format_error, read_expecting

# Data-quality warnings each real file gives (see tests/data/capytaine/README.md: B of the barge
# and of the two cylinders is reciprocal only to ~1-2 % of the diagonal scale in some pairs).
FILES = {
    "barge_6dof_deep.nc": {"asymmetry"},
    "cylinder_finite_depth.nc": set(),
    "cylinder_heave_deep.nc": set(),
    "cylinder_heave_deep_nolid.nc": set(),
    "two_cylinders_deep.nc": {"asymmetry"},
}


def _raw(path):
    with xr.open_dataset(path) as f:
        return f.load()


def _quiet(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        return read_capytaine(path, **kw)


def test_every_file_is_listed(data_dir):
    assert {p.name for p in (data_dir / "capytaine").glob("*.nc")} == set(FILES)


@pytest.mark.parametrize("name", sorted(FILES))
def test_real_file_loads(data_dir, name):
    path = data_dir / "capytaine" / name
    ds = read_expecting(read_capytaine, path, FILES[name])
    raw = _raw(path)
    w = raw.omega.values
    finite = np.isfinite(w) & (w > 0)
    assert ds.attrs["source_format"] == "capytaine"
    assert ds.attrs["source_file"] == str(path)
    assert ds.attrs["rho"] == float(raw.rho) == 1025.0
    assert ds.attrs["g"] == float(raw.g) == 9.81
    assert ds.attrs["water_depth"] == float(raw.water_depth)
    np.testing.assert_array_equal(ds.omega.values, w[finite])
    # values carried over unchanged (SI in both)
    np.testing.assert_array_equal(ds.added_mass.values, raw.added_mass.values[finite])
    np.testing.assert_array_equal(ds.radiation_damping.values, raw.radiation_damping.values[finite])
    np.testing.assert_array_equal(ds.hydrostatic_stiffness.values, raw.hydrostatic_stiffness.values)
    np.testing.assert_array_equal(ds.inertia_matrix.values, raw.inertia_matrix.values)
    # excitation: Capytaine's e^{-iωt} kept (no conjugation), NaN at ω = 0, ∞ dropped with them
    X = raw.excitation_force.sel(complex="re") + 1j * raw.excitation_force.sel(complex="im")
    np.testing.assert_array_equal(ds.excitation_force.values, X.values[finite])
    np.testing.assert_array_equal(ds.wave_direction.values, raw.wave_direction.values)
    assert np.isnan(X.values[~finite]).all()


@pytest.mark.parametrize("name", sorted(FILES))
def test_infinite_and_zero_frequency_entries_are_exact(data_dir, name):
    path = data_dir / "capytaine" / name
    ds = _quiet(path)
    raw = _raw(path)
    np.testing.assert_array_equal(ds.added_mass_inf.values, raw.added_mass.sel(omega=np.inf).values)
    if 0.0 in raw.omega.values:
        A0 = raw.added_mass.sel(omega=0.0).values
        np.testing.assert_array_equal(ds.added_mass_zero.values, A0)
    else:
        # finite-depth file: Capytaine 3.0.0 cannot solve ω = 0 there (README (c))
        assert name == "cylinder_finite_depth.nc"
        assert "added_mass_zero" not in ds


def test_two_cylinders_has_twelve_named_dofs(data_dir):
    ds = _quiet(data_dir / "capytaine" / "two_cylinders_deep.nc")
    expected = [f"cyl{b}__{d}" for b in (1, 2) for d in RIGID_DOFS]
    assert list(ds.influenced_dof.values) == expected
    assert list(ds.radiating_dof.values) == expected
    assert ds.added_mass.shape == (80, 12, 12)
    assert ds.excitation_force.shape == (80, 2, 12)
    # yaw of a body of revolution is hydrodynamically null (README (d)): skipped couplings
    nz = ds.coupling_nonzero.to_pandas()
    assert not nz.loc["cyl1__Yaw"].any() and not nz["cyl2__Yaw"].any()
    assert nz.loc["cyl1__Surge", "cyl2__Surge"]


def test_read_hydro_sniffs_capytaine(data_dir):
    path = data_dir / "capytaine" / "cylinder_heave_deep.nc"
    xr.testing.assert_identical(read_hydro(path), read_capytaine(path))


# ------------------------------------------------------------------ layout variants
@pytest.fixture(scope="module")
def barge(data_dir):
    path = data_dir / "capytaine" / "barge_6dof_deep.nc"
    return _raw(path), _quiet(path)


def _same_data(a: xr.Dataset, b: xr.Dataset, rtol: float = 0.0):
    """Same dataset apart from source_file; omega to rtol (a conversion may round)."""
    np.testing.assert_allclose(a.omega.values, b.omega.values, rtol=rtol, atol=0)
    b = b.assign_coords(omega=a.omega)
    b.attrs["source_file"] = a.attrs["source_file"]
    xr.testing.assert_identical(a, b)


@pytest.mark.parametrize("axis", ["period", "freq", "wavenumber", "wavelength"])
@pytest.mark.parametrize("keep_omega_coord", [True, False])
def test_other_frequency_axes_give_the_same_dataset(barge, tmp_path, axis, keep_omega_coord):
    raw, ref = barge
    alt = raw.swap_dims(omega=axis)
    if not keep_omega_coord:
        alt = alt.drop_vars("omega")
    # reverse the order: ascending period means descending ω; the reader must sort
    alt = alt.isel({axis: slice(None, None, -1)})
    path = tmp_path / f"barge_{axis}.nc"
    alt.to_netcdf(path)
    with pytest.warns(HydroDataWarning, match="worst pair"):
        ds = read_capytaine(path)
    # converted from the axis values: 2π/T, 2πf, sqrt(g k) round in the last bits
    _same_data(ref, ds, rtol=0.0 if keep_omega_coord else 1e-13)
    np.testing.assert_array_equal(ds.added_mass_inf.values, ref.added_mass_inf.values)
    np.testing.assert_array_equal(ds.added_mass_zero.values, ref.added_mass_zero.values)


def test_wavenumber_axis_in_finite_depth_uses_the_dispersion_relation(data_dir, tmp_path):
    path = data_dir / "capytaine" / "cylinder_finite_depth.nc"
    raw = _raw(path)
    alt = raw.swap_dims(omega="wavenumber").drop_vars("omega")
    alt.to_netcdf(tmp_path / "k.nc")
    ds = read_capytaine(tmp_path / "k.nc")
    ref = read_capytaine(path)
    # ω² = g k tanh(k h) with h = 15 m; Capytaine's k comes from an iterative solution of it,
    # converged to ~6e-11 relative in this file, so ω agrees to that, not to the last bit
    _same_data(ref, ds, rtol=1e-9)


@pytest.mark.skipif(
    "auto_complex" not in inspect.signature(xr.Dataset.to_netcdf).parameters,
    reason="writing native complex NetCDF needs xarray >= 2024.10 and netCDF4 >= 1.7",
)
def test_native_complex_gives_the_same_dataset(barge, tmp_path):
    raw, ref = barge
    alt = raw.copy()
    for name in ("excitation_force", "diffraction_force", "Froude_Krylov_force"):
        alt[name] = raw[name].sel(complex="re") + 1j * raw[name].sel(complex="im")
    alt = alt.drop_vars("complex")
    path = tmp_path / "barge_complex.nc"
    alt.to_netcdf(path, auto_complex=True)
    with pytest.warns(HydroDataWarning, match="worst pair"):
        ds = read_capytaine(path)
    _same_data(ref, ds)


def test_older_layout_byte_strings_and_excitation_from_components(barge, tmp_path):
    raw, ref = barge
    alt = raw.drop_vars("excitation_force")  # excitation = diffraction + Froude-Krylov
    alt = alt.assign_coords(
        influenced_dof=raw.influenced_dof.values.astype("S"),
        radiating_dof=raw.radiating_dof.values.astype("S"),
        complex=np.array([b"re", b"im"]),
    )
    path = tmp_path / "barge_old.nc"
    alt.to_netcdf(path)
    with pytest.warns(HydroDataWarning, match="worst pair"):
        ds = read_capytaine(path)
    assert list(ds.influenced_dof.values) == list(RIGID_DOFS)
    # Capytaine defines excitation = FK + diffraction: agreement to rounding of the sum
    np.testing.assert_allclose(
        ds.excitation_force.values, ref.excitation_force.values, rtol=1e-12, atol=1e-9
    )
    xr.testing.assert_identical(ds.added_mass, ref.added_mass)


def test_squeezed_length_one_dims_are_restored(data_dir, tmp_path):
    path = data_dir / "capytaine" / "cylinder_heave_deep.nc"
    raw, ref = _raw(path), read_capytaine(path)
    alt = raw.isel(wave_direction=0, influenced_dof=0, radiating_dof=0)
    assert "wave_direction" not in alt.excitation_force.dims
    alt.to_netcdf(tmp_path / "squeezed.nc")
    _same_data(ref, read_capytaine(tmp_path / "squeezed.nc"))


def test_missing_rho_needs_the_argument_and_conflicts_are_errors(data_dir, tmp_path):
    path = data_dir / "capytaine" / "cylinder_heave_deep.nc"
    raw = _raw(path)
    raw.drop_vars("rho").to_netcdf(tmp_path / "norho.nc")
    expect_format_error(lambda: read_capytaine(tmp_path / "norho.nc"), tmp_path / "norho.nc",
                        "has no 'rho'", "pass rho=")
    ds = read_capytaine(tmp_path / "norho.nc", rho=1025.0)
    assert ds.attrs["rho"] == 1025.0
    expect_format_error(lambda: read_capytaine(path, rho=1000.0), path,
                        "rho = 1025", "drop the argument")
    assert read_capytaine(path, rho=1025.0).attrs["rho"] == 1025.0


# ------------------------------------------------------------------ bad input
def _corpus_case(name, raw, tmp_path):
    p = tmp_path / f"{name}.nc"
    if name == "empty":
        p.write_bytes(b"")
        return p, ("is empty",)
    if name == "text":
        p.write_text("omega added_mass\n0.1 2.0\n")
        return p, ("not a NetCDF file", "signature")
    if name == "binary":
        p.write_bytes(bytes(range(256)) * 8)
        return p, ("not a NetCDF file", "signature")
    if name == "truncated":
        full = tmp_path / "full.nc"
        raw.to_netcdf(full)
        data = full.read_bytes()
        p.write_bytes(data[: len(data) // 2])
        return p, ("not a readable NetCDF",)
    if name == "no_added_mass":
        raw.drop_vars("added_mass").to_netcdf(p)
        return p, ("variable 'added_mass' is missing",)
    if name == "nan_in_damping":
        alt = raw.copy(deep=True)
        alt.radiation_damping[5, 0, 0] = np.nan
        alt.to_netcdf(p)
        w = float(raw.omega[5])
        return p, ("'radiation_damping'", f"omega = {w:.6g} rad/s", "(Heave, Heave)")
    if name == "inf_in_excitation":
        alt = raw.copy(deep=True)
        alt.excitation_force[0, 7, 0, 0] = np.inf
        alt.to_netcdf(p)
        return p, ("'excitation_force'", "NaN/inf", "DOF Heave")
    if name == "sweep_dimension":
        alt = xr.concat([raw, raw], dim="forward_speed_case")
        alt.to_netcdf(p)
        return p, ("extra dimension 'forward_speed_case' of length 2", "select one")
    if name == "no_frequency_dim":
        alt = raw.rename_dims(omega="frequency_index").drop_vars(
            ["omega", "period", "freq", "wavenumber", "wavelength"]
        )
        alt.to_netcdf(p)
        return p, ("no frequency dimension", "omega")
    if name == "complex_of_three":
        alt = raw.isel(complex=[0, 1, 1]).assign_coords(complex=["re", "im", "im2"])
        alt.to_netcdf(p)
        return p, ("dimension 'complex' has length 3",)
    if name == "repeated_frequency":
        alt = raw.isel(omega=[0, 1, 2, 2, 3]).assign_coords(omega=[0.0, 0.05, 0.1, 0.1, 0.15])
        alt.to_netcdf(p)
        return p, ("strictly ascending and unique",)
    if name == "rho_as_text":
        raw.assign_coords(rho="sea water").to_netcdf(p)
        return p, ("'rho' = ", "is not a number")
    raise AssertionError(name)


CORPUS = [
    "rho_as_text",
    "empty", "text", "binary", "truncated", "no_added_mass", "nan_in_damping",
    "inf_in_excitation", "sweep_dimension", "no_frequency_dim", "complex_of_three",
    "repeated_frequency",
]


@pytest.mark.parametrize("case", CORPUS)
def test_bad_input_is_a_file_format_error(data_dir, tmp_path, case):
    raw = _raw(data_dir / "capytaine" / "cylinder_heave_deep.nc")
    path, fragments = _corpus_case(case, raw, tmp_path)
    err = expect_format_error(lambda: read_capytaine(path), path, *fragments)
    assert err.path == str(path)


def test_missing_file_is_a_file_format_error(tmp_path):
    with pytest.raises(FileFormatError, match="no such file"):
        read_capytaine(tmp_path / "absent.nc")
