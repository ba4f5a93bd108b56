"""cummins' own hydrodynamic NetCDF file: an exact round trip of the data model.

The file is a NetCDF-4 file that any NetCDF tool can open. It holds the dataset of
:mod:`cummins.hydro` unchanged, with three encodings that NetCDF needs:

- complex variables (``excitation_force``) get a leading dimension ``complex`` = ``re, im``,
  as in Capytaine's files, so the floats are stored bit for bit;
- boolean variables (``coupling_nonzero``) are stored as ``int8`` with xarray's
  ``dtype = "bool"`` marker;
- attributes NetCDF cannot hold (booleans, ``None``, dicts, lists of strings) are stored as
  JSON text in an attribute ``cummins_json_attrs`` of the same variable (or of the file).

The global attribute ``cummins_hydro_version`` marks the file; :func:`cummins.read_hydro`
sniffs on it. It is removed again on reading, so that ``read_cummins_hydro(write(ds))`` is
identical to ``ds`` (``xarray.testing.assert_identical``).
"""

from __future__ import annotations

import json
import numbers
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..errors import FileFormatError, HydroDataError
from ..hydro import validate_hydro
from ._files import atomic_output, unreadable_hdf5

__all__ = ["write_cummins_hydro", "read_cummins_hydro", "HYDRO_FILE_VERSION"]

#: Version of the file layout written here. A reader accepts files up to this version.
HYDRO_FILE_VERSION = 1

_MARKER = "cummins_hydro_version"
_COMPLEX_VARS = "cummins_complex_variables"
_JSON_ATTRS = "cummins_json_attrs"
_COMPLEX_DIM = "complex"


def _native_attr(value: Any) -> bool:
    """True if NetCDF-4 stores ``value`` as an attribute and gives it back unchanged."""
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, str):
        return True
    if isinstance(value, (numbers.Integral, numbers.Real, np.integer, np.floating)):
        return not isinstance(value, (complex, np.complexfloating))
    if isinstance(value, np.ndarray):
        return value.ndim == 1 and value.size > 0 and value.dtype.kind in "iuf"
    return False


def _to_json(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.generic,)):
        return value.item()
    raise TypeError(f"cannot encode {type(value).__name__}")


