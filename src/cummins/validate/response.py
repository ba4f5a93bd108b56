"""Force-to-motion responses (section 6): parametric (21)–(22) from the model, non-parametric
(19) from the data, and a metric comparing them.

The parametric responses are taken from the Cummins state space (:func:`cummins.simulate.
cummins_state_space`): Ĥ(jω) = C (jωI − A)⁻¹ B gives ξ and ξ̇ for the force τ_exc. It equals
(21)–(22) but avoids forming [I + G̃K̂]⁻¹ from separately evaluated factors, which is
ill-conditioned near the undamped resonances of G̃(s) (23).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from ..conventions import DIM_INFLUENCED, DIM_OMEGA, DIM_RADIATING
from ..errors import HydroDataError, ModelError
from ..models import CumminsModel, ss_frequency_response

__all__ = ["force_to_motion", "force_to_motion_data", "compare_force_to_motion"]

#: Dims of a force-to-motion response: motion of ``motion_dof`` due to a force on ``force_dof``.
DIMS = (DIM_OMEGA, "motion_dof", "force_dof")


def _wrap(H: np.ndarray, omega: np.ndarray, dofs: list[str], kind: str, how: str) -> xr.DataArray:
    units = {
        "displacement": "m/N | rad/(N m) | ...",
        "velocity": "m/(N s) | rad/(N m s) | ...",
    }[kind]
    return xr.DataArray(
        H,
        dims=DIMS,
        coords={
            DIM_OMEGA: (DIM_OMEGA, omega, {"units": "rad/s"}),
            "motion_dof": dofs,
            "force_dof": dofs,
        },
        name=f"force_to_{kind}",
        attrs={"long_name": f"force-to-{kind} response, {how}", "units": units},
    )


def _omega(omega: Any) -> np.ndarray:
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    if w.ndim != 1 or not np.all(np.isfinite(w)) or (w < 0).any():
        raise ModelError("omega: expected a 1-D array of finite frequencies >= 0 [rad/s]")
    return w


def force_to_motion(
    model: CumminsModel, omega: Any, *, output: str = "displacement"
) -> xr.DataArray:
    """Parametric force-to-displacement (21) or force-to-velocity (22) response of the model.

    Ĥ_f2d(jω) = [−ω²(M + A∞) + jω(K̂(jω) + B_e) + G + G_e]⁻¹, Ĥ_f2v = jω Ĥ_f2d.

    Parameters
    ----------
    model
        A :class:`~cummins.models.CumminsModel`.
    omega
        Frequencies [rad/s].
    output
        ``"displacement"`` or ``"velocity"``.

    Returns
    -------
    xarray.DataArray
        Complex, dims (omega, motion_dof, force_dof).

    Notes
    -----
    Computed as C (jωI − A)⁻¹ B of the Cummins state space; the paper's (21) prints K̂(s)
    where G̃(s) is meant as the last factor (s⁻¹[I + G̃K̂]⁻¹G̃ is the Laplace transform of
    (4)); the state space has no such ambiguity.
    """
    from ..timedomain import cummins_state_space

    if output not in ("displacement", "velocity"):
        raise ModelError(f"output must be 'displacement' or 'velocity', got {output!r}")
    w = _omega(omega)
    A, B, C, D = cummins_state_space(model)
    n = len(model.dofs)
    rows = slice(0, n) if output == "displacement" else slice(n, 2 * n)
    H = ss_frequency_response(A, B, C[rows], D[rows], w)
    return _wrap(H, w, list(model.dofs), output, "model, eqs. (21)-(22)")


def force_to_motion_data(
    hydro: xr.Dataset,
    omega: Any = None,
    *,
    mass: Any = None,
    stiffness: Any = None,
    extra_damping: Any = None,
    extra_stiffness: Any = None,
    dofs: Any = None,
    output: str = "displacement",
) -> xr.DataArray:
    """Non-parametric force-to-displacement response (19) from the data.

    H_f2d(jω) = [−ω²(M + A(ω)) + jω(B(ω) + B_e) + G + G_e]⁻¹ at data frequencies.

    Parameters
    ----------
    hydro
        Hydrodynamic data.
    omega
        A subset of the data frequencies [rad/s] (default all); no interpolation is done.
    mass, stiffness
        M and G [SI]; default the data's ``inertia_matrix`` and ``hydrostatic_stiffness``.
    extra_damping, extra_stiffness
        B_e, G_e as in the model, for a like-for-like comparison.
    dofs
        Restrict to these DOFs (default all).
    output
        ``"displacement"`` or ``"velocity"`` (jω H_f2d).
    """
    if output not in ("displacement", "velocity"):
        raise ModelError(f"output must be 'displacement' or 'velocity', got {output!r}")
    src = hydro.attrs.get("source_file") or "the dataset"
    all_dofs = [str(d) for d in hydro[DIM_INFLUENCED].values]
    dof_list = all_dofs if dofs is None else [str(d) for d in dofs]
    missing = [d for d in dof_list if d not in all_dofs]
    if missing:
        raise HydroDataError(f"{src}: unknown DOFs {missing}; the data have {all_dofs}")
    n = len(dof_list)
    sel = {DIM_INFLUENCED: dof_list, DIM_RADIATING: dof_list}

    def mat(name: str, value: Any, var: str | None, argname: str) -> np.ndarray:
        if value is None:
            if var is None:
                return np.zeros((n, n))
            if var not in hydro:
                raise HydroDataError(f"{src} has no {var}; pass {argname}= (an ({n}, {n}) matrix)")
            return np.asarray(hydro[var].sel(sel).values, dtype=float)
        a = np.asarray(value, dtype=float)
        if a.shape != (n, n):
            raise ModelError(f"{argname}: expected shape ({n}, {n}), got {a.shape}")
        return a

    M = mat("mass", mass, "inertia_matrix", "mass")
    G = mat("stiffness", stiffness, "hydrostatic_stiffness", "stiffness")
    Be = mat("extra_damping", extra_damping, None, "extra_damping")
    Ge = mat("extra_stiffness", extra_stiffness, None, "extra_stiffness")
    wd = np.asarray(hydro[DIM_OMEGA].values, dtype=float)
    if omega is None:
        idx = np.arange(wd.size)
    else:
        w = _omega(omega)
        idx = np.array([int(np.argmin(np.abs(wd - x))) for x in w], dtype=int)
        bad = np.abs(wd[idx] - w) > 1e-9 * np.maximum(1.0, w)
        if bad.any():
            raise HydroDataError(
                f"{src}: omega = {w[bad][:3]} rad/s are not data frequencies; "
                "(19) is known only there"
            )
    w = wd[idx]
    order = (DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING)
    A = hydro["added_mass"].sel(sel).transpose(*order).values[idx]
    B = hydro["radiation_damping"].sel(sel).transpose(*order).values[idx]
    Z = (
        -(w**2)[:, None, None] * (M[None] + A)
        + 1j * w[:, None, None] * (B + Be[None])
        + (G + Ge)[None]
    )
    try:
        H = np.linalg.inv(Z)
    except np.linalg.LinAlgError as exc:
        raise HydroDataError(
            f"{src}: the impedance of (19) is singular at some frequency ({exc})"
        ) from exc
    if output == "velocity":
        H = 1j * w[:, None, None] * H
    return _wrap(H, w, dof_list, output, "data, eq. (19)")


def compare_force_to_motion(
    model: CumminsModel,
    hydro: xr.Dataset,
    *,
    omega: Any = None,
    output: str = "displacement",
) -> dict[str, dict[str, float]]:
    """Parametric (21) against non-parametric (19) force-to-motion, per diagonal term.

    Parameters
    ----------
    model
        The Cummins model (its M, G, B_e, G_e are used for (19) too).
    hydro
        The data.
    omega
        Data frequencies to compare at (default: every data frequency, the "data band").

    Returns
    -------
    dict
        ``{dof: {"max_abs": ..., "rms_abs": ..., "l2": ...}}`` with
        max_abs = max_ω ||Ĥ_ii| − |H_ii|| / max_ω |H_ii| (the relative error of |H| over the
        band, scaled by its peak so that antiresonances do not blow it up),
        rms_abs the same with RMS in place of the maxima, and
        l2 = ‖Ĥ_ii − H_ii‖₂ / ‖H_ii‖₂ on the complex values.
    """
    Hd = force_to_motion_data(
        hydro,
        omega,
        mass=model.mass,
        stiffness=model.stiffness,
        extra_damping=model.extra_damping,
        extra_stiffness=model.extra_stiffness,
        dofs=list(model.dofs),
        output=output,
    )
    Hm = force_to_motion(model, Hd[DIM_OMEGA].values, output=output)
    out: dict[str, dict[str, float]] = {}
    for k, d in enumerate(model.dofs):
        h = Hd.values[:, k, k]
        hm = Hm.values[:, k, k]
        da = np.abs(np.abs(hm) - np.abs(h))
        out[d] = {
            "max_abs": float(da.max() / np.abs(h).max()),
            "rms_abs": float(np.sqrt(np.mean(da**2)) / np.sqrt(np.mean(np.abs(h) ** 2))),
            "l2": float(np.linalg.norm(hm - h) / np.linalg.norm(h)),
        }
    return out
