"""Fluid-memory kernels from the frequency-domain data: K(jω) (10), K(t) (9), K̂(t).

- :func:`kernel_response`: K(jω) = B(ω) + jω[A(ω) − A∞], eq. (10), of arrays: the one place
  the package forms K(jω) from the data (:func:`kernel_frequency_response` for a dataset).
- :func:`retardation_function`: K(t) = 2/π ∫ B(ω) cos(ωt) dω, eq. (9), by a quadrature that
  is exact for piecewise-linear B(ω), optionally extended beyond the last frequency by the
  asymptotic tail β/ω² of eq. (29), integrated in closed form.
- :func:`impulse_response`: K̂(t) = C e^{At} B of a fitted model, so that K(t) and K̂(t) can be
  compared (the distortion of section 7 made visible).
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import scipy.linalg
import scipy.special
import xarray as xr

from .conventions import DIM_INFLUENCED, DIM_OMEGA, DIM_RADIATING
from .errors import HydroDataError, ModelError

__all__ = [
    "kernel_response",
    "kernel_frequency_response",
    "retardation_function",
    "retardation_weights",
    "tail_coefficient",
    "impulse_response",
    "compare_kernels",
]

log = logging.getLogger(__name__)

#: Number of highest-frequency points used to fit the tail coefficient β of B ≈ β/ω² (29).
TAIL_POINTS = 3


def _ainf(hydro: xr.Dataset, added_mass_inf: Any) -> np.ndarray:
    n = hydro.sizes[DIM_INFLUENCED]
    if added_mass_inf is None:
        if "added_mass_inf" not in hydro:
            src = hydro.attrs.get("source_file") or "the dataset"
            raise HydroDataError(
                f"{src} has no added_mass_inf (A∞); pass added_mass_inf= (an ({n}, {n}) array), "
                "or identify it jointly with the fit (section 9)"
            )
        return np.asarray(hydro["added_mass_inf"].values, dtype=float)
    a = np.asarray(added_mass_inf, dtype=float)
    if a.shape != (n, n):
        raise HydroDataError(f"added_mass_inf must have shape ({n}, {n}), got {a.shape}")
    return a


def kernel_response(omega: Any, added_mass: Any, damping: Any, added_mass_inf: Any) -> np.ndarray:
    """K(jω) = B(ω) + jω (A(ω) − A∞), eq. (10)/(48) [SI].

    Parameters
    ----------
    omega
        Frequencies [rad/s], 1-D: the first axis of ``added_mass`` and ``damping``.
    added_mass, damping
        A(ω), B(ω) [SI], of shape (len(omega), ...) (one coupling, or a matrix per frequency).
    added_mass_inf
        A∞ [SI]: a number, or an array of the trailing shape of ``added_mass``.
    """
    A = np.asarray(added_mass, dtype=float)
    w = np.asarray(omega, dtype=float)
    w = w.reshape(w.shape + (1,) * (A.ndim - w.ndim))
    return np.asarray(damping, float) + 1j * w * (A - np.asarray(added_mass_inf, dtype=float))


def kernel_frequency_response(hydro: xr.Dataset, *, added_mass_inf: Any = None) -> xr.DataArray:
    """K(jω) = B(ω) + jω[A(ω) − A∞] at the data frequencies, eq. (10).

    Parameters
    ----------
    hydro
        Hydrodynamic dataset (:mod:`cummins.hydro`).
    added_mass_inf
        A∞ [SI], shape (n_dof, n_dof); default the dataset's ``added_mass_inf``.

    Returns
    -------
    xarray.DataArray
        Complex, dims (omega, influenced_dof, radiating_dof) [kg/s | kg m/s | kg m²/s].
    """
    ainf = _ainf(hydro, added_mass_inf)
    w = hydro[DIM_OMEGA].values
    A = hydro["added_mass"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values
    B = hydro["radiation_damping"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values
    K = kernel_response(w, A, B, ainf)
    return xr.DataArray(
        K,
        dims=(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING),
        coords={
            DIM_OMEGA: hydro[DIM_OMEGA],
            DIM_INFLUENCED: hydro[DIM_INFLUENCED].values,
            DIM_RADIATING: hydro[DIM_RADIATING].values,
        },
        name="kernel_frequency_response",
        attrs={
            "long_name": "K(jω) = B + jω(A − A∞), eq. (10)",
            "units": "kg/s | kg m/s | kg m^2/s",
        },
    )


def _sin_over_t(w: np.ndarray, t: np.ndarray) -> np.ndarray:
    """sin(ωt)/t, continuous at t = 0 (= ω); shape (len(t), len(w))."""
    return w[None, :] * np.sinc(np.outer(t, w) / np.pi)


def retardation_weights(omega: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Weights W with K(t) = W @ B: the exact integral (2/π)∫_{ω_0}^{ω_N} B cos(ωt) dω of B
    interpolated linearly between the nodes ``omega``.

    Parameters
    ----------
    omega
        Strictly increasing nodes [rad/s] (include 0 yourself if B(0) = 0 is meant).
    t
        Times [s], any order, ≥ 0 or not (K is even in t).

    Returns
    -------
    numpy.ndarray
        Shape (len(t), len(omega)).

    Notes
    -----
    On a segment [a, b] with slope s, ∫ f cos(ωt) dω = [f sin(ωt)/t + s cos(ωt)/t²]_a^b. The
    first terms telescope; the second is written as −2 s sin(mt)/t · sin(ht/2)/t with m the
    midpoint and h the length, which has no cancellation at small t (both factors are sinc
    functions) and the right limit at t = 0.
    """
    w = np.asarray(omega, dtype=float)
    tt = np.abs(np.asarray(t, dtype=float).ravel())
    if w.ndim != 1 or w.size < 2 or not np.all(np.diff(w) > 0):
        raise HydroDataError(
            "retardation_weights: omega must be 1-D, strictly increasing, >= 2 points"
        )
    h = np.diff(w)
    m = 0.5 * (w[1:] + w[:-1])
    # (nt, nseg): -2/h * sin(m t)/t * sin(h t / 2)/t, times the slope numerator (b_{k+1} - b_k)
    seg = -2.0 / h[None, :] * _sin_over_t(m, tt) * _sin_over_t(0.5 * h, tt)
    W = np.zeros((tt.size, w.size))
    W[:, 1:] += seg
    W[:, :-1] -= seg
    ends = _sin_over_t(w[[0, -1]], tt)
    W[:, 0] -= ends[:, 0]
    W[:, -1] += ends[:, 1]
    return (2.0 / np.pi) * W


