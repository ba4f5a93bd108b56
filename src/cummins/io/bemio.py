"""Reader of WEC-Sim BEMIO HDF5 files (``*.h5``), MATLAB- and Python-written.

Layout facts (``formats.md`` §4, ``tests/data/bemio/README.md``, checked on both files there):

- ``/simulation_parameters/{w, rho, g, water_depth, wave_dir, scaled}``; ``water_depth`` may be
  the string ``'infinite'``; the MATLAB writer stores scalars and vectors as 2-D arrays and
  fixed-length byte strings, the old Python writer (``/bemio_information`` present) 0-D/1-D
  arrays and variable-length strings.
- ``/bodyN/hydro_coeffs/added_mass/all`` and ``radiation_damping/all`` are ``[i, j, f]`` in
  h5py order, with the rows of body N only and the columns of all DOFs;
  ``excitation/{re, im}`` are ``[i, β, f]``.
- Values are normalised unless ``scaled`` is true: A = ρ·all, B = ρ·ω·all, C = ρ·g·value,
  X = ρ·g·(re + i·im) (``normalizeBEM.m``; WEC-Sim's ``bodyClass.m`` multiplies back).
- ``added_mass/inf_freq`` is WAMIT's ω = ∞ solution only for WAMIT sources; for every other
  code BEMIO replaces it by an estimate (the highest frequency, then Ogilvie's average).
- Excitation is in e^{+iωt} (WAMIT, and MATLAB BEMIO's readers flip Nemoh/Capytaine data to
  it) except in old Python-BEMIO files from Nemoh, which kept Nemoh's e^{-iωt} phases.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..conventions import BODY_SEPARATOR, DIM_INFLUENCED, DIM_RADIATING, RIGID_DOFS, is_rotation
from ..errors import FileFormatError
from ..hydro import build_hydro
from ._files import HDF5_SIGNATURE, checksum_error, data_error_names_file, refuse_unphysical

__all__ = ["read_bemio"]

log = logging.getLogger(__name__)

_BODY = re.compile(r"^body(\d+)$")


def __getattr__(name: str) -> Any:
    # The BEMIO writer lives in its own module (io/bemio_write.py); forward to it so that
    # ``from cummins.io.bemio import write_bemio_h5`` also works.
    if name == "write_bemio_h5":
        from . import bemio_write

        return bemio_write.write_bemio_h5
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _decode(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "SOU":
            return " ".join(_decode(v) for v in value.ravel())
        if value.dtype.kind in "iu":  # MATLAB char arrays stored as character codes
            return "".join(chr(int(c)) for c in value.ravel() if int(c) > 0)
    if value is None or type(value).__name__ == "Empty":
        return ""
    return str(value)


class _H5:
    """Access to one open BEMIO file, raising FileFormatError that names the group/dataset."""

    def __init__(self, f: Any, p: Path):
        self.f = f
        self.p = p

    def has(self, key: str) -> bool:
        return key in self.f

    def dataset(self, key: str, what: str) -> Any:
        import h5py

        if key not in self.f:
            raise FileFormatError(
                f"dataset /{key} is missing ({what}); expected a WEC-Sim BEMIO file with "
                "/simulation_parameters and /bodyN/hydro_coeffs (write it with BEMIO's "
                "writeBEMIOH5)",
                path=self.p,
            )
        d = self.f[key]
        if not isinstance(d, h5py.Dataset):
            raise FileFormatError(f"/{key} is a group, expected a dataset ({what})", path=self.p)
        return d

    def array(self, key: str, what: str) -> np.ndarray:
        d = self.dataset(key, what)
        try:
            a = np.asarray(d[()], dtype=float)
        except OSError as exc:
            # HDF5 2.0 names the failed filter; 1.14 (h5py 3.12) says "... Fletcher32 checksum"
            if d.fletcher32 and any(w in str(exc).lower() for w in ("filter", "checksum")):
                raise checksum_error(self.p, f"dataset /{key}") from exc
            raise FileFormatError(
                f"dataset /{key} cannot be read ({exc}); the file is damaged: copy it again "
                "or re-create it",
                path=self.p,
            ) from exc
        except (TypeError, ValueError) as exc:
            raise FileFormatError(
                f"dataset /{key} holds {d.dtype}, expected numbers ({what})", path=self.p
            ) from exc
        return a

    def finite(self, key: str, what: str) -> np.ndarray:
        a = self.array(key, what)
        if not np.all(np.isfinite(a)):
            bad = np.argwhere(~np.isfinite(a))[0]
            raise FileFormatError(
                f"dataset /{key} has {int((~np.isfinite(a)).sum())} NaN/inf values, first at "
                f"index {tuple(int(i) for i in bad)} ({what}); regenerate the file from the BEM "
                "output",
                path=self.p,
            )
        return a

    def scalar(self, key: str, what: str) -> float:
        a = self.finite(key, what).ravel()
        if a.size != 1:
            raise FileFormatError(
                f"dataset /{key} has {a.size} values, expected one ({what})", path=self.p
            )
        return float(a[0])

    def string(self, key: str) -> str:
        if key not in self.f:
            return ""
        return _decode(self.f[key][()]).strip()

    def attr(self, key: str, name: str) -> str:
        if key not in self.f:
            return ""
        return _decode(self.f[key].attrs.get(name)).strip()


def _body_dofs(h: _H5, key: str, nbody: int, m: int) -> list[str]:
    if nbody == 1 and m == 6:
        return list(RIGID_DOFS)
    base = [RIGID_DOFS[k] if k < 6 else f"Mode{k + 1}" for k in range(m)]
    if nbody == 1:
        return base
    return [f"{key}{BODY_SEPARATOR}{d}" for d in base]


def _frequency_last(a: np.ndarray, key: str, p: Path, what: str) -> np.ndarray:
    """A 3-D array stored with frequency first, ``(nω, X, Y)``, brought to ``[.., .., f]``.

    Both BEMIO writers store ``[i, j, f]`` in h5py's order. An array with frequency first is
    either that order reversed ``[f, j, i]`` (a MATLAB array written without reversing its
    dimensions) or a C-order writer's ``[f, i, j]``. The shape decides when ``X != Y``: the
    rows of a body are at most its columns (all DOFs). When ``X == Y`` both readings have the
    same shape; they are taken only if they give the same numbers (a symmetric matrix), else
    the file is refused: silently picking one would transpose the coupling terms.
    """
    reversed_ = a.transpose(2, 1, 0)  # [f, j, i] -> [i, j, f]
    c_order = a.transpose(1, 2, 0)  # [f, i, j] -> [i, j, f]
    if a.shape[1] != a.shape[2]:
        rows_last = a.shape[2] <= a.shape[1]
        log.info("%s: /%s is stored with frequency first; read as %s", p, key,
                 "[f, j, i]" if rows_last else "[f, i, j]")
        return reversed_ if rows_last else c_order
    if np.array_equal(reversed_, c_order):
        return reversed_
    raise FileFormatError(
        f"dataset /{key} has shape {a.shape}, frequency first, which neither BEMIO writer "
        "produces ([i, j, f] in HDF5 order); with as many rows as columns it is either the "
        "MATLAB order read unreversed, [f, j, i], or a C-order [f, i, j], and the two differ "
        f"here (the {what} is not symmetric), so it is not guessed: re-write the file with "
        "frequency as the last axis (WEC-Sim's writeBEMIOH5, or cummins export --to bemio)",
        path=p,
    )


def _orient(a: np.ndarray, shape: tuple[int, ...], key: str, p: Path, what: str) -> np.ndarray:
    """Accept ``shape`` or its reverse (a MATLAB file read without reversing the dimensions)."""
    if a.shape == shape:
        return a
    if (a.ndim == 3 and len(shape) == 3 and a.shape[0] == shape[2]
            and sorted(a.shape[1:]) == sorted(shape[:2])):
        out = _frequency_last(a, key, p, what.split(",")[0])
        if out.shape == shape:
            return out
    if a.shape == shape[::-1]:
        log.info("%s: /%s is stored with reversed dimensions; transposing", p, key)
        return a.transpose(tuple(range(a.ndim))[::-1])
    raise FileFormatError(
        f"dataset /{key} has shape {a.shape}, expected {shape} ({what})", path=p
    )


def _wamit_length_exponents(rot: np.ndarray, base: int) -> np.ndarray:
    """L^k exponents of WAMIT's non-dimensionalisation: base + (i rotation) + (j rotation)."""
    return base + rot[:, None] + rot[None, :]


