"""Reader of Nemoh v2 and v3 result folders.

Files used (``formats.md`` §2, ``tests/data/nemoh/README.md``):

``Nemoh.cal``
    ρ, g, water depth (0 = infinite), bodies with their DOF and force definitions, headings.
    v2 and v3 differ in the frequency line of the load cases: v2 ``Nw ωmin ωmax``, v3
    ``unit Nw min max`` (an extra leading unit flag 1/2/3 = rad/s, Hz, s).
``results/RadiationCoefficients.tec``
    One Tecplot zone per *motion* DOF j; in each row, column pair k holds A and B of the
    *force* k, so the value is A[k, j] (force k due to motion j). The frequency column is in
    the unit of the ``VARIABLES`` line (v3: rad/s, Hz or s).
``results/ExcitationForce.tec`` (optional)
    One zone per heading ("... beta = 0.000 deg"); per force |F| and phase [rad], per metre of
    wave amplitude, Nemoh's e^{-iωt} convention (kept).
``mesh/KH.dat`` or ``Mechanics/Kh.dat`` (optional)
    Hydrostatic stiffness [SI].
``Mechanics/Inertia.dat`` (v3, optional)
    Mass matrix.
``results/IRF.tec`` (optional)
    Nemoh's *estimate* of A∞ (Ogilvie's relation averaged over the computed band). It is
    stored as ``added_mass_inf_estimate``, never as ``added_mass_inf`` (a BEM solution).

Folder names may be capitalised (``Mesh``/``Results``) or not: the case of the folder is not a
version marker.
"""

from __future__ import annotations

import logging
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..conventions import BODY_SEPARATOR, DIM_INFLUENCED, DIM_RADIATING, RIGID_DOFS
from ..errors import FileFormatError, HydroDataWarning
from ..hydro import build_hydro
from ._files import data_error_names_file, refuse_unphysical

__all__ = ["read_nemoh"]

log = logging.getLogger(__name__)

#: Relative difference between the ρ implied by KH.dat (C33 / (g Awp)) and Nemoh.cal's ρ above
#: which a warning is given (KH.dat is written with 7 significant digits).
KH_RHO_TOLERANCE = 1e-3

_ZONE = re.compile(r'^\s*zone\s+t\s*=\s*"([^"]*)"(.*)$', re.IGNORECASE)
_ZONE_I = re.compile(r"\bI\s*=\s*(\d+)", re.IGNORECASE)
_FORTRAN_RECORD = 80  # Nemoh writes rows with format (80(X,E14.7)): longer rows wrap


# ----------------------------------------------------------------------------- small helpers
def _find(folder: Path, *names: str) -> Path | None:
    """First existing entry of ``folder/name`` for the names given, matching case-insensitively."""
    try:
        entries = {e.name.lower(): e for e in folder.iterdir()}
    except OSError:
        return None
    for name in names:
        e = entries.get(name.lower())
        if e is not None:
            return e
    return None


def _find_path(folder: Path, *rel: str) -> Path | None:
    """``folder/a/b`` with every component matched case-insensitively; alternatives allowed."""
    for r in rel:
        cur: Path | None = folder
        for part in r.split("/"):
            cur = _find(cur, part) if cur is not None else None
        if cur is not None and cur.exists():
            return cur
    return None


def _read_lines(p: Path) -> list[str]:
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise FileFormatError(f"cannot be read ({exc.strerror})", path=p) from exc
    if not raw.strip():
        raise FileFormatError("is empty; expected Nemoh text output (re-run Nemoh)", path=p)
    if b"\x00" in raw[:4096]:
        raise FileFormatError("is a binary file, not Nemoh text output", path=p)
    # Nemoh writes ASCII; v2 headers carry an ISO-8859-1 degree sign (Fe.dat), latin-1 never fails.
    return raw.decode("latin-1").splitlines()


def _numbers(p: Path, lineno: int, text: str, count: int, what: str) -> list[float]:
    """The first ``count`` numbers of a line (before a ``!`` comment)."""
    tokens = text.split("!")[0].split()
    if len(tokens) < count:
        raise FileFormatError(
            f"expected {count} number(s) ({what}), found {len(tokens)} in {text.strip()!r}",
            path=p, line=lineno,
        )
    try:
        vals = [float(t.replace("D", "E").replace("d", "e")) for t in tokens[:count]]
    except ValueError as exc:
        raise FileFormatError(
            f"expected {count} number(s) ({what}), got {text.strip()!r}", path=p, line=lineno
        ) from exc
    if not all(np.isfinite(vals)):
        raise FileFormatError(
            f"expected finite number(s) ({what}), got {text.strip()!r}", path=p, line=lineno
        )
    return vals


