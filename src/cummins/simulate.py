"""The Cummins equation (4) in time: state-space model, exact simulation, direct convolution.

(M + A∞) ξ̈ + ∫_0^t K(t − t') ξ̇(t') dt' + B_e ξ̇ + (G + G_e) ξ = τ_exc        (4)

- :func:`cummins_model` gathers M, A∞, G, the MIMO radiation model K̂ and optional extra
  linear damping B_e and stiffness G_e into a :class:`~cummins.models.CumminsModel`.
- :func:`cummins_state_space` writes it as one LTI system, states [ξ, ξ̇, x_rad], input
  τ_exc, outputs [ξ; ξ̇].
- :func:`simulate` integrates it exactly (matrix exponential, zero- or first-order hold).
- :func:`simulate_convolution` is the reference: (4) with K(t) from the data by eq. (9),
  the convolution evaluated directly at every step.
- :func:`wave_excitation` builds τ_exc(t) from the excitation force of the data and a wave
  spectrum (JONSWAP, Pierson–Moskowitz) or a regular wave.

Results are :class:`xarray.Dataset` over ``time`` and ``dof`` with variables
``displacement`` [m | rad], ``velocity`` [m/s | rad/s] and ``force`` [N | N m].
"""

from __future__ import annotations

import logging
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import scipy.fft
import scipy.linalg
import xarray as xr

from .conventions import DIM_DIRECTION, DIM_INFLUENCED, DIM_OMEGA, DIM_RADIATING, is_rotation
from .errors import DriftWarning, HydroDataError, HydroDataWarning, ModelError, PassivityWarning
from .models import CumminsModel, RadiationFit, RadiationModel

__all__ = [
    "cummins_model",
    "cummins_state_space",
    "discretize",
    "simulate",
    "free_decay",
    "simulate_convolution",
    "wave_excitation",
    "wave_spectrum",
    "mechanical_energy",
    "drift",
    "write_motions",
]

log = logging.getLogger(__name__)

#: Name of the DOF dimension of simulation results.
DIM_DOF = "dof"
#: Steps per block of the batched state-space propagation (see :func:`_propagate`).
BLOCK_STEPS = 32
#: Relative size below which K(t) counts as decayed when the convolution kernel is truncated.
KERNEL_TOLERANCE = 1e-3
#: A DOF without restoring drifts when the mean or the trend of its displacement over the
#: record exceeds this many standard deviations of its motion about that trend (see :func:`drift`).
DRIFT_BOUND = 3.0
#: A DOF counts as without restoring when its natural frequency is below this fraction of the
#: body's highest one (see :func:`drift`).
FREE_RATIO = 1e-3


# ----------------------------------------------------------------------------- the model


def _matrix(name: str, value: Any, n: int, *, what: str = "") -> np.ndarray:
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


def _hydro_matrix(hydro: xr.Dataset | None, var: str, dofs: list[str]) -> np.ndarray | None:
    if hydro is None or var not in hydro:
        return None
    da = hydro[var]
    known = [str(d) for d in hydro[DIM_INFLUENCED].values]
    missing = [d for d in dofs if d not in known]
    if missing:
        raise ModelError(f"the hydrodynamic data have no DOFs {missing} (they have {known})")
    return np.asarray(da.sel({DIM_INFLUENCED: dofs, DIM_RADIATING: dofs}).values, dtype=float)


