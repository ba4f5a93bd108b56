"""Reader of WAMIT numeric output: ``.1`` (added mass, damping), ``.3`` (excitation), ``.hst``.

The layouts and the re-dimensionalisation follow ``formats.md`` §1 (WAMIT User Manual ch. 3
and 5 as implemented by OpenFAST HydroDyn ``WAMIT.f90`` and BEMRosetta ``wamit.cpp``).

Files beside the ``.1`` that share its stem are used when present:

``.3``
    diffraction excitation force (WAMIT's e^{+iωt}, conjugated here to e^{-iωt}); when there
    is no ``.3``, the Haskind excitation ``.2`` (same layout) is used instead;
``.hst``
    hydrostatic and gravitational restoring;
``.out``
    ρ ("Water density:"), g ("Gravity:"), ULEN ("Length scale:"), water depth;
``.gdf``
    ULEN and g (line 2: ``ULEN GRAV``);
``.cfg``
    IPEROUT (v7) or IPERIO (v6): what the first column holds;
``.frc``
    alternative form 2 only: ρ and the body mass matrix (``inertia_matrix``).
"""

from __future__ import annotations

import glob
import logging
import re
from collections import Counter
from dataclasses import dataclass
from itertools import chain
from pathlib import Path

import numpy as np
import xarray as xr

from ..conventions import dof_names
from ..errors import FileFormatError
from ..hydro import build_hydro
from ._files import PHYSICAL_BOUND

__all__ = ["read_wamit"]

logger = logging.getLogger(__name__)

#: Column layouts, for error messages.
_LAYOUT_1 = "PER I J Abar Bbar (PER I J Abar on PER <= 0 lines)"
_LAYOUT_3 = "PER BETA I |Xbar| phase[deg] Re(Xbar) Im(Xbar)"
_LAYOUT_HST = "I J Cbar"

#: What the first column of ``.1``/``.3`` holds, by IPEROUT (WAMIT manual, config parameters).
_IPEROUT_MEANING = {
    1: "wave period [s]",
    2: "angular frequency [rad/s]",
    3: "infinite-depth wavenumber KL [-]",
    4: "finite-depth wavenumber nuL [-]",
}


@dataclass(frozen=True)
class _Table:
    """Numeric lines of one WAMIT file: values padded with 0 to the widest allowed row."""

    path: Path
    values: np.ndarray  # (n_rows, max_columns)
    counts: np.ndarray  # number of values on each row
    lines: np.ndarray  # 1-based line number of each row

    def error(self, row: int, message: str) -> FileFormatError:
        return FileFormatError(message, path=self.path, line=int(self.lines[row]))


def _read_text(path: Path, what: str) -> str:
    """Whole text of a WAMIT file, refusing empty and binary files with a clear message."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise FileFormatError(
            f"cannot be read ({exc.strerror}); check the path", path=path
        ) from exc
    if not raw.strip():
        raise FileFormatError(
            f"is empty; expected WAMIT {what}; re-run or re-export the BEM case", path=path
        )
    # Text files never hold NUL or most C0 control bytes; a MAT/HDF5/zip file does at once.
    head = raw[:4096]
    controls = sum(head.count(bytes([c])) for c in range(32) if c not in (9, 10, 12, 13))
    if b"\x00" in head or controls > 0.01 * len(head):
        raise FileFormatError(
            f"is a binary file, not a WAMIT text file (expected {what}); pass the WAMIT "
            "numeric output (.1) or use the reader of the file's real format",
            path=path,
        )
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def _is_number_line(tokens: list[str]) -> bool:
    if not tokens:
        return False
    try:
        for t in tokens:
            float(t)
    except ValueError:
        return False
    return True


#: A Fortran double-precision exponent (``1.0D+03``): a number, read as ``1.0E+03``.
_FORTRAN_D = re.compile(r"(?<=[0-9.])[dD](?=[-+]?[0-9])")

#: A word of a header or title line: two letters in a row, or no digit at all. A damaged
#: number such as ``1.3O8480E+04`` is neither, so the line holding it is not a header.
_WORD = re.compile(r"[A-Za-z]{2}|^[^0-9]+$")

#: Largest number of modes read (100 six-DOF bodies): a guard on the arrays' size before
#: they are allocated, so that a damaged mode index cannot ask for gigabytes.
_MAX_MODES = 600


def _is_header_line(tokens: list[str]) -> bool:
    """A line that is not numbers and has a word: WAMIT's NUMHDR line or a title."""
    return any(_WORD.search(t) for t in tokens)


def _check_bound(table: _Table, rows: np.ndarray, values: np.ndarray, what: str) -> None:
    """Refuse SI values beyond :data:`PHYSICAL_BOUND` (or overflowed), naming file and line."""
    bad = ~(np.abs(values) <= PHYSICAL_BOUND)
    if bad.any():
        k = int(np.argmax(bad))
        raise table.error(
            int(rows[k]),
            f"{what} = {complex(values[k]) if np.iscomplexobj(values) else float(values[k]):g} "
            f"in SI units, beyond the physical bound |x| <= {PHYSICAL_BOUND:g}; the digits are "
            "damaged or the value overflowed: re-export the file",
        )