def _leading_numbers(text: str) -> int:
    n = 0
    for t in text.split("!")[0].split():
        try:
            float(t)
        except ValueError:
            break
        n += 1
    return n


# ----------------------------------------------------------------------------- Nemoh.cal
@dataclass
class _Body:
    name: str
    dofs: list[tuple[int, tuple[float, ...], tuple[float, ...]]]  # (type, direction, point)
    forces: list[tuple[int, tuple[float, ...], tuple[float, ...]]]


@dataclass
class _Cal:
    path: Path
    version: int
    rho: float
    g: float
    depth: float
    bodies: list[_Body]
    headings_deg: np.ndarray
    #: Nw of the frequency line, and that line's number (for the check against the results)
    n_frequencies: int = 0
    frequency_line: int = 0


class _CalLines:
    """The lines of a Nemoh.cal read in order, each with its line number for the errors."""

    def __init__(self, p: Path) -> None:
        self.p = p
        self.lines = _read_lines(p)
        self.pos = 0

    def next_line(self, what: str) -> tuple[int, str]:
        lines, p = self.lines, self.p
        if self.pos >= len(lines):
            raise FileFormatError(
                f"ends after {len(lines)} lines; expected {what}: the file is truncated",
                path=p, line=len(lines),
            )
        self.pos += 1
        return self.pos, lines[self.pos - 1]

    def header(self, what: str) -> None:
        n, t = self.next_line(f"a '--- {what}' line")
        if not t.strip().startswith("---"):
            raise FileFormatError(
                f"expected a '--- {what} ---' section line, got {t.strip()!r}; "
                "is this a Nemoh.cal?",
                path=self.p, line=n,
            )

    def definitions(self, what: str) -> list[tuple[int, tuple[float, ...], tuple[float, ...]]]:
        """A body's degrees of freedom or generalised forces: a count, then one line each."""
        p = self.p
        n, t = self.next_line(f"number of {what}")
        k = _numbers(p, n, t, 1, f"number of {what}")[0]
        if k < 0 or k != int(k):
            raise FileFormatError(f"number of {what} = {k} must be an integer", path=p, line=n)
        out = []
        for _ in range(int(k)):
            n, t = self.next_line(f"a {what} line")
            v = _numbers(
                p, n, t, 7, f"{what}: type (1 translation, 2 rotation), direction, point"
            )
            if v[0] not in (1.0, 2.0):
                raise FileFormatError(
                    f"{what} type {v[0]:g} is not 1 (translation) or 2 (rotation)",
                    path=p, line=n,
                )
            out.append((int(v[0]), tuple(v[1:4]), tuple(v[4:7])))
        return out


