"""WEC-Sim BEMIO .h5 reader: the real files, the Nemoh cross-check, layout variants, bad input."""

from __future__ import annotations

import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
import xarray as xr

from cummins import FileFormatError, HydroDataWarning, read_bemio, read_hydro, read_nemoh
from cummins.conventions import RIGID_DOFS

try:  # tests/io may or may not be a package
    from ._expect import expect_format_error, read_expecting
except ImportError:
    from _expect import expect_format_error, read_expecting

# Both files carry irregular-frequency damage (README: rm3 from a Nemoh run without removal;
# wavestar's B_ii dips below zero above 35 rad/s) and non-reciprocal pairs.
FILES = {
    "wavestar.h5": {"asymmetry", "negative_damping", "damping_not_psd"},
    "rm3nemoh.h5": {"asymmetry", "negative_damping", "damping_not_psd"},
}


def _quiet(reader, path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        return reader(path, **kw)


@pytest.fixture(scope="module")
def wavestar(data_dir):
    return _quiet(read_bemio, data_dir / "bemio" / "wavestar.h5")


@pytest.fixture(scope="module")
def rm3(data_dir):
    return _quiet(read_bemio, data_dir / "bemio" / "rm3nemoh.h5")


def test_every_file_is_listed(data_dir):
    assert {p.name for p in (data_dir / "bemio").glob("*.h5")} == set(FILES)


@pytest.mark.parametrize("name", sorted(FILES))
def test_real_file_loads(data_dir, name):
    path = data_dir / "bemio" / name
    ds = read_expecting(read_bemio, path, FILES[name])
    assert ds.attrs["source_format"] == "bemio" and ds.attrs["source_file"] == str(path)
    assert list(ds.influenced_dof.values) == list(RIGID_DOFS)
    np.testing.assert_array_equal(ds.wave_direction.values, [0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        xr.testing.assert_identical(read_hydro(path), ds)


def test_wavestar_values_from_the_wamit_out(data_dir, wavestar):
    """Figures of tests/data/bemio/README.md (as in wavestar.out), times rho, g."""
    rho, g = 1000.0, 9.80665
    assert wavestar.attrs["rho"] == rho and wavestar.attrs["g"] == g
    assert wavestar.attrs["water_depth"] == 0.65
    A, Ainf = wavestar.added_mass, wavestar.added_mass_inf  # WAMIT source: exact A∞
    assert "added_mass_inf_estimate" not in wavestar
    assert Ainf.sel(influenced_dof="Heave", radiating_dof="Heave") == 2.145409e-3 * rho
    # ω = 2π/31.41593 s is the lowest frequency
    assert A.isel(omega=0).sel(influenced_dof="Heave", radiating_dof="Heave") == 5.326885e-3 * rho
    # [i, j] = WAMIT's (force I, motion J): A15 = -4.789817e-5, A51 = -4.790102e-5
    assert A.isel(omega=0).sel(influenced_dof="Surge", radiating_dof="Pitch") == -4.789817e-5 * rho
    assert A.isel(omega=0).sel(influenced_dof="Pitch", radiating_dof="Surge") == -4.790102e-5 * rho
    C = wavestar.hydrostatic_stiffness.sel(influenced_dof="Heave", radiating_dof="Heave")
    assert C == pytest.approx(0.051648 * rho * g, rel=1e-15)  # order of the products
    with h5py.File(data_dir / "bemio" / "wavestar.h5") as f:
        w = f["simulation_parameters/w"][()].ravel()
        b = f["body1/hydro_coeffs/radiation_damping/all"][()]
        re = f["body1/hydro_coeffs/excitation/re"][()]
        im = f["body1/hydro_coeffs/excitation/im"][()]
    B = rho * w[:, None, None] * np.moveaxis(b, 2, 0)
    np.testing.assert_array_equal(wavestar.radiation_damping.values, B)
    # e^{+iωt} in the file -> conjugate
    X = wavestar.excitation_force.isel(wave_direction=0).values
    np.testing.assert_array_equal(X, rho * g * (re[:, 0, :].T - 1j * im[:, 0, :].T))
    assert wavestar.attrs["excitation_convention_source"].startswith("exp(+i omega t)")


def test_rm3_h5_equals_the_nemoh_folder_it_came_from(data_dir, rm3):
    """Same A, B, stiffness, excitation, A∞ estimate as tests/data/nemoh/rm3_float_v2.

    The README checked every array equal after BEMIO's normalisation, so the only differences
    allowed are the rounding of ρ·(x/ρ) and ρω·(x/(ρω)): a few ulp.
    """
    nemoh = _quiet(read_nemoh, data_dir / "nemoh" / "rm3_float_v2")
    np.testing.assert_array_equal(rm3.omega.values, nemoh.omega.values)
    np.testing.assert_array_equal(rm3.wave_direction.values, nemoh.wave_direction.values)
    for var in ("added_mass", "radiation_damping", "hydrostatic_stiffness", "excitation_force",
                "added_mass_inf_estimate"):
        a, b = rm3[var].values, nemoh[var].values
        rel = np.abs(a - b).max() / np.abs(b).max()
        assert rel < 1e-15, (var, rel)
    # the KH ρ = 1025 quirk survives in both: C33 = KH.dat, not 1000 g A_wp = 2.786546e6
    C33 = rm3.hydrostatic_stiffness.sel(influenced_dof="Heave", radiating_dof="Heave")
    assert C33 == pytest.approx(2.856211e6, rel=1e-15)
    # A∞ of a Nemoh source is an estimate and stays out of added_mass_inf
    assert "added_mass_inf" not in rm3 and "added_mass_inf_estimate" in rm3
    # Nemoh-sourced [zone i, column j] transposed to [force, motion]: as in the Nemoh reader
    A0 = rm3.added_mass.isel(omega=0)
    A51 = A0.sel(influenced_dof="Pitch", radiating_dof="Surge")
    assert A51 == pytest.approx(1.189604e6, rel=1e-15)
    assert rm3.attrs["index_order_source"].endswith("transposed")
    # old Python BEMIO kept Nemoh's e^{-iωt} phases: no conjugation
    assert rm3.attrs["excitation_convention_source"].startswith("exp(-i omega t)")
    assert rm3.attrs["water_depth"] == 100.0


# ------------------------------------------------------------------ synthetic files
def _write(path: Path, *, A, B, w, X=None, C=None, Ainf=None, beta=(0.0,), beta_units="deg",
           rho=1000.0, g=9.81, depth=50.0, code="WAMIT", python=False, scaled=False,
           body_rows=None) -> Path:
    """A BEMIO file in the MATLAB (2-D scalars, byte strings) or Python (0-D, vlen) layout.

    A, B: (N, N, nf) [i, j, f]; X: (N, nbeta, nf); C: (N, N) block diagonal; stored as given.
    """
    n = A.shape[0]
    body_rows = body_rows or [n]

    def put(key, value, **attrs):
        value = np.asarray(value) if not isinstance(value, (str, bytes)) else value
        if not python and isinstance(value, np.ndarray) and value.ndim < 2:
            value = value.reshape(-1, 1)
        d = f.create_dataset(key, data=value)
        for k, v in attrs.items():
            d.attrs[k] = v

    with h5py.File(path, "w") as f:
        put("bem_data/code", code if python else np.bytes_(code))
        if python:
            put("bemio_information/version", "1.1")
        put("simulation_parameters/w", w, units="rad/s")
        put("simulation_parameters/T", 2 * np.pi / w)
        put("simulation_parameters/rho", rho)
        put("simulation_parameters/g", g)
        if isinstance(depth, str):
            put("simulation_parameters/water_depth", depth if python else np.bytes_(depth))
        else:
            put("simulation_parameters/water_depth", depth)
        put("simulation_parameters/scaled", bool(scaled) if python else float(scaled))
        put("simulation_parameters/wave_dir", np.asarray(beta, dtype=float), units=beta_units)
        r0 = 0
        for b, m in enumerate(body_rows, start=1):
            rows = slice(r0, r0 + m)
            hc = f"body{b}/hydro_coeffs"
            put(f"{hc}/added_mass/all", A[rows])
            put(f"{hc}/radiation_damping/all", B[rows])
            if Ainf is not None:
                put(f"{hc}/added_mass/inf_freq", Ainf[rows])
            if X is not None:
                put(f"{hc}/excitation/re", X[rows].real)
                put(f"{hc}/excitation/im", X[rows].imag)
            if C is not None:
                put(f"{hc}/linear_restoring_stiffness", C[rows, rows])
            put(f"body{b}/properties/name", f"float{b}" if python else np.bytes_(f"float{b}"))
            r0 += m
    return path


def _synthetic(n=6, nf=5, nbeta=1, seed=1):
    rng = np.random.default_rng(seed)
    w = np.linspace(0.3, 1.5, nf)
    sym = lambda M: 0.5 * (M + np.swapaxes(M, 0, 1))  # noqa: E731
    A = sym(rng.uniform(-0.1, 0.1, (n, n, nf))) + 2 * np.eye(n)[:, :, None]
    B = sym(rng.uniform(-0.1, 0.1, (n, n, nf))) + 1 * np.eye(n)[:, :, None]
    X = rng.normal(size=(n, nbeta, nf)) + 1j * rng.normal(size=(n, nbeta, nf))
    C = np.diag(rng.uniform(1, 2, n))
    Ainf = sym(rng.uniform(-0.1, 0.1, (n, n))) + 2 * np.eye(n)
    return dict(A=A, B=B, w=w, X=X, C=C, Ainf=Ainf)


def test_matlab_and_python_layouts_read_alike(tmp_path):
    d = _synthetic()
    a = read_bemio(_write(tmp_path / "m.h5", **d, python=False, depth="infinite"))
    b = read_bemio(_write(tmp_path / "p.h5", **d, python=True, depth="infinite"))
    assert a.attrs["water_depth"] == np.inf  # the string 'infinite' (byte and vlen)
    assert a.attrs["bemio_writer"] == "matlab" and b.attrs["bemio_writer"] == "python"
    b.attrs.update(source_file=a.attrs["source_file"], bemio_writer="matlab")
    xr.testing.assert_identical(a, b)
    rho, g, w = 1000.0, 9.81, d["w"]
    np.testing.assert_allclose(a.added_mass.values, rho * np.moveaxis(d["A"], 2, 0), rtol=1e-15)
    np.testing.assert_allclose(a.radiation_damping.values,
                               rho * w[:, None, None] * np.moveaxis(d["B"], 2, 0), rtol=1e-15)
    np.testing.assert_allclose(a.hydrostatic_stiffness.values, rho * g * d["C"], rtol=1e-15)
    np.testing.assert_allclose(a.added_mass_inf.values, rho * d["Ainf"], rtol=1e-15)
    np.testing.assert_allclose(a.excitation_force.values,
                               rho * g * np.conj(d["X"].transpose(2, 1, 0)), rtol=1e-15)


def test_scaled_file_is_already_dimensional(tmp_path):
    d = _synthetic()
    rho, g, w = 1000.0, 9.81, d["w"]
    ref = read_bemio(_write(tmp_path / "n.h5", **d, python=True))
    dim = dict(d, A=rho * d["A"], B=rho * w * d["B"], C=rho * g * d["C"], X=rho * g * d["X"],
               Ainf=rho * d["Ainf"])
    ds = read_bemio(_write(tmp_path / "s.h5", **dim, python=True, scaled=True))
    assert ds.attrs["bemio_scaled"] == 1
    for var in ("added_mass", "radiation_damping", "hydrostatic_stiffness", "excitation_force",
                "added_mass_inf"):
        np.testing.assert_allclose(ds[var].values, ref[var].values, rtol=1e-14)


def test_two_bodies_rows_per_body_and_dof_names(tmp_path):
    d = _synthetic(n=12, nbeta=2)
    C = np.zeros((12, 12))
    C[:6, :6] = np.diag(np.arange(1.0, 7.0))
    C[6:, 6:] = np.diag(np.arange(7.0, 13.0))
    ds = read_bemio(_write(tmp_path / "two.h5", **dict(d, C=C), beta=(0.0, 90.0), body_rows=[6, 6]))
    assert list(ds.influenced_dof.values) == [f"body{b}__{x}" for b in (1, 2) for x in RIGID_DOFS]
    np.testing.assert_allclose(ds.added_mass.values, 1000.0 * np.moveaxis(d["A"], 2, 0), rtol=1e-15)
    np.testing.assert_allclose(ds.hydrostatic_stiffness.values, 1000.0 * 9.81 * C, rtol=1e-15)
    np.testing.assert_allclose(ds.wave_direction.values, [0.0, np.pi / 2], rtol=1e-15)
    assert ds.attrs["body_names"] == "float1; float2"


def test_nemoh_source_is_transposed_and_its_inf_freq_is_an_estimate(tmp_path):
    d = _synthetic()
    d["A"][0, 4] += 0.05  # non-reciprocal by 2.5 % of the diagonal: shows the index order
    with pytest.warns(HydroDataWarning, match=r"worst pair \(Surge, Pitch\)"):
        ds = read_bemio(_write(tmp_path / "nemoh.h5", **d, code="NEMOH"))
    # stored [motion, force]: the file's [0, 4] (surge zone, pitch force) is A[Pitch, Surge]
    A0 = ds.added_mass.isel(omega=0)
    assert A0.sel(influenced_dof="Pitch", radiating_dof="Surge") == 1000.0 * d["A"][0, 4, 0]
    assert "added_mass_inf" not in ds
    np.testing.assert_allclose(ds.added_mass_inf_estimate.values, 1000.0 * d["Ainf"].T, rtol=1e-15)
    # MATLAB BEMIO flips Nemoh phases to e^{+iωt}: conjugated back
    np.testing.assert_allclose(ds.excitation_force.values,
                               1000.0 * 9.81 * np.conj(d["X"].transpose(2, 1, 0)), rtol=1e-15)


@pytest.mark.parametrize(
    "python, code, units, stored, expected",
    [
        (False, "WAMIT", "deg", [0.0, 30.0], [0.0, np.pi / 6]),
        (False, "CAPYTAINE", "rad", [0.0, 0.5], [0.0, 0.5]),
        (True, "CAPYTAINE", "rad", [0.0, 0.5], [0.0, 0.5]),
        # the old Python writer labels the BEM input's degrees 'rad'
        (True, "NEMOH", "rad", [0.0, 30.0], [0.0, np.pi / 6]),
    ],
)
def test_heading_units(tmp_path, python, code, units, stored, expected):
    d = _synthetic(nbeta=2)
    ds = read_bemio(_write(tmp_path / "b.h5", **d, beta=stored, beta_units=units, python=python,
                           code=code))
    np.testing.assert_allclose(ds.wave_direction.values, expected, rtol=1e-15)


def test_rho_and_ulen_for_wamit_sources(tmp_path):
    d = _synthetic()
    path = _write(tmp_path / "w.h5", **d)
    ref = read_bemio(path)
    # non-dimensional WAMIT values: another ρ re-dimensionalises them
    other = read_bemio(path, rho=1025.0)
    np.testing.assert_allclose(other.added_mass.values, 1.025 * ref.added_mass.values, rtol=1e-15)
    # ULEN = 2: A ~ L^3 (translation), L^4 (mixed), L^5 (rotation); C ~ L^2..L^4; X ~ L^2, L^3
    big = read_bemio(path, ulen=2.0)
    r = big.added_mass_inf.values / ref.added_mass_inf.values
    assert r[0, 0] == 8.0 and r[0, 4] == 16.0 and r[4, 4] == 32.0
    c = np.diag(big.hydrostatic_stiffness.values) / np.diag(ref.hydrostatic_stiffness.values)
    np.testing.assert_array_equal(c, [4, 4, 4, 16, 16, 16])
    x = big.excitation_force.values[0, 0] / ref.excitation_force.values[0, 0]
    np.testing.assert_allclose(x, [4, 4, 4, 8, 8, 8], rtol=1e-15)
    # a Nemoh source was computed at its ρ: another one is an error
    npath = _write(tmp_path / "n.h5", **d, code="NEMOH")
    expect_format_error(lambda: read_bemio(npath, rho=1025.0), npath,
                        "rho = 1000", "drop the argument")


def test_missing_rho_can_be_passed(tmp_path):
    d = _synthetic()
    path = _write(tmp_path / "r.h5", **d)
    ref = read_bemio(path)
    with h5py.File(path, "a") as f:
        del f["simulation_parameters/rho"]
    expect_format_error(lambda: read_bemio(path), path, "/simulation_parameters/rho is missing",
                        "pass rho=")
    xr.testing.assert_identical(read_bemio(path, rho=1000.0), ref)


# ------------------------------------------------------------------ bad input
def _bad(case: str, tmp_path: Path):
    p = tmp_path / f"{case}.h5"
    d = _synthetic()
    if case == "empty":
        p.write_bytes(b"")
        return p, ("is empty",)
    if case == "text":
        p.write_text("VARIABLES = w A B\n0.1 1 2\n")
        return p, ("not an HDF5 file",)
    if case == "binary":
        p.write_bytes(bytes(range(256)) * 16)
        return p, ("not an HDF5 file",)
    if case == "truncated":
        full = _write(tmp_path / "full.h5", **d)
        p.write_bytes(full.read_bytes()[:2000])
        return p, ("cannot be",)
    if case == "no_simulation_parameters":
        with h5py.File(p, "w") as f:
            f["results/data"] = np.zeros(3)
        return p, ("group /simulation_parameters is missing", "results")
    if case == "no_bodies":
        _write(p, **d)
        with h5py.File(p, "a") as f:
            del f["body1"]
        return p, ("no /bodyN groups",)
    if case == "no_added_mass":
        _write(p, **d)
        with h5py.File(p, "a") as f:
            del f["body1/hydro_coeffs/added_mass/all"]
        return p, ("/body1/hydro_coeffs/added_mass/all is missing",)
    if case == "capytaine_excitation_only":
        _write(p, **d, code="Capytaine", python=True)
        with h5py.File(p, "a") as f:
            del f["body1/hydro_coeffs/added_mass"], f["body1/hydro_coeffs/radiation_damping"]
        return p, ("holds no radiation data", "read_capytaine")
    if case == "nan_damping":
        d["B"][1, 1, 2] = np.nan
        _write(p, **d)
        return p, ("/body1/hydro_coeffs/radiation_damping/all", "NaN/inf", "(1, 1, 2)")
    if case == "inf_excitation":
        d["X"][2, 0, 3] = np.inf
        _write(p, **d)
        return p, ("/body1/hydro_coeffs/excitation/re", "NaN/inf")
    if case == "wrong_frequency_count":
        _write(p, **dict(d, w=d["w"][:4]))
        return p, ("/body1/hydro_coeffs/added_mass/all", "4 frequencies")
    if case == "damping_shape":
        _write(p, **dict(d, B=d["B"][:, :5]))
        return p, ("/body1/hydro_coeffs/radiation_damping/all has shape (6, 5, 5)",)
    if case == "depth_text":
        _write(p, **d, depth="deep")
        return p, ("water_depth = 'deep'", "'infinite'")
    if case == "rho_text":
        _write(p, **d)
        with h5py.File(p, "a") as f:
            del f["simulation_parameters/rho"]
            f["simulation_parameters/rho"] = "a lot"
        return p, ("/simulation_parameters/rho holds", "expected numbers")
    if case == "heading_count":
        _write(p, **d, beta=(0.0, 10.0))
        return p, ("2 headings but the excitation has 1",)
    raise AssertionError(case)


CASES = [
    "empty",
    "text",
    "binary",
    "truncated",
    "no_simulation_parameters",
    "no_bodies",
    "no_added_mass",
    "capytaine_excitation_only",
    "nan_damping",
    "inf_excitation",
    "wrong_frequency_count",
    "damping_shape",
    "depth_text",
    "rho_text",
    "heading_count",
]


@pytest.mark.parametrize("case", CASES)
def test_bad_input_is_a_file_format_error(tmp_path, case):
    path, fragments = _bad(case, tmp_path)
    expect_format_error(lambda: read_bemio(path), path, *fragments)


def test_missing_file(tmp_path):
    with pytest.raises(FileFormatError, match="no such file"):
        read_bemio(tmp_path / "absent.h5")


def _frequency_first(path, *, keys=("added_mass/all",), order=(2, 1, 0)):
    """Rewrite body1 datasets ``keys`` with frequency first (axes permuted by ``order``)."""
    with h5py.File(path, "r+") as f:
        for k in keys:
            name = f"body1/hydro_coeffs/{k}"
            data = f[name][()]
            del f[name]
            f[name] = data.transpose(order)
    return path


def test_frequency_first_square_asymmetric_array_is_refused(tmp_path):
    # (nω, 6, 6): [f, j, i] (MATLAB order read unreversed) and [f, i, j] have the same shape;
    # with A non-reciprocal the two readings differ, so neither may be taken silently.
    d = _synthetic()
    d["A"][0, 4] += 0.05
    p = _frequency_first(_write(tmp_path / "f.h5", **d))
    with pytest.raises(FileFormatError, match=r"added_mass/all has shape \(5, 6, 6\).*"
                       r"\[f, j, i\].*\[f, i, j\].*not symmetric"):
        read_bemio(p)


@pytest.mark.parametrize("order", [(2, 1, 0), (2, 0, 1)])
def test_frequency_first_symmetric_array_reads_the_same_either_way(tmp_path, order):
    d = _synthetic()  # symmetric A and B: both readings give the same numbers
    ref = read_bemio(_write(tmp_path / "ref.h5", **d))
    p = _frequency_first(_write(tmp_path / "f.h5", **d),
                         keys=("added_mass/all", "radiation_damping/all"), order=order)
    got = read_bemio(p)
    np.testing.assert_array_equal(got.added_mass.values, ref.added_mass.values)
    np.testing.assert_array_equal(got.radiation_damping.values, ref.radiation_damping.values)


@pytest.mark.filterwarnings("ignore::cummins.errors.HydroDataWarning")  # the asymmetry made here
def test_frequency_first_rows_of_one_body_are_told_by_shape(tmp_path):
    # two bodies: body1's rows are (6, 12, nω); stored (nω, 12, 6) it can only be [f, j, i],
    # stored (nω, 6, 12) only [f, i, j]
    d = _synthetic(n=12)
    d["A"][0, 7] += 0.05
    ref = read_bemio(_write(tmp_path / "ref.h5", **d, body_rows=[6, 6]))
    for order in ((2, 1, 0), (2, 0, 1)):
        p = _frequency_first(_write(tmp_path / f"f{order}.h5", **d, body_rows=[6, 6]),
                             keys=("added_mass/all", "radiation_damping/all"), order=order)
        got = read_bemio(p)
        np.testing.assert_array_equal(got.added_mass.values, ref.added_mass.values)