def read_bemio(
    path: str | Path,
    *,
    rho: float | None = None,
    g: float | None = None,
    ulen: float | None = None,
) -> xr.Dataset:
    """Read a WEC-Sim BEMIO ``.h5`` file into the cummins data model.

    Parameters
    ----------
    path
        The ``.h5`` file.
    rho, g
        Water density [kg/m^3] and gravity [m/s^2]. The file stores both. A different value is
        an error, except for WAMIT-sourced normalised files, whose stored values are WAMIT's
        non-dimensional ones: there the given ρ, g re-dimensionalise them.
    ulen
        WAMIT length scale ULEN [m] for WAMIT-sourced files (BEMIO takes ULEN = 1, so an L^k
        factor remains when ULEN ≠ 1; ``formats.md`` §4). Ignored for other sources.

    Returns
    -------
    xarray.Dataset
        The validated data model. ``added_mass_inf`` only for WAMIT sources; for others the
        stored value is kept as ``added_mass_inf_estimate``. Excitation in e^{-iωt}.

    Notes
    -----
    - Normalisation undone (unless ``scaled`` is true): A = ρ·all, B = ρ·ω·all,
      C = ρ·g·value, X = ρ·g·(re + i·im).
    - Index meaning. For WAMIT sources [i, j] is WAMIT's (force i, motion j). Nemoh-sourced
      files (both BEMIO writers) store Nemoh's zone (motion) first, so this reader transposes
      them to keep [i, j] = force i due to motion j (it shows only where the data are not
      reciprocal, e.g. ``rm3nemoh.h5`` A15/A51 = 1156.6/1189.6 at ω = 0.01). Other sources
      are taken as stored.
    - Time convention: conjugated from e^{+iωt}, except old Python-BEMIO files from Nemoh
      (``/bemio_information`` present, code NEMOH), which kept Nemoh's e^{-iωt} phases.
    - Headings: the ``units`` attribute of ``wave_dir`` decides, except that the old Python
      writer labels every heading 'rad' while storing the BEM input's degrees for WAMIT and
      Nemoh sources: those are read as degrees.
    """
    p = Path(path)
    if not p.is_file():
        raise FileFormatError("no such file; check the path", path=p)
    with p.open("rb") as fh:
        head = fh.read(8)
    if not head:
        raise FileFormatError("is empty; expected a WEC-Sim BEMIO .h5 file", path=p)
    if head != HDF5_SIGNATURE:
        raise FileFormatError(
            "is not an HDF5 file (no HDF5 signature); expected a WEC-Sim BEMIO .h5 file", path=p
        )
    import h5py

    try:
        f = h5py.File(p, "r")
    except OSError as exc:
        raise FileFormatError(
            f"cannot be opened as HDF5 ({exc}); the file may be truncated", path=p
        ) from exc
    with f:
        try:
            return _read(_H5(f, p), rho, g, ulen)
        except FileFormatError:
            raise
        except (OSError, KeyError, RuntimeError, TypeError, ValueError, IndexError) as exc:
            # h5py errors on damaged data, or a layout this reader does not foresee
            raise FileFormatError(
                f"cannot be read as a WEC-Sim BEMIO file ({type(exc).__name__}: {exc})", path=p
            ) from exc


