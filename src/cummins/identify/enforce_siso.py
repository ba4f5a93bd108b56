"""Passivity of one coupling enforced with its poles kept (8.3.5, beyond the paper).

The smallest weighted change of the residues (the output matrix C, with A and B fixed) that
makes Re K̂(jω) ≥ 0 for every 0 < ω < ∞, certified by the exact test
:func:`cummins.validate.passivity.siso_passivity_ss`. Re K̂(jω) is linear in C, so the problem
is a convex quadratic programme, solved exactly by least-distance programming.

Public functions
----------------
least_distance(E, f)
    min ||z|| subject to E z ≥ f (Lawson & Hanson 1974), the solver of every enforcement.
enforce_siso_passivity(A, B, C, omega, K)
    Smallest weighted change of the residues (C) that makes one coupling passive.
"""

from __future__ import annotations

import logging
import warnings
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from ..errors import FitError, ModelError, PassivityWarning
from ..validate.passivity import (
    RTOL,
    SisoPassivity,
    as_ss,
    resolvent,
    siso_passivity_ss,
    ss_response,
)

__all__ = ["least_distance", "enforce_siso_passivity"]

log = logging.getLogger(__name__)


# --------------------------------------------------------------------------------------------
# enforcement: least-distance programming on the residues
# --------------------------------------------------------------------------------------------


def least_distance(E: np.ndarray, f: np.ndarray) -> np.ndarray | None:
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
    try:
        # Lawson-Hanson's own limit of 3 n iterations: NNLS ends well within it, except
        # scipy 1.12-1.14's on a degenerate programme, which never ends (the hemisphere's
        # heave; the thorough enforcement of a three-period HAMS file, where each call to
        # a limit of 50 n took 12-14 s and the fit did not finish in 10 minutes)
        u, _ = scipy.optimize.nnls(G, e, maxiter=3 * (p + m + 1))
    except RuntimeError:
        # bounded-variable least squares solves the same problem by another active-set
        # method (the same residual, hence the same z, to roundoff)
        u = scipy.optimize.lsq_linear(G, e, bounds=(0.0, np.inf), method="bvls",
                                      tol=1e-14).x
    r = G @ u - e
    if np.linalg.norm(r) < 1e-10 or abs(r[m]) < 1e-14:
        return None
    return -fs * r[:m] / r[m]


def _unchanged(C: np.ndarray, info: dict[str, Any], why: str) -> tuple[np.ndarray, dict]:
    """What enforce_siso_passivity returns when it finds no passive model: C as it was, info
    saying so, and a PassivityWarning with ``why`` (pointing at the function's caller)."""
    warnings.warn(f"enforce_siso_passivity: {why}", PassivityWarning, stacklevel=3)
    info["passive"] = False
    return C.copy(), info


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
      (:func:`~cummins.validate.passivity.siso_passivity_ss`) finds a violation, until it
      finds none;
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
        Tolerance of the exact test (see :data:`~cummins.validate.passivity.RTOL`).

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
    A, B, C, w, Kd, wt = _siso_inputs(A, B, C, omega, K, weights)
    n = A.shape[0]
    before = siso_passivity_ss(A, B, C, rtol=rtol)
    Hd = ss_response(A, B, C, w)[:, 0, 0]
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

    a0, a_low, a_high = _lowhigh_rows(A, B)
    # c = N y keeps K̂(0) = 0 exactly (null space of the one equality row)
    N = scipy.linalg.null_space(a0[None, :] / np.linalg.norm(a0))
    if N.shape[1] == 0:
        return _unchanged(C, info, f"no passive model exists with these {n} pole(s): the zero "
                          "at s = 0 leaves no free residue; the model is returned unchanged — "
                          "use order >= 2")
    R, colscale, ystar = _reduced_least_squares(A, B, w, Kd, wt, N)
    Cn, res, it, z, points = _cutting_rounds(A, B, w, Kd, N, R, colscale, ystar,
                                             (a_low, a_high), before, margin=margin,
                                             rtol=rtol, max_iter=max_iter)
    info["iterations"] = it
    info["n_constraints"] = len(set(points)) + 2
    if not res.passive or z is None:
        return _unchanged(C, info, f"no passive model found with these poles after {it} rounds "
                          f"(remaining bands {res.bands}); the model is returned unchanged — "
                          "try another order")
    Hn = ss_response(A, B, Cn, w)[:, 0, 0]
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


