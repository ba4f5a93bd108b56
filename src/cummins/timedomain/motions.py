"""The motions file: a simulation result written as netCDF (:func:`write_motions`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ..conventions import is_rotation
from ..errors import ModelError
from ._common import DIM_DOF

__all__ = ["write_motions"]


def write_motions(ds: xr.Dataset, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write a simulation result to NetCDF (``.nc``) or CSV (``.csv``), atomically.

    The CSV has one row per time and the columns ``time [s]``, then ``<dof> displacement
    [m|rad]``, ``<dof> velocity [m/s|rad/s]`` and ``<dof> force [N|N m]`` for every DOF.
    """
    from ..io._files import atomic_output

    p = Path(path)
    suffix = p.suffix.lower()
    for var in ("displacement", "velocity"):
        if var not in ds:
            raise ModelError(
                f"write_motions: the dataset has no {var!r} (is it a simulation result?)"
            )
    if suffix not in (".nc", ".csv"):
        raise ModelError(f"write_motions: {p}: unknown suffix {p.suffix!r}; use .nc or .csv")
    with atomic_output(p, overwrite=overwrite) as tmp:
        if suffix == ".nc":
            ds.to_netcdf(tmp)
        else:
            dofs = [str(d) for d in ds[DIM_DOF].values]
            cols = [np.asarray(ds["time"].values, dtype=float)]
            head = ["time [s]"]
            columns = (
                ("displacement", ("m", "rad")),
                ("velocity", ("m/s", "rad/s")),
                ("force", ("N", "N m")),
            )
            for var, (ut, ur) in columns:
                if var not in ds:
                    continue
                vals = ds[var].transpose("time", DIM_DOF).values
                for k, d in enumerate(dofs):
                    cols.append(vals[:, k])
                    head.append(f"{d} {var} [{ur if is_rotation(d) else ut}]")
            np.savetxt(
                tmp, np.column_stack(cols), delimiter=",", header=",".join(head),
                comments="", fmt="%.10g",
            )
    return p