def cummins_model(
    fit_or_radiation_model: RadiationFit | RadiationModel,
    hydro: xr.Dataset | None = None,
    *,
    mass: Any = None,
    added_mass_inf: Any = None,
    stiffness: Any = None,
    extra_damping: Any = None,
    extra_stiffness: Any = None,
) -> CumminsModel:
    """The Cummins equation (4) with the identified radiation model.

    Parameters
    ----------
    fit_or_radiation_model
        A :class:`RadiationFit` (assembled with :func:`cummins.realize.radiation_model`; its A∞
        is used) or an assembled :class:`RadiationModel`.
    hydro
        Hydrodynamic dataset supplying ``inertia_matrix`` (M), ``hydrostatic_stiffness`` (G)
        and, for a RadiationModel, ``added_mass_inf``, when they are not given.
    mass
        Rigid-body inertia M [kg | kg m | kg m²], (n, n).
    added_mass_inf
        A∞ [SI]; default the fit's, else the data's.
    stiffness
        Hydrostatic restoring G [N/m | N | N m/rad].
    extra_damping, extra_stiffness
        Additional linear damping B_e (viscous) and stiffness G_e (moorings) [SI].

    Returns
    -------
    CumminsModel
    """
    if isinstance(fit_or_radiation_model, RadiationFit):
        from .realize import radiation_model

        rad = radiation_model(fit_or_radiation_model)
        ainf_default: np.ndarray | None = fit_or_radiation_model.added_mass_inf
        source = "fit"
    elif isinstance(fit_or_radiation_model, RadiationModel):
        rad = fit_or_radiation_model
        ainf_default = None
        source = "radiation model"
    else:
        raise ModelError(
            "cummins_model: expected a RadiationFit or RadiationModel, got "
            f"{type(fit_or_radiation_model).__name__}"
        )
    dofs = list(rad.dofs)
    n = len(dofs)
    shape = f" for the DOFs {dofs}"
    if mass is None:
        mass = _hydro_matrix(hydro, "inertia_matrix", dofs)
        if mass is None:
            raise ModelError(
                "no rigid-body inertia: the hydrodynamic data have no inertia_matrix"
                + ("" if hydro is not None else " (no data given)")
                + f"; pass mass= (an ({n}, {n}) matrix [kg | kg m | kg m^2])"
            )
    if added_mass_inf is None:
        added_mass_inf = ainf_default
        if added_mass_inf is None:
            added_mass_inf = _hydro_matrix(hydro, "added_mass_inf", dofs)
        if added_mass_inf is None:
            raise ModelError(
                f"no infinite-frequency added mass: the {source} carries none and the data have no "
                f"added_mass_inf; pass added_mass_inf= (an ({n}, {n}) matrix)"
            )
    if stiffness is None:
        stiffness = _hydro_matrix(hydro, "hydrostatic_stiffness", dofs)
        if stiffness is None:
            raise ModelError(
                "no restoring stiffness: the hydrodynamic data have no hydrostatic_stiffness"
                + ("" if hydro is not None else " (no data given)")
                + f"; pass stiffness= (an ({n}, {n}) matrix [N/m | N | N m/rad])"
            )
    M = _matrix("mass", mass, n, what=shape)
    Ainf = _matrix("added_mass_inf", added_mass_inf, n, what=shape)
    G = _matrix("stiffness", stiffness, n, what=shape)
    Be = Ge = None
    if extra_damping is not None:
        Be = _matrix("extra_damping", extra_damping, n, what=shape)
    if extra_stiffness is not None:
        Ge = _matrix("extra_stiffness", extra_stiffness, n, what=shape)
    Mt = M + Ainf
    if not np.all(np.isfinite(np.linalg.cond(Mt))) or np.linalg.cond(Mt) > 1e14:
        raise ModelError(
            "M + A∞ is singular (condition number "
            f"{np.linalg.cond(Mt):.3g}); check mass= and added_mass_inf= (every DOF needs inertia)"
        )
    info: dict[str, Any] = {"radiation_source": source, "n_radiation_states": rad.n_states}
    if hydro is not None:
        info["hydro_source_file"] = str(hydro.attrs.get("source_file", ""))
    return CumminsModel(
        dofs=tuple(dofs),
        mass=M,
        added_mass_inf=Ainf,
        stiffness=G,
        radiation=rad,
        extra_damping=Be,
        extra_stiffness=Ge,
        info=info,
    )


