"""Transfer function -> state space, and the MIMO assembly of all couplings (eq. (20)).

Realisations are built in a real block-diagonal (modal) form when the poles are distinct,
which stays well conditioned at high orders, and in a balanced companion form otherwise.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .errors import ModelError

__all__ = ["realize"]


def _companion(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, ...]:
    n = den.size - 1
    A = np.zeros((n, n))
    A[0, :] = -den[1:]
    if n > 1:
        A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = np.zeros((1, n))
    C[0, n - num.size :] = num
    # Diagonal similarity that balances A (scales states, not the transfer function).
    _, (scale, perm) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    T = np.diag(scale)
    Ti = np.diag(1.0 / scale)
    return Ti @ A @ T, Ti @ B, C @ T


def _modal(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, ...] | None:
    """Real modal realisation from poles and residues; None if poles are (nearly) repeated."""
    p = np.roots(den)
    n = p.size
    if n == 0:
        return None
    sep = np.where(np.eye(n, dtype=bool), np.inf, np.abs(p[:, None] - p[None, :]))
    if sep.min() < 1e-6 * max(np.abs(p).max(), 1e-300):
        return None
    dden = np.polyder(den)
    r = np.polyval(num, p) / np.polyval(dden, p)
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    C = np.zeros((1, n))
    used = np.zeros(n, dtype=bool)
    k = 0
    tol = 1e-9 * max(np.abs(p).max(), 1.0)
    for i in range(n):
        if used[i]:
            continue
        if abs(p[i].imag) <= tol:
            A[k, k] = p[i].real
            B[k, 0] = 1.0
            C[0, k] = r[i].real
            used[i] = True
            k += 1
            continue
        # pair with its conjugate
        dist = np.abs(p - np.conj(p[i]))
        dist[used] = np.inf
        dist[i] = np.inf
        j = int(np.argmin(dist))
        used[i] = used[j] = True
        s, w = p[i].real, abs(p[i].imag)
        ri = r[i] if p[i].imag > 0 else r[j]
        # r/(s-p) + conj(r)/(s-conj p) realised with A = [[s, w], [-w, s]], B = [0; 2] ...
        A[k : k + 2, k : k + 2] = [[s, w], [-w, s]]
        B[k, 0], B[k + 1, 0] = 0.0, 2.0
        C[0, k], C[0, k + 1] = -ri.imag, ri.real
        # check: C (sI-A)^-1 B = 2[(s-σ)Re r - ω Im r]/((s-σ)^2+ω^2) = r/(s-p)+c.c.
        k += 2
    return A, B, C


def realize(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A state-space realisation (A, B, C, D) of the strictly proper num(s)/den(s).

    Parameters
    ----------
    num, den
        Coefficients in descending powers of s; ``den`` monic (it is normalised if not),
        deg(num) < deg(den).

    Returns
    -------
    A, B, C, D
        n×n, n×1, 1×n and the 1×1 zero matrix.
    """
    num = np.trim_zeros(np.atleast_1d(np.asarray(num, dtype=float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=float)), "f")
    if den.size < 2:
        raise ModelError("den must have degree >= 1")
    if num.size == 0:
        num = np.zeros(1)
    num, den = num / den[0], den / den[0]
    if num.size >= den.size:
        raise ModelError(
            f"num/den must be strictly proper: deg num = {num.size - 1}, deg den = {den.size - 1}"
        )
    modal = _modal(num, den)
    A, B, C = modal if modal is not None else _companion(num, den)
    return A, B, C, np.zeros((1, 1))