def _constants(h: _H5, rho: float | None, g: float | None) -> tuple[Any, ...]:
    """(code, python_writer, ω, ρ, g, scaled): what the file says, with ρ and g as given.

    ρ and g may differ from the stored ones only for normalised WAMIT data (re-dimensionalised
    freely); otherwise the data were computed with the stored values and an argument that
    differs is refused.
    """
    p = h.p
    if "simulation_parameters" not in h.f:
        groups = sorted(h.f.keys())
        raise FileFormatError(
            f"group /simulation_parameters is missing (top-level groups: {groups}); expected a "
            "WEC-Sim BEMIO file",
            path=p,
        )
    # early Python BEMIO files keep the code under simulation_parameters/bem_code
    code = (h.string("bem_data/code") or h.string("simulation_parameters/bem_code")).upper()
    python_writer = h.has("bemio_information")
    w = h.finite("simulation_parameters/w", "wave frequencies [rad/s]").ravel()
    if w.size == 0 or np.any(w <= 0):
        raise FileFormatError("dataset /simulation_parameters/w must hold frequencies > 0", path=p)
    stored_const = {}
    for name, given, what in (("rho", rho, "water density [kg/m^3]"), ("g", g, "gravity [m/s^2]")):
        key = f"simulation_parameters/{name}"
        if not h.has(key) and given is not None:
            stored_const[name] = float(given)
        else:
            stored_const[name] = h.scalar(key, f"{what}; or pass {name}=")
    rho_f, g_f = stored_const["rho"], stored_const["g"]
    scaled = False
    if h.has("simulation_parameters/scaled"):
        scaled = bool(h.scalar("simulation_parameters/scaled", "0/False = normalised values"))
    elif h.has("simulation_parameters/dimensional"):  # early Python BEMIO: True = dimensional
        scaled = bool(h.scalar("simulation_parameters/dimensional", "True = dimensional"))
    redimensionalise_freely = code == "WAMIT" and not scaled
    rho_v, g_v = rho_f, g_f
    for name, stored, given in (("rho", rho_f, rho), ("g", g_f, g)):
        if given is None or np.isclose(given, stored, rtol=1e-9, atol=0):
            continue
        if not redimensionalise_freely:
            raise FileFormatError(
                f"/simulation_parameters/{name} = {stored:g} but {name}={given:g} was passed; "
                f"the {code or 'BEM'} data were computed with {stored:g}: drop the argument",
                path=p,
            )
        if name == "rho":
            rho_v = float(given)
        else:
            g_v = float(given)

    return code, python_writer, w, rho_v, g_v, scaled