def _siso_inputs(A: Any, B: Any, C: Any, omega: Any, K: Any, weights: Any,
                 ) -> tuple[np.ndarray, ...]:
    """(A, B, C, ω, K, weights) of :func:`enforce_siso_passivity` as arrays, checked."""
    A, B, C = as_ss(A, B, C)
    n = A.shape[0]
    if B.shape != (n, 1) or C.shape != (1, n):
        raise ModelError(
            f"enforce_siso_passivity needs B n×1 and C 1×n, got B{B.shape}, C{C.shape}")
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
    return A, B, C, w, Kd, wt


def _reduced_least_squares(A: np.ndarray, B: np.ndarray, w: np.ndarray, Kd: np.ndarray,
                           wt: np.ndarray, N: np.ndarray) -> tuple[np.ndarray, ...]:
    """(R, colscale, ystar): the weighted least squares of K̂(jω; c) against K in c = N y,
    QR-factorised with unit columns, and its unconstrained optimum (scaled); FitError when
    the data do not determine the residues."""
    n = A.shape[0]
    # basis vectors of K̂(jω) in c: G[l, k] = [(jω_l I − A)^{-1} B]_k
    Gd = resolvent(A, B[:, 0], 1j * w)
    M = np.vstack([(wt[:, None] * Gd).real, (wt[:, None] * Gd).imag])
    rhs = np.concatenate([(wt * Kd).real, (wt * Kd).imag])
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
    return R, colscale, ystar


def _cutting_rounds(A: np.ndarray, B: np.ndarray, w: np.ndarray, Kd: np.ndarray,
                    N: np.ndarray, R: np.ndarray, colscale: np.ndarray, ystar: np.ndarray,
                    ends: tuple[np.ndarray, np.ndarray], before: SisoPassivity, *,
                    margin: float, rtol: float, max_iter: int) -> tuple[Any, ...]:
    """The rounds of :func:`enforce_siso_passivity`: least-distance programming under the
    constraints so far, the exact test of the result, constraint points added in its bands.
    Returns (C, its test, rounds, the last least-distance solution (None: infeasible), the
    constraint points)."""

    def c_of(z: np.ndarray) -> np.ndarray:
        return N @ ((ystar + np.linalg.solve(R, z)) / colscale)

    peak = float(np.abs(Kd).max())
    wlo, whi = float(w.min()), float(w.max())
    h_pt = margin * peak
    rows: list[np.ndarray] = []
    rhs_c: list[float] = []
    # asymptotic constraints (always present, cheap): c ≥ margin·peak/ω_max²,
    # d ≥ margin·peak·ω_min²
    rows += list(ends)
    rhs_c += [margin * peak / whi**2, margin * peak * wlo**2]
    points: list[float] = []

    def add_points(res: SisoPassivity) -> None:
        for lo, hi in res.bands:
            a = lo if lo > 0 else wlo * 1e-3
            b = hi if np.isfinite(hi) else whi * 1e3
            pts = list(np.geomspace(a, b, 7)[1:-1])
            points.extend(pts)
        points.extend(x for x in [_worst_omega(res)] if np.isfinite(x))

    add_points(before)
    res = before
    Cn = None
    it = 0
    for it in range(1, max_iter + 1):
        pts = np.array(sorted(set(points)))
        Gp = resolvent(A, B[:, 0], 1j * pts)
        allrows = np.vstack([np.array(rows), Gp.real])
        # the margin follows the asymptotic shape outside the data band (Re K̂ ~ ω² below it,
        # ~ 1/ω² above it), so a point far out does not demand a large c or d
        shape = np.minimum(1.0, np.minimum((pts / wlo) ** 2, (whi / pts) ** 2))
        allrhs = np.concatenate([rhs_c, h_pt * shape])
        # constraint rows in z: row·N·(ystar + R⁻¹ z)/colscale ≥ rhs
        RN = allrows @ N / colscale[None, :]
        E = np.linalg.solve(R.T, RN.T).T
        f = allrhs - RN @ ystar
        z = least_distance(E, f)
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
    return Cn, res, it, z, points


def _worst_omega(res: SisoPassivity) -> float:
    return res.min_omega