def tail_coefficient(omega: np.ndarray, B: np.ndarray, *, points: int | None = None
                     ) -> np.ndarray:
    """β of the asymptotic tail B(ω) ≈ β/ω², eq. (29), least squares over the last points.

    Parameters
    ----------
    omega
        Frequencies [rad/s], increasing.
    B
        Damping, shape (n_ω, ...) [SI].
    points
        How many of the highest frequencies to fit; by default :data:`TAIL_POINTS`, or all
        of them when the data have fewer.

    Returns
    -------
    numpy.ndarray
        β with shape B.shape[1:] [SI · rad²/s²].
    """
    w = np.asarray(omega, dtype=float)
    Bv = np.asarray(B, dtype=float)
    k = min(TAIL_POINTS, w.size) if points is None else int(points)
    if k < 1 or k > w.size:
        raise HydroDataError(f"tail points must be between 1 and {w.size}, got {points}")
    x = w[-k:] ** -2.0
    Bl = Bv[-k:].reshape(k, -1)
    beta = (x @ Bl) / (x @ x)
    return beta.reshape(Bv.shape[1:])


def _tail_weights(omega_max: float, t: np.ndarray) -> np.ndarray:
    """(2/π) ∫_Ω^∞ cos(ωt)/ω² dω = (2/π)[cos(Ωt)/Ω − |t|(π/2 − Si(Ω|t|))], exact."""
    tt = np.abs(np.asarray(t, dtype=float).ravel())
    si, _ = scipy.special.sici(omega_max * tt)
    return (2.0 / np.pi) * (np.cos(omega_max * tt) / omega_max - tt * (0.5 * np.pi - si))


