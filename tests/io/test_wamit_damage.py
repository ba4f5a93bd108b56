"""WAMIT reader on damaged copies of the paper's semi-submersible: every damage is either a
clear FileFormatError naming the file (and line) or read exactly as the file says."""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import numpy as np
import pytest

import cummins
from cummins.errors import FileFormatError

SHARED = Path(__file__).resolve().parents[3] / "shared" / "data"


@pytest.fixture
def case(tmp_path: Path, data_dir: Path) -> Path:
    """A writable copy of tests/data/mss/semisub; returns the .1 path."""
    src = data_dir / "mss" / "semisub"
    for f in src.iterdir():
        if f.suffix != ".mat":
            shutil.copy(f, tmp_path / f.name)
    return tmp_path / "semisub.1"


def _lines(path: Path) -> list[str]:
    return path.read_text().splitlines(keepends=True)


def _edit(path: Path, lineno: int, new: str | None) -> None:
    """Replace (or with None delete) 1-based line ``lineno``."""
    lines = _lines(path)
    if new is None:
        del lines[lineno - 1]
    else:
        lines[lineno - 1] = new
    path.write_text("".join(lines))


def _find(path: Path, *fields: str) -> int:
    """1-based number of the first line whose leading fields are ``fields``."""
    for k, line in enumerate(_lines(path), 1):
        tok = line.split()
        if tok[: len(fields)] == list(fields):
            return k
    raise AssertionError(f"no line {fields} in {path}")


def test_hst_lost_line_is_an_error(case: Path):
    hst = case.with_suffix(".hst")
    _edit(hst, _find(hst, "3", "3"), None)
    with pytest.raises(FileFormatError, match=r"semisub\.hst.*\(3, 3\) is missing"):
        cummins.read_wamit(case)


def test_one_lost_line_in_a_period_block_is_an_error(case: Path):
    # the line "PER = 4.5, I = J = 3" (A33, B33 at one frequency)
    k = _find(case, "0.450000E+01", "3", "3")
    _edit(case, k, None)
    with pytest.raises(FileFormatError, match=r"semisub\.1, line \d+: .*\(I, J\) = \(3, 3\)"):
        cummins.read_wamit(case)


@pytest.mark.parametrize("per", ["-0.100000E+01", "0.000000E+00"])
def test_lost_line_in_zero_or_infinite_block_is_an_error(case: Path, per: str):
    _edit(case, _find(case, per, "3", "3"), None)
    with pytest.raises(FileFormatError, match=r"semisub\.1.*\(3, 3\)"):
        cummins.read_wamit(case)


def test_lost_line_in_excitation_is_an_error(case: Path):
    p3 = case.with_suffix(".3")
    _edit(p3, _find(p3, "0.450000E+01", "0.000000E+00", "3"), None)
    with pytest.raises(FileFormatError, match=r"semisub\.3.*I = 3"):
        cummins.read_wamit(case)


def test_lost_heading_in_excitation_is_an_error(case: Path):
    p3 = case.with_suffix(".3")
    lines = [ln for ln in _lines(p3) if ln.split()[:2] != ["0.450000E+01", "0.100000E+02"]]
    p3.write_text("".join(lines))
    with pytest.raises(FileFormatError, match=r"semisub\.3.*BETA = 10"):
        cummins.read_wamit(case)


def test_damaged_number_on_line_1_is_not_a_header(case: Path):
    text = _lines(case)
    assert "1.308480E+04" in text[0]
    _edit(case, 1, text[0].replace("1.308480E+04", "1.3O8480E+04"))
    with pytest.raises(FileFormatError, match=r"semisub\.1, line 1: .*'1\.3O8480E\+04'"):
        cummins.read_wamit(case)


def test_header_with_words_is_skipped(case: Path):
    ref = cummins.read_wamit(case)
    case.write_text(" PER    I    J    Abar    Bbar\n" + case.read_text())
    got = cummins.read_wamit(case)
    np.testing.assert_array_equal(got["added_mass_zero"].values, ref["added_mass_zero"].values)


def test_fortran_d_exponents_are_numbers(case: Path):
    ref = cummins.read_wamit(case)
    # every exponent of the first 12 lines (the ω = 0 block) written with D
    lines = _lines(case)
    for k in range(12):
        lines[k] = lines[k].replace("E", "D")
    case.write_text("".join(lines))
    got = cummins.read_wamit(case)
    assert "added_mass_zero" in got
    np.testing.assert_array_equal(got["added_mass_zero"].values, ref["added_mass_zero"].values)
    np.testing.assert_array_equal(got["added_mass"].values, ref["added_mass"].values)


