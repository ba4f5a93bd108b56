"""Readers and writers, one module per external format, and :func:`read_hydro` that sniffs.

Every reader returns the validated data model of :mod:`cummins.hydro`.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

import xarray as xr

from ..errors import FileFormatError
from ._files import HDF5_SIGNATURE

__all__ = ["read_hydro", "write_hydro", "sniff_format", "FORMATS"]

#: format name -> (module, reader function)
FORMATS: dict[str, tuple[str, str]] = {
    "wamit": ("wamit", "read_wamit"),
    "capytaine": ("capytaine", "read_capytaine"),
    "mss": ("mss", "read_mss"),
    "nemoh": ("nemoh", "read_nemoh"),
    "bemio": ("bemio", "read_bemio"),
    "cummins": ("netcdf", "read_cummins_hydro"),
}

_WAMIT_SUFFIXES = {".1", ".3", ".hst", ".out", ".2", ".3fk", ".3sc", ".gdf", ".frc", ".pot", ".cfg"}


def sniff_format(path: str | Path) -> str:
    """Name of the format of ``path`` (a file or a Nemoh folder), from its name and first bytes."""
    p = Path(path)
    if not p.exists():
        raise FileFormatError("no such file or folder; check the path", path=p)
    if p.is_dir():
        if (p / "Nemoh.cal").is_file():
            return "nemoh"
        raise FileFormatError(
            "is a folder without Nemoh.cal; pass a file (WAMIT .1, Capytaine .nc, MSS .mat, "
            "BEMIO .h5) or a Nemoh result folder",
            path=p,
        )
    if p.name.lower() == "nemoh.cal":
        return "nemoh"
    try:
        with p.open("rb") as fh:
            head = fh.read(512)
    except OSError as exc:
        raise FileFormatError(f"cannot be read ({exc.strerror})", path=p) from exc
    if not head:
        raise FileFormatError("is empty", path=p)
    suffix = p.suffix.lower()
    if head.startswith(b"MATLAB 5.0 MAT-file") or suffix == ".mat":
        return "mss"
    if head.startswith(b"CDF") or suffix == ".nc":
        return _sniff_netcdf(p)
    # NetCDF-4 files are HDF5 files too; those named .nc were sent to _sniff_netcdf above.
    if head.startswith(HDF5_SIGNATURE) or suffix in {".h5", ".hdf5"}:
        return "bemio"
    if suffix in _WAMIT_SUFFIXES:
        return "wamit"
    raise FileFormatError(
        f"unknown format (suffix {suffix!r}); pass format= one of {sorted(FORMATS)}",
        path=p,
    )


def _sniff_netcdf(p: Path) -> str:
    try:
        with xr.open_dataset(p) as ds:
            if "cummins_hydro_version" in ds.attrs:
                return "cummins"
            if "cummins_model_version" in ds.attrs:
                raise FileFormatError(
                    "is a cummins model file, not hydrodynamic data; read it with "
                    "cummins.read_model (command line: pass it as --model to `cummins report`, "
                    "or give it to `cummins check`/`simulate`/`export`)", path=p
                )
    except FileFormatError:
        raise
    except Exception as exc:  # netCDF4/h5py raise many types for a corrupt file
        from ._files import unreadable_hdf5

        raise unreadable_hdf5(p, f"is not a readable NetCDF file ({exc})") from exc
    return "capytaine"


def read_hydro(
    path: str | Path,
    *,
    format: str | None = None,
    rho: float | None = None,
    g: float | None = None,
    ulen: float | None = None,
    speed: float | None = None,
    iperout: int | None = None,
) -> xr.Dataset:
    """Read hydrodynamic data from any supported format into the cummins data model.

    Parameters
    ----------
    path
        A WAMIT ``.1`` file, a Capytaine or cummins NetCDF file, an MSS ``vessel`` ``.mat``, a
        WEC-Sim BEMIO ``.h5``, or a Nemoh result folder.
    format
        Force a format (``wamit``, ``capytaine``, ``mss``, ``nemoh``, ``bemio``, ``cummins``)
        instead of sniffing.
    rho, g, ulen
        Water density [kg/m^3], gravity [m/s^2] and WAMIT length scale [m], for formats that
        do not store them (used only where the format needs them).
    speed
        Forward speed [m/s] to read from an MSS file with forward-speed data
        (:func:`cummins.read_mss`); other formats hold zero-speed data only.
    iperout
        What the first column of a WAMIT ``.1`` holds (:func:`cummins.read_wamit`).

    Returns
    -------
    xarray.Dataset
        The validated data model (see :mod:`cummins.hydro`).

    References
    ----------
    T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of
    radiation-force models of ships and offshore structures", Modeling, Identification and
    Control 30(1):1-15.

    Examples
    --------
    The semi-submersible bundled with cummins (WAMIT ``.1`` with the ``.3``, ``.hst`` and ``.frc``
    beside it; Perez & Fossen 2009, section 10.1):

    >>> import cummins
    >>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))
    >>> hydro.attrs["source_format"], hydro.sizes["omega"]
    ('wamit', 29)
    >>> [str(d) for d in hydro["influenced_dof"].values]
    ['Surge', 'Sway', 'Heave', 'Roll', 'Pitch', 'Yaw']
    >>> hydro["added_mass"].dims, "added_mass_inf" in hydro
    (('omega', 'influenced_dof', 'radiating_dof'), True)
    """
    fmt = sniff_format(path) if format is None else str(format).lower()
    if fmt not in FORMATS:
        raise FileFormatError(
            f"unknown format {format!r}; choose one of {sorted(FORMATS)}", path=path
        )
    mod, func = FORMATS[fmt]
    reader: Any = getattr(importlib.import_module(f".{mod}", __name__), func)
    kwargs: dict[str, Any] = {}
    if rho is not None:
        kwargs["rho"] = rho
    if g is not None:
        kwargs["g"] = g
    if ulen is not None:
        kwargs["ulen"] = ulen
    if speed is not None:
        if fmt != "mss":
            raise FileFormatError(
                f"speed={speed!r} applies to MSS files with forward-speed data; this {fmt} "
                "file holds zero-speed data only: leave speed out",
                path=path,
            )
        kwargs["speed"] = speed
    if iperout is not None:
        if fmt != "wamit":
            raise FileFormatError(
                f"iperout={iperout!r} says what the first column of a WAMIT .1 holds; this is "
                f"a {fmt} file: leave iperout out",
                path=path,
            )
        kwargs["iperout"] = iperout
    return reader(path, **kwargs)


def write_hydro(ds: xr.Dataset, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write a hydrodynamic dataset to cummins' own NetCDF file (exact round trip)."""
    from .netcdf import write_cummins_hydro

    return write_cummins_hydro(ds, path, overwrite=overwrite)
