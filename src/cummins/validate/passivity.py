"""Exact passivity tests and passivity enforcement of fluid-memory models (8.3.5, A.5).

Property 5 of Table 2: the map ξ̇ ↦ μ is passive, i.e. K̂(s) is positive real. For a stable
K̂ this is ``Φ(jω) = K̂(jω) + K̂(jω)^H ⪰ 0`` for every 0 < ω < ∞ (appendix A.5); for one
coupling it reads Re K̂_ii(jω) ≥ 0, the test (47) of the paper, which the paper only samples.

Here the test is exact over the whole axis: the frequencies where an eigenvalue of Φ(jω) can
change sign are the imaginary-axis zeros of det Φ(s), with Φ(s) = K̂(s) + K̂(−s)ᵀ, found as the
finite eigenvalues of a generalised (Hamiltonian-type) eigenvalue problem; between two
consecutive such frequencies the inertia of Φ(jω) is constant, so one evaluation per interval
decides the sign everywhere, including the two unbounded intervals next to ω = 0 and ω = ∞.

Public functions
----------------
siso_passivity(num, den)
    Exact test of one coupling, violation bands of Re K̂(jω) < 0.
enforce_siso_passivity(A, B, C, omega, K)
    Smallest weighted change of the residues (C) that makes one coupling passive.
check_passivity(model)
    Exact test of the whole MIMO model (issue 8).
enforce_passivity(model_or_fit, ...)
    MIMO enforcement on the output matrix C.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from ..errors import FitError, ModelError, PassivityWarning

__all__ = [
    "SisoPassivity",
    "siso_passivity",
    "siso_passivity_ss",
    "enforce_siso_passivity",
]

log = logging.getLogger(__name__)

#: A negative value of Re K̂ (or of an eigenvalue of K̂ + K̂^H) counts as a violation only below
#: ``-RTOL * peak`` with peak = max_ω |K̂(jω)|: evaluating a realisation in double precision
#: carries a relative error of ~1e-14…1e-12 of the peak (more for high orders), so a model that
#: touches zero exactly (K̂(0) = 0, tangency) must not be flagged by roundoff. 1e-10 keeps four
#: decades of headroom above that and is far below any violation that matters physically (the
#: violations found in BEM-based fits are 1e-4…1e-2 of the peak, DESIGN.md).
RTOL = 1e-10


# --------------------------------------------------------------------------------------------
# shared machinery: state-space responses, imaginary-axis zeros of Φ(s) = K̂(s) + K̂(−s)ᵀ
# --------------------------------------------------------------------------------------------


def _as_ss(A: Any, B: Any, C: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    try:
        A = np.atleast_2d(np.asarray(A, dtype=float))
        B = np.asarray(B, dtype=float)
        C = np.asarray(C, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"A, B, C must be real arrays: {exc}") from None
    n = A.shape[0]
    if B.ndim == 1:
        B = B.reshape(n, 1) if B.size == n else B
    if C.ndim == 1:
        C = C.reshape(1, n) if C.size == n else C
    if A.shape != (n, n) or B.ndim != 2 or C.ndim != 2 or B.shape[0] != n or C.shape[1] != n:
        raise ModelError(
            f"state-space shapes do not fit: A{A.shape}, B{B.shape}, C{C.shape} "
            "(expected n×n, n×m, p×n)"
        )
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B)) and np.all(np.isfinite(C))):
        raise ModelError("A, B, C contain NaN or inf")
    return A, B, C


def _response(A: np.ndarray, B: np.ndarray, C: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """C (jωI − A)^{-1} B at each ω, shape (n_ω, p, m), by one LU per frequency.

    A solve per frequency is used rather than an eigendecomposition so that nearly defective A
    (repeated poles of a compact realisation) cost accuracy nowhere.
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    n = A.shape[0]
    out = np.empty((w.size, C.shape[0], B.shape[1]), dtype=complex)
    I = np.eye(n)
    for k, wk in enumerate(w):
        out[k] = C @ np.linalg.solve(1j * wk * I - A, B)
    return out