def _parse_table(path: Path, text: str, widths: tuple[int, ...], layout: str) -> _Table:
    """Parse whitespace-separated numeric lines with one of ``widths`` values each.

    Leading lines that are not all numbers are a header (WAMIT's NUMHDR=1 line, or a title)
    and are skipped; a non-numeric line after the data started is an error. Blank lines are
    ignored. The conversion runs over all tokens at once (no per-line Python work on the good
    path); only a failure falls back to a line-by-line search for the offending line.
    """
    if "d" in text or "D" in text:
        text = _FORTRAN_D.sub("E", text)
    lines = text.splitlines()
    tokens = list(map(str.split, lines))
    start = 0
    while start < len(tokens) and not _is_number_line(tokens[start]):
        if tokens[start] and not _is_header_line(tokens[start]):
            damaged = next(t for t in tokens[start] if not _is_number_line([t]))
            raise FileFormatError(
                f"text {damaged!r} where a number was expected (line layout '{layout}'); a "
                "header line has words, this looks like a damaged number: fix the line or "
                "re-export the file",
                path=path,
                line=start + 1,
            )
        start += 1
    if start == len(tokens):
        raise FileFormatError(
            f"holds no numeric data lines; expected lines '{layout}'. Is this a WAMIT file of "
            "that kind?",
            path=path,
        )
    body = tokens[start:]
    counts_all = np.fromiter(map(len, body), dtype=np.intp, count=len(body))
    flat = chain.from_iterable(body)
    n_tokens = int(counts_all.sum())
    try:
        values = np.fromiter(map(float, flat), dtype=float, count=n_tokens)
    except ValueError:
        for k, toks in enumerate(body):
            for c, t in enumerate(toks):
                try:
                    float(t)
                except ValueError:
                    raise FileFormatError(
                        f"text {t!r} in column {c + 1} where a number was expected "
                        f"(line layout '{layout}'); fix the line or re-export the file",
                        path=path,
                        line=start + k + 1,
                    ) from None
        raise  # pragma: no cover - every ValueError comes from one token
    keep = counts_all > 0
    rows = np.nonzero(keep)[0]
    counts = counts_all[keep]
    line_no = rows + start + 1
    bad = ~np.isin(counts, widths)
    if bad.any():
        k = int(np.argmax(bad))
        got = int(counts[k])
        exp = " or ".join(str(w) for w in widths)
        hint = (
            "the line is incomplete: the file looks truncated or damaged; re-export it"
            if got < min(widths)
            else "the file does not have this WAMIT layout; check that it is the right file"
        )
        raise FileFormatError(
            f"{got} values where {exp} were expected ('{layout}'); {hint}",
            path=path,
            line=int(line_no[k]),
        )
    width = max(widths)
    starts = np.concatenate(([0], np.cumsum(counts_all)[:-1]))[keep]
    table = np.zeros((counts.size, width))
    for c in range(width):
        has = counts > c
        table[has, c] = values[starts[has] + c]
    finite = np.isfinite(table)
    if not finite.all():
        k, c = np.argwhere(~finite)[0]
        raise FileFormatError(
            f"non-finite value {float(table[k, c])} in column {c + 1} ('{layout}'); the BEM solver "
            "failed at this entry: re-run it or remove the line",
            path=path,
            line=int(line_no[k]),
        )
    return _Table(path, table, counts, line_no)


def _dof_index(table: _Table, col: int, name: str) -> np.ndarray:
    """0-based DOF index from an integer column, with the offending line named if not valid."""
    v = table.values[:, col]
    bad = (v != np.round(v)) | (v < 1)
    if bad.any():
        k = int(np.argmax(bad))
        raise table.error(
            k,
            f"column {col + 1} ({name}) must be a mode index 1, 2, ..., got {v[k]!r}; "
            "the file is damaged or not this WAMIT layout",
        )
    return v.astype(np.intp) - 1


def _is_rot(index: np.ndarray) -> np.ndarray:
    """Rotation mode (4, 5, 6 of its body): WAMIT/HydroDyn classify with mod(I-1, 6) + 1."""
    return (index % 6) >= 3


def _sibling(path: Path, suffix: str) -> Path | None:
    """File beside ``path`` with the same stem and ``suffix`` (any letter case)."""
    for cand in (path.with_suffix(suffix), path.with_suffix(suffix.upper())):
        if cand.is_file():
            return cand
    return None


def _find_out(stem: Path) -> Path | None:
    """The ``.out`` report of a case: ``case.out``, else ``case.out.wamit`` or one
    ``case_<anything>.out[.wamit]`` beside it (as OpenFAST's model folders ship it)."""
    found = _sibling(stem, ".out")
    if found is not None:
        return found
    folder = stem.parent if str(stem.parent) else Path(".")
    cands = sorted(
        q for q in folder.glob(f"{glob.escape(stem.name)}*")
        if q.is_file() and re.fullmatch(
            re.escape(stem.name) + r"(_[^.]*)?\.out(\.wamit)?", q.name, flags=re.IGNORECASE
        )
    )
    if len(cands) > 1:
        logger.debug("several WAMIT reports beside %s: %s; none used", stem, cands)
    return cands[0] if len(cands) == 1 else None