def _read_cal(p: Path) -> _Cal:
    cal = _CalLines(p)
    next_line, header, definitions = cal.next_line, cal.header, cal.definitions
    header("Environment")
    n, t = next_line("RHO")
    rho = _numbers(p, n, t, 1, "water density RHO [kg/m^3]")[0]
    n, t = next_line("G")
    g = _numbers(p, n, t, 1, "gravity G [m/s^2]")[0]
    n, t = next_line("DEPTH")
    depth = _numbers(p, n, t, 1, "water depth [m], 0 = infinite")[0]
    for name, val, ln in (("RHO", rho, 2), ("G", g, 3)):
        if not np.isfinite(val) or val <= 0:
            raise FileFormatError(f"{name} = {val} must be a positive number", path=p, line=ln)
    if not np.isfinite(depth) or depth < 0:
        raise FileFormatError(f"DEPTH = {depth} must be >= 0 (0 = infinite)", path=p, line=4)
    next_line("XEFF YEFF")
    header("Description of floating bodies")
    n, t = next_line("number of bodies")
    nb_f = _numbers(p, n, t, 1, "number of bodies")[0]
    if nb_f < 1 or nb_f != int(nb_f):
        raise FileFormatError(
            f"number of bodies = {nb_f} must be a positive integer", path=p, line=n
        )
    bodies: list[_Body] = []
    for b in range(int(nb_f)):
        header(f"Body {b + 1}")
        _, mesh = next_line("the mesh file name")
        next_line("number of points and panels")
        dofs = definitions("degrees of freedom")
        forces = definitions("generalised forces")
        n, t = next_line("number of additional lines")
        nadd = _numbers(p, n, t, 1, "number of lines of additional information")[0]
        for _ in range(int(nadd)):
            next_line("an additional information line")
        bodies.append(_Body(mesh.split("!")[0].strip(), dofs, forces))
    header("Load cases to be solved")
    n, t = next_line("the frequency line")
    nlead = _leading_numbers(t)
    if nlead >= 4:
        version = 3
    elif nlead == 3:
        version = 2
    else:
        raise FileFormatError(
            "expected the frequency line: v2 'Nw wmin wmax' or v3 'unit Nw min max', "
            f"got {t.strip()!r}",
            path=p, line=n,
        )
    nw_line = n
    nw = _numbers(p, n, t, nlead, "the frequency line")[1 if version == 3 else 0]
    n, t = next_line("the wave direction line")
    nbeta, bmin, bmax = _numbers(p, n, t, 3, "number of wave directions, min and max [deg]")
    if nbeta < 1 or nbeta != int(nbeta):
        raise FileFormatError(f"number of wave directions = {nbeta} must be >= 1", path=p, line=n)
    headings = np.linspace(bmin, bmax, int(nbeta))
    return _Cal(p, version, rho, g, depth, bodies, headings,
                int(nw) if nw == int(nw) else 0, nw_line)


def _dof_name(kind: int, direction: tuple[float, ...]) -> str | None:
    d = np.asarray(direction, dtype=float)
    nz = np.flatnonzero(np.abs(d) > 1e-12)
    if nz.size != 1 or d[nz[0]] <= 0:
        return None
    return RIGID_DOFS[nz[0] + (3 if kind == 2 else 0)]


def _dof_names(cal: _Cal) -> list[str]:
    names: list[str] = []
    several = len(cal.bodies) > 1
    for b, body in enumerate(cal.bodies):
        if len(body.forces) != len(body.dofs) or any(
            f[0] != d[0] or not np.allclose(f[1], d[1])
            for f, d in zip(body.forces, body.dofs, strict=True)
        ):
            raise FileFormatError(
                f"body {b + 1} has {len(body.dofs)} DOFs and {len(body.forces)} generalised "
                "forces that do not pair up one to one; cummins needs a force definition for "
                "each DOF, in the same order (square A and B)",
                path=cal.path,
            )
        for k, (kind, direction, _point) in enumerate(body.dofs):
            base = _dof_name(kind, direction) or f"Mode{k + 1}"
            names.append(f"body{b + 1}{BODY_SEPARATOR}{base}" if several else base)
    if len(set(names)) != len(names):
        raise FileFormatError(f"DOF definitions give repeated names {names}", path=cal.path)
    return names


# ----------------------------------------------------------------------------- Tecplot
@dataclass
class _Zone:
    title: str
    line: int
    rows: np.ndarray  # (n_rows, n_cols)
    row_lines: list[int]


def _read_tec(p: Path, what: str) -> tuple[str, int, list[_Zone]]:
    """Parse a Nemoh Tecplot file: (first variable label, number of columns, zones)."""
    lines = _read_lines(p)
    first = next((i for i, t in enumerate(lines) if t.strip()), None)
    if first is None or "variables" not in lines[first].lower():
        raise FileFormatError(
            f"expected a Tecplot file starting with VARIABLES= ({what}), got "
            f"{lines[first].strip()[:60]!r}" if first is not None else "is empty",
            path=p, line=(first or 0) + 1,
        )
    labels: list[str] = []
    i = first
    while i < len(lines) and not _ZONE.match(lines[i]):
        labels += re.findall(r'"([^"]*)"', lines[i])
        i += 1
    if not labels:
        raise FileFormatError(
            "the VARIABLES header has no quoted column names", path=p, line=first + 1
        )
    ncols = len(labels)
    zones: list[_Zone] = []
    while i < len(lines):
        m = _ZONE.match(lines[i])
        if not m:
            if lines[i].strip():
                raise FileFormatError(
                    f"expected a 'Zone t=\"...\",I=n' line, got {lines[i].strip()[:60]!r}",
                    path=p, line=i + 1,
                )
            i += 1
            continue
        mi = _ZONE_I.search(m.group(2))
        if mi is None:
            raise FileFormatError("zone line without I= (number of rows)", path=p, line=i + 1)
        nrows = int(mi.group(1))
        zline = i + 1
        i += 1
        rows: list[list[float]] = []
        row_lines: list[int] = []
        while len(rows) < nrows:
            if i >= len(lines) or _ZONE.match(lines[i]):
                raise FileFormatError(
                    f"zone {m.group(1).strip()!r} (line {zline}) promises I={nrows} rows, found "
                    f"{len(rows)}: the file is truncated or was edited; re-run Nemoh's "
                    "post-processor",
                    path=p, line=i + 1 if i < len(lines) else len(lines),
                )
            if not lines[i].strip():
                i += 1
                continue
            start = i
            vals, i = _tec_row(p, lines, i, labels, what)
            rows.append(vals)
            row_lines.append(start + 1)
        table = np.array(rows, dtype=float).reshape(nrows, ncols)
        zones.append(_Zone(m.group(1), zline, table, row_lines))
    if not zones:
        raise FileFormatError(f"has no 'Zone' lines; expected {what}", path=p)
    return labels[0], ncols, zones


