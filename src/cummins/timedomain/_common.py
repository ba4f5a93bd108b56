"""Names shared by the modules of :mod:`cummins.timedomain`."""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from ..conventions import DIM_INFLUENCED, DIM_RADIATING, is_rotation
from ..errors import ModelError

__all__ = ["matrix_arg", "hydro_matrix", "time_grid", "force_array", "vector_arg", "result_dataset"]


#: Name of the DOF dimension of simulation results.
DIM_DOF = "dof"


def matrix_arg(name: str, value: Any, n: int, *, what: str = "") -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(
            f"{name}: expected a real ({n}, {n}) matrix, got {type(value).__name__}"
        ) from exc
    if a.ndim == 1 and a.size == n:
        a = np.diag(a)
    if a.shape != (n, n):
        raise ModelError(f"{name}: expected shape ({n}, {n}){what}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ModelError(f"{name} has non-finite entries")
    return a


def hydro_matrix(hydro: xr.Dataset | None, var: str, dofs: list[str]) -> np.ndarray | None:
    if hydro is None or var not in hydro:
        return None
    da = hydro[var]
    known = [str(d) for d in hydro[DIM_INFLUENCED].values]
    missing = [d for d in dofs if d not in known]
    if missing:
        raise ModelError(f"the hydrodynamic data have no DOFs {missing} (they have {known})")
    return np.asarray(da.sel({DIM_INFLUENCED: dofs, DIM_RADIATING: dofs}).values, dtype=float)


def time_grid(t: Any, *, min_points: int = 2, name: str = "t") -> tuple[np.ndarray, float]:
    try:
        tt = np.asarray(t, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{name}: expected a 1-D array of times [s]") from exc
    if tt.ndim != 1:
        raise ModelError(f"{name}: expected a 1-D array of times [s], got shape {tt.shape}")
    if tt.size < min_points:
        raise ModelError(f"{name}: need at least {min_points} time points, got {tt.size}")
    if not np.all(np.isfinite(tt)):
        raise ModelError(f"{name} contains NaN or inf")
    d = np.diff(tt)
    if not np.all(d > 0):
        k = int(np.argmax(d <= 0))
        raise ModelError(
            f"{name} must be strictly increasing; t[{k + 1}] = {tt[k + 1]} <= t[{k}] = {tt[k]}"
        )
    dt = (tt[-1] - tt[0]) / (tt.size - 1)
    dev = np.abs(d - dt).max()
    if dev > 1e-6 * dt:
        k = int(np.argmax(np.abs(d - dt)))
        raise ModelError(
            f"{name} must be uniformly spaced (exact discretisation uses one step); step {k} is "
            f"{d[k]:.9g} s against a mean of {dt:.9g} s. Use e.g. numpy.arange(n) * dt"
        )
    return tt, float(dt)


def force_array(force: Any, t: np.ndarray, dofs: list[str]) -> np.ndarray:
    n = len(dofs)
    if force is None:
        return np.zeros((t.size, n))
    if isinstance(force, xr.DataArray):
        if "time" not in force.dims:
            raise ModelError(f"force: a DataArray needs a 'time' dimension, got {force.dims}")
        other = [d for d in force.dims if d != "time"]
        if len(other) != 1:
            raise ModelError(f"force: expected dims (time, dof), got {force.dims}")
        dim = other[0]
        names = [str(x) for x in force[dim].values] if dim in force.coords else None
        if names is not None:
            missing = [d for d in dofs if d not in names]
            if missing:
                raise ModelError(f"force has no DOFs {missing} (it has {names})")
            force = force.sel({dim: dofs})
        ft = np.asarray(force["time"].values, dtype=float) if "time" in force.coords else t
        atol = 1e-9 * max(1.0, float(np.abs(t).max()))
        if ft.shape != t.shape or not np.allclose(ft, t, rtol=0, atol=atol):
            raise ModelError("force: its time coordinate differs from t; build it on the same grid")
        arr = np.asarray(force.transpose("time", dim).values, dtype=float)
    else:
        try:
            arr = np.asarray(force, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ModelError(f"force: expected numbers of shape ({t.size}, {n})") from exc
        if arr.ndim == 1 and n == 1:
            arr = arr[:, None]
    if arr.shape != (t.size, n):
        raise ModelError(
            f"force: expected shape (len(t), n_dof) = ({t.size}, {n}), got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ModelError("force contains NaN or inf")
    return arr


def vector_arg(name: str, value: Any, n: int) -> np.ndarray:
    if value is None:
        return np.zeros(n)
    if isinstance(value, dict):
        raise ModelError(f"{name}: pass an array of length {n} in DOF order")
    a = np.asarray(value, dtype=float).ravel()
    if a.shape != (n,):
        raise ModelError(f"{name}: expected {n} values (one per DOF), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ModelError(f"{name} contains NaN or inf")
    return a


def result_dataset(
    model_dofs: list[str],
    t: np.ndarray,
    xi: np.ndarray,
    v: np.ndarray,
    F: np.ndarray,
    attrs: dict[str, Any],
) -> xr.Dataset:
    units = ["rad" if is_rotation(d) else "m" for d in model_dofs]
    return xr.Dataset(
        {
            "displacement": (
                ("time", DIM_DOF), xi, {"units": "m | rad", "long_name": "displacement ξ"}
            ),
            "velocity": (
                ("time", DIM_DOF), v, {"units": "m/s | rad/s", "long_name": "velocity ξ̇"}
            ),
            "force": (
                ("time", DIM_DOF), F, {"units": "N | N m", "long_name": "excitation force τ_exc"}
            ),
        },
        coords={
            "time": ("time", t, {"units": "s"}),
            DIM_DOF: (DIM_DOF, list(model_dofs)),
            "dof_unit": (DIM_DOF, units),
        },
        attrs=attrs,
    )
