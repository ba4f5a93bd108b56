"""Reader of Capytaine NetCDF files (``capytaine.export_dataset`` / ``to_netcdf``).

Layout facts (``formats.md`` §3, checked on the files in ``tests/data/capytaine``):

- complex variables are stored with a dimension ``complex`` = ``re, im`` (Capytaine's
  ``separate_complex_values``); files written by other tools may hold native complex values
  (NetCDF-4 compound type ``{r, i}``);
- the frequency dimension is whatever the user gave the solver: ``omega``, ``period``,
  ``freq``, ``wavenumber`` or ``wavelength``, with the others usually attached as coordinates;
- ω = 0 (period = inf) and ω = ∞ (period = 0) are ordinary entries; the diffraction and
  excitation forces are NaN there;
- ``rho``, ``g``, ``water_depth`` (inf = deep) are scalar coordinates; a length-1 dimension
  may have been squeezed to a scalar coordinate;
- wave directions are in radians, the time convention is x(t) = Re(X e^{-iωt}) (kept as is).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..conventions import DIM_DIRECTION, DIM_INFLUENCED, DIM_RADIATING
from ..errors import FileFormatError
from ..hydro import build_hydro
from ._files import HDF5_SIGNATURE, data_error_names_file, refuse_unphysical

__all__ = ["read_capytaine", "FREQUENCY_DIMS"]

log = logging.getLogger(__name__)

#: Names Capytaine may give the frequency dimension.
FREQUENCY_DIMS = ("omega", "period", "freq", "wavenumber", "wavelength")
_COMPLEX = "complex"


def _open(p: Path) -> xr.Dataset:
    if not p.is_file():
        raise FileFormatError("no such file; check the path", path=p)
    if p.stat().st_size == 0:
        raise FileFormatError("is empty; expected a Capytaine NetCDF file", path=p)
    with p.open("rb") as fh:
        head = fh.read(8)
    if not (head.startswith(b"CDF") or head.startswith(HDF5_SIGNATURE)):
        raise FileFormatError(
            "is not a NetCDF file (no NetCDF-3 or NetCDF-4/HDF5 signature); expected a Capytaine "
            "dataset saved with capytaine.export_dataset or xarray.Dataset.to_netcdf",
            path=p,
        )
    # Native complex (NetCDF-4 compound {r, i}) variables arrive as structured arrays and are
    # merged in _merge_complex. netCDF4's auto_complex=True is not used: with the bundled
    # netCDF-C/HDF5 2.2 it leaves the file half-open, and a later open of the same file can
    # crash the interpreter (seen as a segfault in H5F_addr_decode).
    try:
        with xr.open_dataset(p, decode_times=False, decode_timedelta=False) as f:
            return f.load()
    except Exception as exc:  # the backends raise OSError, ValueError, TypeError, ...
        raise FileFormatError(
            f"is not a readable NetCDF file ({type(exc).__name__}: {exc}); expected a Capytaine "
            "dataset saved with capytaine.export_dataset or xarray.Dataset.to_netcdf",
            path=p,
        ) from exc


def _as_str(values: Any) -> list[str]:
    out = []
    for v in np.atleast_1d(np.asarray(values)).ravel():
        out.append(v.decode("utf-8", "replace") if isinstance(v, bytes) else str(v))
    return out


def _merge_complex(da: xr.DataArray, name: str, p: Path) -> xr.DataArray:
    """A complex DataArray from Capytaine's split ``complex`` dimension or a compound dtype."""
    if _COMPLEX in da.dims:
        n = da.sizes[_COMPLEX]
        if n != 2:
            raise FileFormatError(
                f"variable {name!r}: dimension 'complex' has length {n}, expected 2 (re, im)",
                path=p,
            )
        if _COMPLEX in da.coords:
            labels = _as_str(da[_COMPLEX].values)
            if sorted(labels) != ["im", "re"]:
                raise FileFormatError(
                    f"variable {name!r}: coordinate 'complex' = {labels}, expected ['re', 'im']",
                    path=p,
                )
            i_re, i_im = labels.index("re"), labels.index("im")
        else:
            log.info("%s: %s has no 'complex' labels; taking index 0 = re, 1 = im", p, name)
            i_re, i_im = 0, 1
        d = da.drop_vars(_COMPLEX, errors="ignore")
        re = d.isel({_COMPLEX: i_re})
        im = d.isel({_COMPLEX: i_im})
        return re + 1j * im
    if da.dtype.names is not None:
        names = da.dtype.names
        for a, b in (("r", "i"), ("re", "im"), ("real", "imag")):
            if a in names and b in names:
                vals = da.values[a] + 1j * da.values[b]
                return da.copy(data=vals)
        raise FileFormatError(
            f"variable {name!r} has a compound type with fields {names}; expected (r, i)",
            path=p,
        )
    return da


