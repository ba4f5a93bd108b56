"""A fuzz corpus for every reader: damaged copies of the bundled files (truncations, flipped
bytes, deleted or duplicated lines, NaN and huge values, bad mode indices, broken arrays).

Each mutant must give one of:
- a clean FileFormatError or HydroDataError that names the (damaged) case;
- data that agree with an independent parse of the damaged file (every value returned is a
  value the file holds, at the place it says, after the reader's documented scaling);
in either case perhaps with warnings, never another exception, never more than 10 s or 500 MB
(tracemalloc's peak, which counts numpy's allocations).

The examples are derandomised (a fixed seed set): FAST per reader in the ordinary tests, SLOW
per reader in the ``slow`` ones.
Set CUMMINS_FUZZ_REPORT=1 (and -s) to print how many mutants gave which outcome.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
import time
import tracemalloc
import warnings
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.io
import xarray as xr
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cummins
from cummins.errors import CumminsWarning, FileFormatError, HydroDataError

DATA = Path(__file__).resolve().parents[1] / "data"
WAMIT_SI = {"rho": 1025.0, "g": 9.81, "ulen": 1.0}  # wamit_from_capytaine/README.md

TIME_LIMIT = 10.0  # s of CPU time per mutant (issue 15); CPU, not wall: the test machines
# are shared, and a reader that hangs or loops burns CPU
MEMORY_LIMIT = 500e6  # bytes per mutant (issue 15)

FAST = 8  # examples per reader in the ordinary run
SLOW = 60  # examples per reader in the slow tests

_NUM = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?")


# ------------------------------------------------------------------------------ mutations


def _lines(raw: bytes) -> list[bytes]:
    return raw.splitlines(keepends=True)


def mutate_text(raw: bytes, data: st.DataObject) -> tuple[str, bytes]:
    """One damage of a text file, drawn by hypothesis; returns (kind, new bytes)."""
    kind = data.draw(st.sampled_from(
        ["truncate", "flip", "delete_line", "duplicate_line", "nan", "huge", "bad_index",
         "swap_lines"]), label="kind")
    lines = _lines(raw)
    n = len(lines)
    if kind == "truncate":
        k = data.draw(st.integers(0, len(raw) - 1), label="at")
        return kind, raw[:k]
    if kind == "flip":
        out = bytearray(raw)
        for _ in range(data.draw(st.integers(1, 3), label="count")):
            k = data.draw(st.integers(0, len(raw) - 1), label="byte")
            out[k] = data.draw(st.sampled_from(b"0123456789.-+eEDdO xX\t\n\x00\xff"),
                               label="value")
        return kind, bytes(out)
    k = data.draw(st.integers(0, n - 1), label="line")
    if kind == "delete_line":
        return kind, b"".join(lines[:k] + lines[k + 1:])
    if kind == "duplicate_line":
        return kind, b"".join(lines[: k + 1] + lines[k:])
    if kind == "swap_lines":
        j = data.draw(st.integers(0, n - 1), label="other")
        lines[k], lines[j] = lines[j], lines[k]
        return kind, b"".join(lines)
    nums = list(_NUM.finditer(lines[k]))
    if not nums:
        return kind, raw
    if kind == "bad_index":
        # the integer columns: the first three tokens cover I, J (.1), BETA/I (.3), I, J (.hst)
        m = nums[data.draw(st.integers(0, min(2, len(nums) - 1)), label="column")]
        value = data.draw(st.sampled_from([b"0", b"-1", b"7", b"13", b"999", b"100000", b"3.5"]),
                          label="index")
    else:
        m = nums[data.draw(st.integers(0, len(nums) - 1), label="column")]
        value = (data.draw(st.sampled_from([b"NaN", b"nan", b"inf", b"-Infinity"]), label="v")
                 if kind == "nan" else
                 data.draw(st.sampled_from([b"1.0E+300", b"1.7E+308", b"-3.0E+21", b"9D+99"]),
                           label="v"))
    lines[k] = lines[k][: m.start()] + value + lines[k][m.end():]
    return kind, b"".join(lines)


def mutate_bytes(raw: bytes, data: st.DataObject) -> tuple[str, bytes]:
    """Byte-level damage of a binary file: truncation or flipped bytes."""
    kind = data.draw(st.sampled_from(["truncate", "flip", "flip_many"]), label="kind")
    if kind == "truncate":
        return kind, raw[: data.draw(st.integers(0, len(raw) - 1), label="at")]
    out = bytearray(raw)
    count = 1 if kind == "flip" else data.draw(st.integers(2, 64), label="count")
    for _ in range(count):
        k = data.draw(st.integers(0, len(raw) - 1), label="byte")
        out[k] ^= data.draw(st.integers(1, 255), label="mask")
    return kind, bytes(out)


# ------------------------------------------------------------------------------ checks


def _subset(returned: np.ndarray, held: np.ndarray, what: str, rtol: float = 1e-12) -> None:
    """Every returned number is one the file holds (relative to the largest held value)."""
    r = np.asarray(returned, dtype=float).ravel()
    h = np.sort(np.asarray(held, dtype=float).ravel())
    assert np.isfinite(r).all(), f"{what}: non-finite values returned"
    if r.size == 0:
        return
    tol = rtol * max(np.abs(h).max(initial=0.0), 1e-300)
    pos = np.clip(np.searchsorted(h, r), 1, h.size - 1) if h.size > 1 else np.zeros(r.size, int)
    near = np.minimum(np.abs(h[pos] - r), np.abs(h[pos - 1] - r)) if h.size > 1 else \
        np.abs(h[0] - r)
    bad = near > tol
    assert not bad.any(), f"{what}: {int(bad.sum())} values not in the file, e.g. {r[bad][:3]}"


class Outcomes(Counter):
    def show(self, reader: str) -> None:
        if os.environ.get("CUMMINS_FUZZ_REPORT"):
            print(f"\nfuzz {reader}: {sum(self.values())} mutants: {dict(sorted(self.items()))}")


def _attempt(read: Callable[[], object], check: Callable[[object], None], where: Path,
             kind: str, outcomes: Outcomes) -> None:
    """Run one reader on one mutant and classify the outcome (failing on a bad one)."""
    tracemalloc.start()
    t0 = time.process_time()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                ds = read()
            except (FileFormatError, HydroDataError) as exc:
                assert str(where) in str(exc), f"the error does not name the case: {exc}"
                outcome = "error"
            else:
                check(ds)
                outcome = "read, equal to the file"
            if any(issubclass(w.category, CumminsWarning) for w in caught):
                outcome += " (+warning)"
        elapsed = time.process_time() - t0
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert elapsed < TIME_LIMIT, f"{kind}: took {elapsed:.1f} s of CPU time"
    assert peak < MEMORY_LIMIT, f"{kind}: peak {peak / 1e6:.0f} MB"
    outcomes[f"{kind}: {outcome}"] += 1


def _fuzz_settings(n: int):
    return settings(max_examples=n, derandomize=True, deadline=None, database=None,
                    suppress_health_check=list(HealthCheck), print_blob=True)


# ------------------------------------------------------------------------------ WAMIT


def _wamit_expected(case: Path) -> dict[str, object]:
    """Independent parse of a (damaged) WAMIT case: every numeric line of .1, .3, .hst."""

    def rows(p: Path) -> list[list[float]]:
        out = []
        for line in p.read_bytes().decode("latin-1").splitlines():
            tok = re.sub(r"(?<=[0-9.])[dD](?=[-+]?[0-9])", "E", line).split()
            try:
                out.append([float(t) for t in tok])
            except ValueError:
                continue
        return [r for r in out if r]

    return {"lines1": rows(case / "barge.1"), "lines3": rows(case / "barge.3"),
            "lineshst": rows(case / "barge.hst"), "rho": WAMIT_SI["rho"], "g": WAMIT_SI["g"]}


def _wamit_check(case: Path) -> Callable[[object], None]:
    def check(ds: object) -> None:
        assert isinstance(ds, xr.Dataset)
        exp = _wamit_expected(case)
        rho, g = exp["rho"], exp["g"]
        omega = ds["omega"].values
        A, B = ds["added_mass"].values, ds["radiation_damping"].values
        seen = np.zeros(A.shape, dtype=bool)
        for r in exp["lines1"]:
            per, i, j = r[0], int(r[1]) - 1, int(r[2]) - 1
            if per < 0:
                assert ds["added_mass_zero"].values[i, j] == pytest.approx(r[3] * rho, rel=1e-14)
                continue
            if per == 0:
                assert ds["added_mass_inf"].values[i, j] == pytest.approx(r[3] * rho, rel=1e-14)
                continue
            f = int(np.argmin(np.abs(omega - 2 * np.pi / per)))
            assert omega[f] == pytest.approx(2 * np.pi / per, rel=1e-14)
            assert A[f, i, j] == pytest.approx(r[3] * rho, rel=1e-14)
            assert B[f, i, j] == pytest.approx(r[4] * rho * omega[f], rel=1e-14)
            seen[f, i, j] = True
        assert not A[~seen].any() and not B[~seen].any(), "values that no line holds"
        if "hydrostatic_stiffness" in ds:
            C = ds["hydrostatic_stiffness"].values
            held = np.zeros_like(C)
            for r in exp["lineshst"]:
                held[int(r[0]) - 1, int(r[1]) - 1] = r[2] * rho * g
            np.testing.assert_allclose(C, held, rtol=1e-14, atol=0)
        if "excitation_force" in ds:
            X = ds["excitation_force"].values
            beta = np.rad2deg(ds["wave_direction"].values)
            for r in exp["lines3"]:
                f = int(np.argmin(np.abs(omega - 2 * np.pi / r[0])))
                b = int(np.argmin(np.abs(beta - r[1])))
                want = (r[5] - 1j * r[6]) * rho * g
                assert X[f, b, int(r[2]) - 1] == pytest.approx(want, rel=1e-13)
    return check


def _run_wamit(n: int) -> Outcomes:
    src = DATA / "wamit_from_capytaine"
    originals = {s: (src / f"barge{s}").read_bytes() for s in (".1", ".3", ".hst")}
    outcomes = Outcomes()

    @_fuzz_settings(n)
    @given(data=st.data())
    def one(data: st.DataObject) -> None:
        suffix = data.draw(st.sampled_from([".1", ".1", ".3", ".hst"]), label="file")
        kind, new = mutate_text(originals[suffix], data)
        with tempfile.TemporaryDirectory() as d:
            case = Path(d)
            for s, raw in originals.items():
                (case / f"barge{s}").write_bytes(new if s == suffix else raw)
            _attempt(lambda: cummins.read_wamit(case / "barge.1", **WAMIT_SI),
                     _wamit_check(case), case, f"{suffix} {kind}", outcomes)

    one()
    return outcomes


# ------------------------------------------------------------------------------ BEMIO


def _bemio_semantic(path: Path, data: st.DataObject) -> str:
    """Damage inside the HDF5 structure: NaN/huge values, an array reversed, a dataset gone."""
    kind = data.draw(st.sampled_from(["nan", "huge", "reversed", "dropped", "shape"]),
                     label="kind")
    with h5py.File(path, "r+") as f:
        names: list[str] = []
        f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset)
                     and o.dtype.kind == "f" and o.size > 0 else None)
        name = data.draw(st.sampled_from(sorted(names)), label="dataset")
        a = f[name][()]
        del f[name]
        if kind in ("nan", "huge"):
            flat = np.array(a, dtype=float).ravel()
            flat[data.draw(st.integers(0, flat.size - 1), label="at")] = (
                np.nan if kind == "nan" else 1e300)
            a = flat.reshape(np.shape(a))
        elif kind == "reversed":
            a = np.asarray(a).T
        elif kind == "shape":
            a = np.asarray(a).ravel()[:-1] if np.size(a) > 1 else np.zeros(0)
        if kind != "dropped":
            f[name] = a
    return kind


def _bemio_check(path: Path) -> Callable[[object], None]:
    def check(ds: object) -> None:
        assert isinstance(ds, xr.Dataset)
        with h5py.File(path, "r") as f:
            rho = float(np.ravel(f["simulation_parameters/rho"][()])[0])
            held_a = f["body1/hydro_coeffs/added_mass/all"][()]
            w = np.ravel(f["simulation_parameters/w"][()])
        _subset(ds["added_mass"].values / rho, held_a, "added_mass")
        _subset(ds["omega"].values, w, "omega")
    return check


def _run_binary(n: int, src: Path, suffix: str, semantic, read, make_check) -> Outcomes:
    original = src.read_bytes()
    outcomes = Outcomes()

    @_fuzz_settings(n)
    @given(data=st.data())
    def one(data: st.DataObject) -> None:
        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / f"case{suffix}"
            if data.draw(st.booleans(), label="semantic"):
                p.write_bytes(original)
                kind = "semantic " + semantic(p, data)
            else:
                kind, new = mutate_bytes(original, data)
                p.write_bytes(new)
            _attempt(lambda: read(p), make_check(p), p, kind, outcomes)

    one()
    return outcomes


# ------------------------------------------------------------------------------ MSS


def _mss_semantic(path: Path, data: st.DataObject) -> str:
    kind = data.draw(st.sampled_from(["nan", "huge", "freqs", "shape", "dropped"]), label="kind")
    vessel = scipy.io.loadmat(str(path), simplify_cells=True)["vessel"]
    field = data.draw(st.sampled_from(["A", "B", "C", "MRB", "freqs"]), label="field")
    a = np.array(vessel[field], dtype=float)
    if kind in ("nan", "huge"):
        flat = a.ravel()
        flat[data.draw(st.integers(0, flat.size - 1), label="at")] = (
            np.nan if kind == "nan" else 1e300)
        vessel[field] = flat.reshape(a.shape)
    elif kind == "freqs":
        f = np.array(vessel["freqs"], dtype=float).ravel()
        f[data.draw(st.integers(1, f.size - 1), label="at")] = f[0]
        vessel["freqs"] = f
    elif kind == "shape":
        vessel[field] = a[..., :-1] if a.ndim else a
    else:
        del vessel[field]
    scipy.io.savemat(str(path), {"vessel": vessel})
    return f"{kind} {field}"


def _mss_check(path: Path) -> Callable[[object], None]:
    def check(ds: object) -> None:
        assert isinstance(ds, xr.Dataset)
        vessel = scipy.io.loadmat(str(path), simplify_cells=True)["vessel"]
        # axes converted by sign flips only (T M T): magnitudes are the file's
        _subset(np.abs(ds["added_mass"].values), np.abs(np.asarray(vessel["A"])), "added_mass")
        _subset(np.abs(ds["radiation_damping"].values), np.abs(np.asarray(vessel["B"])),
                "radiation_damping")
        _subset(ds["omega"].values, np.asarray(vessel["freqs"]), "omega")
    return check


# ------------------------------------------------------------------------------ Capytaine


def _nc_semantic(path: Path, data: st.DataObject) -> str:
    kind = data.draw(st.sampled_from(["nan", "huge", "dropped", "omega"]), label="kind")
    with xr.open_dataset(path) as f:
        ds = f.load()
    if kind == "dropped":
        name = data.draw(st.sampled_from(sorted(str(v) for v in ds.data_vars)), label="var")
        ds = ds.drop_vars(name)
    elif kind == "omega":
        om = ds["omega"].values.copy()
        om[data.draw(st.integers(1, om.size - 2), label="at")] = om[1]
        ds = ds.assign_coords(omega=om)
    else:
        name = data.draw(st.sampled_from(["added_mass", "radiation_damping",
                                          "excitation_force"]), label="var")
        a = ds[name].values.copy()
        a.ravel()[data.draw(st.integers(0, a.size - 1), label="at")] = (
            np.nan if kind == "nan" else 1e300)
        ds[name] = (ds[name].dims, a)
    path.unlink()
    ds.to_netcdf(path)
    return f"{kind}"


def _nc_check(path: Path) -> Callable[[object], None]:
    def check(ds: object) -> None:
        assert isinstance(ds, xr.Dataset)
        with xr.open_dataset(path) as raw:
            held = np.concatenate([raw["added_mass"].values.ravel(),
                                   raw["radiation_damping"].values.ravel()])
            omega = raw["omega"].values
        _subset(ds["added_mass"].values, held, "added_mass")
        _subset(ds["omega"].values, omega[np.isfinite(omega)], "omega")
    return check


# ------------------------------------------------------------------------------ Nemoh


def _run_nemoh(n: int) -> Outcomes:
    src = DATA / "nemoh" / "rm3_float_v2"
    target = Path("results") / "RadiationCoefficients.tec"
    cal = Path("Nemoh.cal")
    outcomes = Outcomes()

    def check_for(case: Path) -> Callable[[object], None]:
        def check(ds: object) -> None:
            assert isinstance(ds, xr.Dataset)
            text = (case / target).read_bytes()
            held = np.array([float(m.group().replace(b"D", b"E").replace(b"d", b"e"))
                             for m in _NUM.finditer(text)])
            held = held[np.isfinite(held)]
            _subset(ds["added_mass"].values, held, "added_mass", rtol=1e-9)
            _subset(ds["radiation_damping"].values, held, "radiation_damping", rtol=1e-9)
        return check

    @_fuzz_settings(n)
    @given(data=st.data())
    def one(data: st.DataObject) -> None:
        which = data.draw(st.sampled_from([target, target, cal]), label="file")
        with tempfile.TemporaryDirectory() as d:
            case = Path(d) / "case"
            shutil.copytree(src, case)
            kind, new = mutate_text((src / which).read_bytes(), data)
            (case / which).write_bytes(new)
            _attempt(lambda: cummins.read_nemoh(case), check_for(case), case,
                     f"{which.name} {kind}", outcomes)

    one()
    return outcomes


# ------------------------------------------------------------------------------ the tests

READERS = {
    "wamit": lambda n: _run_wamit(n),
    "bemio": lambda n: _run_binary(n, DATA / "bemio" / "rm3nemoh.h5", ".h5", _bemio_semantic,
                                   cummins.read_bemio, _bemio_check),
    "mss": lambda n: _run_binary(n, DATA / "mss" / "semisub" / "semisub.mat", ".mat",
                                 _mss_semantic, cummins.read_mss, _mss_check),
    "capytaine": lambda n: _run_binary(n, DATA / "capytaine" / "cylinder_heave_deep.nc", ".nc",
                                       _nc_semantic, cummins.read_capytaine, _nc_check),
    "nemoh": lambda n: _run_nemoh(n),
}


@pytest.mark.parametrize("reader", sorted(READERS))
def test_fuzz_reader(reader: str):
    outcomes = READERS[reader](FAST)
    outcomes.show(reader)
    assert sum(outcomes.values()) == FAST


@pytest.mark.slow
@pytest.mark.parametrize("reader", sorted(READERS))
def test_fuzz_reader_many(reader: str):
    outcomes = READERS[reader](SLOW)
    outcomes.show(reader)
    assert sum(outcomes.values()) == SLOW


@pytest.mark.parametrize("reader", sorted(READERS))
def test_unmutated_file_passes_its_own_check(reader: str, tmp_path: Path):
    # the independent parse agrees with the reader on the intact file: the checks can pass
    if reader == "wamit":
        case = tmp_path
        for s in (".1", ".3", ".hst"):
            shutil.copy(DATA / "wamit_from_capytaine" / f"barge{s}", case / f"barge{s}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CumminsWarning)
            ds = cummins.read_wamit(case / "barge.1", **WAMIT_SI)
        _wamit_check(case)(ds)
        return
    if reader == "nemoh":
        case = tmp_path / "case"
        shutil.copytree(DATA / "nemoh" / "rm3_float_v2", case)
        text = (case / "results" / "RadiationCoefficients.tec").read_bytes()
        held = np.array([float(m.group()) for m in _NUM.finditer(text)])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CumminsWarning)
            ds = cummins.read_nemoh(case)
        _subset(ds["added_mass"].values, held, "added_mass", rtol=1e-9)
        return
    src, read, make = {
        "bemio": (DATA / "bemio" / "rm3nemoh.h5", cummins.read_bemio, _bemio_check),
        "mss": (DATA / "mss" / "semisub" / "semisub.mat", cummins.read_mss, _mss_check),
        "capytaine": (DATA / "capytaine" / "cylinder_heave_deep.nc", cummins.read_capytaine,
                      _nc_check),
    }[reader]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CumminsWarning)
        ds = read(src)
    make(src)(ds)


def _set_one(path: Path, fmt: str, value: float) -> None:
    """Put ``value`` into one added-mass entry of a copy of a bundled file."""
    if fmt == "bemio":
        with h5py.File(path, "r+") as f:
            f["body1/hydro_coeffs/added_mass/all"][2, 2, 5] = value
    elif fmt == "mss":
        vessel = scipy.io.loadmat(str(path), simplify_cells=True)["vessel"]
        vessel["A"][2, 2, 5] = value
        scipy.io.savemat(str(path), {"vessel": vessel})
    else:
        with xr.open_dataset(path) as f:
            ds = f.load()
        a = ds["added_mass"].values.copy()
        a[5, 0, 0] = value
        ds["added_mass"] = (ds["added_mass"].dims, a)
        path.unlink()
        ds.to_netcdf(path)


@pytest.mark.parametrize(("fmt", "src", "read"), [
    ("bemio", "bemio/rm3nemoh.h5", cummins.read_bemio),
    ("mss", "mss/semisub/semisub.mat", cummins.read_mss),
    ("capytaine", "capytaine/cylinder_heave_deep.nc", cummins.read_capytaine),
])
def test_value_beyond_the_physical_bound_is_refused(tmp_path: Path, fmt: str, src: str, read):
    # 1e300 (normalised by rho in BEMIO: still ~1e303 SI) is no added mass of any structure
    p = tmp_path / Path(src).name
    shutil.copy(DATA / src, p)
    _set_one(p, fmt, 1e300)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CumminsWarning)
        with pytest.raises(FileFormatError, match=rf"{re.escape(str(p))}: added_mass = .*"
                           r"beyond the physical bound"):
            read(p)