def _tec_row(p: Path, lines: list[str], i: int, labels: list[str], what: str,
             ) -> tuple[list[float], int]:
    """The row of numbers that starts at line index ``i`` (wrapped onto the next lines where
    it is longer than a Fortran record), checked, and the index of the line after it."""
    ncols = len(labels)
    start = i
    tokens = lines[i].split()
    i += 1
    # Rows longer than a Fortran record wrap onto the next lines.
    while len(tokens) < ncols and len(tokens) % _FORTRAN_RECORD == 0 and i < len(lines):
        more = lines[i].split()
        if not more or _ZONE.match(lines[i]):
            break
        tokens += more
        i += 1
    if len(tokens) != ncols:
        raise FileFormatError(
            f"expected {ncols} numbers per row ({labels[0]} and {ncols - 1} values: "
            f"{what}), found {len(tokens)}: truncated or malformed line",
            path=p, line=start + 1,
        )
    try:
        vals = [float(t) for t in tokens]
    except ValueError:
        bad = next(t for t in tokens if not _is_float(t))
        raise FileFormatError(
            f"{bad!r} is not a number; expected {ncols} numbers ({what})",
            path=p, line=start + 1,
        ) from None
    if not all(np.isfinite(vals)):
        raise FileFormatError(
            f"NaN or infinite value in a row of {what}; the solver failed at this "
            "frequency: re-run it or remove the frequency",
            path=p, line=start + 1,
        )
    return vals, i


def _is_float(t: str) -> bool:
    try:
        float(t)
    except ValueError:
        return False
    return True


def _omega_from_label(label: str, x: np.ndarray, p: Path, line: int) -> np.ndarray:
    """Convert the frequency column to ω [rad/s] from its VARIABLES label (v3: rad/s, Hz, s)."""
    lab = label.lower().replace(" ", "")
    if "rad/s" in lab:
        return x
    if "hz" in lab:
        return 2 * np.pi * x
    if "(s)" in lab or lab.startswith("t") or "period" in lab:
        if np.any(x <= 0):
            raise FileFormatError("period column has values <= 0", path=p, line=line)
        return 2 * np.pi / x
    raise FileFormatError(
        f"cannot tell the unit of the frequency column {label!r}; expected 'w (rad/s)', "
        "'f (Hz)' or 'T (s)'",
        path=p, line=line,
    )


def _check_frequencies(zones: list[_Zone], p: Path) -> np.ndarray:
    x = zones[0].rows[:, 0]
    for z in zones[1:]:
        if z.rows.shape[0] != x.size or not np.array_equal(z.rows[:, 0], x):
            raise FileFormatError(
                f"zone {z.title.strip()!r} has other frequencies than the first zone; every "
                "zone must list the same frequencies",
                path=p, line=z.line,
            )
    return x


_MOTION = re.compile(r"body\s*(\d+)\s+in\s+DoF\s*(\d+)", re.IGNORECASE)