def _water_depth(h: _H5) -> float:
    """/simulation_parameters/water_depth: a number, 'infinite', or 0 (Nemoh's infinite)."""
    p = h.p
    depth_key = "simulation_parameters/water_depth"
    depth = np.inf
    if h.has(depth_key):
        d = h.dataset(depth_key, "water depth [m] or 'infinite'")
        if d.dtype.kind in "SOU":
            text = _decode(d[()]).strip().lower()
            if text not in ("infinite", "inf"):
                raise FileFormatError(
                    f"dataset /{depth_key} = {text!r}; expected a number or 'infinite'", path=p
                )
        else:
            depth = h.scalar(depth_key, "water depth [m]")
            if depth == 0:
                log.info("%s: water_depth = 0 taken as infinite (Nemoh's convention)", p)
                depth = np.inf
            elif depth < 0:
                raise FileFormatError(f"dataset /{depth_key} = {depth} must be > 0", path=p)

    return depth


def _body_excitation(h: _H5, hc: str, m: int, nw: int) -> np.ndarray:
    """One body's excitation /(ρ g) as [mode, heading, frequency], complex, as BEMIO stores it."""
    p = h.p
    k_re, k_im = f"{hc}/excitation/re", f"{hc}/excitation/im"
    re_ = h.finite(k_re, "excitation real part / (rho g), [i, beta, f]")
    im_ = h.finite(k_im, "excitation imaginary part / (rho g), [i, beta, f]")
    if re_.ndim == 2:  # one heading squeezed
        re_, im_ = re_[:, None, :], im_[:, None, :]
    if re_.ndim != 3:
        raise FileFormatError(
            f"dataset /{k_re} has shape {re_.shape}, expected (m, n_beta, {nw})", path=p
        )
    if re_.shape[2] != nw and re_.shape[0] == nw and im_.shape == re_.shape:
        if re_.shape[1] == re_.shape[2] and re_.shape[1] != 1:
            # [f, beta, i] reversed or [f, i, beta]: both (nω, k, k)
            raise FileFormatError(
                f"dataset /{k_re} has shape {re_.shape}, frequency first, with as many "
                "headings as modes: [f, beta, i] (MATLAB order read unreversed) and "
                "[f, i, beta] cannot be told apart; re-write the file as [mode, "
                "heading, frequency] (BEMIO's order)",
                path=p,
            )
        re_, im_ = re_.transpose(2, 1, 0), im_.transpose(2, 1, 0)
    if re_.shape[0] != m or re_.shape[2] != nw or im_.shape != re_.shape:
        raise FileFormatError(
            f"dataset /{k_re} has shape {re_.shape} (/{k_im}: {im_.shape}), expected "
            f"({m}, n_beta, {nw})",
            path=p,
        )
    return re_ + 1j * im_


