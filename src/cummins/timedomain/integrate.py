"""Exact integration of the Cummins state space (matrix exponential, zero- or first-order
hold): :func:`simulate`, :func:`free_decay`, and what is read off a result
(:func:`mechanical_energy`, :func:`drift`).

Results are :class:`xarray.Dataset` over ``time`` and ``dof`` with variables
``displacement`` [m | rad], ``velocity`` [m/s | rad/s] and ``force`` [N | N m].
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import scipy.linalg
import xarray as xr

from ..conventions import is_rotation
from ..errors import DriftWarning, ModelError, PassivityWarning
from ..models import CumminsModel
from ._common import DIM_DOF, force_array, result_dataset, time_grid, vector_arg
from .assemble import cummins_state_space

__all__ = ["discretize", "simulate", "drift", "free_decay", "mechanical_energy"]


#: Steps per block of the batched state-space propagation (see :func:`_propagate`).
BLOCK_STEPS = 32


#: A DOF without restoring drifts when the mean or the trend of its displacement over the
#: record exceeds this many standard deviations of its motion about that trend (see :func:`drift`).
DRIFT_BOUND = 3.0


#: A DOF counts as without restoring when its natural frequency is below this fraction of the
#: body's highest one (see :func:`drift`).
FREE_RATIO = 1e-3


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
    tt, dt = time_grid(t)
    dofs = list(model.dofs)
    n = len(dofs)
    F = force_array(force, tt, dofs)
    A, B, _, _ = cummins_state_space(model)
    _warn_if_unstable(A)
    Phi, G0, G1 = discretize(A, B, dt, hold=hold)
    z0 = np.zeros(A.shape[0])
    z0[:n] = vector_arg("x0", x0, n)
    z0[n : 2 * n] = vector_arg("v0", v0, n)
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
    ds = result_dataset(dofs, tt, Y[:, :n], Y[:, n : 2 * n], F, attrs)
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