def _check_motion_zones(zones: list[_Zone], cal: _Cal, p: Path) -> None:
    """Zone j must be 'Motion of body b in DoF k' for the j-th DOF of Nemoh.cal."""
    expected = [(b + 1, k + 1) for b, body in enumerate(cal.bodies) for k in range(len(body.dofs))]
    for z, (b, k) in zip(zones, expected, strict=True):
        m = _MOTION.search(z.title)
        if m is None:
            raise FileFormatError(
                f"zone title {z.title.strip()!r} is not 'Motion of body <b> in DoF <k>'; is this "
                "Capytaine's imitation of the Nemoh format (not supported)?",
                path=p, line=z.line,
            )
        if (int(m.group(1)), int(m.group(2))) != (b, k):
            raise FileFormatError(
                f"zone {z.title.strip()!r} is out of order: expected body {b}, DoF {k} here "
                "(zones follow the DOFs of Nemoh.cal)",
                path=p, line=z.line,
            )


# ----------------------------------------------------------------------------- matrices
def _read_matrix(p: Path, n: int | None = None) -> np.ndarray:
    lines = _read_lines(p)
    rows: list[list[float]] = []
    for k, t in enumerate(lines, start=1):
        if not t.strip():
            continue
        try:
            vals = [float(v) for v in t.split()]
        except ValueError:
            raise FileFormatError(
                f"expected a row of numbers of a square matrix, got {t.strip()[:60]!r}",
                path=p, line=k,
            ) from None
        if not all(np.isfinite(vals)):
            raise FileFormatError("NaN or infinite value in the matrix", path=p, line=k)
        if rows and len(vals) != len(rows[0]):
            raise FileFormatError(
                f"expected {len(rows[0])} numbers like the first row, found {len(vals)}",
                path=p, line=k,
            )
        rows.append(vals)
    m = np.array(rows, dtype=float)
    if m.ndim != 2 or m.shape[0] != m.shape[1] or (n is not None and m.shape[0] != n):
        want = f"{n} x {n}" if n is not None else "square"
        got = f"{m.shape[0]} x {m.shape[1] if m.ndim == 2 else 0}"
        raise FileFormatError(f"expected a {want} matrix, got {got}", path=p)
    return m


def _rigid_rows(cal: _Cal) -> list[int]:
    """Row index in a 6-per-body matrix (KH.dat) of each DOF, or [] if not all rigid."""
    idx: list[int] = []
    for b, body in enumerate(cal.bodies):
        for kind, direction, _ in body.dofs:
            base = _dof_name(kind, direction)
            if base is None:
                return []
            idx.append(6 * b + RIGID_DOFS.index(base))
    return idx


def _square_for_dofs(path: Path, n: int, nb: int, rows: list[int]) -> np.ndarray:
    """A matrix file of size n (the DOFs) or 6·Nbody (all rigid DOFs, then selected)."""
    m = _read_matrix(path)
    if m.shape[0] == n:
        return m
    if m.shape[0] == 6 * nb and rows:
        return m[np.ix_(rows, rows)]
    raise FileFormatError(
        f"expected a {n} x {n} matrix (one row per DOF of Nemoh.cal) or {6 * nb} x {6 * nb}, "
        f"got {m.shape[0]} x {m.shape[1]}",
        path=path,
    )


def _stiffness(folder: Path, cal: _Cal, names: list[str]) -> tuple[np.ndarray | None, Path | None]:
    n = len(names)
    rows = _rigid_rows(cal)
    nb = len(cal.bodies)
    full = _find_path(folder, "Mechanics/Kh.dat")
    if full is not None:
        return _square_for_dofs(full, n, nb, rows), full
    if nb == 1:
        kh = _find_path(folder, "mesh/KH.dat", "mesh/KH_0.dat", "mesh/KH_1.dat")
        if kh is None:
            return None, None
        return _square_for_dofs(kh, n, nb, rows), kh
    for first in (0, 1):
        files = [_find_path(folder, f"mesh/KH_{b + first}.dat") for b in range(nb)]
        if all(f is not None for f in files):
            big = np.zeros((6 * nb, 6 * nb))
            for b, f in enumerate(files):
                assert f is not None
                big[6 * b : 6 * b + 6, 6 * b : 6 * b + 6] = _read_matrix(f, 6)
            if not rows:
                return None, None
            return big[np.ix_(rows, rows)], files[0]
    return None, None


def _waterplane_area(folder: Path) -> float | None:
    h = _find_path(folder, "mesh/Hydrostatics.dat", "mesh/Hydrostatics_0.dat")
    if h is None:
        return None
    for t in _read_lines(h):
        if "waterplane" in t.lower() and "=" in t:
            try:
                return float(t.split("=")[-1].split()[0])
            except (ValueError, IndexError):
                return None
    return None


