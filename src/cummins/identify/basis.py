"""The real partial-fraction basis of a set of poles, and the small least-squares solves the
Sanathanan–Koerner iterations build on it (:mod:`cummins.identify.core`, :mod:`.joint`).

A real pole a contributes 1/(s − a); a complex pair a, ā contributes 1/(s − a) + 1/(s − ā) and
j/(s − a) − j/(s − ā), so that a model K̂ = Σ c_k φ_k with real coefficients is real, and
(c1, c2) stand for the residue c1 + j c2 at a.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.linalg.lapack

from ..errors import FitError

__all__ = ["split_poles", "pf_basis", "basis_at_zero", "poles_and_residues", "nullspace_row",
           "lstsq", "weighted_stack", "real_stack", "norm2"]


def split_poles(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real poles and one of each complex-conjugate pair (Im > 0)."""
    p = np.asarray(p, dtype=complex)
    a = np.abs(p)
    scale = max(float(a.max()), 1e-300) if p.size else 1.0
    im = p.imag
    is_real = np.abs(im) <= 1e-12 * scale
    real = np.sort(p.real[is_real])
    up = ~is_real & (im > 0)
    if 2 * np.count_nonzero(up) != p.size - np.count_nonzero(is_real):
        raise FitError("poles are not in complex-conjugate pairs (internal error)")
    upper = p[up]
    # (argsort of |upper|: the same values as np.abs(upper), taken from the one abs above)
    upper = upper[np.argsort(a[up])]
    return real, upper


def pf_basis(s: np.ndarray, real: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Columns φ_k(s) of the real partial-fraction basis, shape (len(s), n).

    Real pole a: 1/(s − a). Pair a, ā: 1/(s − a) + 1/(s − ā) and j/(s − a) − j/(s − ā), so
    that real coefficients (c1, c2) stand for the residue c1 + j c2 at a.
    """
    cols = [1.0 / (s[:, None] - real[None, :])]
    if upper.size:
        d1 = 1.0 / (s[:, None] - upper[None, :])
        d2 = 1.0 / (s[:, None] - np.conj(upper)[None, :])
        pair = np.empty((s.size, 2 * upper.size), dtype=complex)
        pair[:, 0::2] = d1 + d2
        pair[:, 1::2] = 1j * (d1 - d2)
        cols.append(pair)
    return np.concatenate(cols, axis=1)


def basis_at_zero(real: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """φ_k(0) (real), the row of the constraint K̂(0) = 0 (the operations of :func:`pf_basis`
    at s = 0, without its general layout)."""
    r0 = (1.0 / (0j - real)).real
    if not upper.size:
        return r0
    d1 = 1.0 / (0j - upper)
    d2 = 1.0 / (0j - np.conj(upper))
    out = np.empty(real.size + 2 * upper.size)
    out[: real.size] = r0
    out[real.size :: 2] = (d1 + d2).real
    out[real.size + 1 :: 2] = (1j * (d1 - d2)).real
    return out


def poles_and_residues(
    c: np.ndarray, real: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    nr = real.size
    cr = c[:nr]
    cp = c[nr:].reshape(-1, 2)
    res_up = cp[:, 0] + 1j * cp[:, 1]
    poles = np.concatenate([real.astype(complex), np.column_stack([upper, np.conj(upper)]).ravel()])
    res = np.concatenate([cr.astype(complex), np.column_stack([res_up, np.conj(res_up)]).ravel()])
    return poles, res


def nullspace_row(a: np.ndarray) -> np.ndarray:
    """Orthonormal basis Z (n × (n−1)) of {x : a·x = 0} (a Householder reflection of a)."""
    n = a.size
    v = np.array(a, dtype=float)
    norm = norm2(v)
    if norm == 0.0:
        return np.eye(n)[:, 1:]
    v[0] += np.copysign(norm, v[0])
    # columns 1.. of I − (2 / v·v) v vᵀ (only those are needed)
    # (the same operations as np.eye(n) - c * np.outer(v, v), bit for bit)
    H = -((2.0 / float(v @ v)) * (v[:, None] * v[None, 1:]))
    H[np.arange(1, n), np.arange(n - 1)] += 1.0
    return H


def norm2(v: np.ndarray) -> float:
    """‖v‖₂ of a real 1-D array: what ``numpy.linalg.norm(v)`` computes (sqrt(v·v)), without
    its dispatch (the SK iterations take thousands of these tiny norms per vessel)."""
    return float(np.sqrt(v.dot(v)))


def lstsq(M: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Least squares by column-pivoted QR (LAPACK gelsy) on a column-scaled real matrix.

    Never the normal equations (38): their condition number is the square of the matrix's.
    Pivoted QR also copes with rank deficiency (e.g. two nearly equal poles), 2-3× faster than
    the SVD for these small dense systems.
    """
    # (numpy.linalg.norm(M, axis=0) of a real M, without its dispatch)
    norms = np.sqrt(np.add.reduce(M * M, axis=0))
    if not (np.isfinite(norms).all() and np.isfinite(rhs).all()) and not (
            np.isfinite(M).all() and np.isfinite(rhs).all()):
        raise np.linalg.LinAlgError("non-finite entries in the least-squares system")
    norms[norms == 0] = 1.0
    m, n = M.shape
    if m < n or rhs.ndim != 1:
        x, *_ = scipy.linalg.lstsq(M / norms, rhs, lapack_driver="gelsy", check_finite=False)
        return x / norms
    # LAPACK gelsy called directly, as scipy.linalg.lstsq does it (same cond = eps, same
    # workspace): the wrapper's checks cost a third of the solve for these small systems,
    # which the SK iterations solve thousands of times per vessel
    lwork = _gelsy_lwork(m, n)
    _, x, _, _, info = _GELSY(M / norms, rhs[:, None], np.zeros((n, 1), dtype=np.int32),
                              _EPS, lwork, True, False)
    if info != 0:
        raise np.linalg.LinAlgError(f"LAPACK gelsy failed (info = {info})")
    return x[:n, 0] / norms


_GELSY, _GELSY_LWORK = scipy.linalg.lapack.get_lapack_funcs(("gelsy", "gelsy_lwork"),
                                                            (np.zeros((1, 1)),))
_EPS = float(np.finfo(float).eps)
_LWORK: dict[tuple[int, int], int] = {}


def _gelsy_lwork(m: int, n: int) -> int:
    key = (m, n)
    if key not in _LWORK:
        work, info = _GELSY_LWORK(m, n, 1, _EPS)
        _LWORK[key] = max(int(work), 1) if info == 0 else max(1, 2 * m * n + n)
    return _LWORK[key]


def weighted_stack(Mc: np.ndarray, sw: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Weighted real-stacked form [w_re Re; w_im Im] (rows l of the real and imaginary parts)."""
    shape = (-1,) + (1,) * (Mc.ndim - 1)
    return np.concatenate([sw[0].reshape(shape) * Mc.real, sw[1].reshape(shape) * Mc.imag], axis=0)


def real_stack(Mc: np.ndarray) -> np.ndarray:
    """Real-stacked form [Re; Im] of a complex system."""
    return np.concatenate([Mc.real, Mc.imag], axis=0)
