"""The reference integration of the Cummins equation (4): K(t) from the data by eq. (9) and
the convolution evaluated directly at every step (:func:`simulate_convolution`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from ..conventions import DIM_INFLUENCED, DIM_OMEGA, DIM_RADIATING
from ..errors import ModelError
from ..models import CumminsModel
from ._common import force_array, hydro_matrix, matrix_arg, result_dataset, time_grid, vector_arg

__all__ = ["simulate_convolution"]


#: Relative size below which K(t) counts as decayed when the convolution kernel is truncated.
KERNEL_TOLERANCE = 1e-3


def _kernel_on_grid(
    hydro_or_kernel: xr.Dataset | xr.DataArray,
    dofs: list[str],
    dt: float,
    span: float,
    *,
    tail: bool,
    tolerance: float,
    duration: float | None,
) -> tuple[np.ndarray, dict[str, Any]]:
    from ..kernels import retardation_function

    if isinstance(hydro_or_kernel, xr.Dataset):
        # Beyond 2π/Δω (Δω the finest data spacing) K(t) of sampled data is dominated by the
        # echo of the frequency grid, not by the body: never look further.
        w = np.asarray(hydro_or_kernel[DIM_OMEGA].values, dtype=float)
        echo = 2 * np.pi / float(np.diff(w).min()) if w.size > 1 else span
        tmax = min(span, echo) if duration is None else min(span, float(duration))
        m = int(np.floor(tmax / dt + 1e-9)) + 1
        tk = np.arange(m) * dt
        Kda = retardation_function(hydro_or_kernel, tk, tail=tail)
        assert isinstance(Kda, xr.DataArray)  # a Dataset in gives a DataArray out
        K = np.asarray(Kda.sel({DIM_INFLUENCED: dofs, DIM_RADIATING: dofs}).values)
        how = "retardation_function (9)" + (" with the tail (29)" if tail else "")
    elif isinstance(hydro_or_kernel, xr.DataArray):
        Kda = hydro_or_kernel
        if "time" not in Kda.dims:
            raise ModelError("kernel: a DataArray K(t) needs a 'time' dimension")
        tk = np.asarray(Kda["time"].values, dtype=float)
        if tk[0] != 0 or tk.size < 2 or not np.allclose(np.diff(tk), dt, rtol=1e-6, atol=0):
            raise ModelError(
                f"kernel: K(t) must start at t = 0 with the simulation step dt = {dt} s"
            )
        Kda = Kda.sel({DIM_INFLUENCED: dofs, DIM_RADIATING: dofs})
        K = np.asarray(Kda.transpose("time", DIM_INFLUENCED, DIM_RADIATING).values)
        how = "given K(t)"
    else:
        raise ModelError(
            "simulate_convolution: pass hydrodynamic data (a Dataset) or K(t) (a DataArray from "
            f"retardation_function), got {type(hydro_or_kernel).__name__}"
        )
    # Couplings that are identically zero by the hull's symmetry (hydro.coupling_nonzero) are
    # BEM noise: drop them, as the fit does. The rest is truncated where every K_ij has decayed
    # below tolerance x sqrt(peak_ii peak_jj) for good (scaled by the diagonals, so that a
    # coupling that is small everywhere does not keep the whole kernel alive).
    if isinstance(hydro_or_kernel, xr.Dataset) and "coupling_nonzero" in hydro_or_kernel:
        nz = hydro_or_kernel["coupling_nonzero"].sel({DIM_INFLUENCED: dofs, DIM_RADIATING: dofs})
        K = K * np.asarray(nz.values, dtype=bool)[None]
    dpk = np.abs(np.diagonal(K, axis1=1, axis2=2)).max(axis=0)
    scale = np.sqrt(np.outer(dpk, dpk))
    live = np.abs(K) > tolerance * np.where(scale > 0, scale, np.inf)[None]
    idx = np.nonzero(live.any(axis=(1, 2)))[0]
    keep = int(idx[-1]) + 1 if idx.size else 1
    keep = max(keep, 2)
    K = K[:keep]
    info = {"kernel": how, "kernel_duration": float((keep - 1) * dt), "kernel_tolerance": tolerance}
    return K, info


def simulate_convolution(
    hydro_or_kernel: xr.Dataset | xr.DataArray,
    t: Any,
    *,
    model: CumminsModel | None = None,
    mass: Any = None,
    added_mass_inf: Any = None,
    stiffness: Any = None,
    extra_damping: Any = None,
    extra_stiffness: Any = None,
    dofs: Any = None,
    force: Any = None,
    x0: Any = None,
    v0: Any = None,
    tail: bool = True,
    kernel_tolerance: float = KERNEL_TOLERANCE,
    kernel_duration: float | None = None,
) -> xr.Dataset:
    """Reference solution of (4) with the convolution evaluated directly, K(t) from the data.

    Parameters
    ----------
    hydro_or_kernel
        Hydrodynamic data (K(t) by :func:`cummins.kernels.retardation_function` on the
        simulation step), or K(t) itself as a DataArray (time, influenced_dof, radiating_dof)
        starting at 0 with the simulation step.
    t
        Uniform, increasing times [s].
    model
        Take M, A∞, G, B_e, G_e and the DOFs from this CumminsModel (so both simulations use
        the same parts); otherwise give them (``mass``, ``added_mass_inf``, ``stiffness`` default
        to the data's).
    force, x0, v0
        As in :func:`simulate` (the force is sampled; linear between samples).
    tail
        Use the asymptotic tail (29) in K(t) (default). Without it, a damping that is still
        B(Ω) ≠ 0 at the last frequency is cut off, and K(t) carries the ripple
        (2/π) B(Ω) sin(Ωt)/t of (27) that decays only like 1/t (barge roll: still 1e-3 of its
        peak after 260 s), so the kernel cannot be truncated early.
    kernel_tolerance
        K(t) is truncated after the last time any K_ij(t) exceeds this fraction of its peak.
    kernel_duration
        Upper bound [s] on the kernel length (default: the simulation span, and at most
        2π/Δω for the finest data spacing Δω, beyond which K(t) of sampled data is the echo
        of the frequency grid).

    Returns
    -------
    xarray.Dataset
        As :func:`simulate`; attrs say how K(t) was obtained and where it was truncated.

    Notes
    -----
    Time stepping: Newmark average acceleration (trapezoidal rule, second order,
    unconditionally stable) for (M + A∞) ξ̈ + B_e ξ̇ + G ξ = τ − μ, with the convolution
    μ_k = ∫_0^{t_k} K(t_k − s) ξ̇(s) ds by the trapezoidal rule on the same grid. Its newest
    term ½ dt K(0) ξ̇_k is implicit (treated as damping in the Newmark solve); the rest is a
    sum over the stored velocity history. It is vectorised over DOFs (one (n × n m) matrix
    times the flattened window of the last m velocities per step) and the kernel is cut
    where it has decayed, so its cost is n² m per step: the honest cost of direct
    convolution, which the state-space model avoids.
    """
    dof_list, (M, Ainf, G, Be, Ge) = _parts(
        hydro_or_kernel, model, dofs, mass, added_mass_inf, stiffness, extra_damping,
        extra_stiffness)
    n = len(dof_list)
    tt, dt = time_grid(t)
    F = force_array(force, tt, dof_list)
    K, kinfo = _kernel_on_grid(
        hydro_or_kernel,
        dof_list,
        dt,
        tt[-1] - tt[0],
        tail=tail,
        tolerance=kernel_tolerance,
        duration=kernel_duration,
    )
    X, V = _newmark(K, M + Ainf, G + Ge, Be, F, dt, vector_arg("x0", x0, n),
                    vector_arg("v0", v0, n))
    attrs = {"method": "direct convolution, Newmark average acceleration", "dt": dt, **kinfo}
    return result_dataset(dof_list, tt, X, V, F, attrs)


def _parts(
    hydro_or_kernel: xr.Dataset | xr.DataArray, model: CumminsModel | None, dofs: Any,
    mass: Any, added_mass_inf: Any, stiffness: Any, extra_damping: Any, extra_stiffness: Any,
) -> tuple[list[str], tuple[Any, ...]]:
    """The DOFs and (M, A∞, G, B_e, G_e) of :func:`simulate_convolution`: the model's, or the
    ones given, M, A∞ and G defaulting to the data's."""
    if model is not None:
        if not isinstance(model, CumminsModel):
            raise ModelError(f"model: expected a CumminsModel, got {type(model).__name__}")
        dof_list = list(model.dofs)
        M, Ainf, G = model.mass, model.added_mass_inf, model.stiffness
        Be, Ge = model.extra_damping, model.extra_stiffness
    else:
        known = [str(d) for d in hydro_or_kernel[DIM_INFLUENCED].values]
        dof_list = known if dofs is None else [str(d) for d in dofs]
        n = len(dof_list)
        hyd = hydro_or_kernel if isinstance(hydro_or_kernel, xr.Dataset) else None
        if mass is None:
            mass = hydro_matrix(hyd, "inertia_matrix", dof_list)
        if added_mass_inf is None:
            added_mass_inf = hydro_matrix(hyd, "added_mass_inf", dof_list)
        if stiffness is None:
            stiffness = hydro_matrix(hyd, "hydrostatic_stiffness", dof_list)
        parts = (("mass", mass), ("added_mass_inf", added_mass_inf), ("stiffness", stiffness))
        for name, val in parts:
            if val is None:
                raise ModelError(f"simulate_convolution: no {name}; pass {name}= or model=")
        M = matrix_arg("mass", mass, n)
        Ainf = matrix_arg("added_mass_inf", added_mass_inf, n)
        G = matrix_arg("stiffness", stiffness, n)
        Be = np.zeros((n, n))
        Ge = np.zeros((n, n))
        if extra_damping is not None:
            Be = matrix_arg("extra_damping", extra_damping, n)
        if extra_stiffness is not None:
            Ge = matrix_arg("extra_stiffness", extra_stiffness, n)
    return dof_list, (M, Ainf, G, Be, Ge)


def _newmark(K: np.ndarray, Mt: np.ndarray, Gt: np.ndarray, Be: np.ndarray, F: np.ndarray,
             dt: float, x0: np.ndarray, v0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Displacements and velocities of (M + A∞) ξ̈ + B_e ξ̇ + G ξ = τ − μ stepped as the Notes of
    :func:`simulate_convolution` say (``Mt`` = M + A∞, ``Gt`` = G + G_e, K on the time step)."""
    n = Mt.shape[0]
    m = K.shape[0] - 1  # history terms K_1..K_m
    Cimp = Be + 0.5 * dt * K[0]
    S = Mt + 0.5 * dt * Cimp + 0.25 * dt * dt * Gt
    Sinv = np.linalg.inv(S)
    # history weights in time order: window rows v_{k-m} .. v_{k-1} meet K_m .. K_1
    Kflat = np.ascontiguousarray(K[:0:-1].transpose(1, 0, 2).reshape(n, m * n)) * dt
    N = F.shape[0]
    Vp = np.zeros((m + N, n))  # velocity history, m zero rows before t0
    X = np.empty((N, n))
    V = np.empty((N, n))
    X[0] = x0
    V[0] = v0
    # v_0 only ever meets the convolution as its end point, where the trapezoid weight is 1/2
    Vp[m] = 0.5 * V[0]
    a = np.linalg.solve(Mt, F[0] - Gt @ X[0] - Be @ V[0])
    x, v = X[0].copy(), V[0].copy()
    h2, h24 = 0.5 * dt, 0.25 * dt * dt
    flat = Vp.reshape(-1)
    for k in range(1, N):
        hist = Kflat @ flat[k * n : (k + m) * n] if m else 0.0  # v_{k-m} .. v_{k-1}
        xp = x + dt * v + h24 * a
        vp = v + h2 * a
        a = Sinv @ (F[k] - hist - Cimp @ vp - Gt @ xp)
        x = xp + h24 * a
        v = vp + h2 * a
        X[k] = x
        V[k] = v
        Vp[m + k] = v
    return X, V