# ----------------------------------------------------------------------------- the reader
def read_nemoh(
    path: str | Path,
    *,
    rho: float | None = None,
    g: float | None = None,
    ulen: float | None = None,
) -> xr.Dataset:
    """Read a Nemoh v2 or v3 result folder into the cummins data model.

    Parameters
    ----------
    path
        The Nemoh working folder (holding ``Nemoh.cal`` and ``results/``) or its ``Nemoh.cal``.
    rho, g
        Not needed (``Nemoh.cal`` has them); if given and different from ``Nemoh.cal``, an
        error, because the results were computed for the values of ``Nemoh.cal``.
    ulen
        Not used (Nemoh results are SI); accepted for a uniform reader signature.

    Returns
    -------
    xarray.Dataset
        The validated data model: A, B [SI] on the computed frequencies (Nemoh has no ω = 0
        or ω = ∞ solution, so no ``added_mass_zero``/``added_mass_inf``), excitation in
        e^{-iωt} per metre of wave amplitude, headings [rad], ``hydrostatic_stiffness`` and
        (v3) ``inertia_matrix`` when the folder has them. If ``IRF.tec`` is present, its A∞
        estimate is stored as ``added_mass_inf_estimate`` (not as ``added_mass_inf``).

    Notes
    -----
    - Index meaning: zone j of ``RadiationCoefficients.tec`` is the motion, column pair k the
      force, so the file's value goes to A[k, j] (force k due to motion j).
    - Excitation phase reference: Nemoh's ``Results.f90`` comments that its incident wave is
      η = sin(k·x − ωt), not Capytaine's cos. The ``.tec`` phases do not show it: at the
      lowest frequency both bundled folders give surge −90°, heave 0°, pitch −90°, which is
      Capytaine's e^{-iωt} long-wave limit (checked against the Capytaine barge), so they are
      kept unchanged. Nemoh v2's ``Fe.dat`` holds −phase − 90° instead (v3's equals the
      ``.tec``); it is not read.
    - ``KH.dat`` is checked against ``Hydrostatics.dat``: C33 / (g·A_wp) should equal the ρ of
      ``Nemoh.cal``; a mismatch (e.g. the RM3 example, computed with ρ = 1025) is warned about
      and the file's values are kept.
    """
    p = Path(path)
    try:
        return _read(p, rho, g)
    except FileFormatError:
        raise
    except (KeyError, IndexError, TypeError, ValueError, OverflowError) as exc:
        # a layout this reader does not foresee: still name the folder, never a bare traceback
        raise FileFormatError(
            f"has an unexpected Nemoh layout ({type(exc).__name__}: {exc}); expected a Nemoh "
            "v2/v3 working folder with Nemoh.cal and results/RadiationCoefficients.tec",
            path=p,
        ) from exc


def _locate(p: Path) -> tuple[Path, Path]:
    """(folder, Nemoh.cal) of a Nemoh result folder given as the folder or its Nemoh.cal."""
    if not p.exists():
        raise FileFormatError("no such file or folder; check the path", path=p)
    if p.is_file():
        if p.name.lower() != "nemoh.cal":
            raise FileFormatError(
                "expected a Nemoh result folder or its Nemoh.cal file", path=p
            )
        folder, cal_path = p.parent, p
    else:
        folder = p
        found = _find(p, "Nemoh.cal")
        if found is None:
            raise FileFormatError(
                "has no Nemoh.cal; pass the Nemoh working folder that holds Nemoh.cal and "
                "results/", path=p,
            )
        cal_path = found
    return folder, cal_path