def _frequency_dim(ds: xr.Dataset, p: Path) -> str:
    da = ds["added_mass"]
    found = [d for d in FREQUENCY_DIMS if d in da.dims]
    if len(found) == 1:
        return found[0]
    if len(found) > 1:
        raise FileFormatError(
            f"variable 'added_mass' has several frequency dimensions {found}; expected one of "
            f"{list(FREQUENCY_DIMS)}",
            path=p,
        )
    # A single frequency squeezed to a scalar coordinate.
    for d in FREQUENCY_DIMS:
        if d in ds.coords and ds[d].ndim == 0:
            return d
    raise FileFormatError(
        f"variable 'added_mass' has dims {da.dims} and no frequency dimension; expected one of "
        f"{list(FREQUENCY_DIMS)}",
        path=p,
    )


def _scalar(ds: xr.Dataset, name: str, given: float | None, p: Path) -> float | None:
    """A scalar coordinate of the file, reconciled with the argument of the same name."""
    value = None
    if name in ds.variables:
        try:
            v = np.asarray(ds[name].values, dtype=float)
        except (TypeError, ValueError) as exc:
            raise FileFormatError(
                f"{name!r} = {ds[name].values!r} is not a number", path=p
            ) from exc
        if v.size != 1:
            raise FileFormatError(
                f"{name!r} has {v.size} values {v.ravel()[:4]}; this file is a sweep over "
                f"{name}: select one value with xarray (ds.sel({name}=...)) and save it first",
                path=p,
            )
        value = float(v.ravel()[0])
    if given is not None:
        if value is not None and not np.isclose(value, given, rtol=1e-9, atol=0):
            raise FileFormatError(
                f"the file says {name} = {value:g} but {name}={given:g} was passed; the data "
                f"were computed for {name} = {value:g}: drop the argument",
                path=p,
            )
        value = float(given)
    return value


