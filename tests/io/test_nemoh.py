"""Nemoh v2/v3 folder reader: the real folders, unit and multibody variants, bad input."""

from __future__ import annotations

import re
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from cummins import FileFormatError, HydroDataWarning, read_hydro, read_nemoh
from cummins.conventions import RIGID_DOFS

try:  # tests/io may or may not be a package
    from ._expect import expect_format_error, read_expecting
except ImportError:
    from _expect import expect_format_error, read_expecting

RM3 = "rm3_float_v2"
SPHERE = "sphere_v3.0.2"
# Warnings the real folders give (their READMEs: no irregular-frequency removal, RM3 KH.dat
# computed with rho = 1025, RM3 not reciprocal at the irregular frequencies 2.31-2.54 rad/s).
FOLDERS = {
    RM3: {"kh_rho", "asymmetry", "negative_damping", "damping_not_psd"},
    SPHERE: {"negative_damping"},
}


def _quiet(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        return read_nemoh(path, **kw)


@pytest.fixture(scope="module")
def rm3(data_dir):
    return _quiet(data_dir / "nemoh" / RM3)


@pytest.fixture(scope="module")
def sphere(data_dir):
    return _quiet(data_dir / "nemoh" / SPHERE)


def test_every_folder_is_listed(data_dir):
    assert {p.name for p in (data_dir / "nemoh").iterdir() if p.is_dir()} == set(FOLDERS)


@pytest.mark.parametrize("name", sorted(FOLDERS))
def test_real_folder_loads(data_dir, name):
    path = data_dir / "nemoh" / name
    ds = read_expecting(read_nemoh, path, FOLDERS[name])
    assert ds.attrs["source_format"] == "nemoh"
    assert list(ds.influenced_dof.values) == list(RIGID_DOFS)
    assert ds.attrs["rho"] == 1000.0 and ds.attrs["g"] == 9.81
    # Nemoh solves no ω = 0 or ω = ∞ problem: nothing may pretend to be A∞
    assert "added_mass_inf" not in ds and "added_mass_zero" not in ds
    assert ds.excitation_force.shape == (ds.omega.size, 1, 6)
    np.testing.assert_array_equal(ds.wave_direction.values, [0.0])


def test_versions_depth_and_grids(rm3, sphere):
    assert rm3.attrs["nemoh_version"] == 2 and sphere.attrs["nemoh_version"] == 3
    assert rm3.attrs["water_depth"] == 100.0 and sphere.attrs["water_depth"] == 50.0
    # README: RM3 40 values 0.01-3.00 rad/s; sphere 420 values 0.02-8.40 step 0.02
    assert rm3.omega.size == 40 and rm3.omega[0] == 0.01 and rm3.omega[-1] == 3.0
    assert sphere.omega.size == 420
    np.testing.assert_allclose(sphere.omega.values, 0.02 * np.arange(1, 421), rtol=1e-6)


def test_nemoh_cal_path_reads_the_same(data_dir, sphere):
    ds = _quiet(data_dir / "nemoh" / SPHERE / "Nemoh.cal")
    xr.testing.assert_identical(ds, sphere)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        xr.testing.assert_identical(read_hydro(data_dir / "nemoh" / SPHERE), sphere)


def test_zone_is_motion_and_column_is_force(rm3):
    # rm3 RadiationCoefficients.tec, first row: zone 1 (surge motion), column pair 5 (pitch
    # force) = 0.1189604E+07; zone 5 (pitch motion), pair 1 (surge force) = 0.1156643E+07
    A = rm3.added_mass.isel(omega=0)
    assert A.sel(influenced_dof="Pitch", radiating_dof="Surge") == 0.1189604e07
    assert A.sel(influenced_dof="Surge", radiating_dof="Pitch") == 0.1156643e07
    assert A.sel(influenced_dof="Surge", radiating_dof="Surge") == 0.2618410e06


def test_stiffness_inertia_and_the_kh_density_quirk(rm3, sphere):
    # RM3 mesh/KH.dat kept as written (README: C33 = 1025 g Awp although Nemoh.cal has 1000)
    heave = {"influenced_dof": "Heave", "radiating_dof": "Heave"}
    assert rm3.hydrostatic_stiffness.sel(heave) == 0.2856211e07
    assert "inertia_matrix" not in rm3  # v2 has only the hull-shell Inertia_hull.dat: not a mass
    # sphere: Mechanics/Kh.dat (= Mesh/KH.dat) and Mechanics/Inertia.dat
    assert sphere.hydrostatic_stiffness.sel(heave) == 0.7699646e06
    np.testing.assert_array_equal(np.diag(sphere.inertia_matrix.values)[:3], [0.2613639e06] * 3)


def test_irf_tec_is_an_estimate_not_added_mass_inf(rm3, sphere):
    est = rm3.added_mass_inf_estimate
    assert "estimate" in est.attrs["long_name"]
    # README rm3_float_v2: IRF.tec A∞ surge/sway 1.0514e5 kg, heave 1.1120e6, roll/pitch 1.8530e7
    readme = [1.0514e5, 1.0514e5, 1.1120e6, 1.8530e7, 1.8530e7]
    np.testing.assert_allclose(np.diag(est.values)[:5], readme, rtol=1e-4)
    assert "added_mass_inf_estimate" not in sphere  # IRF flag 0 there


@pytest.mark.parametrize("name", sorted(FOLDERS))
def test_excitation_against_fe_dat(data_dir, name, rm3, sphere):
    """ExcitationForce.tec (phase in rad) against Fe.dat (phase in deg): independent files.

    v3's Fe.dat equals the .tec; v2's Fe.dat holds -phase - 90 deg (a different phase
    reference, cf. the eta = sin(kx - wt) comment in Nemoh's Results.f90). Magnitudes agree.
    """
    ds = rm3 if name == RM3 else sphere
    folder = data_dir / "nemoh" / name
    fe = next(folder.glob("[Rr]esults/Fe.dat"))
    vals = np.loadtxt(fe, skiprows=3, encoding="latin-1")
    mag, deg = vals[:, 1:7], vals[:, 7:13]
    if name == RM3:
        deg = -deg - 90.0
    X_fe = mag * np.exp(1j * np.deg2rad(deg))
    X = ds.excitation_force.isel(wave_direction=0).values
    np.testing.assert_allclose(vals[:, 0], ds.omega.values, atol=5e-5)  # F7.4 labels
    # Fe.dat: 6 significant digits in |F|, 0.01 deg in phase
    tol = np.abs(X_fe) * (1e-5 + np.deg2rad(0.006)) + 1e-12
    assert np.all(np.abs(X - X_fe) <= tol)


@pytest.mark.parametrize("name", sorted(FOLDERS))
def test_long_wave_phases_match_capytaine(data_dir, name, rm3, sphere):
    """At the lowest frequency the .tec phases are Capytaine's e^{-iwt} long-wave limit.

    Capytaine's barge (tests/data/capytaine) at w = 0.05 rad/s, beta = 0: surge -90 deg,
    heave 0 deg, pitch -90 deg (a small body: F_x ~ -i rho g k V, F_z ~ rho g A_wp). The
    Nemoh .tec values kept unchanged give the same, so no conjugation or 90 deg shift is due.
    """
    ds = rm3 if name == RM3 else sphere
    cap = read_expecting(read_hydro, data_dir / "capytaine" / "barge_6dof_deep.nc", {"asymmetry"})
    for d in (ds, cap):
        X = d.excitation_force.isel(omega=0, wave_direction=0)
        phase = np.angle(X.sel(influenced_dof=["Surge", "Heave", "Pitch"]).values, deg=True)
        np.testing.assert_allclose(phase, [-90.0, 0.0, -90.0], atol=0.5)


# ------------------------------------------------------------------ v3 frequency units
def _copy(src: Path, dst: Path, files: list[str]) -> Path:
    for rel in files:
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(src / rel, dst / rel)
    return dst


SPHERE_FILES = ["Nemoh.cal", "Results/RadiationCoefficients.tec", "Results/ExcitationForce.tec",
                "Mechanics/Kh.dat", "Mechanics/Inertia.dat"]


def _rewrite_frequency_column(path: Path, label: str, convert) -> None:
    out = []
    for line in path.read_text().splitlines():
        if line.startswith("VARIABLES"):
            out.append(f'VARIABLES="{label}"')
        elif line.strip() and line.split()[0][0] in "0123456789-.":
            tok = line.split()
            out.append("  ".join([f"{convert(float(tok[0])):.7E}", *tok[1:]]))
        else:
            out.append(line)
    path.write_text("\n".join(out) + "\n")


@pytest.mark.parametrize(
    "label, convert",
    [("f (Hz)", lambda w: w / (2 * np.pi)), ("T (s)", lambda w: 2 * np.pi / w)],
    ids=["Hz", "period"],
)
def test_v3_frequency_column_units(data_dir, tmp_path, sphere, label, convert):
    folder = _copy(data_dir / "nemoh" / SPHERE, tmp_path / "sphere", SPHERE_FILES)
    for f in ("Results/RadiationCoefficients.tec", "Results/ExcitationForce.tec"):
        _rewrite_frequency_column(folder / f, label, convert)
    ds = read_expecting(read_nemoh, folder, {"negative_damping"})
    # the column is printed with 8 significant digits: ω back to ~1e-7
    np.testing.assert_allclose(ds.omega.values, sphere.omega.values, rtol=2e-7)
    # a period column runs downwards; the reader sorts ascending and keeps A, B with their ω
    np.testing.assert_array_equal(ds.added_mass.values, sphere.added_mass.values)
    np.testing.assert_array_equal(ds.radiation_damping.values, sphere.radiation_damping.values)
    np.testing.assert_array_equal(ds.excitation_force.values, sphere.excitation_force.values)


# ------------------------------------------------------------------ several bodies
def _write_multibody(folder: Path, A: np.ndarray, B: np.ndarray, w: np.ndarray, X: np.ndarray,
                     beta_deg: list[float]) -> None:
    folder.mkdir()
    (folder / "results").mkdir()
    dof_lines = ["1 1. 0. 0. 0. 0. 0.", "1 0. 1. 0. 0. 0. 0.", "1 0. 0. 1. 0. 0. 0.",
                 "2 1. 0. 0. {x} 0. -1.", "2 0. 1. 0. {x} 0. -1.", "2 0. 0. 1. {x} 0. -1."]
    cal = ["--- Environment ---", "1025.0 ! RHO", "9.81 ! G", "0. ! DEPTH", "0. 0. ! XEFF YEFF",
           "--- Description of floating bodies ---", "2 ! Number of bodies"]
    for b, x in ((1, -5.0), (2, 5.0)):
        cal += [f"--- Body {b} ---", f"mesh\\body{b}.dat", "100 50", "6 ! dofs"]
        cal += [d.format(x=x) for d in dof_lines]
        cal += ["6 ! forces"] + [d.format(x=x) for d in dof_lines] + ["0 ! additional lines"]
    cal += ["--- Load cases to be solved ---", f"{w.size} {w[0]} {w[-1]} ! freqs (rad/s)",
            f"{len(beta_deg)} {beta_deg[0]} {beta_deg[-1]} ! directions (deg)",
            "--- Post processing ---", "0 0.1 10. ! IRF"]
    (folder / "Nemoh.cal").write_text("\n".join(cal) + "\n")
    n = A.shape[1]
    head = ['VARIABLES="w (rad/s)"']
    head += [f'"A   {k // 6 + 1}   {k % 6 + 1}" "B   {k // 6 + 1}   {k % 6 + 1}"' for k in range(n)]
    lines = list(head)
    for j in range(n):
        lines.append(f'Zone t="Motion of body {j // 6 + 1} in DoF {j % 6 + 1}",I= {w.size},F=POINT')
        for i in range(w.size):
            vals = [w[i]] + [v for k in range(n) for v in (A[i, k, j], B[i, k, j])]
            lines.append(" ".join(f"{v:.17e}" for v in vals))
    (folder / "results" / "RadiationCoefficients.tec").write_text("\n".join(lines) + "\n")
    lines = list(head)
    for b, beta in enumerate(beta_deg):
        lines.append(f'Zone t="Excitation force - beta = {beta:8.3f} deg",I= {w.size},F=POINT')
        for i in range(w.size):
            vals = [w[i]] + [v for k in range(n) for v in (abs(X[i, b, k]), np.angle(X[i, b, k]))]
            lines.append(" ".join(f"{v:.17e}" for v in vals))
    (folder / "results" / "ExcitationForce.tec").write_text("\n".join(lines) + "\n")


def test_two_bodies_give_body_prefixed_dofs_and_the_right_entries(tmp_path):
    rng = np.random.default_rng(7)
    w = np.array([0.2, 0.5, 1.0, 2.0])
    n = 12
    # diagonally dominant, deliberately non-reciprocal so that a transposition would show
    A = rng.uniform(-1, 1, (w.size, n, n)) + 20 * np.eye(n)
    B = rng.uniform(0, 1, (w.size, n, n)) + 20 * np.eye(n)
    X = rng.normal(size=(w.size, 2, n)) + 1j * rng.normal(size=(w.size, 2, n))
    folder = tmp_path / "two"
    _write_multibody(folder, A, B, w, X, [0.0, 90.0])
    (folder / "Mechanics").mkdir()
    K = np.diag(np.arange(1.0, 13.0)) * 1e5
    np.savetxt(folder / "Mechanics" / "Kh.dat", K, fmt="%15.7E")  # v3: one (6 Nbody)^2 matrix
    ds = read_expecting(read_nemoh, folder, {"asymmetry"})
    np.testing.assert_array_equal(ds.hydrostatic_stiffness.values, K)
    assert list(ds.influenced_dof.values) == [f"body{b}__{d}" for b in (1, 2) for d in RIGID_DOFS]
    np.testing.assert_array_equal(ds.added_mass.values, A)
    np.testing.assert_array_equal(ds.radiation_damping.values, B)
    # |F| e^{i angle}: rounding of the polar form only
    np.testing.assert_allclose(ds.excitation_force.values, X, rtol=1e-14)
    np.testing.assert_allclose(ds.wave_direction.values, [0.0, np.pi / 2], rtol=1e-15)
    assert ds.attrs["water_depth"] == np.inf  # DEPTH 0 = infinite
    assert ds.attrs["rho"] == 1025.0


# ------------------------------------------------------------------ bad input
RM3_FILES = ["Nemoh.cal", "results/RadiationCoefficients.tec", "results/ExcitationForce.tec",
             "mesh/KH.dat"]
RAD = "results/RadiationCoefficients.tec"
EXC = "results/ExcitationForce.tec"


def _edit_line(path: Path, lineno: int, edit) -> None:
    lines = path.read_text().splitlines()
    lines[lineno - 1] = edit(lines[lineno - 1])
    path.write_text("\n".join(lines) + "\n")


def _set_token(k: int, value: str):
    def edit(line: str) -> str:
        tok = line.split()
        tok[k] = value
        return "  ".join(tok)

    return edit


# case -> (file edited, edit(folder) returning nothing, expected fragments, expected line)
def _case(name: str, folder: Path):
    rad, exc, cal = folder / RAD, folder / EXC, folder / "Nemoh.cal"
    if name == "truncated_line":
        _edit_line(rad, 20, lambda t: "  ".join(t.split()[:6]))
        return rad, ("expected 13 numbers per row", "found 6"), 20
    if name == "text_in_number":
        _edit_line(rad, 21, _set_token(3, "abc"))
        return rad, ("'abc' is not a number",), 21
    if name == "extra_column":
        _edit_line(rad, 22, lambda t: t + "  0.1000000E+01")
        return rad, ("expected 13 numbers per row", "found 14"), 22
    if name == "nan_value":
        _edit_line(rad, 23, _set_token(2, "NaN"))
        return rad, ("NaN or infinite",), 23
    if name == "inf_in_excitation":
        _edit_line(exc, 12, _set_token(1, "Infinity"))
        return exc, ("NaN or infinite",), 12
    if name == "truncated_file":
        lines = rad.read_text().splitlines()
        rad.write_text("\n".join(lines[:-3]) + "\n")
        return rad, ("promises I=40 rows, found 37", "truncated"), None
    if name == "empty_file":
        rad.write_text("")
        return rad, ("is empty",), None
    if name == "binary_file":
        rad.write_bytes(bytes(range(256)) * 4)
        return rad, ("binary file",), None
    if name == "unrelated_text":
        rad.write_text("hello world\nthis is not tecplot\n")
        return rad, ("expected a Tecplot file starting with VARIABLES",), 1
    if name == "missing_radiation":
        rad.unlink()
        return rad, ("RadiationCoefficients.tec is missing", "post-processor"), None
    if name == "missing_zone":
        lines = rad.read_text().splitlines()
        rad.write_text("\n".join(lines[: 7 + 5 * 41]) + "\n")
        return rad, ("has 5 zones", "6 DOFs"), None
    if name == "zones_swapped":
        _edit_line(rad, 49, lambda t: t.replace("DoF   2", "DoF   3"))
        return rad, ("out of order", "expected body 1, DoF 2"), 49
    if name == "capytaine_imitation":
        _edit_line(rad, 8, lambda t: 'Zone t="Surge",I=    40,F=POINT')
        return rad, ("not 'Motion of body <b> in DoF <k>'", "Capytaine"), 8
    if name == "unknown_frequency_unit":
        _edit_line(rad, 1, lambda t: 'VARIABLES="x (furlongs)"')
        return rad, ("cannot tell the unit of the frequency column",), 8
    if name == "phase_in_degrees":
        _edit_line(exc, 10, _set_token(6, "-0.9000000E+02"))
        return exc, ("exceeds pi", "degrees"), 10
    if name == "excitation_other_frequencies":
        _edit_line(exc, 9, _set_token(0, "0.2000000E-01"))
        return exc, ("other frequencies",), None
    if name == "cal_text_for_rho":
        _edit_line(cal, 2, lambda t: "thousand ! RHO")
        return cal, ("water density RHO",), 2
    if name == "cal_nan_depth":
        _edit_line(cal, 4, lambda t: "NaN ! DEPTH")
        return cal, ("expected finite number(s)", "water depth"), 4
    if name == "cal_truncated":
        lines = cal.read_text().splitlines()
        cal.write_text("\n".join(lines[:15]) + "\n")
        return cal, ("truncated",), 15
    if name == "cal_missing":
        cal.unlink()
        return folder, ("has no Nemoh.cal",), None
    if name == "cal_unrelated":
        cal.write_text("just some text\n")
        return cal, ("expected a '--- Environment ---' section line",), 1
    if name == "cal_bad_dof_type":
        _edit_line(cal, 12, lambda t: "3 1. 0. 0. 0. 0. 0. ! Surge")
        return cal, ("type 3 is not 1 (translation) or 2 (rotation)",), 12
    if name == "kh_wrong_shape":
        kh = folder / "mesh/KH.dat"
        lines = kh.read_text().splitlines()
        kh.write_text("\n".join(lines[:5]) + "\n")
        return kh, ("expected a square matrix, got 5 x 6",), None
    if name == "kh_text":
        kh = folder / "mesh/KH.dat"
        _edit_line(kh, 3, _set_token(2, "x"))
        return kh, ("expected a row of numbers",), 3
    raise AssertionError(name)


CASES = [
    "truncated_line",
    "text_in_number",
    "extra_column",
    "nan_value",
    "inf_in_excitation",
    "truncated_file",
    "empty_file",
    "binary_file",
    "unrelated_text",
    "missing_radiation",
    "missing_zone",
    "zones_swapped",
    "capytaine_imitation",
    "unknown_frequency_unit",
    "phase_in_degrees",
    "excitation_other_frequencies",
    "cal_text_for_rho",
    "cal_nan_depth",
    "cal_truncated",
    "cal_missing",
    "cal_unrelated",
    "cal_bad_dof_type",
    "kh_wrong_shape",
    "kh_text",
]


@pytest.mark.parametrize("case", CASES)
def test_bad_input_is_a_file_format_error(data_dir, tmp_path, case):
    folder = _copy(data_dir / "nemoh" / RM3, tmp_path / "rm3", RM3_FILES)
    target, fragments, line = _case(case, folder)
    expect_format_error(lambda: read_nemoh(folder), target, *fragments, line=line)


def test_the_corpus_folder_itself_reads(data_dir, tmp_path):
    # the bad-input cases start from a good copy: it must read (no Hydrostatics.dat: no KH check)
    folder = _copy(data_dir / "nemoh" / RM3, tmp_path / "rm3", RM3_FILES)
    ds = read_expecting(read_nemoh, folder, {"asymmetry", "negative_damping", "damping_not_psd"})
    assert ds.omega.size == 40


def test_missing_path_and_wrong_arguments(data_dir, tmp_path):
    with pytest.raises(FileFormatError, match="no such file or folder"):
        read_nemoh(tmp_path / "nothing")
    folder = data_dir / "nemoh" / SPHERE
    expect_format_error(lambda: read_nemoh(folder, rho=1025.0), folder / "Nemoh.cal",
                        "rho = 1000", "drop the argument")


@pytest.mark.parametrize(("name", "line"), [
    ("rm3_float_v2", "41\t0.01\t3\t\t! Number of wave frequencies, Min, and Max (rad/s)\n"),
    ("sphere_v3.0.2", "1   421\t0.02\t8.4\t\t! Freq type, Number of wave frequencies, Min, Max\n"),
])
def test_a_nemoh_cal_that_asks_for_other_frequencies_is_said(data_dir, tmp_path, name, line):
    # LHEEA's NonSymmetrical verification case: its Nemoh.cal asks for 41 frequencies, its
    # RadiationCoefficients.tec holds 40 (another run of the case); the results are read, and
    # the mismatch is said with the line of Nemoh.cal (v2: Nw first; v3: after the unit)
    folder = tmp_path / name
    shutil.copytree(data_dir / "nemoh" / name, folder)
    cal = folder / "Nemoh.cal"
    lines = cal.read_text().splitlines(keepends=True)
    assert "wave frequencies" in lines[26]
    ref = _quiet(data_dir / "nemoh" / name)
    assert not [w for w in _warnings_of(folder) if "asks for" in str(w.message)]
    lines[26] = line
    cal.write_text("".join(lines))
    said = [str(w.message) for w in _warnings_of(folder)
            if issubclass(w.category, HydroDataWarning) and "asks for" in str(w.message)]
    assert len(said) == 1, said
    assert re.search(rf"Nemoh\.cal, line 27: Nemoh\.cal asks for 4\d+ wave frequencies but "
                     rf"RadiationCoefficients\.tec holds {ref.sizes['omega']} ", said[0])
    np.testing.assert_array_equal(_quiet(folder)["added_mass"].values,
                                  ref["added_mass"].values)


def _warnings_of(folder):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        read_nemoh(folder)
    return caught
