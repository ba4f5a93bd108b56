"""cummins' own hydro NetCDF file: exact round trip of every reader's output, atomic writes,
bad input."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import cummins
from cummins import (
    FileFormatError,
    HydroDataError,
    HydroDataWarning,
    build_hydro,
    read_hydro,
    write_hydro,
)
from cummins.io import sniff_format
from cummins.io.netcdf import read_cummins_hydro, write_cummins_hydro

try:  # tests/io may or may not be a package
    from ._expect import expect_format_error
except ImportError:
    from _expect import expect_format_error

# (path under tests/data, read_hydro keyword arguments): one output of every reader
SOURCES = {
    "capytaine-barge": ("capytaine/barge_6dof_deep.nc", {}),
    "capytaine-finite-depth": ("capytaine/cylinder_finite_depth.nc", {}),
    "capytaine-heave": ("capytaine/cylinder_heave_deep.nc", {}),
    "capytaine-two-cylinders": ("capytaine/two_cylinders_deep.nc", {}),
    "nemoh-v2": ("nemoh/rm3_float_v2", {}),
    "nemoh-v3": ("nemoh/sphere_v3.0.2", {}),
    "bemio-matlab-wamit": ("bemio/wavestar.h5", {}),
    "bemio-python-nemoh": ("bemio/rm3nemoh.h5", {}),
    "wamit-semisub": ("mss/semisub/semisub.1", {}),
    "wamit-from-capytaine": (
        "wamit_from_capytaine/barge.1", {"rho": 1025.0, "g": 9.81, "ulen": 1.0}
    ),
    "mss-semisub": ("mss/semisub/semisub.mat", {}),
    "mss-supply-shipx": ("mss/supply/supply.mat", {}),
}


@pytest.fixture(scope="module")
def datasets(data_dir):
    # Their data-quality warnings are checked in the reader tests; here only the file matters.
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        for key, (rel, kw) in SOURCES.items():
            out[key] = read_hydro(data_dir / rel, **kw)
    return out


def _bits_equal(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit-for-bit equality of float/complex arrays (tells -0.0 from 0.0)."""
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    if a.dtype.kind in "fc":
        a = np.ascontiguousarray(a).view(np.uint8)
        b = np.ascontiguousarray(b).view(np.uint8)
    return bool(np.array_equal(a, b))


def _assert_exact(ds: xr.Dataset, back: xr.Dataset) -> None:
    xr.testing.assert_identical(ds, back)
    assert list(back.data_vars) == list(ds.data_vars)
    for name, var in ds.variables.items():
        assert _bits_equal(var.values, back[name].values) or var.dtype.kind in "UO", name
        assert back[name].dtype == var.dtype, (name, back[name].dtype, var.dtype)
    for k, v in ds.attrs.items():
        assert type(back.attrs[k]) in (type(v), np.dtype(type(v)).type) or isinstance(v, float), k


@pytest.mark.parametrize("key", sorted(SOURCES))
def test_round_trip_is_exact_for_every_reader(datasets, tmp_path, key):
    ds = datasets[key]
    path = write_hydro(ds, tmp_path / f"{key}.nc")
    assert sniff_format(path) == "cummins"
    back = read_hydro(path)
    _assert_exact(ds, back)
    assert back.coupling_nonzero.dtype == bool
    assert back.influenced_dof.dtype.kind == "U"
    if "excitation_force" in ds:
        assert back.excitation_force.dtype == np.complex128
    assert "cummins_hydro_version" not in back.attrs
    # Capytaine's reader hands a cummins file on to this one
    if key.startswith("capytaine"):
        xr.testing.assert_identical(cummins.read_capytaine(path), ds)


def test_attributes_netcdf_cannot_hold_survive_with_their_types(datasets, tmp_path):
    ds = datasets["capytaine-heave"].copy()
    ds.attrs.update(
        flag=True, nothing=None, names=["a", "b"], table={"x": 1, "y": [1.5, 2]},
        empty="", count=np.int32(3), scale=np.float32(0.25), vector=np.array([1.0, -0.0]),
        text="ρ = 1025 kg/m³",
    )
    ds["added_mass"].attrs["checked"] = False
    back = read_cummins_hydro(write_cummins_hydro(ds, tmp_path / "attrs.nc"))
    _assert_exact(ds, back)
    assert back.attrs["flag"] is True and back.attrs["nothing"] is None
    assert back.attrs["names"] == ["a", "b"] and back.attrs["table"] == {"x": 1, "y": [1.5, 2]}
    assert back.attrs["scale"].dtype == np.float32 and back.attrs["count"].dtype == np.int32
    assert back["added_mass"].attrs["checked"] is False


# Every float bit pattern a BEM result can hold (signed zeros, subnormals, 17 digits), up to
# 1e12 in size: the validation of hydro.py squares values, and beyond ~1e154 that overflows.
_float = st.floats(min_value=-1e12, max_value=1e12, allow_nan=False, width=64)