def cummins_state_space(
    model: CumminsModel,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The Cummins model (4) as one LTI system: :meth:`CumminsModel.state_space` of ``model``.

    States z = [ξ, ξ̇, x_rad] (n + n + n_rad), input τ_exc (n), outputs [ξ; ξ̇] (2n).

    Returns
    -------
    A, B, C, D
        (n_z, n_z), (n_z, n), (2n, n_z), (2n, n) with D = 0.
    """
    if not isinstance(model, CumminsModel):
        raise ModelError(f"expected a CumminsModel, got {type(model).__name__}")
    return model.state_space()


# ----------------------------------------------------------------------------- time grid


def _time_grid(t: Any, *, min_points: int = 2, name: str = "t") -> tuple[np.ndarray, float]:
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


def _force_array(force: Any, t: np.ndarray, dofs: list[str]) -> np.ndarray:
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


def _vector(name: str, value: Any, n: int) -> np.ndarray:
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


# ----------------------------------------------------------------------------- exact simulation


def discretize(
    A: np.ndarray, B: np.ndarray, dt: float, *, hold: str = "zoh"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation x_{k+1} = Φ x_k + Γ0 u_k + Γ1 u_{k+1} of ẋ = A x + B u.

    Parameters
    ----------
    hold
        ``"zoh"``: u constant on [t_k, t_{k+1}) (Γ1 = 0). ``"foh"``: u linear between samples
        (triangle hold).

    Notes
    -----
    Both come from one matrix exponential of an augmented matrix: for ZOH
    exp([[A, B], [0, 0]] dt) = [[Φ, Γ], [0, I]]; for FOH, with u(t_k + τ) = u_k + τ (u_{k+1} −
    u_k)/dt, exp([[A, B, 0], [0, 0, I/dt], [0, 0, 0]] dt) = [[Φ, Γa, Γb], ...] and
    x_{k+1} = Φ x_k + Γa u_k + Γb (u_{k+1} − u_k).
    """
    n, m = B.shape
    if hold == "zoh":
        Maug = np.zeros((n + m, n + m))
        Maug[:n, :n] = A
        Maug[:n, n:] = B
        E = scipy.linalg.expm(Maug * dt)
        return E[:n, :n], E[:n, n:], np.zeros((n, m))
    if hold == "foh":
        Maug = np.zeros((n + 2 * m, n + 2 * m))
        Maug[:n, :n] = A
        Maug[:n, n : n + m] = B
        Maug[n : n + m, n + m :] = np.eye(m) / dt
        E = scipy.linalg.expm(Maug * dt)
        Phi, Ga, Gb = E[:n, :n], E[:n, n : n + m], E[:n, n + m :]
        return Phi, Ga - Gb, Gb
    raise ModelError(f"hold must be 'zoh' or 'foh', got {hold!r}")


def _propagate(
    Phi: np.ndarray,
    G0: np.ndarray,
    G1: np.ndarray,
    Cd: np.ndarray,
    U: np.ndarray,
    x0: np.ndarray,
    *,
    block: int = BLOCK_STEPS,
) -> tuple[np.ndarray, np.ndarray]:
    """Outputs y_k = Cd x_k of x_{k+1} = Φ x_k + G0 u_k + G1 u_{k+1}, k = 0..N−1, and x_{N−1}.

    Notes
    -----
    Exact block form of the same recursion (no approximation): with L steps per block,
    x_{bL+m} = Φ^m x_{bL} + Σ_l (Φ^{m−1−l} G0 u_{bL+l} + Φ^{m−l} G1 u_{bL+l+1}). The
    block-boundary states need a Python loop of N/L steps; every output inside a block is
    then one matrix product for all blocks at once, with a lower block-triangular Toeplitz
    matrix of Markov parameters Cd Φ^p G. This trades the per-step interpreter overhead for
    BLAS work.
    """
    N, nu = U.shape
    ns = Phi.shape[0]
    ny = Cd.shape[0]
    L = int(max(1, min(block, N - 1))) if N > 1 else 1
    nb = int(np.ceil((N - 1) / L)) if N > 1 else 0
    Y = np.empty((N, ny))
    Y[0] = Cd @ x0
    if nb == 0:
        return Y, x0.copy()
    Up = np.zeros((nb * L + 1, nu))
    Up[:N] = U
    # Ub[b] = [u_{bL}, ..., u_{bL+L}] flattened, (nb, (L+1) nu)
    Ub = np.concatenate([Up[:-1].reshape(nb, L * nu), Up[L::L]], axis=1)
    # powers: P[p] = Φ^p G0, Q[p] = Φ^p G1 (p = 0..L), Op[m] = Cd Φ^m (m = 0..L)
    P = np.empty((L + 1, ns, nu))
    Q = np.empty((L + 1, ns, nu))
    Op = np.empty((L + 1, ny, ns))
    P[0], Q[0], Op[0] = G0, G1, Cd
    for p in range(1, L + 1):
        P[p] = Phi @ P[p - 1]
        Q[p] = Phi @ Q[p - 1]
        Op[p] = Op[p - 1] @ Phi
    PhiL = np.linalg.matrix_power(Phi, L)
    # block-end state: x_{(b+1)L} = Φ^L x_{bL} + R Ub[b]
    R = np.zeros((ns, L + 1, nu))
    for lag in range(L):
        R[:, lag] += P[L - 1 - lag]
    for lag in range(1, L + 1):
        R[:, lag] += Q[L - lag]
    r = Ub @ R.reshape(ns, (L + 1) * nu).T  # (nb, ns)
    Xb = np.empty((nb + 1, ns))
    Xb[0] = x0
    for b in range(nb):
        Xb[b + 1] = PhiL @ Xb[b] + r[b]
    # outputs inside blocks: y_{bL+m} = Cd Φ^m x_{bL} + Σ_l T[m, l] u_{bL+l}, m = 1..L
    Obs = Op[1:].reshape(L * ny, ns)
    CP = np.einsum("yx,pxu->pyu", Cd, P[:L])  # Cd Φ^p G0
    CQ = np.einsum("yx,pxu->pyu", Cd, Q[:L])  # Cd Φ^p G1
    T = np.zeros((L, ny, L + 1, nu))
    for m in range(1, L + 1):
        for lag in range(m):
            T[m - 1, :, lag] += CP[m - 1 - lag]
        for lag in range(1, m + 1):
            T[m - 1, :, lag] += CQ[m - lag]
    Yb = Xb[:-1] @ Obs.T + Ub @ T.reshape(L * ny, (L + 1) * nu).T  # (nb, L ny)
    Y[1:] = Yb.reshape(nb * L, ny)[: N - 1]
    # state at the last sample: from the last block boundary, step by step
    last_b = (N - 1) // L
    x = Xb[last_b].copy()
    for k in range(last_b * L, N - 1):
        x = Phi @ x + G0 @ U[k] + G1 @ U[k + 1]
    return Y, x


def _result(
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


def _warn_if_unstable(A: np.ndarray) -> None:
    lam = np.linalg.eigvals(A)
    if lam.size == 0:
        return
    # free DOFs (no stiffness) give poles at 0, computed as ±rounding: not a growth
    tol = 1e-8 * max(1.0, float(np.abs(lam).max()))
    bad = lam[lam.real > tol]
    if bad.size:
        worst = bad[np.argmax(bad.real)]
        warnings.warn(
            f"the Cummins model is unstable: pole at {worst:.4g} rad/s (and {bad.size - 1} more), "
            "so the response grows without bound; a non-passive radiation model K̂ can do "
            "this (check fit.all_passive, or enforce passivity when fitting)",
            PassivityWarning,
            stacklevel=3,
        )


def simulate(
    model: CumminsModel,
    t: Any,
    *,
    force: Any = None,
    x0: Any = None,
    v0: Any = None,
    hold: str = "foh",
    block: int = BLOCK_STEPS,
    radiation_states: bool = False,
    check_drift: bool = True,
) -> xr.Dataset:
    """Simulate the Cummins model (4) exactly on a uniform time grid.

    Parameters
    ----------
    model
        From :func:`cummins_model`.
    t
        Uniform, increasing times [s], at least 2.
    force
        τ_exc at the times t, (len(t), n_dof) array or DataArray (time, dof) (e.g. from
        :func:`wave_excitation`) [N | N m]; default zero (a free decay).
    x0, v0
        Initial displacement [m | rad] and velocity [m/s | rad/s]; the fluid-memory states
        start at rest (no motion before t[0]).
    hold
        ``"foh"`` (default: force linear between samples, right for a sampled smooth force
        such as waves) or ``"zoh"`` (force constant over each step, right for a piecewise-
        constant input; on a smooth force it lags by half a step: 2 % RMS error on the
        cylinder in waves at dt = 0.05 s, against 0.014 % for FOH).
    block
        Steps per block of the batched propagation (speed only; results are the same).
    radiation_states
        Also return the fluid-memory states x_rad as ``radiation_state`` (time,
        radiation_state_index), e.g. to evaluate a storage function (costs more).
    check_drift
        Warn (:class:`~cummins.DriftWarning`) when a DOF without restoring drifts (see
        :func:`drift`).

    Returns
    -------
    xarray.Dataset
        ``displacement``, ``velocity``, ``force`` over (time, dof); attrs ``method``,
        ``hold``, ``dt``, ``n_states`` and, for a force from :func:`wave_excitation`,
        ``ramp_s``.

    Notes
    -----
    The discretisation is exact for the chosen hold (:func:`discretize`): the only error is
    the hold assumption on the force. The propagation is batched (:func:`_propagate`).

    References
    ----------
    T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of
    radiation-force models of ships and offshore structures", Modeling, Identification and
    Control 30(1):1-15.

    Examples
    --------
    A free decay in heave from 1 m: without excitation the mechanical energy never exceeds its
    initial value, since a passive fluid memory only takes energy out (section 5):

    >>> import numpy as np
    >>> import cummins
    >>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))
    >>> fit = cummins.fit_radiation(hydro, couplings=[("Heave", "Heave"), ("Pitch", "Pitch")],
    ...                             order=6, workers=1)
    >>> model = cummins.cummins_model(fit, hydro)
    >>> t = np.arange(0.0, 200.0, 0.1)
    >>> res = cummins.simulate(model, t, x0=[0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    >>> res["displacement"].dims, res["displacement"].shape
    (('time', 'dof'), (2000, 6))
    >>> E = cummins.mechanical_energy(model, res).values
    >>> bool(np.all(E <= E[0] * (1 + 1e-9)))  # (1e-9: roundoff)
    True
    """
    if not isinstance(model, CumminsModel):
        raise ModelError(
            f"simulate: expected a CumminsModel (see cummins_model), got {type(model).__name__}"
        )
    if hold not in ("zoh", "foh"):
        raise ModelError(f"hold must be 'zoh' or 'foh', got {hold!r}")
    tt, dt = _time_grid(t)
    dofs = list(model.dofs)
    n = len(dofs)
    F = _force_array(force, tt, dofs)
    A, B, _, _ = cummins_state_space(model)
    _warn_if_unstable(A)
    Phi, G0, G1 = discretize(A, B, dt, hold=hold)
    z0 = np.zeros(A.shape[0])
    z0[:n] = _vector("x0", x0, n)
    z0[n : 2 * n] = _vector("v0", v0, n)
    Cd = np.eye(A.shape[0] if radiation_states else 2 * n, A.shape[0])
    Y, _ = _propagate(Phi, G0, G1, Cd, F, z0, block=block)
    attrs = {
        "method": "state space, exact discretisation",
        "hold": hold,
        "dt": dt,
        "n_states": int(A.shape[0]),
        "n_radiation_states": int(model.radiation.n_states),
    }
    if isinstance(force, xr.DataArray) and "ramp_s" in force.attrs:
        attrs["ramp_s"] = float(force.attrs["ramp_s"])
    ds = _result(dofs, tt, Y[:, :n], Y[:, n : 2 * n], F, attrs)
    if check_drift:
        _warn_if_drifting(model, ds)
    if radiation_states:
        ds["radiation_state"] = (
            ("time", "radiation_state_index"),
            Y[:, 2 * n :],
            {"long_name": "fluid-memory states x_rad (see RadiationModel.blocks)"},
        )
        ds = ds.assign_coords(
            radiation_state_dof=(
                "radiation_state_index",
                [dofs[k] for k in model.radiation.state_dof],
            )
        )
    return ds


def drift(model: CumminsModel, result: xr.Dataset) -> dict[str, dict[str, Any]]:
    """Which DOFs without restoring drift in a simulation result, and by how much.

    Parameters
    ----------
    model
        The model simulated.
    result
        Its :func:`simulate` result.

    Returns
    -------
    dict
        For every DOF without restoring: ``mean`` and ``trend`` (the least-squares slope times
        the record length) of the displacement [m | rad], ``std_about_trend`` (the oscillation
        left about that line) and ``drifts`` (bool).

    Notes
    -----
    A DOF has no restoring when its undamped natural frequency ω_i = √((G + G_e)_ii /
    (M + A∞)_ii) is zero or below :data:`FREE_RATIO` (10⁻³) times the highest ω_j of the body
    (surge, sway and yaw of an unmoored floater). Nothing pulls such a DOF back, so a
    sudden wave start or any zero-frequency content of the force leaves it a velocity that
    lasts: a steady drift. It ``drifts`` when |mean| or |trend| exceeds :data:`DRIFT_BOUND`
    (3) standard deviations of the motion about the trend. A stationary zero-mean
    oscillation stays far inside this bound (the mean of a record of many wave periods is a
    small fraction of one standard deviation), so crossing it means the record is dominated by
    the drift, not by the wave-frequency motion.
    """
    t = np.asarray(result["time"].values, dtype=float)
    span = float(t[-1] - t[0])
    Mt = np.diag(model.mass + model.added_mass_inf)
    G = np.diag(model.stiffness + model.extra_stiffness)
    out: dict[str, dict[str, Any]] = {}
    w2 = np.where(Mt > 0, G / np.where(Mt > 0, Mt, 1.0), 0.0)  # ω_n² [rad²/s²]
    free = w2 <= FREE_RATIO**2 * max(float(w2.max()), 0.0)
    for k, d in enumerate(model.dofs):
        if not free[k]:
            continue
        x = np.asarray(result["displacement"].sel({DIM_DOF: d}).values, dtype=float)
        slope, icpt = np.polyfit(t - t[0], x, 1)
        about = float(np.std(x - (icpt + slope * (t - t[0]))))
        mean, trend = float(x.mean()), float(slope * span)
        big = max(abs(mean), abs(trend))
        out[str(d)] = {
            "mean": mean,
            "trend": trend,
            "std_about_trend": about,
            "drifts": bool(big > DRIFT_BOUND * about and big > 0),
        }
    return out


def _warn_if_drifting(model: CumminsModel, result: xr.Dataset) -> None:
    bad = {d: v for d, v in drift(model, result).items() if v["drifts"]}
    if not bad:
        return
    t = result["time"].values
    span = float(t[-1] - t[0])

    def u(d: str) -> str:
        return "rad" if is_rotation(d) else "m"

    parts = [
        f"{d} (mean {v['mean']:.3g} {u(d)}, trend {v['trend']:+.3g} {u(d)} over {span:g} s, "
        f"against {v['std_about_trend']:.3g} {u(d)} of motion about the trend)"
        for d, v in bad.items()
    ]
    first = next(iter(bad))
    warnings.warn(
        f"no restoring, and the motion drifts away: {'; '.join(parts)}. Add mooring stiffness "
        "or damping (cummins_model(extra_stiffness=, extra_damping=); on the command line "
        f"--stiffness {first}=VALUE, --damping {first}=VALUE), or fade the wave in over "
        "longer (wave_excitation(ramp=); --ramp)",
        DriftWarning,
        stacklevel=3,
    )


def free_decay(model: CumminsModel, t: Any, *, x0: Any = None, v0: Any = None) -> xr.Dataset:
    """Decay test: :func:`simulate` from initial displacement/velocity with no excitation."""
    if x0 is None and v0 is None:
        raise ModelError("free_decay: give an initial displacement x0= or velocity v0=")
    return simulate(model, t, x0=x0, v0=v0)


def mechanical_energy(model: CumminsModel, result: xr.Dataset) -> xr.DataArray:
    """E(t) = ½ ξ̇ᵀ (M + A∞) ξ̇ + ½ ξᵀ (G + G_e) ξ [J] of a simulation result.

    Without excitation and with a passive K̂ and B_e ≥ 0, E(t) ≤ E(0): the fluid memory can
    only take energy out in the long run (section 5, property 5).
    """
    v = result["velocity"].sel({DIM_DOF: list(model.dofs)}).values
    x = result["displacement"].sel({DIM_DOF: list(model.dofs)}).values
    Mt = model.mass + model.added_mass_inf
    G = model.stiffness + model.extra_stiffness
    Gs = 0.5 * (G + G.T)
    E = 0.5 * np.einsum("ti,ij,tj->t", v, Mt, v) + 0.5 * np.einsum("ti,ij,tj->t", x, Gs, x)
    return xr.DataArray(
        E, dims=("time",), coords={"time": result["time"]}, name="energy", attrs={"units": "J"}
    )


# ----------------------------------------------------------------------------- direct convolution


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
    from .kernels import retardation_function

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
            mass = _hydro_matrix(hyd, "inertia_matrix", dof_list)
        if added_mass_inf is None:
            added_mass_inf = _hydro_matrix(hyd, "added_mass_inf", dof_list)
        if stiffness is None:
            stiffness = _hydro_matrix(hyd, "hydrostatic_stiffness", dof_list)
        parts = (("mass", mass), ("added_mass_inf", added_mass_inf), ("stiffness", stiffness))
        for name, val in parts:
            if val is None:
                raise ModelError(f"simulate_convolution: no {name}; pass {name}= or model=")
        M = _matrix("mass", mass, n)
        Ainf = _matrix("added_mass_inf", added_mass_inf, n)
        G = _matrix("stiffness", stiffness, n)
        Be = np.zeros((n, n))
        Ge = np.zeros((n, n))
        if extra_damping is not None:
            Be = _matrix("extra_damping", extra_damping, n)
        if extra_stiffness is not None:
            Ge = _matrix("extra_stiffness", extra_stiffness, n)
    n = len(dof_list)
    tt, dt = _time_grid(t)
    F = _force_array(force, tt, dof_list)
    K, kinfo = _kernel_on_grid(
        hydro_or_kernel,
        dof_list,
        dt,
        tt[-1] - tt[0],
        tail=tail,
        tolerance=kernel_tolerance,
        duration=kernel_duration,
    )
    m = K.shape[0] - 1  # history terms K_1..K_m
    Mt = M + Ainf
    Gt = G + Ge
    Cimp = Be + 0.5 * dt * K[0]
    S = Mt + 0.5 * dt * Cimp + 0.25 * dt * dt * Gt
    Sinv = np.linalg.inv(S)
    # history weights in time order: window rows v_{k-m} .. v_{k-1} meet K_m .. K_1
    Kflat = np.ascontiguousarray(K[:0:-1].transpose(1, 0, 2).reshape(n, m * n)) * dt
    N = tt.size
    Vp = np.zeros((m + N, n))  # velocity history, m zero rows before t0
    X = np.empty((N, n))
    V = np.empty((N, n))
    X[0] = _vector("x0", x0, n)
    V[0] = _vector("v0", v0, n)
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
    attrs = {"method": "direct convolution, Newmark average acceleration", "dt": dt, **kinfo}
    return _result(dof_list, tt, X, V, F, attrs)


# ----------------------------------------------------------------------------- waves


def wave_spectrum(
    omega: Any, *, hs: float, tp: float, spectrum: str = "jonswap", gamma: float = 3.3
) -> np.ndarray:
    """One-sided wave spectrum S(ω) [m² s/rad] with ∫_0^∞ S dω = Hs²/16.

    Parameters
    ----------
    omega
        Frequencies [rad/s], > 0.
    hs, tp
        Significant wave height [m] and peak period [s].
    spectrum
        ``"jonswap"`` or ``"pm"`` (Pierson–Moskowitz, i.e. γ = 1).
    gamma
        JONSWAP peak enhancement (σ = 0.07 below the peak, 0.09 above).

    Notes
    -----
    Shape S ∝ ω⁻⁵ exp(−5/4 (ω_p/ω)⁴) γ^r (Hasselmann et al. 1973; DNV-RP-C205 3.5.5). The
    scale is set by a numerical integral so that m0 = Hs²/16 exactly, instead of DNV's
    approximate factor 1 − 0.287 ln γ.
    """
    if spectrum not in ("jonswap", "pm"):
        raise ModelError(f"spectrum must be 'jonswap' or 'pm', got {spectrum!r}")
    if not (np.isfinite(hs) and hs > 0 and np.isfinite(tp) and tp > 0):
        raise ModelError(f"hs and tp must be positive numbers [m, s], got hs={hs!r}, tp={tp!r}")
    g_ = 1.0 if spectrum == "pm" else float(gamma)
    if not g_ >= 1.0:
        raise ModelError(f"gamma must be >= 1, got {gamma!r}")
    wp = 2 * np.pi / tp

    def shape(w: np.ndarray) -> np.ndarray:
        w = np.asarray(w, dtype=float)
        out = np.zeros_like(w)
        pos = w > 0
        ww = w[pos]
        sig = np.where(ww <= wp, 0.07, 0.09)
        r = np.exp(-((ww - wp) ** 2) / (2 * sig**2 * wp**2))
        out[pos] = ww**-5.0 * np.exp(-1.25 * (wp / ww) ** 4) * g_**r
        return out

    # integrate the shape in x = ω/ω_p over (0, 20], the remainder ∝ ∫ x^-5 is added in closed form
    x = np.linspace(1e-3, 20.0, 40001)
    val = shape(x * wp)
    m0 = np.trapezoid(val, x * wp)
    m0 += (20.0 * wp) ** -4 / 4.0
    return (hs**2 / 16.0) / m0 * shape(np.asarray(omega, dtype=float))


def _excitation_at(
    hydro: xr.Dataset, heading: float, dofs: list[str]
) -> tuple[np.ndarray, np.ndarray]:
    src = hydro.attrs.get("source_file") or "the dataset"
    if "excitation_force" not in hydro:
        raise HydroDataError(f"{src} has no excitation_force; wave excitation needs it")
    beta = np.asarray(hydro[DIM_DIRECTION].values, dtype=float)
    hit = np.nonzero(np.abs(np.angle(np.exp(1j * (beta - heading)))) < 1e-6)[0]
    if hit.size == 0:
        have = ", ".join(f"{b:.6g} rad ({np.degrees(b):.4g} deg)" for b in beta)
        raise HydroDataError(
            f"{src}: no excitation for heading {heading!r} rad; the data have {have}"
        )
    X = hydro["excitation_force"].isel({DIM_DIRECTION: int(hit[0])})
    X = X.sel({DIM_INFLUENCED: dofs}).transpose(DIM_OMEGA, DIM_INFLUENCED)
    return np.asarray(hydro[DIM_OMEGA].values, dtype=float), np.asarray(X.values, dtype=complex)


def _ramp(t: np.ndarray, ramp: float) -> np.ndarray:
    """½ (1 − cos(π (t − t₀)/ramp)) up to t₀ + ramp, then 1: zero value and slope at the start."""
    x = np.clip((t - t[0]) / ramp, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * x))


def _interp_complex(w: np.ndarray, X: np.ndarray, wq: np.ndarray) -> np.ndarray:
    """Interpolate X(ω) linearly in modulus and unwrapped phase (phases rotate with ω)."""
    mag = np.abs(X)
    ph = np.unwrap(np.angle(X), axis=0)
    out = np.empty((wq.size, X.shape[1]), dtype=complex)
    for i in range(X.shape[1]):
        out[:, i] = np.interp(wq, w, mag[:, i]) * np.exp(1j * np.interp(wq, w, ph[:, i]))
    return out


def wave_excitation(
    hydro: xr.Dataset,
    t: Any,
    *,
    hs: float | None = None,
    tp: float | None = None,
    spectrum: str = "jonswap",
    gamma: float = 3.3,
    heading: float = 0.0,
    seed: int | None = None,
    regular: tuple[float, float] | None = None,
    dofs: Any = None,
    ramp: float = 0.0,
) -> xr.DataArray:
    """Wave excitation force τ_exc(t) from the data's excitation force and a wave.

    Parameters
    ----------
    hydro
        Hydrodynamic data with ``excitation_force`` (e^{−iωt}, per metre of wave amplitude).
    t
        Uniform, increasing times [s].
    hs, tp
        Significant wave height [m] and peak period [s] of an irregular sea.
    spectrum, gamma
        ``"jonswap"`` (peak enhancement ``gamma``) or ``"pm"``; see :func:`wave_spectrum`.
    heading
        Wave direction [rad], one of the data's ``wave_direction`` values.
    seed
        Seed of the random phases (numpy default_rng); the same seed gives the same sea.
    regular
        ``(amplitude [m], omega [rad/s])`` for a regular wave instead of a spectrum.
    dofs
        DOFs to return (default all of the data).
    ramp
        Duration [s] over which the wave (elevation and force) is faded in from zero by a
        half-cosine, ½ (1 − cos(π (t − t₀)/ramp)); 0 (default) starts the wave at full strength
        at t₀ = t[0]. A sudden start gives a DOF without restoring (surge, sway, yaw of a
        floating body) a velocity it keeps: a steady drift. A few peak periods (the command
        line's default is 3 Tp, or 3 periods of a regular wave) remove it.

    Returns
    -------
    xarray.DataArray
        (time, dof) [N | N m], with the wave elevation at the origin as coordinate
        ``wave_elevation`` [m] and attrs describing the sea (``ramp_s``: the ramp [s]).

    Notes
    -----
    Complex amplitudes follow Capytaine, x(t) = Re(X e^{−iωt}). A component of elevation
    η_k(t) = a_k cos(ω_k t − φ_k) = Re(a_k e^{iφ_k} e^{−iω_k t}) then exerts
    F_k(t) = Re(X(ω_k) a_k e^{iφ_k} e^{−iω_k t}), with a_k = √(2 S(ω_k) Δω) and φ_k uniform
    random on [0, 2π). The components are spaced Δω = 2π/(N dt) with N ≥ len(t), so the sea
    does not repeat within the record, and summed exactly by one FFT. X is interpolated
    between data frequencies in modulus and unwrapped phase; components outside the data
    band are left out (a :class:`HydroDataWarning` says so when they would carry more than
    5 % of the spectrum's variance).
    """
    tt, dt = _time_grid(t)
    try:
        ramp = float(ramp)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"ramp: expected a duration [s] >= 0, got {ramp!r}") from exc
    if not (np.isfinite(ramp) and ramp >= 0):
        raise ModelError(f"ramp: expected a duration [s] >= 0, got {ramp!r}")
    names = hydro[DIM_INFLUENCED].values if dofs is None else dofs
    dof_list = [str(d) for d in names]
    w, X = _excitation_at(hydro, float(heading), dof_list)
    attrs: dict[str, Any] = {
        "heading_rad": float(heading),
        "units": "N | N m",
        "time_convention": "exp(-i omega t)",
    }
    if regular is not None:
        F, eta = _regular_force(regular, w, X, tt, attrs)
    else:
        if hs is None or tp is None:
            raise ModelError(
                "wave_excitation: give hs= and tp= for an irregular sea, "
                "or regular=(amplitude, omega)"
            )
        F, eta = _irregular_force(w, X, tt, dt, len(dof_list), hs=hs, tp=tp, spectrum=spectrum,
                                  gamma=gamma, seed=seed, attrs=attrs)
    if ramp > 0:
        fade = _ramp(tt, ramp)
        F = F * fade[:, None]
        eta = eta * fade
    attrs["ramp_s"] = ramp
    return xr.DataArray(
        F,
        dims=("time", DIM_DOF),
        coords={
            "time": ("time", tt, {"units": "s"}),
            DIM_DOF: (DIM_DOF, dof_list),
            "wave_elevation": ("time", eta, {"units": "m"}),
        },
        name="force",
        attrs=attrs,
    )