def _radiation(folder: Path, n: int, cal: _Cal) -> tuple[np.ndarray, np.ndarray, np.ndarray, Path]:
    """(ω, A, B, path) from results/RadiationCoefficients.tec, [ω, force, motion]."""
    results = _find(folder, "results")
    rad_path = _find_path(folder, "results/RadiationCoefficients.tec")
    if rad_path is None:
        where = results if results is not None else folder / "results"
        raise FileFormatError(
            "RadiationCoefficients.tec is missing; run Nemoh's post-processor (postProc) in "
            "this folder, which writes it from the solver's results",
            path=where / "RadiationCoefficients.tec",
        )
    label, ncols, zones = _read_tec(rad_path, "radiation coefficients A, B per force")
    if ncols != 1 + 2 * n:
        raise FileFormatError(
            f"has {ncols} columns (frequency + A, B per force) but Nemoh.cal defines {n} "
            f"forces, which needs {1 + 2 * n}; the folder mixes runs",
            path=rad_path,
        )
    if len(zones) != n:
        raise FileFormatError(
            f"has {len(zones)} zones (one per motion DOF) but Nemoh.cal defines {n} DOFs",
            path=rad_path,
        )
    _check_motion_zones(zones, cal, rad_path)
    x = _check_frequencies(zones, rad_path)
    w = _omega_from_label(label, x, rad_path, zones[0].line)
    nw = w.size
    A = np.empty((nw, n, n))
    B = np.empty((nw, n, n))
    for j, z in enumerate(zones):
        # zone j = motion j; columns (1 + 2k, 2 + 2k) = force k  ->  [ω, k, j]
        A[:, :, j] = z.rows[:, 1::2]
        B[:, :, j] = z.rows[:, 2::2]

    return w, A, B, rad_path