def _bodies(h: _H5, code: str, nw: int) -> tuple[Any, ...]:
    """Each /bodyN's rows of A, B, A∞, X and its C block, in body order, with its DOF names."""
    p = h.p
    bodies = sorted(
        ((int(m.group(1)), k) for k in h.f.keys() if (m := _BODY.match(k))), key=lambda t: t[0]
    )
    if not bodies:
        raise FileFormatError(
            f"has no /bodyN groups (top-level groups: {sorted(h.f.keys())}); expected "
            "/body1/hydro_coeffs/...",
            path=p,
        )
    nb = len(bodies)
    rows_A, rows_B, rows_inf, rows_X, blocks_C = [], [], [], [], []
    dofs: list[str] = []
    ntot = None
    names: list[str] = []
    has_inf, has_x, has_c = True, True, True
    for _, key in bodies:
        hc = f"{key}/hydro_coeffs"
        k_am = f"{hc}/added_mass/all"
        a = _body_added_mass(h, k_am, code, nw)
        m, ncol = a.shape[0], a.shape[1]
        if ntot is None:
            ntot = ncol
        elif ncol != ntot:
            raise FileFormatError(
                f"dataset /{k_am} has {ncol} columns, other bodies {ntot}", path=p
            )
        k_rd = f"{hc}/radiation_damping/all"
        b = _orient(
            h.finite(k_rd, "radiation damping / (rho w), [i, j, f]"), (m, ncol, nw), k_rd, p,
            "radiation damping, like added_mass/all",
        )
        rows_A.append(a)
        rows_B.append(b)
        k_inf = f"{hc}/added_mass/inf_freq"
        if has_inf and h.has(k_inf):
            a_inf = h.finite(k_inf, "A-infinity / rho")
            rows_inf.append(_orient(a_inf, (m, ncol), k_inf, p, "A-infinity"))
        else:
            has_inf = False
        k_re, k_im = f"{hc}/excitation/re", f"{hc}/excitation/im"
        if has_x and h.has(k_re) and h.has(k_im):
            rows_X.append(_body_excitation(h, hc, m, nw))
        else:
            has_x = False
        k_c = f"{hc}/linear_restoring_stiffness"
        if has_c and h.has(k_c):
            c_b = h.finite(k_c, "hydrostatic stiffness / (rho g)")
            blocks_C.append(_orient(c_b, (m, m), k_c, p, "stiffness of this body"))
        else:
            has_c = False
        dofs += _body_dofs(h, key, nb, m)
        names.append(h.string(f"{key}/properties/name"))
    assert ntot is not None
    n = len(dofs)
    if n != ntot:
        raise FileFormatError(
            f"the bodies have {n} rows in all but added_mass/all has {ntot} columns; the file "
            "is incomplete (a body group is missing?)",
            path=p,
        )
    return (rows_A, rows_B, rows_inf if has_inf else None, rows_X if has_x else None,
            blocks_C if has_c else None, dofs, names)


def _body_added_mass(h: _H5, k_am: str, code: str, nw: int) -> np.ndarray:
    """A body's rows of added mass / rho, (m, N, n_omega), checked (and turned frequency-last
    when written frequency-first)."""
    p = h.p
    if code == "CAPYTAINE" and not h.has(k_am):
        # Capytaine's own save_as_bemio_hdf5 writes the excitation forces only.
        raise FileFormatError(
            f"dataset /{k_am} is missing: this file (bem_data/code = Capytaine) holds no "
            "radiation data, as written by Capytaine's save_as_bemio_hdf5; read the "
            "Capytaine NetCDF file instead (cummins.read_capytaine)",
            path=p,
        )
    a = h.finite(k_am, "added mass / rho, [i, j, f]")
    if a.ndim != 3:
        raise FileFormatError(
            f"dataset /{k_am} has shape {a.shape}, expected (m, N, {nw})", path=p
        )
    if a.shape[2] != nw and a.shape[0] == nw:
        a = _frequency_last(a, k_am, p, "added mass")
    if a.shape[2] != nw:
        raise FileFormatError(
            f"dataset /{k_am} has shape {a.shape}: its last axis should match the {nw} "
            "frequencies of /simulation_parameters/w",
            path=p,
        )
    return a


def _excitation(h: _H5, rows_X: list[np.ndarray], rot: np.ndarray, rho_g: float | None,
                L: float, conj: bool, *, degrees_always: bool) -> tuple[np.ndarray, np.ndarray]:
    """X (nω, nβ, n) in SI and e^{-iωt}, and the headings [rad], from the bodies' rows.

    ``rho_g`` re-dimensionalises normalised data (None: stored in SI); ``degrees_always`` is
    for the old Python writer, which labels the BEM input's degrees 'rad'.
    """
    p = h.p
    Xs = np.concatenate(rows_X, axis=0)  # (n, nbeta, nw)
    X = Xs.transpose(2, 1, 0)  # (nw, nbeta, n)
    if rho_g is not None:
        X = rho_g * X * (L ** (2 + rot))[None, None, :]
    if conj:
        X = np.conj(X)
    k_dir = "simulation_parameters/wave_dir"
    beta_raw = h.finite(k_dir, "wave headings").ravel()
    if beta_raw.size != X.shape[1]:
        raise FileFormatError(
            f"dataset /{k_dir} has {beta_raw.size} headings but the excitation has "
            f"{X.shape[1]}",
            path=p,
        )
    units = h.attr(k_dir, "units").lower()
    degrees = units.startswith("deg") or not units
    if degrees_always:
        degrees = True
    beta = np.deg2rad(beta_raw) if degrees else beta_raw
    return X, beta


