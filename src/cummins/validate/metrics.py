"""Fit quality of a fluid-memory model (section 6): Â(ω), B̂(ω) and the fit metrics (relerrK, R²)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ModelError
from ..kernels import impulse_response, kernel_response, retardation_function, tail_coefficient
from ..lti import evaluate

__all__ = ["fit_metrics", "added_mass_damping", "r_squared", "relative_error", "kernel_agreement"]


def r_squared(x: np.ndarray, xhat: np.ndarray) -> float:
    """R² = 1 − Σ(x − x̂)² / Σ(x − x̄)² (1 is perfect; can be negative).

    A constant x (zero variance) gives 1 if it is reproduced exactly and −inf otherwise.
    """
    x = np.asarray(x, dtype=float)
    xhat = np.asarray(xhat, dtype=float)
    ss_res = float(np.sum((x - xhat) ** 2))
    ss_tot = float(np.sum((x - x.mean()) ** 2))
    if ss_tot == 0.0:
        return 1.0 if ss_res == 0.0 else -np.inf
    return 1.0 - ss_res / ss_tot


def relative_error(x: np.ndarray, xhat: np.ndarray) -> float:
    """‖x − x̂‖₂ / ‖x‖₂ (inf when x is zero and x̂ is not)."""
    x = np.asarray(x)
    xhat = np.asarray(xhat)
    num = float(np.linalg.norm(x - xhat))
    den = float(np.linalg.norm(x))
    if den == 0.0:
        return 0.0 if num == 0.0 else np.inf
    return num / den


def added_mass_damping(
    omega: np.ndarray, K_hat: np.ndarray, added_mass_inf: float
) -> tuple[np.ndarray, np.ndarray]:
    """Â(ω) = Im{K̂(jω)/ω} + A∞ (52) and B̂(ω) = Re{K̂(jω)} (53) [SI]."""
    w = np.asarray(omega, dtype=float)
    kh = np.asarray(K_hat, dtype=complex)
    return np.imag(kh / w) + float(added_mass_inf), np.real(kh)


def fit_metrics(
    omega: Any,
    added_mass: Any,
    damping: Any,
    added_mass_inf: float,
    model: Any,
    *,
    K: Any = None,
) -> dict[str, float]:
    """R2A, R2B, relerrK, relerrA, relerrB of a model on the fitted frequencies.

    Parameters
    ----------
    omega
        The fitted frequencies [rad/s].
    added_mass, damping
        Data A(ω), B(ω) at ``omega`` [SI].
    added_mass_inf
        A∞ used to form K(jω) = B + jω(A − A∞) (10)/(48) [SI].
    model
        K̂(jω) at ``omega`` (complex array), a ``(num, den)`` pair of descending coefficients,
        or an object with ``frequency_response(omega)`` (e.g. a CouplingFit).
    K
        K(jω) data; default formed from A, B and A∞ by (48).

    Returns
    -------
    dict
        ``R2A``, ``R2B`` (1 − Σ(x − x̂)²/Σ(x − x̄)²), ``relerrK`` = ‖K − K̂‖₂/‖K‖₂,
        ``relerrA`` = ‖A − Â‖₂/‖A‖₂, ``relerrB`` = ‖B − B̂‖₂/‖B‖₂, with Â, B̂ by (52)-(53).
    """
    w = np.asarray(omega, dtype=float)
    A = np.asarray(added_mass, dtype=float)
    B = np.asarray(damping, dtype=float)
    if w.ndim != 1 or A.shape != w.shape or B.shape != w.shape:
        raise ModelError(
            f"omega, added_mass and damping must be 1-D of equal length, got {w.shape}, "
            f"{A.shape}, {B.shape}"
        )
    if hasattr(model, "frequency_response"):
        kh = np.asarray(model.frequency_response(w), dtype=complex)
    elif isinstance(model, tuple) and len(model) == 2:
        kh = evaluate(np.asarray(model[0], float), np.asarray(model[1], float), w)
    else:
        kh = np.asarray(model, dtype=complex)
    if kh.shape != w.shape:
        raise ModelError(f"model response has shape {kh.shape}, expected {w.shape}")
    Kd = kernel_response(w, A, B, added_mass_inf) if K is None else np.asarray(K, dtype=complex)
    Ahat, Bhat = added_mass_damping(w, kh, added_mass_inf)
    return {
        "R2A": r_squared(A, Ahat),
        "R2B": r_squared(B, Bhat),
        "relerrK": relative_error(Kd, kh),
        "relerrA": relative_error(A, Ahat),
        "relerrB": relative_error(B, Bhat),
    }


#: Time samples of :func:`kernel_agreement` over 0 … 2π/ω_min (the longest period of the data).
KERNEL_TIMES = 1001
#: Points per data interval at which :func:`kernel_agreement` integrates |B − B̂| in the band.
KERNEL_SUBDIVISIONS = 20


def kernel_agreement(fit: Any, omega: Any, damping: Any, *, t: Any = None) -> dict[str, Any]:
    """K̂(t) of a coupling model against K(t) of its data with the tail of eq. (29), t = 0 included.

    Parameters
    ----------
    fit
        A :class:`~cummins.models.CouplingFit`.
    omega, damping
        The data the model was fitted to [rad/s, SI] (B at those frequencies).
    t
        Times [s] (default :data:`KERNEL_TIMES` points over 0 … 2π/ω_min).

    Returns
    -------
    dict
        ``max_error`` = max_t |K(t) − K̂(t)| / max_t |K(t)|, ``error_t0`` (the same at t = 0),
        ``K_hat0_over_K0`` = K̂(0)/K(0), ``tolerance`` and its three parts ``misfit_share``,
        ``tail_share`` and ``tail_difference_share``, and ``agrees`` = max_error ≤ tolerance.

    Notes
    -----
    K(t) = (2/π) ∫ B(ω) cos(ωt) dω (9) of the data is taken with B linear between the points,
    from B(0) = 0, and beyond the last frequency Ω with the tail β/ω² of (29), β fitted to the
    last points (:func:`cummins.kernels.retardation_function`). Then for every t

        |K(t) − K̂(t)| ≤ (2/π) ∫_0^Ω |B − B̂| dω + (2/π) ∫_Ω^∞ |β/ω² − B̂| dω.

    The tolerance is, relative to max_t |K(t)| (= K(0) for a diagonal coupling):

    - ``misfit_share``: the first term, exactly (the piecewise-linear B of the data against
      B̂ on :data:`KERNEL_SUBDIVISIONS` points per data interval, so that it holds the data's
      own interpolation error on a coarse grid as well as the misfit at the points);
    - ``tail_difference_share``: the second term for a model that decays past Ω as the
      relative degree one of Table 2 lets it, B̂(ω) = B̂(Ω) Ω²/ω², i.e. (2/π) Ω |B̂(Ω) − β/Ω²|:
      it depends on the model only through its value at Ω, so a resonance past the band or a
      pole far beyond it buys no tolerance;
    - ``tail_share``: (2/π) |β|/Ω, the tail's own share of K(0), since the tail is an
      estimate (the model may miss it or double it).

    A damping hump past the band (issue 19: semisub surge, whose K̂(0) was ≈ 1.9 K(0) of the
    data without the tail) adds its area to K̂(0) and leaves the tolerance. Where the data
    end while B is still large (the semisub, B(Ω) ≈ 0.36 max B), the tail share is large:
    the data do not determine K(t) at small t better than that.
    """
    w = np.asarray(omega, dtype=float)
    B = np.asarray(damping, dtype=float)
    o = np.argsort(w)
    w, B = w[o], B[o]
    if t is None:
        t = np.linspace(0.0, 2.0 * np.pi / w[0], KERNEL_TIMES)
    tt = np.asarray(t, dtype=float)
    K = np.asarray(retardation_function((w, B), tt, tail=True))
    Kh = np.asarray(impulse_response(fit, tt))
    beta = float(tail_coefficient(w, B))
    scale = float(np.abs(K).max())
    # the in-band term on a fine grid: B linear between the data points (what K(t) of the
    # data integrates) against the model's B̂ between them
    wz = np.concatenate([[0.0], w]) if w[0] > 0 else w
    Bz = np.concatenate([[0.0], B]) if w[0] > 0 else B
    u = np.linspace(0.0, 1.0, KERNEL_SUBDIVISIONS + 1)[:-1]
    wf = np.concatenate([(wz[:-1, None] + u[None, :] * np.diff(wz)[:, None]).ravel(), wz[-1:]])
    dB = np.abs(np.interp(wf, wz, Bz) - fit.damping(wf))
    misfit = 2.0 / np.pi * float(np.trapezoid(dB, wf))
    tail = 2.0 / np.pi * abs(beta) / float(w[-1])
    # the two tails continued as 1/ω² from Ω, the model's from its own value there
    wm = float(w[-1])
    tails = 2.0 / np.pi * wm * abs(float(fit.damping(np.array([wm]))[0]) - beta / wm**2)
    if not scale > 0:
        return {"max_error": 0.0, "error_t0": 0.0, "K_hat0_over_K0": float("nan"),
                "tolerance": 0.0, "misfit_share": 0.0, "tail_share": 0.0,
                "tail_difference_share": 0.0, "agrees": True}
    err = np.abs(K - Kh) / scale
    i0 = int(np.argmin(np.abs(tt)))
    tol = (misfit + tail + tails) / scale
    return {
        "max_error": float(err.max()),
        "error_t0": float(err[i0]),
        "K_hat0_over_K0": float(Kh[i0] / K[i0]) if K[i0] != 0 else float("nan"),
        "tolerance": float(tol),
        "misfit_share": float(misfit / scale),
        "tail_share": float(tail / scale),
        "tail_difference_share": float(tails / scale),
        "agrees": bool(err.max() <= tol),
    }
