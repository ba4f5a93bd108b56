"""WAMIT reader: published values, block order, several bodies, constants, bad input."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import cummins
from cummins.errors import FileFormatError

ROT = ("Roll", "Pitch", "Yaw")


def _is_rot(name: str) -> bool:
    return name.split("__")[-1] in ROT


# ---------------------------------------------------------------------------------------------
# Real data: the paper's semi-submersible (tests/data/mss/semisub, WAMIT v6.3)


@pytest.fixture(scope="module")
def semisub(data_dir: Path):
    return cummins.read_wamit(data_dir / "mss" / "semisub" / "semisub.1")


def test_semisub_published_values(semisub):
    # Issue 2 / paper section 10.1: A33(inf) = 5.9291e7 kg, B33(2*pi/4.5) = 3.134e6 kg/s; the
    # tolerances are half a unit of the last published digit.
    a33 = semisub["added_mass_inf"].sel(influenced_dof="Heave", radiating_dof="Heave").item()
    assert abs(a33 - 5.9291e7) <= 0.00005e7
    w = semisub["omega"].values
    k = int(np.argmin(np.abs(w - 2 * np.pi / 4.5)))
    # PER = 4.5 s is written with 7 digits, so ω is exact to rounding of 2π/4.5.
    assert w[k] == pytest.approx(2 * np.pi / 4.5, rel=1e-12)
    b33 = semisub["radiation_damping"].isel(omega=k).sel(
        influenced_dof="Heave", radiating_dof="Heave"
    ).item()
    assert abs(b33 - 3.134e6) <= 0.0005e6


def test_semisub_constants_and_companions(semisub):
    # .out gives rho = 1025, g = 9.81, ULEN = 1, infinite depth (tests/data/mss/README.md).
    assert semisub.attrs["rho"] == 1025.0
    assert semisub.attrs["g"] == 9.81
    assert semisub.attrs["water_depth"] == np.inf
    assert semisub.attrs["source_format"] == "wamit"
    assert semisub.sizes["omega"] == 29  # 29 periods 4.5-100 s, plus PER = -1 and PER = 0
    assert "added_mass_zero" in semisub and "added_mass_inf" in semisub
    # .hst: C33 = 9.731387E+02 * rho * g (L = 1).
    c33 = semisub["hydrostatic_stiffness"].sel(influenced_dof="Heave", radiating_dof="Heave")
    assert c33.item() == pytest.approx(9.731387e2 * 1025 * 9.81, rel=1e-12)
    # .frc (alternative form 2) mass matrix: m = 51979800 kg, M15 = -25989900 kg m (z_g = -0.5).
    M = semisub["inertia_matrix"]
    assert M.sel(influenced_dof="Surge", radiating_dof="Surge").item() == 51979800.0
    assert M.sel(influenced_dof="Surge", radiating_dof="Pitch").item() == -25989900.0
    # 19 headings 0..180 deg in the .3 file, stored in rad.
    np.testing.assert_allclose(semisub["wave_direction"].values, np.deg2rad(np.arange(0, 181, 10)))


def test_semisub_excitation_conjugated(semisub, data_dir: Path):
    # .3 line "0.450000E+01 0.000000E+00 3 ... 7.847429E+01 -2.327975E+02" (Re, Im in e^{+iωt}):
    # X = conj(Re + i Im) * rho * g (heave force, L^2 = 1).
    X = semisub["excitation_force"]
    k = int(np.argmin(np.abs(semisub["omega"].values - 2 * np.pi / 4.5)))
    x = X.isel(omega=k, wave_direction=0).sel(influenced_dof="Heave").item()
    assert x == pytest.approx((7.847429e1 + 2.327975e2j) * 1025 * 9.81, rel=1e-12)


def test_semisub_zero_couplings(semisub):
    # Fore-aft and port-starboard symmetric hull: tests/data/mss/README.md.
    names = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
    expected = {(1, 1), (1, 5), (2, 2), (2, 4), (3, 3), (4, 4), (5, 5), (6, 6), (5, 1), (4, 2)}
    got = {(names.index(i) + 1, names.index(j) + 1) for i, j in cummins.nonzero_couplings(semisub)}
    assert got == expected


def test_haskind_dot2_when_no_dot3(semisub, data_dir: Path, tmp_path: Path):
    src = data_dir / "mss" / "semisub"
    for suffix in (".1", ".out"):
        shutil.copy(src / f"semisub{suffix}", tmp_path / f"semisub{suffix}")
    shutil.copy(src / "semisub.3", tmp_path / "semisub.2")  # same layout as .3
    ds = cummins.read_wamit(tmp_path / "semisub.1")
    assert ds.attrs["wamit_excitation_file"] == "semisub.2"
    np.testing.assert_array_equal(ds["excitation_force"].values,
                                  semisub["excitation_force"].values)


def test_sibling_file_reads_the_same_case(semisub, data_dir: Path):
    other = cummins.read_wamit(data_dir / "mss" / "semisub" / "semisub.out")
    np.testing.assert_array_equal(other["added_mass"].values, semisub["added_mass"].values)
    assert other.attrs["source_file"].endswith("semisub.1")


# ---------------------------------------------------------------------------------------------
# Block order and header lines


def test_shuffled_blocks_and_header(data_dir: Path, tmp_path: Path):
    src = (data_dir / "mss" / "semisub" / "semisub.1").read_text()
    lines = [ln for ln in src.splitlines() if ln.strip()]
    blocks: dict[str, list[str]] = {}
    for ln in lines:
        blocks.setdefault(ln.split()[0], []).append(ln)
    keys = list(blocks)
    rng = np.random.default_rng(2)
    rng.shuffle(keys)
    assert keys[:2] != list(blocks)[:2]  # really reordered: -1 and 0 no longer first
    body = []
    for key in keys:
        block = list(blocks[key])
        rng.shuffle(block)
        body += block
    header = ["WAMIT  semisub  (header written by NUMHDR=1)", "PER  I  J  Abar  Bbar"]
    (tmp_path / "shuffled.1").write_text("\n".join(header + body) + "\n")
    (tmp_path / "plain.1").write_text(src)
    kw = dict(rho=1025.0, g=9.81, ulen=1.0)
    a = cummins.read_wamit(tmp_path / "shuffled.1", **kw)
    b = cummins.read_wamit(tmp_path / "plain.1", **kw)
    for var in ("added_mass", "radiation_damping", "added_mass_inf", "added_mass_zero"):
        np.testing.assert_array_equal(a[var].values, b[var].values)
    np.testing.assert_array_equal(a["omega"].values, b["omega"].values)
    assert np.all(np.diff(a["omega"].values) > 0)


# ---------------------------------------------------------------------------------------------
# Several bodies, exponents of L, .out / .gdf / .cfg handling (synthetic files, known truth


def _write_case(folder: Path, *, ulen: float, rho: float, g: float, n: int = 12, seed: int = 0):
    """A synthetic WAMIT case with n modes; returns the non-dimensional truth."""
    rng = np.random.default_rng(seed)
    periods = np.array([20.0, 8.0, 12.5])  # not sorted on purpose
    nf = periods.size
    Abar = rng.normal(size=(nf + 2, n, n))
    Abar = Abar + np.swapaxes(Abar, 1, 2)
    Bbar = rng.normal(size=(nf, n, n))
    Bbar = Bbar + np.swapaxes(Bbar, 1, 2)
    for k in range(n):
        Abar[:, k, k] = 5 + np.abs(Abar[:, k, k])
        Bbar[:, k, k] = 5 + np.abs(Bbar[:, k, k])
    # zero couplings: WAMIT leaves them out of the file
    j0 = 7 if n > 7 else 1
    Abar[:, 0, j0] = Abar[:, j0, 0] = 0.0
    Bbar[:, 0, j0] = Bbar[:, j0, 0] = 0.0
    lines = []
    for blk, per in ((nf, -1.0), (nf + 1, 0.0)):
        for i in range(n):
            for j in range(n):
                if Abar[blk, i, j] != 0:
                    lines.append(f"{per: .6E} {i + 1:5d} {j + 1:5d} {Abar[blk, i, j]: .12E}")
    for f, per in enumerate(periods):
        for i in range(n):
            for j in range(n):
                if Abar[f, i, j] != 0 or Bbar[f, i, j] != 0:
                    lines.append(
                        f"{per: .6E} {i + 1:5d} {j + 1:5d} {Abar[f, i, j]: .12E} "
                        f"{Bbar[f, i, j]: .12E}"
                    )
    (folder / "multi.1").write_text("\n".join(lines) + "\n")
    betas = [0.0, 90.0]
    Xbar = rng.normal(size=(nf, 2, n)) + 1j * rng.normal(size=(nf, 2, n))
    l3 = []
    for f, per in enumerate(periods):
        for b, beta in enumerate(betas):
            for i in range(n):
                x = Xbar[f, b, i]
                l3.append(
                    f"{per: .6E} {beta: .6E} {i + 1:5d} {abs(x): .12E} "
                    f"{np.degrees(np.angle(x)): .12E} {x.real: .12E} {x.imag: .12E}"
                )
    (folder / "multi.3").write_text("\n".join(l3) + "\n")
    Cbar = rng.normal(size=(n, n))
    (folder / "multi.hst").write_text(
        "\n".join(f"{i + 1} {j + 1} {Cbar[i, j]: .12E}" for i in range(n) for j in range(n)) + "\n"
    )
    return periods, Abar, Bbar, Xbar, betas, Cbar


def test_multibody_12_dof_and_length_scale(tmp_path: Path):
    rho, g, L = 1000.0, 9.80665, 2.5
    periods, Abar, Bbar, Xbar, betas, Cbar = _write_case(tmp_path, ulen=L, rho=rho, g=g)
    # the synthetic B (arbitrary numbers) is not positive semidefinite as a 12 x 12 matrix: the
    # reader says so, and the test is about the layout
    with pytest.warns(cummins.HydroDataWarning, match="not positive semidefinite"):
        ds = cummins.read_wamit(tmp_path / "multi.1", rho=rho, g=g, ulen=L)
    names = [str(d) for d in ds["influenced_dof"].values]
    assert names[:6] == [f"body1__{d}" for d in ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")]
    assert names[6:] == [f"body2__{d}" for d in ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")]
    order = np.argsort(2 * np.pi / periods)
    w = (2 * np.pi / periods)[order]
    np.testing.assert_allclose(ds["omega"].values, w, rtol=1e-15)
    # Truth built from the DOF names (formats.md §1.2-1.4): k = 3 + number of rotations.
    rot = np.array([_is_rot(d) for d in names], dtype=int)
    k1 = 3 + rot[:, None] + rot[None, :]
    A = Abar[:3][order] * rho * L**k1
    B = Bbar[order] * rho * L**k1 * w[:, None, None]
    np.testing.assert_allclose(ds["added_mass"].values, A, rtol=1e-12)
    np.testing.assert_allclose(ds["radiation_damping"].values, B, rtol=1e-12)
    np.testing.assert_allclose(ds["added_mass_zero"].values, Abar[3] * rho * L**k1, rtol=1e-12)
    np.testing.assert_allclose(ds["added_mass_inf"].values, Abar[4] * rho * L**k1, rtol=1e-12)
    # coupling body1__Surge / body2__Sway was left out of the file: zero
    assert ds["added_mass"].values[:, 0, 7].tolist() == [0.0, 0.0, 0.0]
    C = Cbar * rho * g * L ** (2 + rot[:, None] + rot[None, :])
    np.testing.assert_allclose(ds["hydrostatic_stiffness"].values, C, rtol=1e-12)
    X = np.conj(Xbar[order]) * rho * g * L ** (2 + rot)[None, None, :]
    np.testing.assert_allclose(ds["excitation_force"].values, X, rtol=1e-12)
    np.testing.assert_allclose(ds["wave_direction"].values, np.deg2rad(betas))


def test_constants_from_out_and_gdf(tmp_path: Path):
    rho, g, L = 1000.0, 9.80665, 2.5
    periods, Abar, *_ = _write_case(tmp_path, ulen=L, rho=rho, g=g, n=6)
    ref = cummins.read_wamit(tmp_path / "multi.1", rho=rho, g=g, ulen=L)
    (tmp_path / "multi.out").write_text(
        " header\n Gravity:     9.80665                Length scale:        2.50000\n"
        " Water depth:        infinite       Water density:     1000.00000\n"
    )
    got = cummins.read_wamit(tmp_path / "multi.1")
    np.testing.assert_array_equal(got["added_mass"].values, ref["added_mass"].values)
    assert (got.attrs["rho"], got.attrs["g"]) == (rho, g)
    # explicit arguments win over .out
    other = cummins.read_wamit(tmp_path / "multi.1", rho=1025.0)
    np.testing.assert_allclose(other["added_mass"].values, ref["added_mass"].values * 1.025)
    # .gdf gives ULEN and g, not rho: the message asks for rho only
    (tmp_path / "multi.out").unlink()
    (tmp_path / "multi.gdf").write_text("title\n2.5  9.80665   ULEN GRAV\n0 0 ISX ISY\n")
    with pytest.raises(FileFormatError) as err:
        cummins.read_wamit(tmp_path / "multi.1")
    msg = str(err.value)
    assert "pass rho=" in msg and "ulen=" not in msg and "g=" not in msg.replace("rho=", "")
    assert cummins.read_wamit(tmp_path / "multi.1", rho=rho)["added_mass"].equals(ref["added_mass"])


def test_missing_constants_say_which_argument(data_dir: Path):
    # Capytaine's WAMIT export has no .out or .gdf (tests/data/wamit_from_capytaine/README.md).
    with pytest.raises(FileFormatError) as err:
        cummins.read_wamit(data_dir / "wamit_from_capytaine" / "barge.1")
    msg = str(err.value)
    assert "barge.1" in msg
    for arg in ("rho=", "g=", "ulen="):
        assert arg in msg


def test_fpso_out_has_no_density(data_dir: Path):
    # WAMIT v6.3 printed no "Water density:" for the FPSO and its .frc is form 1.
    with pytest.raises(FileFormatError, match=r"pass rho=\.\.\. \(water density, kg/m\^3\)$"):
        cummins.read_wamit(data_dir / "mss" / "fpso" / "fpso.1")


def _with_frequency_column(tmp_path: Path) -> Path:
    """The case of tmp_path rewritten in tmp_path/freq with ω instead of the period in the
    first column of its .1 and .3 (the ω = 0 and ∞ flags kept)."""
    as_w = tmp_path / "freq"
    as_w.mkdir()
    for suffix in (".1", ".3"):
        out = []
        for ln in (tmp_path / f"multi{suffix}").read_text().splitlines():
            tok = ln.split()
            per = float(tok[0])
            tok[0] = f"{2 * np.pi / per:.17g}" if per > 0 else tok[0]
            out.append(" ".join(tok))
        (as_w / f"multi{suffix}").write_text("\n".join(out) + "\n")
    return as_w


def test_iperout_frequency_column(tmp_path: Path):
    periods, *_ = _write_case(tmp_path, ulen=1.0, rho=1025.0, g=9.81, n=6)
    ref = cummins.read_wamit(tmp_path / "multi.1", rho=1025.0, g=9.81, ulen=1.0)
    as_w = _with_frequency_column(tmp_path)
    (as_w / "multi.cfg").write_text("ILOWHI=0\nIPEROUT=2\n")
    got = cummins.read_wamit(as_w / "multi.1", rho=1025.0, g=9.81, ulen=1.0)
    np.testing.assert_allclose(got["omega"].values, ref["omega"].values, rtol=1e-15)
    np.testing.assert_allclose(got["radiation_damping"].values, ref["radiation_damping"].values,
                               rtol=1e-14)
    np.testing.assert_allclose(got["excitation_force"].values, ref["excitation_force"].values,
                               rtol=1e-14)
    assert got.attrs["wamit_iperout"] == 2
    # infinite-depth wavenumber KL = ω² L / g (IPEROUT = 3)
    (as_w / "multi.3").unlink()
    text = (as_w / "multi.1").read_text().splitlines()
    kl = []
    for ln in text:
        tok = ln.split()
        w = float(tok[0])
        tok[0] = f"{w * w / 9.81:.17g}" if w > 0 else tok[0]
        kl.append(" ".join(tok))
    (as_w / "multi.1").write_text("\n".join(kl) + "\n")
    (as_w / "multi.cfg").write_text("IPEROUT=3\n")
    got3 = cummins.read_wamit(as_w / "multi.1", rho=1025.0, g=9.81, ulen=1.0)
    np.testing.assert_allclose(got3["omega"].values, ref["omega"].values, rtol=1e-14)


def test_iperout_argument_without_a_cfg(tmp_path: Path):
    # a file in WAMIT's layout whose first column is ω and no .cfg says so (other codes write
    # such files): iperout=2 reads it as WAMIT would with IPEROUT = 2; the argument wins
    # over a .cfg; anything but 1-4 is refused
    _write_case(tmp_path, ulen=1.0, rho=1025.0, g=9.81, n=6)
    ref = cummins.read_wamit(tmp_path / "multi.1", rho=1025.0, g=9.81, ulen=1.0)
    as_w = _with_frequency_column(tmp_path)
    got = cummins.read_hydro(as_w / "multi.1", rho=1025.0, g=9.81, ulen=1.0, iperout=2)
    np.testing.assert_allclose(got["omega"].values, ref["omega"].values, rtol=1e-15)
    np.testing.assert_allclose(got["excitation_force"].values, ref["excitation_force"].values,
                               rtol=1e-14)
    (as_w / "multi.cfg").write_text("IPEROUT=1\n")
    again = cummins.read_wamit(as_w / "multi.1", rho=1025.0, g=9.81, ulen=1.0, iperout=2)
    assert again.attrs["wamit_iperout"] == 2
    with pytest.raises(FileFormatError, match="iperout=5: give 1 \\(period\\), 2"):
        cummins.read_wamit(as_w / "multi.1", rho=1025.0, g=9.81, ulen=1.0, iperout=5)


def test_iperout_is_refused_for_other_formats(data_dir):
    with pytest.raises(FileFormatError, match="iperout=2 says what the first column of a WAMIT"):
        cummins.read_hydro(data_dir / "capytaine" / "cylinder_heave_deep.nc", iperout=2)


# ---------------------------------------------------------------------------------------------
# Bad input: each message names the file, the line and what was expected

GOOD = [
    " -0.100000E+01     1     1  1.308480E+04",
    "  0.000000E+00     1     1  7.183676E+03",
    "  0.450000E+01     1     1  7.236000E+03  1.000000E+02",
    "  0.450000E+01     3     3  5.765000E+04  2.000000E+03",
    "  0.500000E+01     1     1  7.245000E+03  1.200000E+02",
    "  0.500000E+01     3     3  5.775000E+04  2.500000E+03",
    # WAMIT writes the same (I, J) set in every block, the ω = 0 and ω = ∞ ones included
    # (a block lacking one lost a line); these two close the PER = -1 and PER = 0 blocks.
    " -0.100000E+01     3     3  6.100000E+04",
    "  0.000000E+00     3     3  5.500000E+04",
]


def _with(line_no: int, text: str, *, replace: bool = True) -> str:
    lines = list(GOOD)
    if replace:
        lines[line_no - 1] = text
    else:
        lines.insert(line_no - 1, text)
    return "\n".join(lines) + "\n"


BAD_1 = [
    # (id, content, line, fragments of the message)
    ("truncated-last-line", "\n".join(GOOD[:5] + ["  0.500000E+01     3     3  5.77"]),
     6, ["4 values on a line with PER = 5", "expected 5", "truncated"]),
    ("truncated-in-a-number", "\n".join(GOOD[:5] + ["  0.500000E+01     3     3  5.775000E+"]),
     6, ["'5.775000E+'", "column 4", "number was expected"]),
    ("text-in-numeric-column", _with(4, "  0.450000E+01     3     3  abc  2.000000E+03"),
     4, ["'abc'", "column 4", "number was expected"]),
    ("text-line-in-the-middle", _with(3, "  end of block", replace=False),
     3, ["'end'", "column 1", "PER I J Abar Bbar"]),
    ("too-many-columns", _with(5, "  0.500000E+01  1  1  7.2E+03  1.2E+02  9.9"),
     5, ["6 values where 4 or 5 were expected", "PER I J Abar Bbar"]),
    ("too-few-columns", _with(5, "  0.500000E+01  1  1"),
     5, ["3 values where 4 or 5 were expected", "truncated"]),
    ("nan", _with(4, "  0.450000E+01     3     3  NaN  2.000000E+03"),
     4, ["non-finite value nan in column 4"]),
    ("inf", _with(5, "  0.500000E+01     1     1  7.245000E+03  inf"),
     5, ["non-finite value inf in column 5"]),
    ("bad-mode-index", _with(4, "  0.450000E+01     0     3  5.765000E+04  2.000000E+03"),
     4, ["column 2 (I) must be a mode index"]),
    ("fractional-mode-index", _with(4, "  0.450000E+01   3.5     3  5.765000E+04  2.000000E+03"),
     4, ["column 2 (I) must be a mode index"]),
    ("duplicate-entry", _with(6, "  0.500000E+01     1     1  7.245000E+03  1.200000E+02"),
     6, ["written twice", "first on line 5"]),
    # header and blank lines count in the line numbers
    ("after-header-and-blank-lines",
     "WAMIT .1 header\n\n" + "\n".join(GOOD[:3]) + "\n\n  0.500000E+01  1  1  x  1.0\n",
     7, ["'x'", "column 4"]),
    ("nan-after-header", "title line\n" + _with(4, "  0.450000E+01  3  3  nan  1.0"),
     5, ["non-finite value nan in column 4"]),
    ("two-zero-frequency-blocks", _with(2, " -0.200000E+01     1     1  7.0E+03"),
     2, ["second ω = 0 block"]),
]


@pytest.mark.parametrize("content, line, fragments", [c[1:] for c in BAD_1],
                         ids=[c[0] for c in BAD_1])
def test_bad_dot1(tmp_path: Path, content: str, line: int, fragments: list[str]):
    p = tmp_path / "bad.1"
    p.write_text(content)
    with pytest.raises(FileFormatError) as err:
        cummins.read_wamit(p, rho=1025.0, g=9.81, ulen=1.0)
    msg = str(err.value)
    assert err.value.path == str(p) and err.value.line == line
    assert msg.startswith(f"{p}, line {line}: ")
    for frag in fragments:
        assert frag in msg, msg


BAD_FILE = [
    ("empty", b"", ["is empty", "expected WAMIT added mass and damping"]),
    ("blank-lines-only", b"\n   \n\t\n", ["is empty"]),
    ("binary", b"MATLAB 5.0 MAT-file\x00\x00\x01\x02" + bytes(range(256)) * 4, ["binary file"]),
    ("header-only", b"WAMIT output\nno data here\n", ["no numeric data lines", "PER I J Abar"]),
    ("only-zero-and-inf", "\n".join(GOOD[:2]).encode(), ["no finite-frequency lines"]),
]


@pytest.mark.parametrize("content, fragments", [c[1:] for c in BAD_FILE],
                         ids=[c[0] for c in BAD_FILE])
def test_bad_whole_file(tmp_path: Path, content: bytes, fragments: list[str]):
    p = tmp_path / "bad.1"
    p.write_bytes(content)
    with pytest.raises(FileFormatError) as err:
        cummins.read_wamit(p, rho=1025.0, g=9.81, ulen=1.0)
    assert err.value.path == str(p)
    for frag in fragments:
        assert frag in str(err.value), str(err.value)


def test_missing_companion_dot1(tmp_path: Path):
    p = tmp_path / "case.3"
    p.write_text("  0.450000E+01  0.0  3  1.0  0.0  1.0  0.0\n")
    with pytest.raises(FileFormatError) as err:
        cummins.read_wamit(p, rho=1025.0, g=9.81, ulen=1.0)
    assert "case.1 is missing" in str(err.value) and err.value.path == str(p)
    with pytest.raises(FileFormatError, match="no such file"):
        cummins.read_wamit(tmp_path / "nothing.1")


L45 = "  0.450000E+01  0.0  3  1.0  0.0  1.0  0.0\n"  # a good .3 line at PER = 4.5 s
BAD_COMPANION = [
    # (suffix, content, line, fragments)
    (".3", "  0.450000E+01  0.0  3  1.0  0.0  1.0\n", 1,
     ["6 values where 7 were expected", "PER BETA I"]),
    (".3", L45 + "  0.600000E+01  0.0  3  1.0  0.0  1.0  0.0\n",
     2, ["first column 6 is not one of the 2 periods", "move the .3 away"]),
    (".3", L45 + "  0.500000E+01  0.0  9  1.0  0.0  1.0  0.0\n",
     2, ["mode I = 9", "6 modes"]),
    (".3", "  0.000000E+00  0.0  3  1.0  0.0  1.0  0.0\n", 1,
     ["exists only at finite frequencies"]),
    (".hst", "1 1 0.0\n3 3 abc\n", 2, ["'abc'", "column 3", "I J Cbar"]),
    (".hst", "1 1 0.0\n3 7 1.0\n", 2, ["mode (3, 7)", "6 modes"]),
    (".hst", "1 1 0.0\n3 3\n", 2, ["2 values where 3 were expected", "truncated"]),
    (".cfg", "ILOWHI=0\nIPEROUT = 7\n", 2, ["IPEROUT = '7'", "expected 1 (period)"]),
    (".gdf", "title\nULEN GRAV\n", 2, ["line 2 should start with 'ULEN GRAV'"]),
]


@pytest.mark.parametrize("suffix, content, line, fragments", BAD_COMPANION,
                         ids=[f"{c[0]}-{i}" for i, c in enumerate(BAD_COMPANION)])
def test_bad_companion(tmp_path: Path, suffix: str, content: str, line: int, fragments: list[str]):
    (tmp_path / "case.1").write_text("\n".join(GOOD) + "\n")
    p = tmp_path / f"case{suffix}"
    p.write_text(content)
    # the .gdf is only read when a constant is missing
    kw = {"rho": 1025.0} if suffix == ".gdf" else {"rho": 1025.0, "g": 9.81, "ulen": 1.0}
    with pytest.raises(FileFormatError) as err:
        cummins.read_wamit(tmp_path / "case.1", **kw)
    assert err.value.path == str(p) and err.value.line == line, str(err.value)
    for frag in fragments:
        assert frag in str(err.value), str(err.value)


def test_excitation_missing_periods(tmp_path: Path):
    (tmp_path / "case.1").write_text("\n".join(GOOD) + "\n")
    (tmp_path / "case.3").write_text("  0.450000E+01  0.0  3  1.0  0.0  1.0  0.0\n")
    with pytest.raises(FileFormatError) as err:
        cummins.read_wamit(tmp_path / "case.1", rho=1025.0, g=9.81, ulen=1.0)
    assert "no excitation at 1 of the 2 periods" in str(err.value)
    assert err.value.path == str(tmp_path / "case.3")


def test_good_minimal_file_reads(tmp_path: Path):
    # The corpus base itself is valid: the failures above come from the one damaged line.
    p = tmp_path / "ok.1"
    p.write_text("\n".join(GOOD) + "\n")
    ds = cummins.read_wamit(p, rho=1000.0, g=9.81, ulen=1.0)
    np.testing.assert_allclose(ds["omega"].values, 2 * np.pi / np.array([5.0, 4.5]))
    assert ds["radiation_damping"].values[0, 2, 2] == pytest.approx(2.5e3 * 1000 * 2 * np.pi / 5)


def test_copy_without_companions_needs_constants(data_dir: Path, tmp_path: Path):
    shutil.copy(data_dir / "mss" / "semisub" / "semisub.1", tmp_path / "s.1")
    with pytest.raises(FileFormatError, match="looked in: no .out/.gdf/.frc beside it"):
        cummins.read_wamit(tmp_path / "s.1")