def _encode_attrs(attrs: dict[str, Any], where: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    extra: dict[str, Any] = {}
    for key, value in attrs.items():
        if key in (_JSON_ATTRS, _MARKER, _COMPLEX_VARS):
            raise HydroDataError(f"{where}: attribute name {key!r} is reserved by the cummins file")
        if _native_attr(value):
            out[key] = value
        else:
            extra[key] = value
    if extra:
        try:
            out[_JSON_ATTRS] = json.dumps(extra, default=_to_json)
        except (TypeError, ValueError) as exc:
            raise HydroDataError(
                f"{where}: attributes {sorted(extra)} cannot be stored in a NetCDF file ({exc}); "
                "use numbers, strings, 1-D numeric arrays, or JSON-serialisable values"
            ) from exc
    return out


def _decode_attrs(attrs: dict[str, Any], path: Path, where: str) -> dict[str, Any]:
    out = dict(attrs)
    text = out.pop(_JSON_ATTRS, None)
    if text is not None:
        try:
            out.update(json.loads(text))
        except (TypeError, ValueError) as exc:
            raise FileFormatError(
                f"{where}: attribute {_JSON_ATTRS!r} is not valid JSON ({exc}); the file was "
                "altered after cummins wrote it: write it again with cummins.write_hydro",
                path=path,
            ) from exc
    return out


def write_cummins_hydro(ds: xr.Dataset, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write a hydrodynamic dataset to cummins' own NetCDF file, exactly.

    Parameters
    ----------
    ds
        A dataset of the cummins data model (as returned by :func:`cummins.build_hydro` or any
        reader).
    path
        Output file (conventionally ``.nc``). Its folder must exist.
    overwrite
        Replace an existing file. Without it an existing file is an error.

    Returns
    -------
    pathlib.Path
        ``path``.

    Notes
    -----
    The file is written to a temporary name beside ``path`` and moved into place only when
    complete, so a failure leaves no partial file.
    """
    if not isinstance(ds, xr.Dataset):
        raise HydroDataError(f"expected an xarray.Dataset, got {type(ds).__name__}")
    for name in ("added_mass", "radiation_damping"):
        if name not in ds:
            raise HydroDataError(
                f"the dataset has no {name!r}: it is not hydrodynamic data of the cummins data "
                "model (build it with cummins.build_hydro or a reader)"
            )
    if _COMPLEX_DIM in ds.dims:
        raise HydroDataError(
            f"the dataset already has a dimension {_COMPLEX_DIM!r}; merge it into complex "
            "values before writing"
        )
    out = xr.Dataset(coords={})
    complex_vars: list[str] = []
    encoding: dict[str, dict[str, Any]] = {}
    for raw_name, var in ds.variables.items():
        name = str(raw_name)
        attrs = _encode_attrs(dict(var.attrs), f"variable {name!r}")
        data = var.values
        dims = var.dims
        if np.iscomplexobj(data):
            complex_vars.append(name)
            data = np.stack([data.real, data.imag])
            dims = (_COMPLEX_DIM, *dims)
        elif data.dtype.kind == "U" or data.dtype.kind == "O":
            data = data.astype(str)
        v = xr.Variable(dims, data, attrs)
        if name in ds.coords:
            out = out.assign_coords({name: v})
        else:
            out[name] = v
        if data.dtype.kind == "f":
            # No fill value: every float is stored and read back as it is (no NaN masking).
            encoding[name] = {"_FillValue": None}
        if data.ndim and data.dtype.kind in "biuf":
            # HDF5's fletcher32 checksum: a reader sees a flipped bit instead of taking it.
            encoding.setdefault(name, {})["fletcher32"] = True
    if complex_vars:
        out = out.assign_coords({_COMPLEX_DIM: ["re", "im"]})
    gattrs = _encode_attrs(dict(ds.attrs), "dataset")
    gattrs[_MARKER] = HYDRO_FILE_VERSION
    gattrs[_COMPLEX_VARS] = json.dumps(complex_vars)
    out.attrs = gattrs
    target = Path(path)
    with atomic_output(target, overwrite=overwrite, suffix=".nc") as tmp:
        out.to_netcdf(tmp, mode="w", format="NETCDF4", engine="netcdf4", encoding=encoding)
    return target


def _check_layout(raw: xr.Dataset, p: Path) -> None:
    """FileFormatError unless ``raw`` is a cummins hydro file of a version this cummins reads,
    with added_mass and radiation_damping."""
    if _MARKER not in raw.attrs:
        raise FileFormatError(
            f"has no global attribute {_MARKER!r}, so it is not a cummins hydro file; read a "
            "Capytaine file with cummins.read_capytaine, or let cummins.read_hydro sniff it",
            path=p,
        )
    try:
        version = int(raw.attrs[_MARKER])
    except (TypeError, ValueError) as exc:
        raise FileFormatError(
            f"global attribute {_MARKER!r} = {raw.attrs[_MARKER]!r} is not an integer", path=p
        ) from exc
    if version > HYDRO_FILE_VERSION or version < 1:
        raise FileFormatError(
            f"{_MARKER} = {version}, but this cummins reads versions 1..{HYDRO_FILE_VERSION}; "
            "upgrade cummins",
            path=p,
        )
    for name in ("added_mass", "radiation_damping"):
        if name not in raw.variables:
            raise FileFormatError(
                f"variable {name!r} is missing; a cummins hydro file holds added_mass and "
                "radiation_damping (omega, influenced_dof, radiating_dof): write it again with "
                "cummins.write_hydro",
                path=p,
            )


def read_cummins_hydro(path: str | Path, **ignored: Any) -> xr.Dataset:
    """Read a file written by :func:`write_cummins_hydro`.

    Parameters
    ----------
    path
        The file.
    **ignored
        ``rho``, ``g``, ``ulen`` as passed by :func:`cummins.read_hydro`; the file stores
        everything, so they are not used.

    Returns
    -------
    xarray.Dataset
        The dataset as it was written (identical, including ``coupling_nonzero`` and all
        attributes). Its structure is checked again (:func:`cummins.validate_hydro`); its
        data-quality warnings are not repeated (they were given when the data were first read;
        :func:`cummins.check_hydro` lists them).
    """
    p = Path(path)
    if not p.is_file():
        raise FileFormatError("no such file; check the path", path=p)
    try:
        with xr.open_dataset(
            p, engine="netcdf4", mask_and_scale=False, decode_times=False, decode_timedelta=False
        ) as f:
            raw = f.load()
    except Exception as exc:  # netCDF4 raises OSError, RuntimeError, ... for corrupt files
        raise unreadable_hdf5(
            p, f"is not a readable NetCDF-4 file ({type(exc).__name__}: {exc}); write it with "
            "cummins.write_hydro",
        ) from exc
    _check_layout(raw, p)
    try:
        complex_vars = json.loads(raw.attrs.get(_COMPLEX_VARS, "[]"))
    except (TypeError, ValueError) as exc:
        raise FileFormatError(
            f"global attribute {_COMPLEX_VARS!r} is not valid JSON", path=p
        ) from exc

    data_vars: dict[str, xr.Variable] = {}
    coords: dict[str, xr.Variable] = {}
    for raw_name, var in raw.variables.items():
        name = str(raw_name)
        if name == _COMPLEX_DIM:
            continue
        attrs = _decode_attrs(dict(var.attrs), p, f"variable {name!r}")
        data = var.values
        dims = var.dims
        if name in complex_vars:
            if not dims or dims[0] != _COMPLEX_DIM or data.shape[0] != 2:
                raise FileFormatError(
                    f"variable {name!r} should have a leading dimension {_COMPLEX_DIM!r} of "
                    f"length 2 (re, im), got dims {dims}",
                    path=p,
                )
            # Assign the parts: re + 1j * im would turn an imaginary -0.0 into +0.0.
            merged = np.empty(data.shape[1:], dtype=np.result_type(data.dtype, np.complex64))
            merged.real, merged.imag = data[0], data[1]
            data = merged
            dims = dims[1:]
        elif data.dtype.kind == "O":
            data = data.astype(str)
        v = xr.Variable(dims, data, attrs)
        if name in raw.coords:
            coords[name] = v
        else:
            data_vars[name] = v
    gattrs = _decode_attrs(dict(raw.attrs), p, "global attributes")
    gattrs.pop(_MARKER, None)
    gattrs.pop(_COMPLEX_VARS, None)
    ds = xr.Dataset(data_vars, coords=coords, attrs=gattrs)
    # Keep the variable order of the file (the order of build_hydro).
    order = [str(n) for n in raw.data_vars]
    ds = ds[[n for n in order if n in ds.data_vars]]
    ds.attrs = gattrs
    try:
        validate_hydro(ds.copy(deep=False), warn=False)
    except HydroDataError as exc:
        raise FileFormatError(f"holds inconsistent hydrodynamic data: {exc}", path=p) from exc
    return ds