@settings(max_examples=15, deadline=None)
@given(
    n=st.integers(1, 3),
    nw=st.integers(1, 4),
    nb=st.integers(0, 2),
    data=st.data(),
)
def test_property_any_built_dataset_round_trips_exactly(tmp_path_factory, n, nw, nb, data):
    w = np.sort(data.draw(hnp.arrays(float, nw, elements=st.floats(1e-3, 1e3), unique=True)))
    A = data.draw(hnp.arrays(float, (nw, n, n), elements=_float))
    B = data.draw(hnp.arrays(float, (nw, n, n), elements=_float))
    kw = {}
    if nb:
        re = data.draw(hnp.arrays(float, (nw, nb, n), elements=_float))
        im = data.draw(hnp.arrays(float, (nw, nb, n), elements=_float))
        kw = {"excitation_force": re + 1j * im, "wave_direction": np.linspace(0, np.pi, nb)}
    if data.draw(st.booleans()):
        kw["added_mass_inf"] = data.draw(hnp.arrays(float, (n, n), elements=_float))
    dofs = ["Surge", "Heave", "Pitch"][:n]
    with warnings.catch_warnings():
        # arbitrary numbers: asymmetry, negative damping, overflow in the checks are expected
        warnings.simplefilter("ignore")
        ds = build_hydro(w, A, B, dofs, source_format="hypothesis", **kw)
    path = tmp_path_factory.mktemp("prop") / "h.nc"
    _assert_exact(ds, read_cummins_hydro(write_cummins_hydro(ds, path)))


# ------------------------------------------------------------------ writing
def test_existing_file_is_kept_unless_overwrite(datasets, tmp_path):
    ds = datasets["capytaine-heave"]
    path = write_hydro(ds, tmp_path / "h.nc")
    before = path.read_bytes()
    with pytest.raises(FileExistsError, match="overwrite=True"):
        write_hydro(datasets["nemoh-v3"], path)
    assert path.read_bytes() == before
    write_hydro(datasets["nemoh-v3"], path, overwrite=True)
    xr.testing.assert_identical(read_hydro(path), datasets["nemoh-v3"])


def test_failed_write_leaves_no_partial_file(datasets, tmp_path, monkeypatch):
    ds = datasets["capytaine-heave"]
    old = write_hydro(ds, tmp_path / "old.nc")
    before = old.read_bytes()

    def broken(self, target, *args, **kwargs):
        Path(target).write_bytes(b"CDF\x01 partial")
        raise RuntimeError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        write_hydro(ds, tmp_path / "new.nc")
    with pytest.raises(RuntimeError, match="disk full"):
        write_hydro(ds, old, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.nc"]
    assert old.read_bytes() == before


def test_writer_refuses_what_is_not_hydro_data(datasets, tmp_path):
    with pytest.raises(HydroDataError, match="expected an xarray.Dataset"):
        write_hydro({"added_mass": 1}, tmp_path / "x.nc")
    with pytest.raises(HydroDataError, match="no 'added_mass'"):
        write_hydro(xr.Dataset({"x": ("a", [1.0])}), tmp_path / "x.nc")
    ds = datasets["capytaine-heave"].copy()
    ds.attrs["thing"] = object()
    with pytest.raises(HydroDataError, match=r"attributes \['thing'\] cannot be stored"):
        write_hydro(ds, tmp_path / "x.nc")
    assert not (tmp_path / "x.nc").exists()


# ------------------------------------------------------------------ bad input
def _bad(case: str, ds: xr.Dataset, tmp_path: Path):
    p = tmp_path / f"{case}.nc"
    if case == "empty":
        p.write_bytes(b"")
        return p, ("not a readable NetCDF-4 file",)
    if case == "text":
        p.write_text("added_mass = 1\n")
        return p, ("not a readable NetCDF-4 file",)
    if case == "binary":
        p.write_bytes(bytes(range(256)) * 8)
        return p, ("not a readable NetCDF-4 file",)
    if case == "truncated":
        full = write_hydro(ds, tmp_path / "full.nc")
        p.write_bytes(full.read_bytes()[:3000])
        return p, ("not a readable NetCDF-4 file",)
    if case == "not_cummins":
        ds.drop_vars("excitation_force").to_netcdf(p)
        return p, ("has no global attribute 'cummins_hydro_version'", "read_capytaine")
    if case == "no_added_mass":
        write_hydro(ds, p)
        with xr.open_dataset(p) as f:
            g = f.load()
        p.unlink()
        g.drop_vars("added_mass").to_netcdf(p)
        return p, ("variable 'added_mass' is missing",)
    if case == "future_version":
        write_hydro(ds, p)
        import netCDF4

        with netCDF4.Dataset(p, "a") as f:
            f.setncattr("cummins_hydro_version", 99)
        return p, ("cummins_hydro_version = 99", "upgrade cummins")
    if case == "bad_json":
        ds = ds.copy()
        ds.attrs["flag"] = True
        write_hydro(ds, p)
        import netCDF4

        with netCDF4.Dataset(p, "a") as f:
            f.setncattr("cummins_json_attrs", "{broken")
        return p, ("not valid JSON",)
    if case == "inconsistent":
        write_hydro(ds, p)
        import netCDF4

        with netCDF4.Dataset(p, "a") as f:
            f["omega"][0] = 100.0
        return p, ("inconsistent hydrodynamic data", "strictly ascending")
    raise AssertionError(case)


CASES = ["empty", "text", "binary", "truncated", "not_cummins", "no_added_mass",
         "future_version", "bad_json", "inconsistent"]


@pytest.mark.parametrize("case", CASES)
def test_bad_input_is_a_file_format_error(datasets, tmp_path, case):
    path, fragments = _bad(case, datasets["capytaine-heave"], tmp_path)
    expect_format_error(lambda: read_cummins_hydro(path), path, *fragments)


def test_missing_file(tmp_path):
    with pytest.raises(FileFormatError, match="no such file"):
        read_cummins_hydro(tmp_path / "absent.nc")