def _regular_force(regular: Any, w: np.ndarray, X: np.ndarray, tt: np.ndarray,
                   attrs: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """(F, η) of a regular wave (amplitude [m], ω [rad/s]); records it in ``attrs``."""
    try:
        amp, wr = (float(x) for x in regular)
    except (TypeError, ValueError) as exc:
        raise ModelError("regular: expected (amplitude [m], omega [rad/s])") from exc
    if not (w[0] <= wr <= w[-1]):
        raise HydroDataError(
            f"regular wave omega = {wr} rad/s is outside the data band "
            f"[{w[0]}, {w[-1]}] rad/s"
        )
    Xr = _interp_complex(w, X, np.array([wr]))[0]
    ph = np.exp(-1j * wr * tt)
    F = np.real(np.outer(ph, amp * Xr))
    eta = amp * np.cos(wr * tt)
    attrs.update(wave="regular", amplitude=amp, omega=wr)
    return F, eta


def _irregular_force(w: np.ndarray, X: np.ndarray, tt: np.ndarray, dt: float, n_dof: int, *,
                     hs: float, tp: float, spectrum: str, gamma: float, seed: int | None,
                     attrs: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """(F, η) of a random-phase sea of the spectrum, summed by one FFT; records it in ``attrs``."""
    # N ≥ len(t), a fast FFT size: the record is (nearly) one period of the sea, so it
    # does not repeat and its variance is (nearly) the spectrum's
    N = int(scipy.fft.next_fast_len(tt.size))
    dw = 2 * np.pi / (N * dt)
    k = np.arange(N // 2)
    wk = k * dw
    inband = (wk >= w[0]) & (wk <= w[-1])
    S = wave_spectrum(wk, hs=hs, tp=tp, spectrum=spectrum, gamma=gamma)
    m0 = hs**2 / 16.0
    frac = float(np.sum(S[inband]) * dw / m0)
    if frac < 0.95:
        warnings.warn(
            f"only {frac:.1%} of the wave variance lies in the data band "
            f"[{w[0]:.4g}, {w[-1]:.4g}] rad/s (and below the Nyquist frequency "
            f"{np.pi / dt:.4g} rad/s); the excitation misses the rest",
            HydroDataWarning,
            stacklevel=3,  # the caller of wave_excitation
        )
    rng = np.random.default_rng(seed)
    phi = rng.uniform(0.0, 2 * np.pi, size=k.size)  # drawn for every bin: same seed, same sea
    a = np.sqrt(2.0 * S * dw)
    ki = k[inband]
    c_eta = np.zeros(N, dtype=complex)
    c_eta[ki] = a[ki] * np.exp(1j * phi[ki]) * np.exp(-1j * wk[ki] * tt[0])
    Xk = _interp_complex(w, X, wk[ki])
    cF = np.zeros((N, n_dof), dtype=complex)
    cF[ki] = c_eta[ki, None] * Xk
    F = np.real(np.fft.fft(cF, axis=0))[: tt.size]
    eta = np.real(np.fft.fft(c_eta))[: tt.size]
    attrs.update(
        wave="irregular",
        spectrum=spectrum,
        hs=float(hs),
        tp=float(tp),
        gamma=float(gamma if spectrum == "jonswap" else 1.0),
        seed=-1 if seed is None else int(seed),
        n_components=int(ki.size),
        domega=float(dw),
        variance_fraction_in_band=frac,
    )
    return F, eta


# ----------------------------------------------------------------------------- output


def write_motions(ds: xr.Dataset, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write a simulation result to NetCDF (``.nc``) or CSV (``.csv``), atomically.

    The CSV has one row per time and the columns ``time [s]``, then ``<dof> displacement
    [m|rad]``, ``<dof> velocity [m/s|rad/s]`` and ``<dof> force [N|N m]`` for every DOF.
    """
    from .io._files import atomic_output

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