def _stem_path(path: Path) -> Path:
    """``path`` with a WAMIT suffix removed (``case.1`` -> ``case``)."""
    return path.with_suffix("") if path.suffix else path


def _parse_out(path: Path) -> dict[str, float]:
    """ρ, g, ULEN and water depth from a WAMIT ``.out`` report (those it prints)."""
    text = _read_text(path, "report (.out)")
    found: dict[str, float] = {}
    num = r"([-+]?\d+\.?\d*(?:[eEdD][-+]?\d+)?)"
    for key, pattern in (
        ("g", r"Gravity:\s*" + num),
        ("ulen", r"Length scale:\s*" + num),
        ("rho", r"Water density:\s*" + num),
    ):
        m = re.search(pattern, text)
        if m:
            found[key] = float(m.group(1).replace("D", "E").replace("d", "e"))
    m = re.search(r"Water depth:\s*(infinite|" + num[1:-1] + ")", text, flags=re.IGNORECASE)
    if m:
        found["water_depth"] = np.inf if m.group(1).lower() == "infinite" else float(m.group(1))
    # WAMIT prints one "XBODY = ..." line per body in its BODY PARAMETERS section.
    n_bodies = len(re.findall(r"\bXBODY\s*=", text))
    if n_bodies:
        found["n_bodies"] = n_bodies
    return found


def _parse_gdf(path: Path) -> dict[str, float]:
    """ULEN and g from line 2 of a ``.gdf`` geometry file (``ULEN GRAV``)."""
    text = _read_text(path, "geometry (.gdf)")
    lines = text.splitlines()
    toks = lines[1].split() if len(lines) > 1 else []
    try:
        ulen, grav = float(toks[0]), float(toks[1])
    except (IndexError, ValueError):
        raise FileFormatError(
            "line 2 should start with 'ULEN GRAV' (two numbers); fix the file or pass ulen= "
            "and g= to read_wamit",
            path=path,
            line=2,
        ) from None
    return {"ulen": ulen, "g": grav}


def _parse_cfg(path: Path) -> tuple[int | None, int | None]:
    """IPEROUT (v7) or IPERIO (v6) and NBODY from a ``.cfg`` file, None where absent."""
    text = _read_text(path, "configuration (.cfg)")
    m = re.search(r"^\s*NBODY\s*=\s*(\d+)\s*$", text, flags=re.IGNORECASE | re.MULTILINE)
    return _parse_iperout(path, text), (int(m.group(1)) if m else None)


def _parse_iperout(path: Path, text: str) -> int | None:
    for key in ("IPEROUT", "IPERIO"):
        m = re.search(rf"^\s*{key}\s*=\s*(\S+)", text, flags=re.IGNORECASE | re.MULTILINE)
        if m:
            try:
                value = int(m.group(1))
            except ValueError:
                value = -1
            if value not in _IPEROUT_MEANING:
                line = text[: m.start(1)].count("\n") + 1
                raise FileFormatError(
                    f"{key} = {m.group(1)!r}; expected 1 (period), 2 (frequency), 3 or 4 "
                    "(wavenumbers); fix the .cfg file",
                    path=path,
                    line=line,
                )
            return value
    return None


def _parse_frc(path: Path) -> dict[str, object]:
    """ρ and the mass matrix from a ``.frc`` in alternative form 2, or {} for other forms.

    Form 2 (as BEMRosetta reads it): title; 9 option flags; RHO; XCG YCG ZCG; IMASS; 6 rows of
    the 6x6 mass matrix when IMASS = 1; ... Form 1 has VCG and radii of gyration instead
    and carries no density, so nothing is taken from it.
    """
    try:
        lines = _read_text(path, "force control (.frc)").splitlines()
        rho = float(lines[2].split()[0])
        if len(lines[2].split()) != 1 or len(lines[3].split()) != 3 or rho <= 0:
            return {}
        out: dict[str, object] = {"rho": rho}
        if lines[4].split() == ["1"]:
            mass = np.array([[float(t) for t in lines[5 + r].split()[:6]] for r in range(6)])
            if mass.shape == (6, 6) and np.isfinite(mass).all():
                out["mass"] = mass
        return out
    except (IndexError, ValueError):
        # Form 1 (or a file that is not form 2): it does not hold these values.
        return {}


def _frequencies(
    values: np.ndarray, iperout: int, *, g: float | None, ulen: float, depth: float, path: Path
) -> np.ndarray:
    """ω [rad/s] from the first column (positive entries only) for the given IPEROUT."""
    if iperout == 1:
        return 2.0 * np.pi / values
    if iperout == 2:
        return values.copy()
    if g is None:
        raise FileFormatError(
            f"the first column is a {_IPEROUT_MEANING[iperout]} (IPEROUT={iperout}), which needs "
            "g to give frequencies; pass g=... (gravity, m/s^2)",
            path=path,
        )
    nu = values / ulen
    if iperout == 3 or not np.isfinite(depth):
        return np.sqrt(g * nu)
    # Finite-depth dispersion relation ω² = g ν tanh(ν h).
    return np.sqrt(g * nu * np.tanh(nu * depth))