def _omega_from(ds: xr.Dataset, fdim: str, g: float | None, depth: float, p: Path) -> np.ndarray:
    if "omega" in ds.coords and ("omega" == fdim or ds["omega"].dims == ds[fdim].dims):
        w = np.atleast_1d(np.asarray(ds["omega"].values, dtype=float))
        return w
    x = np.atleast_1d(np.asarray(ds[fdim].values, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        if fdim == "period":
            w = np.where(x == 0, np.inf, 2 * np.pi / x)
        elif fdim == "freq":
            w = 2 * np.pi * x
        else:
            if g is None:
                raise FileFormatError(
                    f"the frequency axis is {fdim!r} and the file has no 'g'; pass g= to "
                    "convert it to omega",
                    path=p,
                )
            k = x if fdim == "wavenumber" else np.where(x == 0, np.inf, 2 * np.pi / x)
            # Dispersion relation ω² = g k tanh(k h) (deep water: tanh = 1).
            th = np.ones_like(k) if np.isinf(depth) else np.tanh(k * depth)
            w = np.where(np.isinf(k), np.inf, np.sqrt(g * k * th))
    return w


def _prepare(
    da: xr.DataArray, name: str, fdim: str, core: tuple[str, ...], p: Path
) -> xr.DataArray:
    """Squeeze length-1 extra dims, restore squeezed core dims, order as ``core``."""
    for d in da.dims:
        if d not in core:
            if da.sizes[d] == 1:
                da = da.isel({d: 0}, drop=True)
            else:
                raise FileFormatError(
                    f"variable {name!r} has an extra dimension {d!r} of length {da.sizes[d]} "
                    f"(dims {da.dims}); cummins reads one case: select one {d} with xarray and "
                    "save that",
                    path=p,
                )
    for d in core:
        if d not in da.dims:
            if d in da.coords and da[d].ndim == 0:
                da = da.expand_dims(d)
            else:
                raise FileFormatError(
                    f"variable {name!r} has dims {da.dims}; expected {core}", path=p
                )
    return da.transpose(*core)


def _check_finite(arr: np.ndarray, name: str, w: np.ndarray, dofs: list[str], p: Path) -> None:
    """NaN/inf at finite, positive frequencies is an error (ω = 0 and ∞ are dropped later)."""
    regular = np.isfinite(w) & (w > 0)
    bad = ~np.isfinite(arr) & regular.reshape((-1,) + (1,) * (arr.ndim - 1))
    if bad.any():
        idx = np.argwhere(bad)[0]
        where = f"omega = {w[idx[0]]:.6g} rad/s"
        if arr.ndim == 3 and name != "excitation_force":
            where += f", ({dofs[idx[1]]}, {dofs[idx[2]]})"
        elif arr.ndim == 3:
            where += f", DOF {dofs[idx[2]]}"
        raise FileFormatError(
            f"variable {name!r} has {int(bad.sum())} NaN/inf values at finite frequencies, first "
            f"at {where}; re-run that case or drop that frequency from the file",
            path=p,
        )


def read_capytaine(
    path: str | Path,
    *,
    rho: float | None = None,
    g: float | None = None,
    ulen: float | None = None,
) -> xr.Dataset:
    """Read a Capytaine NetCDF file into the cummins data model.

    Parameters
    ----------
    path
        A NetCDF file written by Capytaine (``export_dataset``) or by xarray from a Capytaine
        dataset.
    rho, g
        Water density [kg/m^3] and gravity [m/s^2], used only if the file has none (older
        layouts); if the file has them, a different value is an error.
    ulen
        Not used (Capytaine data are SI); accepted for a uniform reader signature.

    Returns
    -------
    xarray.Dataset
        The validated data model: the ω = 0 and ω = ∞ entries become ``added_mass_zero`` and
        ``added_mass_inf`` (exact BEM solutions), the excitation keeps Capytaine's e^{-iωt}
        convention, ``wave_direction`` is in radians.

    Notes
    -----
    A frequency axis other than ``omega`` is converted with the ``omega`` coordinate when the
    file has it, otherwise from its definition (period T: ω = 2π/T; frequency f: ω = 2πf;
    wavenumber k: ω² = g k tanh(k h); wavelength λ: k = 2π/λ).
    """
    p = Path(path)
    try:
        return _read(p, rho, g)
    except FileFormatError:
        raise
    except (KeyError, IndexError, TypeError, ValueError) as exc:
        # a layout this reader does not foresee: still name the file, never a bare traceback
        raise FileFormatError(
            f"has an unexpected layout for a Capytaine dataset ({type(exc).__name__}: {exc}); "
            "expected the variables of capytaine.assemble_dataset",
            path=p,
        ) from exc


def _constants(ds: xr.Dataset, rho: float | None, g: float | None,
               p: Path) -> tuple[float, float, float]:
    """(ρ, g, depth) from the file or the arguments; depth inf when the file has none."""
    rho_v = _scalar(ds, "rho", rho, p)
    g_v = _scalar(ds, "g", g, p)
    depth = _scalar(ds, "water_depth", None, p)
    if depth is None:
        log.info("%s: no water_depth in the file; taking deep water", p)
        depth = np.inf
    if depth <= 0 or np.isnan(depth):
        raise FileFormatError(f"water_depth = {depth} must be > 0 (inf = deep)", path=p)
    for name, val in (("rho", rho_v), ("g", g_v)):
        if val is None:
            raise FileFormatError(
                f"the file has no {name!r} (older layout); pass {name}= to read it", path=p
            )
    assert rho_v is not None and g_v is not None  # for the type checker; checked just above
    return rho_v, g_v, depth


def _excitation(ds: xr.Dataset, fdim: str, dofs: list[str], w: np.ndarray,
                p: Path) -> tuple[np.ndarray | None, np.ndarray | None]:
    """X [ω, heading, DOF] and headings [rad]: excitation_force, else diffraction + FK."""
    X = beta = None
    xname = None
    if "excitation_force" in ds.variables:
        xname = "excitation_force"
        Xda = _merge_complex(ds["excitation_force"], xname, p)
    elif "diffraction_force" in ds.variables and "Froude_Krylov_force" in ds.variables:
        xname = "diffraction_force + Froude_Krylov_force"
        Xda = _merge_complex(ds["diffraction_force"], "diffraction_force", p) + _merge_complex(
            ds["Froude_Krylov_force"], "Froude_Krylov_force", p
        )
    if xname is not None:
        Xda = _prepare(Xda, xname, fdim, (fdim, DIM_DIRECTION, DIM_INFLUENCED), p)
        xdofs = _as_str(Xda[DIM_INFLUENCED].values)
        if sorted(xdofs) != sorted(dofs):
            raise FileFormatError(
                f"{xname} has DOFs {xdofs}, the radiation variables {dofs}", path=p
            )
        X = np.asarray(Xda.values).astype(complex)[:, :, [xdofs.index(d) for d in dofs]]
        _check_finite(X, "excitation_force", w, dofs, p)
        beta = np.atleast_1d(np.asarray(Xda[DIM_DIRECTION].values, dtype=float))
        units = str(Xda[DIM_DIRECTION].attrs.get("units", "rad")).lower()
        if units.startswith("deg"):
            beta = np.deg2rad(beta)
    return X, beta


def _matrices(ds: xr.Dataset, fdim: str, dofs: list[str], p: Path) -> dict[str, np.ndarray]:
    """hydrostatic_stiffness and inertia_matrix when the file has them, in ``dofs`` order."""
    mats: dict[str, np.ndarray] = {}
    for name in ("hydrostatic_stiffness", "inertia_matrix"):
        if name not in ds.variables:
            continue
        da = _prepare(ds[name], name, fdim, (DIM_INFLUENCED, DIM_RADIATING), p)
        infl = _as_str(da[DIM_INFLUENCED].values)
        if sorted(infl) != sorted(dofs):
            raise FileFormatError(f"{name} has DOFs other than {dofs}", path=p)
        da = da.assign_coords(
            {DIM_INFLUENCED: infl, DIM_RADIATING: _as_str(da[DIM_RADIATING].values)}
        ).sel({DIM_INFLUENCED: dofs, DIM_RADIATING: dofs})
        m = np.asarray(da.values, dtype=float)
        if not np.all(np.isfinite(m)):
            raise FileFormatError(f"variable {name!r} has NaN/inf values", path=p)
        mats[name] = m
    return mats


def _read(p: Path, rho: float | None, g: float | None) -> xr.Dataset:
    ds = _open(p)
    if "cummins_hydro_version" in ds.attrs:
        from .netcdf import read_cummins_hydro

        return read_cummins_hydro(p)
    for name in ("added_mass", "radiation_damping"):
        if name not in ds.variables:
            raise FileFormatError(
                f"variable {name!r} is missing (variables: {sorted(map(str, ds.data_vars))}); "
                "expected a Capytaine dataset with added_mass and radiation_damping "
                "(omega, influenced_dof, radiating_dof)",
                path=p,
            )
    fdim = _frequency_dim(ds, p)
    rho_v, g_v, depth = _constants(ds, rho, g, p)

    core3 = (fdim, DIM_INFLUENCED, DIM_RADIATING)
    A_da = _prepare(_merge_complex(ds["added_mass"], "added_mass", p), "added_mass", fdim, core3, p)
    B_da = _prepare(
        _merge_complex(ds["radiation_damping"], "radiation_damping", p),
        "radiation_damping", fdim, core3, p,
    )
    dofs = _as_str(A_da[DIM_INFLUENCED].values)
    rad = _as_str(A_da[DIM_RADIATING].values)
    if sorted(dofs) != sorted(rad) or len(set(dofs)) != len(dofs):
        raise FileFormatError(
            f"influenced_dof {dofs} and radiating_dof {rad} are not the same set of unique DOFs",
            path=p,
        )
    order = [rad.index(d) for d in dofs]
    w = _omega_from(ds, fdim, g_v, depth, p)
    if w.size != A_da.sizes[fdim]:
        raise FileFormatError(
            f"omega has {w.size} values but added_mass has {A_da.sizes[fdim]} along {fdim!r}",
            path=p,
        )
    if np.isnan(w).any() or (w < 0).any():
        raise FileFormatError(f"frequency axis {fdim!r} has NaN or negative values", path=p)

    def matrix_stack(da: xr.DataArray, name: str) -> np.ndarray:
        vals = np.asarray(da.values)
        if np.iscomplexobj(vals):
            if np.any(vals.imag != 0):
                raise FileFormatError(f"variable {name!r} is complex; expected real values", path=p)
            vals = vals.real
        vals = vals.astype(float)[:, :, order]
        _check_finite(vals, name, w, dofs, p)
        return vals

    A = matrix_stack(A_da, "added_mass")
    B = matrix_stack(B_da, "radiation_damping")

    X, beta = _excitation(ds, fdim, dofs, w, p)

    mats = _matrices(ds, fdim, dofs, p)

    attrs: dict[str, Any] = {}
    for k, v in ds.attrs.items():
        key = str(k) if str(k).startswith("capytaine") else f"capytaine_{k}"
        attrs[key] = v
    with data_error_names_file(p):
        ds_out = build_hydro(
            w, A, B, dofs,
            excitation_force=X,
            wave_direction=beta,
            hydrostatic_stiffness=mats.get("hydrostatic_stiffness"),
            inertia_matrix=mats.get("inertia_matrix"),
            rho=rho_v, g=g_v, water_depth=depth,
            source_format="capytaine", source_file=str(p),
            attrs=attrs,
        )
    return refuse_unphysical(ds_out, p)