def _pole_scale(A: np.ndarray) -> tuple[float, float]:
    """(smallest, largest) pole magnitude [rad/s], used to scale frequencies."""
    lam = np.abs(np.linalg.eigvals(A))
    lam = lam[lam > 0]
    if lam.size == 0:
        return 1.0, 1.0
    return float(lam.min()), float(lam.max())


def _balance_io(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, ...]:
    """Diagonal state scaling that equalises the size of B's rows and C's columns.

    A similarity, so the transfer function and its zeros are unchanged; it only stops SI
    magnitudes (residues of 1e6…1e10 against B entries of 1) from wrecking the pencil below.
    """
    rb = np.linalg.norm(B, axis=1)
    cc = np.linalg.norm(C, axis=0)
    ok = (rb > 0) & (cc > 0)
    d = np.ones(A.shape[0])
    d[ok] = np.sqrt(cc[ok] / rb[ok])
    # keep the ratio of scales inside 2x2 modal blocks moderate: a similarity by any d is exact,
    # but a huge d_i/d_j inflates the off-diagonal entries of A.
    return (d[:, None] * A) / d[None, :], d[:, None] * B, C / d[None, :]


def _axis_zero_candidates(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Positive frequencies [rad/s] at which det(K̂(jω) + K̂(jω)^H) may vanish.

    Φ(s) = K̂(s) + K̂(−s)ᵀ = [C, Bᵀ] (sI − diag(A, −Aᵀ))^{-1} [B; −Cᵀ] has D = 0, so its zeros
    are the finite eigenvalues of the pencil ([[Â, B̂], [Ĉ, 0]], diag(I, 0)) (the
    Rosenbrock system matrix). Zeros on the imaginary axis are exactly the frequencies where an
    eigenvalue of K̂(jω) + K̂(jω)^H crosses or touches zero. Because the usual Hamiltonian
    matrix needs (D + Dᵀ)^{-1} and D = 0 here, the pencil form is used (see Notes of
    :func:`check_passivity`).

    Every eigenvalue close to the axis is returned (a loose tolerance): extra candidates only
    split the axis into more intervals, whose signs are then evaluated, so they cannot cause a
    wrong answer, while a missed one could.
    """
    A, B, C = _balance_io(A, B, C)
    n, m = B.shape
    wmin, wmax = _pole_scale(A)
    ws = np.sqrt(wmin * wmax)
    # frequency normalisation s = ws·σ: A/ws, and the transfer function scales by 1/ws.
    An = A / ws
    g = np.sqrt(max(np.linalg.norm(B), 1e-300) * max(np.linalg.norm(C), 1e-300))
    Bn, Cn = B / g, C / g  # scalar output/input scaling leaves the zeros unchanged
    Ah = scipy.linalg.block_diag(An, -An.T)
    Bh = np.vstack([Bn, -Cn.T])
    Ch = np.hstack([Cn, Bn.T])
    M = np.block([[Ah, Bh], [Ch, np.zeros((m, m))]])
    E = scipy.linalg.block_diag(np.eye(2 * n), np.zeros((m, m)))
    alpha, beta = scipy.linalg.eig(M, E, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-12 * np.abs(alpha)
    lam = alpha[finite] / beta[finite]
    lam = lam[np.isfinite(lam)]
    # |σ| > 1e8 relative to the pole scale: numerically infinite eigenvalues of the pencil
    near_axis = (np.abs(lam.real) <= 1e-3 * np.abs(lam)) & (lam.imag > 0) & (np.abs(lam) < 1e8)
    # zeros within 1e-9 of the pole scale from s = 0 are the (double) zero of Φ at s = 0 that
    # the constraint K̂(0) = 0 puts there; the interval (0, first crossing) decides the sign.
    near_axis &= np.abs(lam) > 1e-9 * wmin / ws
    w = np.sort(lam[near_axis].imag * ws)
    return w


def _min_eig_phi(A: np.ndarray, B: np.ndarray, C: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Smallest eigenvalue of K̂(jω) + K̂(jω)^H at each ω (2 Re K̂ for one coupling)."""
    H = _response(A, B, C, omega)
    P = H + np.conj(np.swapaxes(H, 1, 2))
    if P.shape[1] == 1:
        return P[:, 0, 0].real
    return np.linalg.eigvalsh(P)[:, 0]


def _peak(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    """max_ω ||K̂(jω)||₂ estimated on a log grid around the poles and at the poles' frequencies."""
    wmin, wmax = _pole_scale(A)
    lam = np.linalg.eigvals(A)
    w = np.concatenate([np.geomspace(wmin * 1e-2, wmax * 1e2, 200), np.abs(lam.imag), np.abs(lam)])
    w = w[w > 0]
    H = _response(A, B, C, w)
    if H.shape[1] == 1 and H.shape[2] == 1:
        return float(np.abs(H).max())
    return float(np.linalg.norm(H, ord=2, axis=(1, 2)).max())


@dataclass(frozen=True)
class _Band:
    lo: float
    hi: float
    depth: float  # min eigenvalue of K̂ + K̂^H in the band (< 0)
    omega: float  # where it is reached


def _asymptotic_matrices(
    A: np.ndarray, B: np.ndarray, C: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Leading terms of Φ(jω) = K̂(jω) + K̂(jω)^H at both ends of the axis (K̂(0) = 0).

    K̂(s) = −C A⁻² B s − C A⁻³ B s² + … (s → 0) and K̂(s) = C B/s + C A B/s² + … (s → ∞), so

    Φ(jω) ≈ jω (G1 − G1ᵀ) + ω² (G2 + G2ᵀ),  G1 = −C A⁻² B, G2 = C A⁻³ B  (ω → 0),
    Φ(jω) ≈ −j (G3 − G3ᵀ)/ω − (G4 + G4ᵀ)/ω²,  G3 = C B, G4 = C A B  (ω → ∞).

    Returns (S_low, L, S_high, H) = (G1 − G1ᵀ, G2 + G2ᵀ, G3 − G3ᵀ, −(G4 + G4ᵀ)). Passivity needs
    L ⪰ 0 and H ⪰ 0 and — unless those are zero — vanishing antisymmetric parts (an
    antisymmetric term gives Φ eigenvalues ±, at first order, that the second cannot mend).
    """
    x1 = np.linalg.solve(A, B)
    x2 = np.linalg.solve(A, x1)
    x3 = np.linalg.solve(A, x2)
    G1, G2, G3, G4 = -C @ x2, C @ x3, C @ B, C @ A @ B
    return G1 - G1.T, G2 + G2.T, G3 - G3.T, -(G4 + G4.T)


def _find_bands(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, *, rtol: float
) -> tuple[list[_Band], float, np.ndarray]:
    """Violation bands of K̂(jω) + K̂(jω)^H ⪰ 0 over 0 < ω < ∞; also the peak and crossings.

    A negative interval is a violation when its depth is below −rtol·peak, or when it touches
    ω = 0 (ω = ∞) and the exact asymptotic term there is negative beyond roundoff: a violation
    that starts as c ω² with c < 0 is real however shallow it is on the computed interval.
    """
    peak = _peak(A, B, C)
    if peak == 0.0:
        return [], 0.0, np.zeros(0)
    wc = _axis_zero_candidates(A, B, C)
    # merge candidates closer than 1e-12 relative (a double root computed as two)
    if wc.size:
        keep = np.concatenate([[True], np.diff(wc) > 1e-12 * wc[1:]])
        wc = wc[keep]
    edges = np.concatenate([[0.0], wc, [np.inf]])
    # one test point inside each interval; the unbounded ends use a factor 2 off the last edge
    wmin, wmax = _pole_scale(A)
    mids = np.empty(edges.size - 1)
    for k in range(edges.size - 1):
        lo, hi = edges[k], edges[k + 1]
        if lo == 0.0 and np.isinf(hi):
            mids[k] = np.sqrt(wmin * wmax)
        elif lo == 0.0:
            mids[k] = hi / 2.0
        elif np.isinf(hi):
            mids[k] = lo * 2.0
        else:
            mids[k] = np.sqrt(lo * hi)
    vals = _min_eig_phi(A, B, C, mids)
    tol = rtol * peak
    S_low, L, S_high, H = _asymptotic_matrices(A, B, C)
    low_bad = (
        np.linalg.eigvalsh(L)[0] * wmin**2 < -tol or np.abs(S_low).max() * wmin > tol
    )
    high_bad = (
        np.linalg.eigvalsh(H)[0] / wmax**2 < -tol or np.abs(S_high).max() / wmax > tol
    )
    neg = vals < 0.0
    bands: list[_Band] = []
    k = 0
    while k < neg.size:
        if not neg[k]:
            k += 1
            continue
        j = k
        while j + 1 < neg.size and neg[j + 1]:
            j += 1
        lo, hi = float(edges[k]), float(edges[j + 1])
        depth, wdepth = _band_minimum(A, B, C, lo, hi, mids[k : j + 1], vals[k : j + 1])
        if depth < -tol or (lo == 0.0 and low_bad) or (np.isinf(hi) and high_bad):
            bands.append(_Band(lo, hi, depth, wdepth))
        k = j + 1
    return bands, peak, wc


def _band_minimum(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    lo: float,
    hi: float,
    w0: np.ndarray,
    v0: np.ndarray,
) -> tuple[float, float]:
    """Minimum of λ_min(K̂ + K̂^H) over (lo, hi), by a bounded search in log ω."""
    wmin, wmax = _pole_scale(A)
    a = lo if lo > 0 else min(hi, wmin) * 1e-4
    b = hi if np.isfinite(hi) else max(lo, wmax) * 1e4
    grid = np.geomspace(a * (1 + 1e-12), b * (1 - 1e-12), 64)
    gv = _min_eig_phi(A, B, C, grid)
    allw = np.concatenate([grid, w0])
    allv = np.concatenate([gv, v0])
    i = int(np.argmin(allv))
    best_w, best_v = float(allw[i]), float(allv[i])
    # refine around the best grid point
    j = int(np.argmin(np.abs(grid - best_w)))
    la = np.log(grid[max(j - 1, 0)])
    lb = np.log(grid[min(j + 1, grid.size - 1)])
    if lb > la:
        res = scipy.optimize.minimize_scalar(
            lambda u: float(_min_eig_phi(A, B, C, np.array([np.exp(u)]))[0]),
            bounds=(la, lb),
            method="bounded",
            options={"xatol": 1e-10},
        )
        if res.fun < best_v:
            best_w, best_v = float(np.exp(res.x)), float(res.fun)
    return best_v, best_w


# --------------------------------------------------------------------------------------------
# one coupling
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SisoPassivity:
    """Exact passivity verdict of one coupling K̂(s).

    Attributes
    ----------
    passive
        Re K̂(jω) ≥ 0 for every 0 < ω < ∞ (to within ``RTOL`` × ``peak``).
    bands
        ``((ω_lo, ω_hi), ...)`` [rad/s] where Re K̂(jω) < 0; ω_lo may be 0 and ω_hi may be inf.
    depths
        Minimum of Re K̂ [SI] in each band.
    min_value
        Minimum of Re K̂(jω) over the whole axis [SI] (0.0 for a passive model: Re K̂ → 0 at
        both ends of the axis).
    min_omega
        Where it is reached [rad/s] (nan when passive).
    margin
        ``min_value / peak`` (dimensionless, ≤ 0).
    peak
        max_ω |K̂(jω)| [SI].
    low_coef
        c in Re K̂(jω) ≈ c ω² as ω → 0 (= C A⁻³ B) [SI·s²]; passivity needs c ≥ 0.
    high_coef
        d in Re K̂(jω) ≈ d / ω² as ω → ∞ (= −C A B) [SI/s²]; passivity needs d ≥ 0.
    crossings
        Frequencies where Re K̂(jω) may change sign [rad/s] (zeros of K̂(s) + K̂(−s) on the axis).
    """

    passive: bool
    bands: tuple[tuple[float, float], ...]
    depths: tuple[float, ...]
    min_value: float
    min_omega: float
    margin: float
    peak: float
    low_coef: float
    high_coef: float
    crossings: tuple[float, ...] = field(default=())


def siso_passivity_ss(A: Any, B: Any, C: Any, *, rtol: float = RTOL) -> SisoPassivity:
    """Exact passivity test of one coupling given as a state-space realisation (D = 0).

    Parameters
    ----------
    A, B, C
        n×n, n×1 and 1×n real matrices; A must be stable.
    rtol
        Violations shallower than ``rtol`` × max|K̂| are roundoff, not violations.

    Returns
    -------
    SisoPassivity
    """
    A, B, C = _as_ss(A, B, C)
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise ModelError(f"siso_passivity_ss needs one input and one output, got B{B.shape}, C{C.shape}")
    lam = np.linalg.eigvals(A)
    if lam.size and lam.real.max() >= 0:
        raise ModelError(
            f"passivity is only defined here for stable models; pole {lam[np.argmax(lam.real)]} "
            "is not in the open left half-plane (stabilise the fit first, 8.3.4)"
        )
    bands, peak, wc = _find_bands(A, B, C, rtol=rtol)
    Ainv_B = np.linalg.solve(A, B)
    low = float((C @ np.linalg.solve(A, np.linalg.solve(A, Ainv_B)))[0, 0])
    high = float(-(C @ A @ B)[0, 0])
    if bands:
        worst = min(bands, key=lambda b: b.depth)
        min_value, min_omega = worst.depth / 2.0, worst.omega
    else:
        min_value, min_omega = 0.0, float("nan")
    return SisoPassivity(
        passive=not bands,
        bands=tuple((b.lo, b.hi) for b in bands),
        depths=tuple(b.depth / 2.0 for b in bands),
        min_value=float(min_value),
        min_omega=float(min_omega),
        margin=float(min_value / peak) if peak > 0 else 0.0,
        peak=peak,
        low_coef=low,
        high_coef=high,
        crossings=tuple(float(w) for w in wc),
    )


def siso_passivity(num: Any, den: Any, *, rtol: float = RTOL) -> SisoPassivity:
    """Exact passivity test of K̂(s) = num(s)/den(s) over the whole axis 0 < ω < ∞.

    Decides Re K̂(jω) ≥ 0 for all ω — the test (47) of section 8.3.5, which the paper samples at
    the data frequencies and recommends checking "below and above" them; here no frequency is
    left unchecked.

    Parameters
    ----------
    num, den
        Coefficients in descending powers of s [SI]; strictly proper and stable.
    rtol
        Violations shallower than ``rtol`` × max|K̂(jω)| are treated as roundoff (default
        :data:`RTOL`).

    Returns
    -------
    SisoPassivity
        The verdict, the violation bands (ω_lo, ω_hi) with their depth, the asymptotic
        coefficients c (Re K̂ ≈ c ω², ω → 0) and d (Re K̂ ≈ d/ω², ω → ∞).

    Notes
    -----
    Re K̂(jω) changes sign only at the imaginary-axis zeros of K̂(s) + K̂(−s), i.e. at the
    positive real roots x = ω² of N(x) with Re K̂(jω) = N(ω²)/|den(jω)|². Instead of forming N
    (whose coefficients span many decades for orders ~20 in SI units) the zeros are computed as
    generalised eigenvalues of the system matrix of a modal, input/output-balanced, frequency
    normalised realisation; the sign in each interval between them is then evaluated directly
    from the realisation. With K̂(0) = 0, Re K̂ starts as c ω² and ends as d/ω², so the first
    and last interval carry the signs of c and d: a negative c (or d) shows up as a band
    (0, ω₁) (or (ω_k, ∞)).
    """
    from ..realize import realize

    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    A, B, C, _ = realize(num, den)
    return siso_passivity_ss(A, B, C, rtol=rtol)


# --------------------------------------------------------------------------------------------
# enforcement: least-distance programming on the residues
# --------------------------------------------------------------------------------------------


def _ldp(E: np.ndarray, f: np.ndarray) -> np.ndarray | None:
    """min ||z|| subject to E z ≥ f (least-distance programming), None if infeasible.

    Lawson & Hanson (1974), ch. 23: with u ≥ 0 minimising ||[Eᵀ; fᵀ] u − e_{m+1}||, the
    residual r gives z = −r[:m] / r[m]; r = 0 means the constraints are inconsistent.
    """
    p, m = E.shape
    if p == 0:
        return np.zeros(m)
    scale = np.linalg.norm(E, axis=1)
    scale[scale == 0] = 1.0
    En, fn = E / scale[:, None], f / scale
    # solve for z / fs so that the right-hand side is O(1): otherwise the NNLS residual of a
    # far-away feasible set is numerically indistinguishable from an inconsistent one
    fs = float(np.abs(fn).max())
    if fs == 0.0:
        return np.zeros(m)
    fn = fn / fs
    G = np.vstack([En.T, fn[None, :]])
    e = np.zeros(m + 1)
    e[m] = 1.0
    u, _ = scipy.optimize.nnls(G, e, maxiter=50 * (p + m + 1))
    r = G @ u - e
    if np.linalg.norm(r) < 1e-10 or abs(r[m]) < 1e-14:
        return None
    return -fs * r[:m] / r[m]


def _lowhigh_rows(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows a0, a_low, a_high with K̂(0) = a0·c, low_coef = a_low·c, high_coef = a_high·c."""
    x1 = np.linalg.solve(A, B[:, 0])
    x3 = np.linalg.solve(A, np.linalg.solve(A, x1))
    return -x1, x3, -(A @ B[:, 0])


def enforce_siso_passivity(
    A: Any,
    B: Any,
    C: Any,
    omega: Any,
    K: Any,
    *,
    weights: Any = None,
    max_iter: int = 30,
    margin: float = 1e-7,
    rtol: float = RTOL,
) -> tuple[np.ndarray, dict[str, Any]]:
    """The passive K̂ closest to the data with the poles kept: a new output matrix C.

    Solves ``min_c Σ_l w_l² |K̂(jω_l; c) − K(jω_l)|²`` over the residues c (= C, with A, B fixed)
    subject to

    - K̂(0) = −C A⁻¹ B = 0 (zero at s = 0, Table 2 property 1), as an equality;
    - Re K̂(jω_p) ≥ margin · max|K| at constraint points ω_p, added where the exact test
      (:func:`siso_passivity_ss`) finds a violation, until it finds none;
    - the asymptotic coefficients c = C A⁻³ B ≥ 0 (Re K̂ ≈ c ω² as ω → 0) and d = −C A B ≥ 0
      (Re K̂ ≈ d/ω² as ω → ∞) with a small positive margin, so the ends of the axis cannot
      flip sign by roundoff.

    Parameters
    ----------
    A, B, C
        The realisation of the fitted coupling (n×n, n×1, 1×n); A stable. D = 0.
    omega
        Fitting frequencies [rad/s].
    K
        Data K(jω_l) [SI] (eq. 10/48) at ``omega``.
    weights
        Real weights per frequency (default 1: the objective is then relerrK's numerator).
    max_iter
        Cap on the number of constraint-adding rounds.
    margin
        Relative margin (× max|K|) kept at the constraint points.
    rtol
        Tolerance of the exact test (see :data:`RTOL`).

    Returns
    -------
    C_new
        1×n output matrix of the passive model (C itself if the model is already passive).
    info
        ``passive`` (certified by the exact test), ``changed``, ``iterations``,
        ``n_constraints``, ``relerrK_before``, ``relerrK_after``, ``bands_before``
        (list of [ω_lo, ω_hi]), ``min_before``, ``CB_before``, ``CB_after``.

    Notes
    -----
    Beyond the paper, which only suggests lowering the order or optimising the numerator
    (Damaren 2000). Re K̂(jω) is linear in C, so with the poles fixed the problem is a convex
    quadratic programme. It is solved exactly: the weighted, real-stacked least-squares matrix
    restricted to the null space of the equality is QR-factorised, which turns the programme
    into least-distance programming (min ||z|| s.t. E z ≥ f), solved through its NNLS dual
    (Lawson & Hanson 1974) — no normal equations, no general-purpose optimiser. The relative
    degree stays one: a passive K̂ has K̂(t=0⁺) = C B = (2/π) ∫₀^∞ Re K̂(jω) dω > 0 unless
    Re K̂ ≡ 0, which the fit to data excludes; this is checked on the result.
    """
    A, B, C = _as_ss(A, B, C)
    n = A.shape[0]
    if B.shape != (n, 1) or C.shape != (1, n):
        raise ModelError(f"enforce_siso_passivity needs B n×1 and C 1×n, got B{B.shape}, C{C.shape}")
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    Kd = np.atleast_1d(np.asarray(K, dtype=complex))
    if w.shape != Kd.shape or w.ndim != 1:
        raise ModelError(f"omega {w.shape} and K {Kd.shape} must be 1-D of equal length")
    if weights is None:
        wt = np.ones(w.size)
    else:
        wt = np.broadcast_to(np.asarray(weights, dtype=float), w.shape).copy()
        if np.any(wt < 0) or not np.all(np.isfinite(wt)):
            raise ModelError("weights must be finite and non-negative")

    before = siso_passivity_ss(A, B, C, rtol=rtol)
    Hd = _response(A, B, C, w)[:, 0, 0]
    nK = float(np.linalg.norm(Kd)) or 1.0
    rel_before = float(np.linalg.norm(Kd - Hd) / nK)
    info: dict[str, Any] = {
        "passive": before.passive,
        "changed": False,
        "iterations": 0,
        "n_constraints": 0,
        "relerrK_before": rel_before,
        "relerrK_after": rel_before,
        "bands_before": [list(b) for b in before.bands],
        "min_before": before.min_value,
        "margin_before": before.margin,
        "CB_before": float((C @ B)[0, 0]),
        "CB_after": float((C @ B)[0, 0]),
    }
    if before.passive:
        return C.copy(), info

    # basis vectors of K̂(jω) in c: G[l, k] = [(jω_l I − A)^{-1} B]_k
    Gd = np.stack([np.linalg.solve(1j * wl * np.eye(n) - A, B[:, 0]) for wl in w])
    M = np.vstack([(wt[:, None] * Gd).real, (wt[:, None] * Gd).imag])
    rhs = np.concatenate([(wt * Kd).real, (wt * Kd).imag])
    a0, a_low, a_high = _lowhigh_rows(A, B)
    # c = N y keeps K̂(0) = 0 exactly (null space of the one equality row)
    N = scipy.linalg.null_space(a0[None, :] / np.linalg.norm(a0))
    if N.shape[1] == 0:
        warnings.warn(
            f"enforce_siso_passivity: no passive model exists with these {n} pole(s): the zero "
            "at s = 0 leaves no free residue; the model is returned unchanged — use order >= 2",
            PassivityWarning,
            stacklevel=2,
        )
        info["passive"] = False
        return C.copy(), info
    MN = M @ N
    colscale = np.linalg.norm(MN, axis=0)
    colscale[colscale == 0] = 1.0
    Q, R = np.linalg.qr(MN / colscale[None, :])
    if np.abs(np.diag(R)).min() < 1e-13 * np.abs(np.diag(R)).max():
        raise FitError(
            "enforce_siso_passivity: the data do not determine the residues (rank-deficient "
            f"least squares with {w.size} frequencies and order {n}); use more frequencies"
        )
    ystar = np.linalg.solve(R, Q.T @ rhs)  # scaled unconstrained optimum

    def c_of(z: np.ndarray) -> np.ndarray:
        return N @ ((ystar + np.linalg.solve(R, z)) / colscale)

    peak = float(np.abs(Kd).max())
    wlo, whi = float(w.min()), float(w.max())
    h_pt = margin * peak
    rows: list[np.ndarray] = []
    rhs_c: list[float] = []
    # asymptotic constraints (always present, cheap): c ≥ margin·peak/ω_max², d ≥ margin·peak·ω_min²
    rows += [a_low, a_high]
    rhs_c += [margin * peak / whi**2, margin * peak * wlo**2]
    points: list[float] = []

    def add_points(res: SisoPassivity) -> None:
        for (lo, hi), wm in zip(res.bands, [None] * len(res.bands)):
            a = lo if lo > 0 else wlo * 1e-3
            b = hi if np.isfinite(hi) else whi * 1e3
            pts = list(np.geomspace(a, b, 7)[1:-1])
            points.extend(pts)
        points.extend(x for x in [_worst_omega(res)] if np.isfinite(x))

    add_points(before)
    res = before
    Cn = C.copy()
    it = 0
    for it in range(1, max_iter + 1):
        pts = np.array(sorted(set(points)))
        Gp = np.stack([np.linalg.solve(1j * wp * np.eye(n) - A, B[:, 0]) for wp in pts])
        allrows = np.vstack([np.array(rows), Gp.real])
        # the margin follows the asymptotic shape outside the data band (Re K̂ ~ ω² below it,
        # ~ 1/ω² above it), so a point far out does not demand a large c or d
        shape = np.minimum(1.0, np.minimum((pts / wlo) ** 2, (whi / pts) ** 2))
        allrhs = np.concatenate([rhs_c, h_pt * shape])
        # constraint rows in z: row·N·(ystar + R⁻¹ z)/colscale ≥ rhs
        RN = allrows @ N / colscale[None, :]
        E = np.linalg.solve(R.T, RN.T).T
        f = allrhs - RN @ ystar
        z = _ldp(E, f)
        if z is None:
            break
        Cn = c_of(z)[None, :]
        res = siso_passivity_ss(A, B, Cn, rtol=rtol)
        log.debug(
            "enforce_siso_passivity: iteration %d, %d points, passive=%s, bands=%s",
            it,
            pts.size,
            res.passive,
            res.bands,
        )
        if res.passive:
            break
        add_points(res)
    info["iterations"] = it
    info["n_constraints"] = len(set(points)) + 2
    if not res.passive or z is None:
        warnings.warn(
            f"enforce_siso_passivity: no passive model found with these poles after {it} "
            f"rounds (remaining bands {res.bands}); the model is returned unchanged — try "
            "another order",
            PassivityWarning,
            stacklevel=2,
        )
        info["passive"] = False
        return C.copy(), info
    Hn = _response(A, B, Cn, w)[:, 0, 0]
    info.update(
        passive=True,
        changed=True,
        relerrK_after=float(np.linalg.norm(Kd - Hn) / nK),
        CB_after=float((Cn @ B)[0, 0]),
        K0_after=float((Cn @ np.linalg.solve(A, B))[0, 0]),
    )
    if not info["CB_after"] > 0:
        # cannot happen for a passive, non-zero model (Notes); guard the relative degree anyway
        raise FitError(
            f"enforce_siso_passivity: the passive model has C·B = {info['CB_after']:.3g} ≤ 0, "
            "i.e. relative degree > 1 (Table 2 property 3); the fit is unusable"
        )
    return Cn, info


def _worst_omega(res: SisoPassivity) -> float:
    return res.min_omega