def _read(h: _H5, rho: float | None, g: float | None, ulen: float | None) -> xr.Dataset:
    p = h.p
    code, python_writer, w, rho_v, g_v, scaled = _constants(h, rho, g)
    nw = w.size
    depth = _water_depth(h)
    rows_A, rows_B, rows_inf, rows_X, blocks_C, dofs, names = _bodies(h, code, nw)
    n = len(dofs)
    has_c = blocks_C is not None
    A = np.concatenate(rows_A, axis=0)  # (n, n, nw) [i, j, f]
    B = np.concatenate(rows_B, axis=0)
    Ainf = np.concatenate(rows_inf, axis=0) if rows_inf is not None else None
    transposed = code == "NEMOH"
    if transposed:
        # Nemoh-sourced: stored [motion, force]; make it [force, motion].
        A, B = A.transpose(1, 0, 2), B.transpose(1, 0, 2)
        if Ainf is not None:
            Ainf = Ainf.T
    A = np.moveaxis(A, 2, 0)
    B = np.moveaxis(B, 2, 0)
    rot = np.array([is_rotation(d) for d in dofs], dtype=int)
    L = 1.0 if (ulen is None or code != "WAMIT") else float(ulen)  # only for normalised data
    if not scaled:
        if not np.isfinite(L) or L <= 0:
            raise FileFormatError(f"ulen = {ulen} must be a positive length [m]", path=p)
        kA = _wamit_length_exponents(rot, 3)
        A = rho_v * A * L**kA
        B = rho_v * w[:, None, None] * B * L**kA
        if Ainf is not None:
            Ainf = rho_v * Ainf * L**kA
    C = None
    if has_c:
        C = np.zeros((n, n))
        k = 0
        for blk in blocks_C or ():
            C[k : k + blk.shape[0], k : k + blk.shape[0]] = blk
            k += blk.shape[0]
        if not scaled:
            C = rho_v * g_v * C * L ** _wamit_length_exponents(rot, 2)
    conj = not (python_writer and code == "NEMOH")
    X = beta = None
    if rows_X is not None:
        X, beta = _excitation(h, rows_X, rot, rho_v * g_v if not scaled else None, L, conj,
                              degrees_always=python_writer and code in ("NEMOH", "WAMIT"))

    attrs: dict[str, Any] = {
        "bem_code": code,
        "bemio_writer": "python" if python_writer else "matlab",
        "bemio_scaled": int(scaled),
        "body_names": "; ".join(names),
        "excitation_convention_source": (
            "exp(+i omega t), conjugated" if conj else "exp(-i omega t) (Nemoh), kept"
        ),
        "index_order_source": "[motion, force], transposed" if transposed else "[force, motion]",
    }
    with data_error_names_file(p):
        ds = build_hydro(
            w, A, B, dofs,
            added_mass_inf=Ainf if code == "WAMIT" else None,
            excitation_force=X,
            wave_direction=beta,
            hydrostatic_stiffness=C,
            rho=rho_v, g=g_v, water_depth=depth,
            source_format="bemio", source_file=str(p),
            attrs=attrs,
        )
    refuse_unphysical(ds, p)
    if Ainf is not None and code != "WAMIT":
        ds["added_mass_inf_estimate"] = (
            (DIM_INFLUENCED, DIM_RADIATING),
            Ainf,
            {
                "units": ds["added_mass"].attrs.get("units", ""),
                "long_name": f"BEMIO's estimate of A-infinity for a {code or 'non-WAMIT'} source "
                "(not a BEM solution)",
                "description": (
                    "BEMIO replaces inf_freq for non-WAMIT codes by A at the highest frequency "
                    "or Ogilvie's average over the band; not used as added_mass_inf"
                ),
            },
        )
    return ds