def _check_duplicates(table: _Table, key: np.ndarray, rows: np.ndarray, what: str) -> None:
    """Raise on the second occurrence of an integer ``key`` (same entry written twice)."""
    if key.size == 0:
        return
    order = np.argsort(key, kind="stable")
    dup = np.nonzero(np.diff(key[order]) == 0)[0]
    if dup.size:
        second = int(rows[order[dup[0] + 1]])
        first = int(rows[order[dup[0]]])
        raise table.error(
            second,
            f"{what} is written twice (first on line {int(table.lines[first])}); the file holds "
            "two runs or a repeated block: keep one",
        )


def _mode_count(table: _Table, ii: np.ndarray, jj: np.ndarray | None) -> int:
    """Number of modes from the indices: 6 per body, as many bodies as the highest index
    reaches (WAMIT writes no line for a mode it did not solve, IMODE = 0, in a run of one body
    or several; HydroDyn reads such a file by NBODY × 6 the same way).

    Checked on the index columns before any (n, n) array is allocated, so that a damaged index
    (100000) is a clear error naming its line, not a huge array. A damaged index within the
    bound makes an entry that the other period blocks do not have, which the check of the
    blocks' entry sets reports with its line (:func:`_check_same_sets`).
    """
    both = ii if jj is None else np.maximum(ii, jj)
    top = int(both.max()) + 1
    if top > _MAX_MODES:
        k = int(np.argmax(both == top - 1))
        raise table.error(
            k,
            f"mode index {top} is beyond the {_MAX_MODES} modes (100 bodies) this reader "
            "takes; the index is damaged: re-export the file",
        )
    n = 6 * -(-top // 6)
    present = np.zeros(n, dtype=bool)
    present[ii] = True
    if jj is not None:
        present[jj] = True
    if n > 6 and not present.all():
        absent = np.flatnonzero(~present) + 1
        logger.info("%s: modes %s have no line (not solved: IMODE = 0); read as zero",
                    table.path, ", ".join(map(str, absent)))
    return n


def _check_same_sets(
    table: _Table, group: np.ndarray, key: np.ndarray, rows: np.ndarray,
    block_name, entry_name,
) -> None:
    """Every block (rows of one ``group``) must hold the same set of ``key`` entries.

    WAMIT writes, in every period block, the entries it computed; a block lacking one that
    the others have lost a line (read as 0 it would be silently wrong), a block with one
    that no other has holds a damaged index. The reference is the set most blocks hold.
    """
    if key.size == 0:
        return
    order = np.lexsort((key, group))
    g_sorted, k_sorted = group[order], key[order]
    bounds = np.flatnonzero(np.diff(g_sorted)) + 1
    sets = np.split(k_sorted, bounds)
    starts = np.concatenate(([0], bounds))
    signatures = [s.tobytes() for s in sets]
    ref_sig, n_ref = Counter(signatures).most_common(1)[0]
    if n_ref == len(sets):
        return
    ref = sets[signatures.index(ref_sig)]
    for b, sig in enumerate(signatures):
        if sig == ref_sig:
            continue
        block_rows = rows[order[starts[b]: starts[b] + sets[b].size]]
        gid = int(g_sorted[starts[b]])
        extra = np.setdiff1d(sets[b], ref)
        if extra.size:
            k = int(block_rows[np.argmax(sets[b] == extra[0])])
            raise table.error(
                k,
                f"{entry_name(int(extra[0]))} in {block_name(gid)}, an entry that the "
                f"{n_ref} blocks like it do not have; the index is damaged: re-export the file",
            )
        missing = np.setdiff1d(ref, sets[b])
        k = int(block_rows.min())
        raise table.error(
            k,
            f"{block_name(gid)} (from this line on) has no {entry_name(int(missing[0]))}"
            f"{f' (and {missing.size - 1} more)' if missing.size > 1 else ''}, which the "
            f"{n_ref} blocks like it have; a line was lost, and reading it as 0 would be "
            "wrong: re-export the file",
        )


def read_wamit(
    path: str | Path,
    *,
    rho: float | None = None,
    g: float | None = None,
    ulen: float | None = None,
    iperout: int | None = None,
) -> xr.Dataset:
    """Read WAMIT ``.1`` (+ ``.3``, ``.hst`` beside it) into the cummins data model.

    Parameters
    ----------
    path
        The ``.1`` file, or any file of the same case (``.out``, ``.3``, ``.gdf`` ...): the
        ``.1`` with the same stem is then used.
    rho
        Water density [kg/m^3]. Default: "Water density:" of the ``.out``, else RHO of a
        ``.frc`` in alternative form 2.
    g
        Gravity [m/s^2]. Default: "Gravity:" of the ``.out``, else GRAV of the ``.gdf``.
    ulen
        WAMIT length scale ULEN [m]. Default: "Length scale:" of the ``.out``, else ULEN of
        the ``.gdf``.
    iperout
        What the first column holds, as WAMIT's IPEROUT: 1 period [s], 2 frequency ω
        [rad/s], 3 infinite-depth and 4 finite-depth wavenumber KL/νL. Default: IPEROUT of
        the ``.cfg`` beside the file, else 1. Files in WAMIT's layout written by other codes
        may hold ω without a ``.cfg`` (HAMS writes its output-frequency type there): pass 2.

    Returns
    -------
    xarray.Dataset
        ``added_mass``, ``radiation_damping`` (ω > 0, ascending), ``added_mass_inf`` (PER = 0
        block), ``added_mass_zero`` (PER < 0 block), and when the files are there
        ``excitation_force`` (``.3``, e^{-iωt}, per metre of wave amplitude),
        ``hydrostatic_stiffness`` (``.hst``) and ``inertia_matrix`` (``.frc`` form 2); SI;
        attributes ``rho``, ``g``, ``water_depth`` (inf = deep), ``source_format = "wamit"``.

    Raises
    ------
    FileFormatError
        For a missing ``.1``, an empty or binary file, text in a numeric column, a wrong
        number of values on a line (e.g. a truncated file), NaN/inf, a repeated entry, or when
        ρ, g or ULEN cannot be found (the message says which argument to pass).

    Notes
    -----
    Re-dimensionalisation (``formats.md`` §1.2-1.4, HydroDyn ``RdtnDim``/``DffrctDim``/
    ``SttcDim``), with L = ULEN and the mode of each index classified by mod(I−1, 6)+1 so that
    several bodies work:

    * A_ij = Ā_ij ρ L^k, B_ij = B̄_ij ρ ω L^k, k = 3, 4, 5 for translation-translation, mixed,
      rotation-rotation;
    * X_i = conj(X̄_i) ρ g L^m, m = 2 (force), 3 (moment); the conjugate turns WAMIT's
      e^{+iωt} into Capytaine's e^{-iωt}; headings BETA [deg] become radians;
    * C_ij = C̄_ij ρ g L^k, k = 2, 3, 4.

    Lines are grouped by their first-column value, so blocks may come in any order; WAMIT
    writes only the entries it computes, the others are zero. PER < 0 is ω = 0 and PER = 0 is
    ω = ∞ (WAMIT manual §3.9); these special values are taken as flags whatever IPEROUT says
    (as BEMRosetta does). With IPEROUT = 2 the first column is ω, with 3 or 4 a
    non-dimensional wavenumber KL, νL (converted with g, ULEN and the depth of the ``.out``).
    More than 6 modes are read as several rigid bodies (``body1__Surge`` ...); WAMIT's
    generalised modes cannot be told apart from a second body in the ``.1`` alone.
    """
    files = _case_files(Path(path))
    p1 = files.p1
    logger.debug("WAMIT case %s: .3=%s .hst=%s .out=%s .gdf=%s .cfg=%s", p1, files.p3,
                 files.phst, files.pout, files.pgdf, files.pcfg)
    const = _constants(files, rho, g, ulen)
    cfg_iperout, cfg_bodies = (_parse_cfg(files.pcfg) if files.pcfg is not None
                               else (None, None))
    if iperout is not None:
        if isinstance(iperout, bool) or iperout not in _IPEROUT_MEANING:
            raise FileFormatError(
                f"iperout={iperout!r}: give 1 (period), 2 (frequency), 3 or 4 (wavenumber), "
                "as WAMIT's IPEROUT", path=files.p1)
        iperout = int(iperout)
    else:
        iperout = 1 if cfg_iperout is None else cfg_iperout
    rad = _read_radiation(files, const, iperout, cfg_bodies)
    n = len(rad.dofs)

    # ---- .3: excitation
    X = beta = None
    if files.p3 is not None:
        X, beta = _read_excitation(files.p3, rad.first_col, n, const.rho, const.g, const.L)

    # ---- .hst: restoring
    C = None
    if files.phst is not None:
        C = _read_hst(files.phst, n, const.rho, const.g, const.L)

    mass = const.frc.get("mass") if n == 6 else None

    return build_hydro(
        rad.omega,
        rad.A,
        rad.B,
        rad.dofs,
        added_mass_inf=rad.a_inf,
        added_mass_zero=rad.a_zero,
        excitation_force=X,
        wave_direction=beta,
        hydrostatic_stiffness=C,
        inertia_matrix=mass,  # type: ignore[arg-type]
        rho=const.rho,
        g=const.g,
        water_depth=const.water_depth,
        source_format="wamit",
        source_file=str(p1),
        attrs={
            "wamit_ulen": const.L,
            "wamit_iperout": iperout,
            "wamit_excitation_file": "" if files.p3 is None else files.p3.name,
        },
    )


@dataclass(frozen=True)
class _CaseFiles:
    """The files of one WAMIT case: the ``.1`` and whichever companions sit beside it."""

    p1: Path
    p3: Path | None
    phst: Path | None
    pout: Path | None
    pgdf: Path | None
    pcfg: Path | None
    pfrc: Path | None


def _case_files(given: Path) -> _CaseFiles:
    if not given.exists():
        raise FileFormatError("no such file; check the path", path=given)
    stem = _stem_path(given)
    if given.suffix.lower() == ".1":
        p1 = given
    else:
        found1 = _sibling(stem, ".1")
        if found1 is None:
            raise FileFormatError(
                f"the added-mass and damping file {stem.name}.1 is missing beside it; a WAMIT "
                "case is read from its .1 (with .3 and .hst when present): pass the .1 file",
                path=given,
            )
        p1 = found1
    return _CaseFiles(
        p1=p1,
        p3=_sibling(stem, ".3") or _sibling(stem, ".2"),
        phst=_sibling(stem, ".hst"),
        pout=_find_out(stem),
        pgdf=_sibling(stem, ".gdf"),
        pcfg=_sibling(stem, ".cfg"),
        pfrc=_sibling(stem, ".frc"),
    )


@dataclass(frozen=True)
class _Constants:
    """ρ, g, ULEN and the depth that re-dimensionalise a case, with what the .out/.frc said."""

    rho: float
    g: float
    L: float
    water_depth: float
    out_bodies: float | None
    frc: dict[str, object]


def _constants(files: _CaseFiles, rho: float | None, g: float | None,
               ulen: float | None) -> _Constants:
    """Explicit arguments, then the .out, then the .gdf / .frc (only read when needed)."""
    params: dict[str, float] = {}
    out_bodies = None
    if files.pout is not None:
        params = _parse_out(files.pout)
        out_bodies = params.pop("n_bodies", None)
    water_depth = float(params.get("water_depth", np.inf))
    rho_v = rho if rho is not None else params.get("rho")
    g_v = g if g is not None else params.get("g")
    ulen_v = ulen if ulen is not None else params.get("ulen")
    if (g_v is None or ulen_v is None) and files.pgdf is not None:
        gdf = _parse_gdf(files.pgdf)
        g_v = gdf["g"] if g_v is None else g_v
        ulen_v = gdf["ulen"] if ulen_v is None else ulen_v
    frc = _parse_frc(files.pfrc) if files.pfrc is not None else {}
    if rho_v is None and "rho" in frc:
        rho_v = float(frc["rho"])  # type: ignore[arg-type]
    missing = []
    names = []
    if rho_v is None:
        missing.append("rho=... (water density, kg/m^3)")
        names.append("rho")
    if g_v is None:
        missing.append("g=... (gravity, m/s^2)")
        names.append("g")
    if ulen_v is None:
        missing.append("ulen=... (WAMIT length scale ULEN, m; 1 for most files)")
        names.append("ulen")
    if missing:
        looked = ", ".join(
            p.name for p in (files.pout, files.pgdf, files.pfrc) if p is not None
        ) or "no .out/.gdf/.frc beside it"
        raise FileFormatError(
            "WAMIT data are non-dimensional and the values needed to re-dimensionalise them "
            f"were not found (looked in: {looked}); pass " + " and ".join(missing),
            path=files.p1, missing=tuple(names),
        )
    for name, val in (("rho", rho_v), ("g", g_v), ("ulen", ulen_v)):
        if val is None or not (np.isfinite(val) and val > 0):
            raise FileFormatError(f"{name} must be a positive number, got {val!r}",
                                  path=files.p1)
    return _Constants(rho=float(rho_v), g=float(g_v), L=float(ulen_v),  # type: ignore[arg-type]
                      water_depth=water_depth, out_bodies=out_bodies, frc=frc)


@dataclass(frozen=True)
class _Radiation:
    """What the ``.1`` gives, in SI: A(ω), B(ω) on ascending ω, A(0) and A∞ when present."""

    omega: np.ndarray
    first_col: np.ndarray
    A: np.ndarray
    B: np.ndarray
    a_zero: np.ndarray | None
    a_inf: np.ndarray | None
    dofs: list[str]


def _blocks(t1: _Table, per: np.ndarray, ii: np.ndarray, jj: np.ndarray,
            n: int) -> tuple[np.ndarray, ...]:
    """The rows of the ω = 0, ω = ∞ and finite blocks of a ``.1``, checked to be consistent.

    Returns the three row sets, the distinct first-column values of the finite block and each
    finite row's index into them.
    """
    zero_rows = np.nonzero(per < 0)[0]
    inf_rows = np.nonzero(per == 0)[0]
    pos_rows = np.nonzero(per > 0)[0]
    if np.unique(per[zero_rows]).size > 1:
        k = int(zero_rows[np.argmax(per[zero_rows] != per[zero_rows[0]])])
        raise t1.error(
            k,
            f"a second ω = 0 block (PER = {per[k]:g}, the first had PER = {per[zero_rows[0]]:g}); "
            "WAMIT writes one PER < 0 block: keep one",
        )
    if pos_rows.size == 0:
        raise FileFormatError(
            "has no finite-frequency lines (PER > 0); A(ω) and B(ω) cannot be built",
            path=t1.path,
        )
    first_col, inverse = np.unique(per[pos_rows], return_inverse=True)
    nf = first_col.size
    for rows, label in ((zero_rows, "the ω = 0 entry"), (inf_rows, "the ω = ∞ entry")):
        _check_duplicates(t1, ii[rows] * n + jj[rows], rows, f"{label} (I, J)")
    _check_duplicates(t1, (inverse * n + ii[pos_rows]) * n + jj[pos_rows], pos_rows,
                      "this (PER, I, J) entry")
    group = np.empty(per.size, dtype=np.intp)
    group[pos_rows] = inverse
    group[zero_rows] = nf
    group[inf_rows] = nf + 1

    def block_name(gid: int) -> str:
        if gid == nf:
            return f"the ω = 0 block (PER = {per[zero_rows[0]]:g})"
        if gid == nf + 1:
            return "the ω = ∞ block (PER = 0)"
        return f"the block of first column {first_col[gid]:g}"

    def pair_name(key: int) -> str:
        return f"the (I, J) = ({key // n + 1}, {key % n + 1}) entry"

    _check_same_sets(t1, group, ii * n + jj, np.arange(per.size), block_name, pair_name)
    return zero_rows, inf_rows, pos_rows, first_col, inverse


def _read_radiation(files: _CaseFiles, const: _Constants, iperout: int,
                    cfg_bodies: int | None) -> _Radiation:
    p1 = files.p1
    t1 = _parse_table(p1, _read_text(p1, f"added mass and damping ({_LAYOUT_1})"), (4, 5),
                      _LAYOUT_1)
    per = t1.values[:, 0]
    short = (t1.counts == 4) & (per > 0)
    if short.any():
        k = int(np.argmax(short))
        raise t1.error(
            k,
            f"4 values on a line with PER = {per[k]:g} > 0; expected 5 ('PER I J Abar Bbar'): "
            "only the PER <= 0 lines (ω = 0 or ∞) have no damping. The line looks truncated; "
            "re-export the file",
        )
    ii = _dof_index(t1, 1, "I")
    jj = _dof_index(t1, 2, "J")
    n = _mode_count(t1, ii, jj)
    for pcheck, nb_found in ((files.pout, const.out_bodies), (files.pcfg, cfg_bodies)):
        if nb_found is None or 6 * nb_found == n:
            continue
        if n < 6 * nb_found:
            # the last bodies' modes were not solved (no lines): the run's own count holds
            n = 6 * int(nb_found)
            continue
        k = int(np.argmax(np.maximum(ii, jj) >= 6 * nb_found))
        raise t1.error(
            k,
            f"mode index {int(max(ii[k], jj[k])) + 1} on this line is beyond the "
            f"{6 * nb_found} modes of the {nb_found} bod{'y' if nb_found == 1 else 'ies'} "
            f"{pcheck.name} describes; the index is damaged, or the files come from "  # type: ignore[union-attr]
            "different runs: re-export them together",
        )
    exponent = 3 + _is_rot(ii).astype(int) + _is_rot(jj).astype(int)
    scale = const.rho * const.L**exponent

    zero_rows, inf_rows, pos_rows, first_col, inverse = _blocks(t1, per, ii, jj, n)
    nf = first_col.size
    omega = _frequencies(first_col, iperout, g=const.g, ulen=const.L, depth=const.water_depth,
                         path=p1)
    if nf * n * n > 50_000_000:
        raise FileFormatError(
            f"{nf} frequencies x {n} modes would need {3 * nf * n * n * 8 / 1e9:.1f} GB; "
            "this is beyond what cummins reads (split the case, or check the file)",
            path=p1,
        )
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused just below
        a_si = t1.values[:, 3] * scale
        b_si = t1.values[pos_rows, 4] * scale[pos_rows] * omega[inverse]
    _check_bound(t1, np.arange(per.size), a_si, "added mass")
    _check_bound(t1, pos_rows, b_si, "radiation damping")
    A = np.zeros((nf, n, n))
    B = np.zeros((nf, n, n))
    r = pos_rows
    A[inverse, ii[r], jj[r]] = a_si[r]
    B[inverse, ii[r], jj[r]] = b_si
    a_zero = a_inf = None
    if zero_rows.size:
        a_zero = np.zeros((n, n))
        a_zero[ii[zero_rows], jj[zero_rows]] = a_si[zero_rows]
    if inf_rows.size:
        a_inf = np.zeros((n, n))
        a_inf[ii[inf_rows], jj[inf_rows]] = a_si[inf_rows]
    return _Radiation(omega=omega, first_col=first_col, A=A, B=B, a_zero=a_zero, a_inf=a_inf,
                      dofs=dof_names(n // 6))


def _read_excitation(
    p3: Path, first_col: np.ndarray, n: int, rho: float, g: float, L: float
) -> tuple[np.ndarray, np.ndarray]:
    """Excitation (n_omega, n_beta, n) in e^{-iωt} and headings [rad] from a ``.3`` file."""
    t3 = _parse_table(p3, _read_text(p3, f"excitation forces ({_LAYOUT_3})"), (7,), _LAYOUT_3)
    per = t3.values[:, 0]
    if (per <= 0).any():
        k = int(np.argmax(per <= 0))
        raise t3.error(
            k,
            f"PER = {per[k]:g}: excitation exists only at finite frequencies (PER > 0); "
            "remove the line",
        )
    # Match each line's period to the .1 periods (same writer, same digits; allow rounding).
    pos = np.searchsorted(first_col, per)
    pos = np.clip(pos, 0, first_col.size - 1)
    lower = np.clip(pos - 1, 0, first_col.size - 1)
    pick = np.where(
        np.abs(first_col[lower] - per) < np.abs(first_col[pos] - per), lower, pos
    )
    off = np.abs(first_col[pick] - per) > 1e-6 * np.abs(per)
    if off.any():
        k = int(np.argmax(off))
        raise t3.error(
            k,
            f"first column {per[k]:g} is not one of the {first_col.size} periods/frequencies of "
            f"the .1 file; the .3 and .1 come from different runs: re-export both, or move the "
            ".3 away to read A and B without excitation",
        )
    have = np.unique(pick)
    if have.size != first_col.size:
        absent = np.setdiff1d(np.arange(first_col.size), have)
        raise FileFormatError(
            f"has no excitation at {absent.size} of the {first_col.size} periods of the .1 file "
            f"(first column {', '.join(f'{first_col[a]:g}' for a in absent[:5])}); re-export "
            "both from one run, or move the .3 away to read A and B without excitation",
            path=p3,
        )
    ii = _dof_index(t3, 2, "I")
    if ii.max() >= n:
        k = int(np.argmax(ii >= n))
        raise t3.error(
            k, f"mode I = {ii[k] + 1} but the .1 file has {n} modes; the files do not match"
        )
    beta_deg, ib = np.unique(t3.values[:, 1], return_inverse=True)
    rows = np.arange(per.size)
    nb = beta_deg.size
    _check_duplicates(t3, (pick * nb + ib) * n + ii, rows, "this (PER, BETA, I) entry")
    heads = np.zeros((first_col.size, nb), dtype=bool)
    heads[pick, ib] = True
    if not heads.all():
        f, b = np.argwhere(~heads)[0]
        raise FileFormatError(
            f"has no line for heading BETA = {beta_deg[b]:g} deg at first column "
            f"{first_col[f]:g}, while other periods have it; lines were lost: re-export the file",
            path=p3,
        )
    _check_same_sets(
        t3, pick * nb + ib, ii, rows,
        lambda gid: (f"the block of first column {first_col[gid // nb]:g}, BETA = "
                     f"{beta_deg[gid % nb]:g} deg"),
        lambda key: f"the mode I = {key + 1} entry",
    )
    m = 2 + _is_rot(ii).astype(int)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused just below
        val = (t3.values[:, 5] - 1j * t3.values[:, 6]) * (rho * g * L**m)
    _check_bound(t3, rows, np.maximum(np.abs(val.real), np.abs(val.imag)), "excitation force")
    X = np.zeros((first_col.size, beta_deg.size, n), dtype=complex)
    X[pick, ib, ii] = val
    return X, np.deg2rad(beta_deg)


def _read_hst(phst: Path, n: int, rho: float, g: float, L: float) -> np.ndarray:
    """Hydrostatic and gravitational restoring (n, n) [SI] from a ``.hst`` file."""
    th = _parse_table(phst, _read_text(phst, f"hydrostatics ({_LAYOUT_HST})"), (3,), _LAYOUT_HST)
    ii = _dof_index(th, 0, "I")
    jj = _dof_index(th, 1, "J")
    big = (ii >= n) | (jj >= n)
    if big.any():
        k = int(np.argmax(big))
        raise th.error(
            k,
            f"mode ({ii[k] + 1}, {jj[k] + 1}) but the .1 file has {n} modes; the files do not "
            "match",
        )
    _check_duplicates(th, ii * n + jj, np.arange(ii.size), "this (I, J) entry")
    if (th.values[:, 2] == 0).any() and ii.size != n * n:
        # A writer that writes zero entries writes them all (WAMIT writes the n x n matrix).
        have = np.zeros((n, n), dtype=bool)
        have[ii, jj] = True
        i, j = np.argwhere(~have)[0]
        raise FileFormatError(
            f"has {ii.size} of the {n} x {n} entries: it writes zero entries, so it writes "
            f"every entry, but (I, J) = ({i + 1}, {j + 1}) is missing; a line was lost, and "
            "reading it as 0 would be wrong: re-export the file",
            path=phst,
        )
    k_exp = 2 + _is_rot(ii).astype(int) + _is_rot(jj).astype(int)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused just below
        c_si = th.values[:, 2] * rho * g * L**k_exp
    _check_bound(th, np.arange(ii.size), c_si, "hydrostatic stiffness")
    C = np.zeros((n, n))
    C[ii, jj] = c_si
    return C