def _excitation(exc_path: Path, n: int, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(X [ω, heading, force], headings [rad]) from results/ExcitationForce.tec."""
    nw = w.size
    xlabel, xcols, xz = _read_tec(exc_path, "excitation |F| and phase [rad] per force")
    if xcols != 1 + 2 * n:
        raise FileFormatError(
            f"has {xcols} columns but {1 + 2 * n} are needed for {n} forces", path=exc_path
        )
    xx = _check_frequencies(xz, exc_path)
    wx = _omega_from_label(xlabel, xx, exc_path, xz[0].line)
    if wx.size != nw or not np.allclose(wx, w, rtol=1e-6, atol=0):
        raise FileFormatError(
            "has other frequencies than RadiationCoefficients.tec; both must come from the "
            "same run",
            path=exc_path,
        )
    heads = []
    for z in xz:
        m = re.search(r"beta\s*=\s*([-+0-9.eE]+)", z.title)
        if m is None:
            raise FileFormatError(
                f"zone title {z.title.strip()!r} has no 'beta = <deg>'",
                path=exc_path, line=z.line,
            )
        heads.append(float(m.group(1)))
    X = np.empty((nw, len(xz), n), dtype=complex)
    for b, z in enumerate(xz):
        mag, ph = z.rows[:, 1::2], z.rows[:, 2::2]
        if np.abs(ph).max() > np.pi + 1e-5:
            k = int(np.argmax(np.abs(ph).max(axis=1)))
            raise FileFormatError(
                f"phase {np.abs(ph).max():.4g} exceeds pi: ExcitationForce.tec phases are in "
                "radians; this file looks like degrees (convert it, or remove it to read "
                "A, B only)",
                path=exc_path, line=z.row_lines[k],
            )
        # Nemoh's convention is e^{-iωt} like cummins': no conjugation.
        X[:, b, :] = mag * np.exp(1j * ph)
    beta = np.deg2rad(np.array(heads))
    return X, beta


def _check_heave_density(C: np.ndarray, c_path: Path | None, folder: Path, cal: _Cal,
                         names: list[str]) -> None:
    """Warn when C33 / (g A_wp) says another ρ than Nemoh.cal's (a one-body heave check)."""
    if "Heave" in names and len(cal.bodies) == 1:
        awp = _waterplane_area(folder)
        k = names.index("Heave")
        if awp and awp > 0 and C[k, k] > 0:
            rho_kh = C[k, k] / (cal.g * awp)
            if abs(rho_kh / cal.rho - 1) > KH_RHO_TOLERANCE:
                warnings.warn(
                    f"{c_path}: heave stiffness C33 = {C[k, k]:.7g} N/m implies rho = "
                    f"{rho_kh:.6g} kg/m^3 (C33 / (g A_wp), A_wp = {awp:.7g} m^2 from "
                    f"Hydrostatics.dat), but Nemoh.cal has rho = {cal.rho:g}: the stiffness was "
                    "computed with another density; the file's values are kept (scale them by "
                    f"{cal.rho / rho_kh:.6g} if Nemoh.cal's rho is right)",
                    HydroDataWarning,
                    stacklevel=4,  # the caller of read_nemoh
                )


def _irf_added_mass(irf: Path, n: int) -> np.ndarray:
    """Nemoh's A∞ estimate (first row of each zone of results/IRF.tec), [force, motion]."""
    _, icols, iz = _read_tec(irf, "IRF: A-infinity estimate and K(t) per force")
    if icols != 1 + 2 * n or len(iz) != n:
        raise FileFormatError(
            f"has {len(iz)} zones of {icols} columns; expected {n} zones of {1 + 2 * n}",
            path=irf,
        )
    a_inf_est = np.empty((n, n))
    for j, z in enumerate(iz):
        a_inf_est[:, j] = z.rows[0, 1::2]  # zone j = motion, pair k = force
    return a_inf_est


def _read(p: Path, rho: float | None, g: float | None) -> xr.Dataset:
    folder, cal_path = _locate(p)
    cal = _read_cal(cal_path)
    for name, val, given in (("rho", cal.rho, rho), ("g", cal.g, g)):
        if given is not None and not np.isclose(given, val, rtol=1e-9, atol=0):
            raise FileFormatError(
                f"Nemoh.cal says {name} = {val:g} but {name}={given:g} was passed; the results "
                f"were computed with {val:g}: drop the argument",
                path=cal_path,
            )
    names = _dof_names(cal)
    n = len(names)
    w, A, B, rad_path = _radiation(folder, n, cal)
    if cal.n_frequencies and cal.n_frequencies != w.size:
        # the results were written by another run of the case than this Nemoh.cal describes
        # (LHEEA's NonSymmetrical verification case: 41 in Nemoh.cal, 40 in the .tec)
        warnings.warn(
            f"{cal.path}, line {cal.frequency_line}: Nemoh.cal asks for {cal.n_frequencies} "
            f"wave frequencies but {rad_path.name} holds {w.size} "
            f"({w.min():.4g}–{w.max():.4g} rad/s): the results may come from another run of "
            "the case; the frequencies of the results are used. Re-run Nemoh, or check that "
            "the files belong together", HydroDataWarning, stacklevel=3)
    X = beta = None
    exc_path = _find_path(folder, "results/ExcitationForce.tec")
    if exc_path is not None:
        X, beta = _excitation(exc_path, n, w)
    else:
        log.info("%s: no ExcitationForce.tec; reading radiation data only", folder)

    C, c_path = _stiffness(folder, cal, names)
    if C is not None:
        _check_heave_density(C, c_path, folder, cal, names)
    M = None
    inertia = _find_path(folder, "Mechanics/Inertia.dat")
    if inertia is not None:
        M = _square_for_dofs(inertia, n, len(cal.bodies), _rigid_rows(cal))
        if not np.any(M):
            log.info("%s: Inertia.dat is all zero; not used", inertia)
            M = None

    a_inf_est = None
    irf = _find_path(folder, "results/IRF.tec")
    if irf is not None:
        a_inf_est = _irf_added_mass(irf, n)

    attrs: dict[str, Any] = {
        "nemoh_version": cal.version,
        "excitation_phase_note": (
            "ExcitationForce.tec phases kept as e^{-i omega t}; their long-wave limit (surge "
            "-90 deg, heave 0 deg) matches Capytaine's convention"
        ),
    }
    with data_error_names_file(rad_path, source=folder):
        ds = build_hydro(
            w, A, B, names,
            excitation_force=X,
            wave_direction=beta,
            hydrostatic_stiffness=C,
            inertia_matrix=M,
            rho=cal.rho, g=cal.g,
            water_depth=np.inf if cal.depth == 0 else cal.depth,
            source_format="nemoh", source_file=str(folder),
            attrs=attrs,
        )
    refuse_unphysical(ds, folder, {"added_mass": rad_path, "radiation_damping": rad_path})
    if a_inf_est is not None:
        ds["added_mass_inf_estimate"] = (
            (DIM_INFLUENCED, DIM_RADIATING),
            a_inf_est,
            {
                "units": ds["added_mass"].attrs.get("units", ""),
                "long_name": "estimate of A-infinity from Nemoh's IRF.tec (not a BEM solution)",
                "description": (
                    "mean over the computed frequencies of A(w) + (1/w) int_0^T K(t) sin(w t) dt "
                    "(Ogilvie); depends on the band and on T; not used as added_mass_inf"
                ),
                "source_file": str(irf),
            },
        )
    return ds