def retardation_function(
    hydro_or_omega_B: xr.Dataset | tuple[Any, Any],
    t: Any,
    *,
    tail: bool = False,
    tail_points: int | None = None,
    zero_start: bool = True,
) -> xr.DataArray | np.ndarray:
    """Retardation functions K(t) = 2/π ∫_0^∞ B(ω) cos(ωt) dω, eq. (9).

    Parameters
    ----------
    hydro_or_omega_B
        A hydrodynamic dataset (all couplings), or a tuple ``(omega, B)`` with B of shape
        (n_ω, ...) [SI].
    t
        Times [s].
    tail
        Extend B beyond the last frequency Ω by β/ω² (29), β fitted to the last
        ``tail_points`` values, and integrate the tail exactly (sine integral). Without it
        the integral stops at Ω, eq. (24), which distorts K(t) for all t, eq. (27).
    tail_points
        Points used to fit β (default: :func:`tail_coefficient`'s).
    zero_start
        Prepend B(0) = 0 when the data start above ω = 0 (true for zero speed: Table 2,
        property 1), so the segment [0, ω_1] is included, linear from 0.

    Returns
    -------
    xarray.DataArray or numpy.ndarray
        For a dataset: dims (time, influenced_dof, radiating_dof) with attrs ``tail``,
        ``omega_max`` and (with a tail) the β matrix ``tail_beta``. For a tuple: an array of
        shape (len(t), ...).

    Notes
    -----
    The quadrature is exact for B linear between the data points, so the only errors are the
    data's own (their spacing and the cut-off Ω, section 7); rectangle or trapezoid rules on
    the product B(ω) cos(ωt) instead lose accuracy for t ≳ 1/Δω.

    References
    ----------
    T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of
    radiation-force models of ships and offshore structures", Modeling, Identification and
    Control 30(1):1-15.

    Examples
    --------
    K(t) of the bundled semi-submersible from its damping; K_ii(0) = 2/π ∫ B_ii dω > 0, since
    the damping of a DOF on itself takes energy out:

    >>> import numpy as np
    >>> import cummins
    >>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))
    >>> K = cummins.retardation_function(hydro, np.linspace(0.0, 30.0, 301))
    >>> K.dims, K.shape
    (('time', 'influenced_dof', 'radiating_dof'), (301, 6, 6))
    >>> bool(K.sel(influenced_dof="Heave", radiating_dof="Heave")[0] > 0)
    True
    """
    if isinstance(hydro_or_omega_B, xr.Dataset):
        hydro = hydro_or_omega_B
        w = np.asarray(hydro[DIM_OMEGA].values, dtype=float)
        B = hydro["radiation_damping"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values
    else:
        try:
            w, B = hydro_or_omega_B
        except (TypeError, ValueError) as exc:
            raise HydroDataError(
                "retardation_function: pass a hydrodynamic dataset or a tuple (omega, B)"
            ) from exc
        hydro = None
        w = np.asarray(w, dtype=float).ravel()
        B = np.asarray(B, dtype=float)
        if B.shape[:1] != w.shape:
            raise HydroDataError(f"B must have shape (len(omega)={w.size}, ...), got {B.shape}")
    if w.size < 2 or not np.all(np.diff(w) > 0) or w[0] < 0 or not np.all(np.isfinite(w)):
        raise HydroDataError("omega must be finite, >= 0, strictly increasing, with >= 2 points")
    tt = np.asarray(t, dtype=float)
    if tt.ndim > 1 or not np.all(np.isfinite(tt)):
        raise HydroDataError("t must be a finite 1-D array of times [s]")
    tt = np.atleast_1d(tt)
    wq, Bq = w, B
    if zero_start and w[0] > 0:
        wq = np.concatenate([[0.0], w])
        Bq = np.concatenate([np.zeros((1, *B.shape[1:])), B], axis=0)
    Wt = retardation_weights(wq, tt)
    K = np.tensordot(Wt, Bq, axes=(1, 0))
    beta = None
    if tail:
        beta = tail_coefficient(w, B, points=tail_points)
        K = K + np.multiply.outer(_tail_weights(w[-1], tt), beta)
    if hydro is None:
        return K
    attrs: dict[str, Any] = {
        "long_name": "retardation function K(t), eq. (9)",
        "units": "kg/s^2 | kg m/s^2 | kg m^2/s^2",
        "omega_max": float(w[-1]),
        "tail": int(bool(tail)),
    }
    if beta is not None:
        attrs["tail_beta"] = beta.tolist()
    return xr.DataArray(
        K,
        dims=("time", DIM_INFLUENCED, DIM_RADIATING),
        coords={
            "time": ("time", tt, {"units": "s"}),
            DIM_INFLUENCED: hydro[DIM_INFLUENCED].values,
            DIM_RADIATING: hydro[DIM_RADIATING].values,
        },
        name="retardation_function",
        attrs=attrs,
    )


def _abc(obj: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    from .models import CouplingFit, RadiationFit, RadiationModel
    from .realize import as_radiation_model

    if isinstance(obj, CouplingFit):
        return obj.A, obj.B, obj.C, "siso"
    if isinstance(obj, (RadiationModel, RadiationFit)):
        rm = as_radiation_model(obj)
        return rm.A, rm.B, rm.C, "mimo"
    if isinstance(obj, tuple) and len(obj) >= 3:
        A, B, C = (np.atleast_2d(np.asarray(x, dtype=float)) for x in obj[:3])
        return A, B, C, "mimo"
    raise ModelError(
        f"impulse_response: expected a CouplingFit, RadiationFit, RadiationModel or (A, B, C), "
        f"got {type(obj).__name__}"
    )


def impulse_response(fit_or_model: Any, t: Any) -> np.ndarray | xr.DataArray:
    """K̂(t) = C e^{At} B of a fitted fluid-memory model (its impulse response, D = 0).

    Parameters
    ----------
    fit_or_model
        A :class:`~cummins.models.CouplingFit` (returns shape (n_t,)), a
        :class:`~cummins.models.RadiationFit` or :class:`~cummins.models.RadiationModel`
        (returns a DataArray (time, influenced_dof, radiating_dof)), or a tuple (A, B, C).
    t
        Times [s], ≥ 0.

    Returns
    -------
    numpy.ndarray or xarray.DataArray
        K̂(t) [SI].

    Notes
    -----
    Uses one eigendecomposition A = V Λ V⁻¹ when V is well conditioned (K̂(t) = C V e^{Λt}
    V⁻¹ B, exact), and otherwise steps the state from one time to the next with the matrix
    exponential of each increment (:func:`_stepped_impulse`).
    """
    A, B, C, kind = _abc(fit_or_model)
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    if tt.ndim != 1 or not np.all(np.isfinite(tt)) or (tt < 0).any():
        raise ModelError("impulse_response: t must be a 1-D array of finite times >= 0 [s]")
    n = A.shape[0]
    if n == 0:
        out = np.zeros((tt.size, C.shape[0], B.shape[1]))
    else:
        lam, V = np.linalg.eig(A)
        if np.isfinite(np.linalg.cond(V)) and np.linalg.cond(V) < 1e8:
            CV = C @ V
            ViB = np.linalg.solve(V, B.astype(complex))
            E = np.exp(np.outer(tt, lam))  # (nt, n)
            out = np.einsum("ok,tk,ki->toi", CV, E, ViB).real
        else:
            out = _stepped_impulse(A, B, C, tt)
    if kind == "siso":
        return out[:, 0, 0]
    dofs = getattr(fit_or_model, "dofs", None)
    if dofs is None:
        return out
    return xr.DataArray(
        out,
        dims=("time", DIM_INFLUENCED, DIM_RADIATING),
        coords={
            "time": ("time", tt, {"units": "s"}),
            DIM_INFLUENCED: list(dofs),
            DIM_RADIATING: list(dofs),
        },
        name="impulse_response",
        attrs={
            "long_name": "K̂(t) = C exp(At) B of the fitted model",
            "units": "kg/s^2 | kg m/s^2 | kg m^2/s^2",
        },
    )


def _stepped_impulse(A: np.ndarray, B: np.ndarray, C: np.ndarray, t: np.ndarray) -> np.ndarray:
    """C e^{At} B at the times ``t`` (any order), X(t_k) = e^{A(t_k − t_{k−1})} X(t_{k−1}) from
    X(0) = B over the sorted times, one matrix exponential per distinct increment.

    The exponential of A·t itself at a late time is not usable when V of A = V Λ V⁻¹ is ill
    conditioned (a companion realisation of order 20-30 with close poles): its scaling and
    squaring multiplies rounding by up to e^{‖A‖t} (the IEA semi's sway fitted at order 30 gave
    |K̂| = 6e19 at t = 118 s, where its true K̂(t) has decayed below 1e6). Stepping needs the
    exponential of the increment only, whose norm is small, and propagates the decaying state."""
    # a diagonal similarity first: it changes no response and brings ‖A‖ down (companion forms)
    _, (sc, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    A, B, C = A * (sc[None, :] / sc[:, None]), B / sc[:, None], C * sc[None, :]
    order = np.argsort(t, kind="stable")
    out = np.empty((t.size, C.shape[0], B.shape[1]))
    X = B.astype(float)
    prev = 0.0
    steps: dict[float, np.ndarray] = {}
    scale = max(float(np.max(t)), 1.0)
    for k in order:
        d = float(t[k]) - prev
        if d > 0:
            key = round(d / scale, 12)  # a uniform grid's increments differ by rounding only
            Phi = steps.get(key)
            if Phi is None:
                Phi = steps[key] = scipy.linalg.expm(A * d)
            X = Phi @ X
            prev = float(t[k])
        out[k] = C @ X
    return out


def compare_kernels(
    fit_or_model: Any, hydro: xr.Dataset, t: Any, *, tail: bool = False
) -> xr.Dataset:
    """K(t) from the data (9) beside K̂(t) of the model, the distortion of section 7 made visible.

    Parameters
    ----------
    fit_or_model
        A RadiationFit or RadiationModel (DOFs a subset of the data's).
    hydro
        The data.
    t
        Times [s], ≥ 0.
    tail
        Extend the data with the asymptotic tail (29) when forming K(t).

    Returns
    -------
    xarray.Dataset
        ``K`` and ``K_hat`` over (time, influenced_dof, radiating_dof) and ``relerr``
        (influenced_dof, radiating_dof) = ‖K_ij − K̂_ij‖₂ / ‖K_ij‖₂ over t (NaN where K_ij ≡ 0).

    Notes
    -----
    K(t) by (24) is the true kernel seen through the window of the finite data band (27), so a
    difference here is not all model error: the model K̂ was fitted to K(jω) on the band and
    continues beyond it with its own high-frequency behaviour.
    """
    Kh = impulse_response(fit_or_model, t)
    if not isinstance(Kh, xr.DataArray):
        raise ModelError("compare_kernels: pass a RadiationFit or RadiationModel (with DOF names)")
    dofs = [str(d) for d in Kh[DIM_INFLUENCED].values]
    Kd = retardation_function(hydro, Kh["time"].values, tail=tail)
    assert isinstance(Kd, xr.DataArray)
    known = [str(d) for d in Kd[DIM_INFLUENCED].values]
    missing = [d for d in dofs if d not in known]
    if missing:
        raise HydroDataError(
            f"compare_kernels: the data have no DOFs {missing} (they have {known})"
        )
    Kd = Kd.sel({DIM_INFLUENCED: dofs, DIM_RADIATING: dofs})
    num = (((Kd - Kh) ** 2).sum("time")) ** 0.5
    den = ((Kd**2).sum("time")) ** 0.5
    rel = xr.where(den > 0, num / den.where(den > 0), np.nan)
    return xr.Dataset(
        {"K": Kd, "K_hat": Kh, "relerr": rel},
        attrs={"tail": int(bool(tail)), "omega_max": Kd.attrs.get("omega_max", np.nan)},
    )
