"""Fit quality of a fluid-memory model (section 6): Â(ω), B̂(ω) and the fit metrics (relerrK, R²)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ModelError

__all__ = ["fit_metrics", "added_mass_damping", "r_squared", "relative_error"]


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
        from ..identify.core import evaluate

        kh = evaluate(np.asarray(model[0], float), np.asarray(model[1], float), w)
    else:
        kh = np.asarray(model, dtype=complex)
    if kh.shape != w.shape:
        raise ModelError(f"model response has shape {kh.shape}, expected {w.shape}")
    Kd = B + 1j * w * (A - float(added_mass_inf)) if K is None else np.asarray(K, dtype=complex)
    Ahat, Bhat = added_mass_damping(w, kh, added_mass_inf)
    return {
        "R2A": r_squared(A, Ahat),
        "R2B": r_squared(B, Bhat),
        "relerrK": relative_error(Kd, kh),
        "relerrA": relative_error(A, Ahat),
        "relerrB": relative_error(B, Bhat),
    }