@pytest.mark.parametrize("index", ["7", "12", "13", "999", "100000"])
def test_one_bad_mode_index_is_an_error_fast(case: Path, index: str):
    k = _find(case, "0.450000E+01", "3", "3")
    _edit(case, k, _lines(case)[k - 1].replace("     3     3", f"     3 {index:>5}", 1))
    t0 = time.perf_counter()
    with pytest.raises(FileFormatError, match=r"semisub\.1, line \d+: "):
        cummins.read_wamit(case)
    # a clear error before any array is sized by the index: well under a second here (the
    # old reader took 51 s and 1.2 GB for index 999)
    assert time.perf_counter() - t0 < 5.0


def test_out_body_count_must_match(case: Path):
    # a second body on every line of the .1 (indices + 6) with a .out describing one body
    lines = []
    for ln in _lines(case):
        t = ln.split()
        lines.append(ln)
        lines.append(" ".join([t[0], str(int(t[1]) + 6), str(int(t[2]) + 6), *t[3:]]) + "\n")
    case.write_text("".join(lines))
    case.with_suffix(".hst").unlink()
    case.with_suffix(".3").unlink()
    with pytest.raises(FileFormatError,
                       match=r"line 2: mode index 7 .* 6 modes of the 1 body semisub\.out"):
        cummins.read_wamit(case)
    case.with_suffix(".out").unlink()
    ds = cummins.read_wamit(case, rho=1025.0)
    assert ds.sizes["influenced_dof"] == 12


def test_a_body_whose_modes_were_not_solved_is_read_as_zero(case: Path):
    # WAMIT writes no line for a mode it did not solve (IMODE = 0), in a run of several bodies
    # too: a real two-body file (BEMRosetta's two_bodies_only_2.1) holds only mode 9, the
    # heave of body 2. Here: the semisub's heave lines as mode 9, nothing else.
    ref = cummins.read_wamit(case, rho=1025.0)
    lines = [ln for ln in _lines(case) if ln.split()[1:3] == ["3", "3"]]
    case.write_text("".join(ln.replace("     3     3", "     9     9", 1) for ln in lines))
    for f in (".out", ".hst", ".3"):
        case.with_suffix(f).unlink()
    ds = cummins.read_wamit(case, rho=1025.0)
    assert ds.sizes["influenced_dof"] == 12
    A = ds["added_mass"].values
    np.testing.assert_array_equal(A[:, 8, 8], ref["added_mass"].values[:, 2, 2])
    A[:, 8, 8] = 0.0
    assert not A.any()  # every other entry (not solved) is zero


def test_the_run_s_body_count_holds_when_its_last_body_has_no_lines(case: Path):
    # a .cfg saying NBODY = 2 beside a .1 with body 1's modes only: two bodies, the second zero
    case.with_suffix(".cfg").write_text("NBODY = 2\n")
    for f in (".out", ".hst", ".3"):  # a two-body run's would hold both bodies
        case.with_suffix(f).unlink()
    ds = cummins.read_wamit(case, rho=1025.0)
    assert ds.sizes["influenced_dof"] == 12
    assert not ds["radiation_damping"].values[:, 6:, :].any()


@pytest.mark.parametrize(
    ("suffix", "fields", "column"),
    [(".1", ("0.450000E+01", "3", "3"), 3), (".3", ("0.450000E+01", "0.000000E+00", "3"), 5),
     (".hst", ("3", "3"), 2)],
)
@pytest.mark.parametrize("value", ["1.7E+308", "1.0E+300", "3.0E+21"])
def test_huge_value_is_refused_naming_its_file(case: Path, suffix: str, fields, column: int,
                                               value: str):
    f = case.with_suffix(suffix)
    k = _find(f, *fields)
    tok = _lines(f)[k - 1].split()
    tok[column] = value
    _edit(f, k, "  ".join(tok) + "\n")
    with pytest.raises(FileFormatError, match=rf"semisub\{suffix}, line {k}: .*physical bound"):
        cummins.read_wamit(case)


@pytest.mark.skipif(not (SHARED / "iea15_umainesemi").is_dir(), reason="shared data not present")
@pytest.mark.filterwarnings("ignore::cummins.errors.HydroDataWarning")  # its asymmetry (README)
def test_out_under_another_name_gives_constants_and_depth():
    # README of the data set: g = 9.80665, rho = 1025, ULEN = 1, water depth 200 m, all from
    # IEA-15-240-RWT-UMaineSemi_1stOrder.out.wamit beside the .1.
    ds = cummins.read_wamit(SHARED / "iea15_umainesemi" / "IEA-15-240-RWT-UMaineSemi.1")
    assert ds.attrs["g"] == 9.80665
    assert ds.attrs["rho"] == 1025.0
    assert ds.attrs["water_depth"] == 200.0
