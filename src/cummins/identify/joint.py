"""Joint identification of A∞ and the fluid-memory model (section 9 of Perez & Fossen 2009).

Strip-theory codes (and many BEM runs) give A(ω), B(ω) but no A∞, so K(jω) = B + jω(A − A∞)
(10)/(48) cannot be formed. Section 9 fits the complex coefficient Ã(jω) = B/(jω) + A (55) with
Â(s) = R(s)/S(s) = A∞ + P'(s)/Q(s) (57)-(58) and reads A∞ off the leading coefficient of R
(61)-(62).

How it is done here
-------------------
For a candidate a∞ the data give K(jω; a∞) = B + jω(A − a∞), and the constrained fit of
:func:`cummins.identify.core.fit_rational` gives K̂(s; a∞) = s P'(s)/Q(s) with deg P' = n − 2,
Q monic of degree n: zero at s = 0 and relative degree exactly one *by construction*. Then

    Ã(jω) − [a∞ + K̂(jω)/(jω)] = [K(jω; a∞) − K̂(jω)] / (jω),

so the residual of (58)-(60) in the Ã space is the residual of the constrained fit, and A∞ is the
a∞ that minimises the fit cost J(a∞) = min_K̂ Σ w |K(jω; a∞) − K̂(jω)|².

J(a∞) has a narrow valley next to a flat plateau: a wrong a∞ adds jω·δ to K, which
a pole far above the band can absorb, so a coarse scan misses the valley. The search therefore
never scans. It uses the structure of the problem instead (variable projection): for a fixed
denominator Q the model is *linear* in (a∞, P'), so the best a∞ for Q is one least-squares
solve,

    a*(Q) = argmin_a min_P' Σ w |K(jω; 0) − jω a − s P'(s)/Q(s)|²,

and A∞ is the fixed point a = a*(Q(a)), where Q(a) is the denominator of the constrained fit of
K(jω; a). At the fixed point the fit is optimal in Q for a and optimal in a for Q, i.e. a
stationary point of J. The fixed point is found by secant steps on a*(Q(a)) − a, started from
the data (A at the highest frequency, the A ≈ a + c/ω² trend of the top of the band, the previous
order's estimate), keeping the lowest-cost end point. Each step is one constrained fit.

The cost is uniform on K by default, i.e. ω²-weighted on the Ã residual (60). The information
about A∞ sits at the top of the band, where A has (almost) levelled off; uniform weights on Ã
(``weights="paper"``) divide the residual there by ω. On the FPSO (band up to 3 rad/s, orders
3-10) they gave A35 within −1.2 … −8.1 % against −0.0 … −1.8 % with uniform weights on K, and
A33 at order 3 −1.4 % against +0.1 %; on the barge and the semisub neither was better beyond the
order-to-order scatter. So they are an option, not the default.

Every returned K̂ comes out of :func:`cummins.identify.core.make_coupling_fit` (stabilised,
realised, diagonal passivity decided exactly and enforced), so nothing is truncated: the MATLAB
toolbox drops the s^n coefficient of R − Â∞S instead of constraining it, which wrecks K̂ at
higher orders.

How well A∞ is determined
-------------------------
The data pin A∞ down only as far as B has decayed and A has levelled off inside the band. Each
:class:`cummins.models.CouplingFit` of a joint fit carries in ``info`` the spread of the
estimate over the orders n, n + 1, n + 2 and over upper band limits lowered by 10, 20 and 30 %
(``ainf_variants``, ``ainf_spread``, ``ainf_relative_spread``,
``ainf_spread_vs_max_added_mass``), how far the damping beyond the band could move it
(``ainf_tail_sensitivity``, :func:`tail_sensitivity`: Kramers–Kronig with the slowest tail a
finite K(0⁺) allows), and ``ainf_well_determined`` = both ≤ ``spread_tolerance``. A coupling
the data cannot pin down says so rather than printing a confident number.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from ..conventions import DIM_INFLUENCED
from ..errors import CumminsWarning, FitError, ModelError
from ..kernels import kernel_response
from ..lti import evaluate
from ..models import CouplingFit, RadiationFit
from .basis import basis_at_zero, lstsq, nullspace_row, pf_basis, real_stack, split_poles
from .core import (
    GUARD_FACTOR,
    RationalFit,
    check_order,
    fit_rational,
    make_coupling_fit,
)
from .options import BAND_CUTS, DEFAULTS, JOINT_MAX_ITER, SPREAD_TOLERANCE, FitOptions
from .order import RELAXED_GUARD_FACTOR, judge_order
from .prepare import (
    coupling_weights,
    per_coupling,
    prepare_coupling,
    residual_outliers,
    wild_point_option,
)

__all__ = [
    "AinfEstimate",
    "estimate_ainf",
    "ainf_sensitivity",
    "fit_coupling_joint",
    "added_mass_inf_matrix",
    "check_added_mass_inf",
    "data_starts",
    "tail_sensitivity",
    "trend_start",
    "SPREAD_TOLERANCE",
    "BAND_CUTS",
]

log = logging.getLogger(__name__)

#: Fixed-point tolerance (× max|A|) while orders are being judged, and for the returned
#: estimate. Judging needs far less precision than the 1e-10 the final estimate gets.
LOOP_TOL = 1e-6
FINAL_TOL = 1e-10
#: Secant steps per start while judging orders: on a smooth map 1e-6 is reached in 2-4 steps;
#: where the fit jumps, more steps buy nothing. (The sensitivity variants get the default 8:
#: an unconverged variant would widen the spread for a reason that is not in the data.)
LOOP_STEPS = 4
#: Above this many frequencies, the A∞ search while judging orders and for the sensitivity runs
#: on every k-th point (always keeping the highest): each constrained fit costs ~N, and 150
#: points resolve every hull response here; the returned estimate is refined on all points.
SEARCH_POINTS = 150
#: Fraction of the highest frequencies used for the A ≈ a + c/ω² trend that starts the search.
TREND_FRACTION = 0.25


@dataclass(frozen=True)
class AinfEstimate:
    """A∞ of one coupling at one order, and the constrained fit that goes with it.

    Attributes
    ----------
    ainf
        The estimate Â∞ [SI].
    fit
        The constrained fit of K(jω; Â∞) (zero at s = 0, relative degree 1).
    cost
        J(Â∞) = Σ w |K(jω; Â∞) − K̂(jω)|² [SI²] (absolute, comparable between starts).
    steps
        Constrained fits spent on the search.
    converged
        The fixed-point condition |a*(Q(a)) − a| ≤ tol · max|A| was met.
    start
        The starting value that gave this estimate [SI].
    """

    ainf: float
    fit: RationalFit
    cost: float
    steps: int
    converged: bool
    start: float


# --------------------------------------------------------------------------------------------
# the search


def _abs_cost(fit: RationalFit, K: np.ndarray, wt: np.ndarray) -> float:
    # RationalFit.cost is relative to the weighted norm of K, which depends on a; make it
    # absolute so that costs at different a∞ compare.
    return float(fit.cost**2 * np.sum(wt * np.abs(K) ** 2))


def _best_ainf_for_den(
    omega: np.ndarray, K0: np.ndarray, poles: np.ndarray, sw: np.ndarray
) -> float:
    """a*(Q): the exact least-squares a for fixed poles (variable projection).

    For fixed poles the model K̂ = Σ c_k φ_k(s) with K̂(0) = 0 (the real partial-fraction basis
    of :mod:`cummins.identify.core`, relative degree one by construction) is linear in c, and
    the residual K0 − jω a − K̂ is linear in (c, a): one least-squares solve, in the normalised
    variable s/ω_ref, gives a* exactly.
    """
    w_ref = float(np.sqrt(omega.min() * omega.max()))
    s = 1j * omega / w_ref
    real, upper = split_poles(np.asarray(poles, dtype=complex) / w_ref)
    Phi = pf_basis(s, real, upper)
    Z = nullspace_row(basis_at_zero(real, upper))
    M = np.concatenate([Phi @ Z, s[:, None]], axis=1)  # jω a = (s ω_ref) a
    x = lstsq(real_stack(sw[:, None] * M), real_stack(sw * K0))
    a = float(x[-1]) / w_ref
    if not np.isfinite(a):
        raise FitError("A∞ search: the denominator leaves no freedom for A∞ (internal error)")
    return a


def trend_start(omega: Any, added_mass: Any, *, fraction: float = TREND_FRACTION) -> float:
    """A∞ from the trend of the top of the band: least squares A(ω) ≈ a + c/ω².

    The ω^-2 law is the high-frequency asymptote of a relative-degree-one K̂ (Im K̂(jω)/ω ≈
    −K(0⁺)/ω²). Used only as a starting point of the search.
    """
    w = np.asarray(omega, dtype=float)
    A = np.asarray(added_mass, dtype=float)
    m = max(3, int(np.ceil(fraction * w.size)))
    if w.size < 3:
        return float(A[-1])
    ws, As = w[-m:], A[-m:]
    M = np.column_stack([np.ones(ws.size), ws**-2.0])
    coef, *_ = np.linalg.lstsq(M, As, rcond=None)
    a = float(coef[0])
    return a if np.isfinite(a) else float(A[-1])


def _search_subset(omega: np.ndarray, order: int) -> np.ndarray:
    """Indices of the points the A∞ search uses (all of them up to :data:`SEARCH_POINTS`)."""
    n = omega.size
    if n <= SEARCH_POINTS:
        return np.arange(n)
    k = int(np.ceil(n / SEARCH_POINTS))
    idx = np.unique(np.concatenate([np.arange(0, n, k), [n - 1]]))
    return idx if idx.size > order + 1 else np.arange(n)


def data_starts(omega: Any, added_mass: Any) -> list[float]:
    """Starting values of the A∞ search from the data alone: A(ω_max) and the a + c/ω² trend."""
    w = np.asarray(omega, dtype=float)
    A = np.asarray(added_mass, dtype=float)
    return [float(A[np.argmax(w)]), trend_start(w, A)]


def estimate_ainf(
    omega: Any,
    added_mass: Any,
    damping: Any,
    order: int,
    *,
    weights: Any = None,
    starts: Any = None,
    max_iter: int = JOINT_MAX_ITER,
    tol: float = 1e-10,
    max_steps: int = 8,
) -> AinfEstimate:
    """A∞ of one coupling at order n, with its constrained fit (section 9, eqs. (55)-(62)).

    Parameters
    ----------
    omega
        Retained frequencies [rad/s], ascending.
    added_mass, damping
        A(ω), B(ω) there [SI].
    order
        n = deg Q ≥ 2 of K̂ (Â(s) = Â∞ + K̂(s)/s then has equal degrees n, eq. (58)).
    weights
        w_l ≥ 0 on |K − K̂|² (default ones; ``1/ω²`` weights the Ã residual (60) uniformly).
    starts
        Starting values [SI] (default: A at the highest frequency and the a + c/ω² trend of the
        top quarter of the band). The end point of lowest cost is returned.
    max_iter
        Cap on the SK iterations of each constrained fit.
    tol
        Fixed-point test |a*(Q(a)) − a| ≤ tol · max|A|.
    max_steps
        Cap on the secant steps per start. On noise-free data the secant converges in a few
        steps; on real data at high orders the constrained fit jumps as poles move, the map is
        then not smooth and more steps buy nothing (the point nearest a fixed point is kept).

    Returns
    -------
    AinfEstimate

    Notes
    -----
    The paper fits R/S directly and takes A∞ as the leading coefficient of R (61); the
    relative-degree constraint on P' = R − A∞S is then not part of the fit (the MATLAB toolbox
    drops the offending coefficient afterwards). Here every trial model is the constrained fit
    and A∞ is the fixed point of the variable-projection map a ↦ a*(Q(a)) (module docstring),
    which is a stationary point of the constrained cost J(a∞).
    """
    w = np.asarray(omega, dtype=float)
    A = np.asarray(added_mass, dtype=float)
    B = np.asarray(damping, dtype=float)
    if w.ndim != 1 or A.shape != w.shape or B.shape != w.shape:
        raise FitError(
            f"omega, added_mass and damping must be 1-D of equal length, got {w.shape}, "
            f"{A.shape}, {B.shape}"
        )
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise FitError("added_mass and damping must be finite")
    n = check_order(order, w.size)
    # one more unknown (A∞) than the A∞-known fit: 2n real unknowns for 2N equations
    if 2 * n >= 2 * w.size:
        raise FitError(
            f"joint A∞ identification at order {n} needs {2 * n} real parameters but {w.size} "
            f"frequencies give only {2 * w.size} equations; lower the order"
        )
    wt = np.ones(w.size) if weights is None else np.asarray(weights, dtype=float)
    sw = np.sqrt(wt)
    scale = float(np.abs(A).max()) or 1.0
    K0 = kernel_response(w, A, B, 0.0)
    if starts is None:
        starts = data_starts(w, A)
    uniq = _distinct_starts(starts, scale)

    steps = 0

    def step(a: float) -> tuple[float, RationalFit, float]:
        nonlocal steps
        steps += 1
        K = K0 - 1j * w * a
        with np.errstate(all="ignore"):
            rf = fit_rational(w, K, n, weights=weights, max_iter=max_iter)
        a_star = _best_ainf_for_den(w, K0, rf.poles, sw)
        return a_star - a, rf, _abs_cost(rf, K, wt)

    best: AinfEstimate | None = None
    for a0 in uniq:
        steps_before = steps
        a_end, rf_end, c_end, converged = _secant(step, a0, tol * scale, max_steps)
        log.debug(
            "order %d: A∞ search from %.6g ended at %.9g after %d fits (converged %s, cost %.3e)",
            n, a0, a_end, steps - steps_before, converged, c_end,
        )
        est = AinfEstimate(float(a_end), rf_end, float(c_end), steps - steps_before, converged, a0)
        if best is None or est.cost < best.cost * (1 - 1e-9):
            best = est
    assert best is not None
    return AinfEstimate(best.ainf, best.fit, best.cost, steps, best.converged, best.start)


def _distinct_starts(starts: Any, scale: float) -> list[float]:
    """The finite starting values of A∞, one of each group closer than 1e-6 ``scale``."""
    starts = [float(s) for s in np.atleast_1d(np.asarray(starts, dtype=float))]
    # starts closer than 1e-6 max|A| lead to the same end point
    uniq: list[float] = []
    for s in starts:
        if np.isfinite(s) and all(abs(s - u) > 1e-6 * scale for u in uniq):
            uniq.append(s)
    if not uniq:
        raise FitError("A∞ search: no finite starting value")
    return uniq


def _secant(
    step: Callable[[float], tuple[float, RationalFit, float]], a0: float, tol: float,
    max_steps: int,
) -> tuple[float, RationalFit, float, bool]:
    """(A∞, fit, cost, converged): the secant search for a*(Q(a)) − a = 0 from ``a0``.

    ``step(a)`` gives (a*(Q(a)) − a, the fit at a, its cost); converged when
    |a*(Q(a)) − a| ≤ ``tol``, otherwise the point closest to a fixed point.
    """
    f0, rf0, c0 = step(a0)
    cand = [(abs(f0), a0, rf0, c0)]
    x0, x1 = a0, a0 + f0
    converged = abs(f0) <= tol
    for _ in range(max_steps):
        if converged:
            break
        f1, rf1, c1 = step(x1)
        cand.append((abs(f1), x1, rf1, c1))
        if abs(f1) <= tol:
            converged = True
            break
        d = f1 - f0
        x2 = x1 - f1 * (x1 - x0) / d if d != 0.0 else x1 + f1
        # The fit jumps when a pole moves: keep the secant step within a few plain
        # fixed-point steps, so one jump cannot throw the search off the valley.
        if not np.isfinite(x2) or abs(x2 - x1) > 4.0 * abs(f1):
            x2 = x1 + f1
        x0, f0, x1 = x1, f1, x2
    if converged:
        _, a_end, rf_end, c_end = cand[-1]
    else:
        # no fixed point to tol: the point closest to one (smallest |a*(Q(a)) − a|)
        _, a_end, rf_end, c_end = min(cand, key=lambda t: t[0])
    return a_end, rf_end, c_end, converged


def ainf_sensitivity(
    omega: Any,
    added_mass: Any,
    damping: Any,
    order: int,
    ainf: float,
    *,
    weights: Any = None,
    orders: Any = None,
    band_cuts: Any = BAND_CUTS,
    spread_tolerance: float = SPREAD_TOLERANCE,
    max_iter: int = JOINT_MAX_ITER,
) -> dict[str, Any]:
    """How well the data determine A∞: the estimate over orders and upper band limits.

    Parameters
    ----------
    omega, added_mass, damping
        The retained data [rad/s, SI].
    order
        The chosen order n.
    ainf
        The estimate at order n on the whole band [SI].
    weights
        As for :func:`estimate_ainf` (one per frequency of ``omega``).
    orders
        Other orders to try (default n + 1, n + 2, those the data can determine).
    band_cuts
        Fractions f: the estimate at order n is repeated on ω ≤ (1 − f) ω_max.

    Notes
    -----
    Above :data:`SEARCH_POINTS` frequencies the variants are searched on a regular subset of
    them. Every variant is searched from Â∞ *and* from the data starts (:func:`data_starts`),
    keeping the lowest-cost end point: J(a∞) can have several stationary points when the data
    do not pin A∞ down, and starting only from Â∞ would report the local stability of one of
    them as if it were the uncertainty of A∞.
    spread_tolerance
        Relative spread up to which A∞ is called well determined.

    Returns
    -------
    dict
        ``ainf_variants`` (list of ``{"order", "omega_max", "ainf"}``, the first being the
        estimate itself), ``ainf_range`` = [min, max] and ``ainf_median`` of the variants [SI],
        ``ainf_spread`` = max − min [SI], ``ainf_relative_spread`` =
        spread/|Â∞|, ``ainf_spread_vs_max_added_mass`` = spread/max|A|,
        ``ainf_tail_sensitivity`` (:func:`tail_sensitivity`), ``ainf_well_determined``
        (relative spread and tail sensitivity both ≤ ``spread_tolerance``).
    """
    w = np.asarray(omega, dtype=float)
    A = np.asarray(added_mass, dtype=float)
    B = np.asarray(damping, dtype=float)
    wt = None if weights is None else np.asarray(weights, dtype=float)
    n = int(order)
    variants = [{"order": n, "omega_max": float(w.max()), "ainf": float(ainf)}]
    sub = _search_subset(w, n + 2)
    if sub.size < w.size:
        w, A, B = w[sub], A[sub], B[sub]
        wt = None if wt is None else wt[sub]
    if orders is None:
        orders = [n + 1, n + 2]
    for m in orders:
        if 2 * int(m) >= 2 * w.size:
            continue
        e = estimate_ainf(w, A, B, int(m), weights=wt, starts=[ainf, *data_starts(w, A)],
                          max_iter=max_iter, tol=LOOP_TOL)
        variants.append({"order": int(m), "omega_max": float(w.max()), "ainf": e.ainf})
    for f in band_cuts:
        hi = (1.0 - float(f)) * float(w.max())
        keep = w <= hi
        if 2 * n >= 2 * int(keep.sum()) or keep.sum() < n + 2:
            continue
        e = estimate_ainf(
            w[keep], A[keep], B[keep], n, weights=None if wt is None else wt[keep],
            starts=[ainf, *data_starts(w[keep], A[keep])], max_iter=max_iter, tol=LOOP_TOL,
        )
        variants.append({"order": n, "omega_max": float(w[keep].max()), "ainf": e.ainf})
    vals = np.array([v["ainf"] for v in variants])
    spread = float(vals.max() - vals.min())
    rel = spread / abs(ainf) if ainf != 0 else np.inf
    scale = float(np.abs(A).max()) or 1.0
    tail = tail_sensitivity(omega, damping, ainf)
    return {
        "ainf_variants": variants,
        "ainf_range": [float(vals.min()), float(vals.max())],
        "ainf_median": float(np.median(vals)),
        "ainf_spread": spread,
        "ainf_relative_spread": float(rel),
        "ainf_spread_vs_max_added_mass": spread / scale,
        "ainf_tail_sensitivity": tail,
        "ainf_well_determined": bool(
            len(variants) > 1 and rel <= spread_tolerance and tail <= spread_tolerance
        ),
        "ainf_spread_tolerance": float(spread_tolerance),
    }


def tail_sensitivity(omega: Any, damping: Any, ainf: float) -> float:
    """How far the damping beyond the band could move A∞, relative to |A∞|: |B(X)| / (π X |A∞|).

    Kramers–Kronig: A(ω) − A∞ = (2/π) PV∫₀^∞ B(x) / (x² − ω²) dx, so the part of B above the
    band top X, which no fit sees, moves A∞ by (2/π)∫_X^∞ B(x) / (x² − ω²) dx. K(t = 0⁺) =
    (2/π)∫₀^∞ B dω is finite, so B decays faster than 1/x; for a tail B(X)(X/x)^p with p ≥ 1
    the term is (2/π) B(X) / ((p + 1) X) at ω ≪ X: anywhere between 0 (B gone at X) and
    B(X) / (π X) (the slowest admissible decay). The joint fit picks one tail (its poles'); this
    is how much another admissible tail could change the answer. It is small where B has
    decayed inside the band (semisub heave, roll and pitch ≤ 1.2 %) and large for the
    horizontal modes of wall-sided bodies (barge surge, sway and yaw ~9 %), whose estimates were
    stable over orders and band limits and still 1.3–1.9 % off.
    """
    w = np.asarray(omega, dtype=float)
    B = np.asarray(damping, dtype=float)
    if not ainf:
        return float("inf")
    k = int(np.argmax(w))
    return float(abs(B[k]) / (np.pi * w[k] * abs(ainf)))


# --------------------------------------------------------------------------------------------
# one coupling


def row_peak(curve: Mapping[str, list[Any]], n: int) -> float:
    """The peak ratio judged for order n (GUARD_FACTOR when the order was given)."""
    if curve and n in curve.get("order", []):
        return float(curve["peak_ratio"][curve["order"].index(n)])
    return GUARD_FACTOR


def _row_without_extra(row: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in row.items() if k != "_extra"}


def _select_order_joint(
    omega: np.ndarray,
    A: np.ndarray,
    B: np.ndarray,
    *,
    order: Any,
    max_order: int,
    tolerance: float,
    r2_min: float,
    weights: Any,
    max_iter: int,
    passive: bool,
    patience: int = 6,
    min_gain: float = 0.05,
    accepted_only: bool = False,
) -> tuple[AinfEstimate, RationalFit, np.ndarray, np.ndarray, dict[str, list[Any]],
           dict[str, Any]] | None:
    """Order selection (8.3.3) with A∞ estimated at every order.

    With ``accepted_only`` the caller wants the result only if an order is accepted: None is
    returned as soon as the search has ended without one (the full-precision estimate of a
    best judged order would be thrown away).

    Each order is judged by :func:`cummins.identify.order.judge_order` on K(jω; Â∞(n)) with the
    same rule as the A∞-known fit (R²A and R²B ≥ r2_min, relerrK ≤ tolerance, stable, peak
    guard, passive model for diagonals). The lowest accepted order wins; otherwise the best
    judged one. The curve records Â∞ at every judged order. The plateau stop waits 6 orders
    instead of 4: relerrK is measured against K(jω; Â∞(n)), which moves with n, so the curve is
    noisier (semisub heave: 0.057 at n = 7, four orders without gain, then < 0.01).
    """
    npts = omega.size
    # No rise-past-the-band guard inside the A∞ search: K(jω; Â∞) = B + jω(A − Â∞) with an Â∞
    # still off grows like ω(A∞ − Â∞) past the band, and a model that follows it is right to
    # rise; rejecting those moved the search to worse estimates (MSS supply heave-pitch: order
    # 10, relerrK 0.82 % -> order 8, 3.6 %). The final model's rise is still reported.
    common = dict(weights=weights, max_iter=max_iter, tolerance=tolerance, r2_min=r2_min,
                  passive=passive, rise_guard=False)
    curve: dict[str, list[Any]] = {}
    J = _JointJudge(omega, A, B, weights, max_iter, common)
    starts = data_starts(omega, A)
    if not isinstance(order, str):
        n = check_order(order, npts)
        if 2 * n >= 2 * npts:
            raise FitError(
                f"order {n} is too high for joint A∞ identification with {npts} frequencies"
            )
        est, (rf, num, den), row = J.judged(n, starts, FINAL_TOL)
        info = {"order_rule": "given", "iterations": rf.iterations, "converged": rf.converged}
        info.update(row.get("_extra", {}))
        return est, rf, num, den, {}, info
    if order != "auto":
        raise FitError(
            f"order must be 'auto', an int or a dict of ints per coupling, got {order!r}"
        )
    top = min(int(max_order), npts - 1)  # 2n < 2N with A∞ as an extra unknown
    if top < 2:
        raise FitError(
            f"only {npts} frequencies: not enough for joint A∞ identification at order 2"
        )
    pools = _joint_search(J, starts, top, patience, min_gain, curve)
    if pools.first_ok is None and accepted_only:
        return None
    (est, rf, num, den, extra), rule = _joint_pick(pools, curve, tolerance, r2_min)
    # The chosen order again, to full precision from its own estimate and from the data
    # starts: keep whichever end point costs less.
    n = rf.order
    alt = estimate_ainf(
        omega,
        A,
        B,
        n,
        weights=weights,
        starts=[est.ainf, *starts],
        max_iter=max_iter,
        tol=FINAL_TOL,
    )
    # (costs compare only on the same points: with a subset search the full-grid estimate wins)
    subset_search = _search_subset(omega, n).size < npts
    if alt.ainf != est.ainf and (subset_search or alt.cost <= est.cost * (1 + 1e-9)):
        K = kernel_response(omega, A, B, alt.ainf)
        rf2, num2, den2, row2 = judge_order(omega, K, A, B, alt.ainf, n, **common)
        if row2["stable"] and row2["peak_ratio"] <= max(GUARD_FACTOR, row_peak(curve, n)):
            log.debug("order %d: refined A∞ %.9g -> %.9g", n, est.ainf, alt.ainf)
            est, rf, num, den, extra = alt, rf2, num2, den2, row2.get("_extra", {})
    info = {"order_rule": rule, "iterations": rf.iterations, "converged": rf.converged}
    info.update(extra)
    return est, rf, num, den, curve, info


@dataclass(frozen=True)
class _JointJudge:
    """One coupling's data and options in :func:`_select_order_joint`."""

    omega: np.ndarray
    A: np.ndarray
    B: np.ndarray
    weights: Any
    max_iter: int
    common: dict[str, Any]

    def judged(
        self, n: int, start: list[float], tol: float = LOOP_TOL
    ) -> tuple[AinfEstimate, tuple[Any, ...], dict[str, Any]]:
        """Â∞ at order n (on the search subset inside the loop), then the order judged on
        K(jω; Â∞) by :func:`cummins.identify.order.judge_order`: (estimate, (fit, num, den),
        row with ``ainf`` and ``ainf_converged``)."""
        omega, A, B, weights = self.omega, self.A, self.B, self.weights
        sub = _search_subset(omega, n) if tol == LOOP_TOL else np.arange(omega.size)
        est = estimate_ainf(
            omega[sub],
            A[sub],
            B[sub],
            n,
            weights=None if weights is None else weights[sub],
            starts=start,
            max_iter=self.max_iter,
            tol=tol,
            max_steps=LOOP_STEPS if tol == LOOP_TOL else 8,
        )
        K = kernel_response(omega, A, B, est.ainf)
        rf, num, den, row = judge_order(omega, K, A, B, est.ainf, n, **self.common)
        row = dict(row)
        row["ainf"] = est.ainf
        row["ainf_converged"] = est.converged
        return est, (rf, num, den), row


@dataclass
class _JointPools:
    """The candidates of the joint order search: the first accepted order, and the best
    within the peak guard, within the relaxed guard and of all stable orders, with their keys.
    An entry is (estimate, fit, num, den, extra)."""

    first_ok: Any = None
    best_key: float | None = None
    best_item: Any = None
    relaxed_key: float | None = None
    relaxed_item: Any = None
    stable_key: tuple[float, float] | None = None
    stable_item: Any = None


def _joint_search(J: _JointJudge, starts: list[float], top: int, patience: int,
                  min_gain: float, curve: dict[str, list[Any]]) -> _JointPools:
    """Judge the orders 2 … ``top`` (into ``curve``) until one is accepted or the plateau stop."""
    pools = _JointPools()
    since = 0
    prev: float | None = None
    for n in range(2, top + 1):
        # after the first order, start from the previous order's estimate only (the data
        # starts are tried again at the chosen order)
        est, item, row = J.judged(n, starts if prev is None else [prev])
        prev = est.ainf
        for k, v in _row_without_extra(row).items():
            curve.setdefault(k, []).append(v)
        log.debug("joint order %d: A∞ %.6g, %s", n, est.ainf, _row_without_extra(row))
        entry = (est, *item, row.get("_extra", {}))
        usable = row["stable"] and row["peak_ratio"] <= GUARD_FACTOR
        if (
            row["stable"]
            and row["peak_ratio"] <= RELAXED_GUARD_FACTOR
            and (pools.relaxed_key is None or row["relerrK"] < pools.relaxed_key)
        ):
            pools.relaxed_key, pools.relaxed_item = row["relerrK"], entry
        if row["stable"] and (pools.stable_key is None
                              or (row["peak_ratio"], row["relerrK"]) < pools.stable_key):
            pools.stable_key, pools.stable_item = (row["peak_ratio"], row["relerrK"]), entry
        if row["accepted"]:
            pools.first_ok = entry
            break
        if usable:
            best_key = pools.best_key
            if best_key is None or row["relerrK"] < best_key * (1 - min_gain):
                since = 0
            else:
                since += 1
            if best_key is None or row["relerrK"] < best_key:
                pools.best_key, pools.best_item = row["relerrK"], entry
        if since >= patience:
            break
    return pools


def _joint_pick(pools: _JointPools, curve: dict[str, list[Any]], tolerance: float,
                r2_min: float) -> tuple[Any, str]:
    """(entry, rule) of the joint order search: the lowest accepted order, else the best judged
    one (within the guard, the relaxed guard, or the least-peaking stable order)."""
    if pools.first_ok is not None:
        return pools.first_ok, "lowest accepted order"
    best_key, relaxed_key = pools.best_key, pools.relaxed_key
    if (
        pools.best_item is not None
        and best_key is not None  # (set together with best_item)
        and (relaxed_key is None or best_key <= 2 * relaxed_key)
    ):
        return pools.best_item, (
            f"best judged order: no order up to {curve['order'][-1]} met relerrK <= {tolerance}, "
            f"R2A and R2B >= {r2_min} and the peak guard"
        )
    if pools.relaxed_item is not None:
        return pools.relaxed_item, (
            f"best judged order with the peak guard relaxed to {RELAXED_GUARD_FACTOR} max|K|: "
            f"no order up to {curve['order'][-1]} met relerrK <= {tolerance}, R2A and R2B >= "
            f"{r2_min} and max|K̂| <= {GUARD_FACTOR} max|K|"
        )
    if pools.stable_item is not None and pools.stable_key is not None:
        # as in the A∞-known fit: the coupling gets its least-peaking stable candidate and the
        # rule says the guard was not met (the requirements then fail), rather than the whole
        # body getting no model
        return pools.stable_item, (
            f"best stable order, peak guard not met: no order up to {curve['order'][-1]} was "
            f"within max|K̂| <= {RELAXED_GUARD_FACTOR} max|K| (this one peaks at "
            f"{pools.stable_key[0]:.3g} max|K|)"
        )
    raise FitError(
        "joint A∞ identification: no judged order was stable; orders tried "
        f"{curve.get('order')}"
    )


def fit_coupling_joint(
    hydro: xr.Dataset,
    influenced: str,
    radiating: str,
    *,
    order: Any = DEFAULTS.order,
    band: Any = DEFAULTS.band,
    tolerance: float = DEFAULTS.tolerance,
    r2_min: float = DEFAULTS.r2_min,
    max_order: int = DEFAULTS.max_order,
    wild_points: Any = DEFAULTS.wild_points,
    passivity: str = "diagonal",
    weights: Any = DEFAULTS.weights,
    max_iter: int = JOINT_MAX_ITER,
    spread_tolerance: float = DEFAULTS.spread_tolerance,
    band_cuts: Any = DEFAULTS.band_cuts,
    options: FitOptions | None = None,
) -> CouplingFit:
    """Identify A∞_ij and K̂_ij(s) of one coupling together (section 9).

    Parameters
    ----------
    hydro
        The data model; its ``added_mass_inf``, if any, is ignored (hidden).
    influenced, radiating
        DOF names.
    order
        ``"auto"`` (the rule of :func:`cummins.identify.fit_radiation`, with A∞ re-estimated
        at every order), an int, or a dict per coupling.
    band
        (ω_min, ω_max) [rad/s], a dict per coupling, or None (all data).
    tolerance, r2_min
        Acceptance of an order: relerrK against K(jω; Â∞) ≤ ``tolerance``, R²A and R²B (with
        Â = Im{K̂/ω} + Â∞, eq. (52)) ≥ ``r2_min``.
    max_order
        Highest order tried.
    wild_points
        As for :func:`cummins.identify.fit_radiation`: ``"auto"`` (irregular frequencies from
        negative diagonal damping, then points the fitted model misses far beyond all others),
        ``"none"``, or frequencies [rad/s] to drop.
    passivity
        ``"diagonal"`` (decide and enforce for a diagonal coupling; ``"mimo"`` means the same
        for one coupling) or ``"check"`` (decide only).
    weights
        None (uniform on K), ``"paper"`` (1/ω² on K: uniform on the Ã residual (60)), a
        callable of ω, or a dict per coupling.
    max_iter
        Cap on the SK iterations per constrained fit:
        :data:`cummins.identify.options.JOINT_MAX_ITER` (30) when this
        function is called on its own; through ``options`` (and so through
        :func:`cummins.fit_coupling` and :func:`cummins.fit_radiation`) ``options.max_iter``.
    spread_tolerance
        Relative spread of the estimate up to which A∞ is called well determined.
    band_cuts
        Fractions by which the upper band limit is lowered for the sensitivity.
    options
        These options as one :class:`cummins.FitOptions` (its ``ainf``, ``refine``,
        ``keep_points``, ``symmetric`` and ``negligible`` are not used here). A keyword left
        at its default defers to it; a keyword set to another value is a FitError.

    Returns
    -------
    CouplingFit
        ``added_mass_inf`` = Â∞, ``ainf_estimated=True``; K̂ has a zero at s = 0, relative
        degree exactly one, is stable, and passive for a diagonal coupling (unless
        ``passivity="check"`` found it not). ``info`` holds the A∞ sensitivity (module
        docstring), ``A_at_omega_max``, ``ainf_extrapolation`` = (Â∞ − A(ω_max))/|Â∞| (how far
        the estimate lies beyond the data; large values, e.g. 0.47 for the barge surge, mean the
        estimate rests on the model's tail, which the spread need not reveal) and
        ``max_abs_added_mass``; ``order_selection["ainf"]`` is Â∞ per judged order.
    """
    o = FitOptions.of_call(options, fit_coupling_joint, locals())
    names = [str(d) for d in hydro[DIM_INFLUENCED].values]
    key = (str(influenced), str(radiating))
    if key[0] not in names or key[1] not in names:
        raise FitError(f"unknown coupling {key}; the data have DOFs {names}")
    wp, auto_wild = wild_point_option(o.wild_points, key)
    # A∞ does not enter the band or the irregular-frequency rule (negative diagonal damping).
    prep = prepare_coupling(hydro, key[0], key[1], added_mass_inf=0.0, band=o.band,
                            wild_points=wp)
    omega, A, B = prep.omega, prep.added_mass, prep.damping
    dropped = list(prep.dropped)
    if not np.any(A != 0) and not np.any(B != 0):
        raise FitError(f"coupling {key} is identically zero: there is nothing to fit (skip it)")
    n_req = per_coupling(o.order, key, "auto")
    diag = key[0] == key[1]
    opts = dict(
        order=n_req, max_order=o.max_order, tolerance=o.tolerance, r2_min=o.r2_min,
        max_iter=o.max_iter, passive=diag and o.enforce_diagonal,
    )
    wts = coupling_weights(o.weights, key, omega)
    chosen = _select_order_joint(omega, A, B, weights=wts, **opts)
    assert chosen is not None  # None only with accepted_only=True
    if auto_wild:
        data: _Data = (omega, A, B, wts)
        data, chosen = _residual_wild_points(key, data, chosen, dropped, o.weights, opts)
        data, chosen = _edge_wild_point(key, data, chosen, dropped, o.weights, opts)
        omega, A, B, wts = data
    est, rf, num, den, curve, info = chosen
    ainf = est.ainf
    K = kernel_response(omega, A, B, ainf)
    sens = ainf_sensitivity(
        omega, A, B, rf.order, ainf, weights=wts, band_cuts=o.band_cuts,
        spread_tolerance=o.spread_tolerance, max_iter=o.max_iter,
    )
    info = _ainf_info(info, sens, prep.corrections, est, omega, A)
    if not sens["ainf_well_determined"]:
        log.info(
            "coupling %s: A∞ = %.6g is poorly determined by the data (estimates spread over "
            "%.1f%% of it across orders and band limits; the damping beyond the band could move "
            "it by up to %.1f%%)", key, ainf, 100 * sens["ainf_relative_spread"],
            100 * sens["ainf_tail_sensitivity"],
        )
    return make_coupling_fit(
        key[0], key[1], omega, K, num, den,
        added_mass=A, damping=B, added_mass_inf=ainf, ainf_estimated=True,
        band=prep.band, dropped=sorted(dropped), order_selection=curve, info=info,
        enforce_passivity=o.enforce_diagonal, weights=wts,
    )


#: (ω, A, B, weights) of one coupling, and a choice of :func:`_select_order_joint`
_Data = tuple[np.ndarray, np.ndarray, np.ndarray, "np.ndarray | None"]
_Choice = tuple[AinfEstimate, RationalFit, np.ndarray, np.ndarray, dict[str, list[Any]],
                dict[str, Any]]


def _ainf_info(info: Mapping[str, Any], sens: Mapping[str, Any], corrections: Any,
               est: AinfEstimate, omega: np.ndarray, A: np.ndarray) -> dict[str, Any]:
    """The ``info`` of a joint fit: the order choice's, the A∞ sensitivity, the spurious
    resonances taken out of the data, and the estimate with where it lies against the data."""
    ainf = est.ainf
    info = dict(info)
    info.pop("judged", None)
    info.update(sens)
    if corrections:
        info["spurious_resonances"] = [dict(c) for c in corrections]
    info.update(
        ainf_estimate=float(ainf),
        ainf_search_fits=int(est.steps),
        ainf_search_converged=bool(est.converged),
        ainf_cost=float(est.cost),
        A_at_omega_max=float(A[np.argmax(omega)]),
        # how far the estimate lies beyond the data: (Â∞ − A(ω_max)) / |Â∞|
        ainf_extrapolation=float((ainf - A[np.argmax(omega)]) / abs(ainf))
        if ainf
        else float("inf"),
        max_abs_added_mass=float(np.abs(A).max()),
    )
    return info


def _residual_wild_points(
    key: tuple[str, str], data: _Data, chosen: _Choice, dropped: list[tuple[float, str]],
    weights: Any, opts: dict[str, Any],
) -> tuple[_Data, _Choice]:
    """Model-based wild points, as in the A∞-known fit: points the fitted model misses far
    beyond every other point are dropped (into ``dropped``) and the order chosen again (once).
    ``data`` = (ω, A, B, weights of the coupling); returns it and the choice, updated."""
    omega, A, B, wts = data
    est, rf, num, den, curve, info = chosen
    K = kernel_response(omega, A, B, est.ainf)
    Kh = evaluate(num, den, omega)
    # In K the residual of A is multiplied by ω, so a wild A at the lowest frequencies
    # (ShipX: the first point of every diagonal) hides there; look in Ã = K/(jω) + Â∞ too.
    out_k = set(residual_outliers(K, Kh).tolist())
    out_a = set(residual_outliers(K / omega, Kh / omega).tolist())
    out = np.array(sorted(out_k | out_a), dtype=int)
    if out.size and omega.size - out.size >= 2 * rf.order + 1:
        rk = np.abs(K - Kh) / np.abs(K).max()
        ra = np.abs(K - Kh) / omega / np.abs(K / omega).max()
        for m in out:
            where = (f"{rk[m]:.1%} of max|K|" if m in out_k
                     else f"{ra[m]:.1%} of max|Ã − Â∞| (eq. (55))")
            dropped.append((float(omega[m]), f"wild point: the order-{rf.order} joint fit "
                            f"misses it by {where}, far beyond the other points"))
        keep = np.ones(omega.size, bool)
        keep[out] = False
        omega, A, B = omega[keep], A[keep], B[keep]
        wts = coupling_weights(weights, key, omega)
        again = _select_order_joint(omega, A, B, weights=wts, **opts)
        assert again is not None  # None only with accepted_only=True
        chosen = again
    return (omega, A, B, wts), chosen


def _edge_wild_point(
    key: tuple[str, str], data: _Data, chosen: _Choice, dropped: list[tuple[float, str]],
    weights: Any, opts: dict[str, Any],
) -> tuple[_Data, _Choice]:
    """An edge point: a single wild point at the end of the band can be absorbed by a
    spurious pole just outside it, which then spikes (peak guard) instead of showing as a
    residual. When no order is accepted, try without the lowest and without the highest
    frequency, and keep the removal if an order is then accepted. Only an edge point among the
    three worst-fitted points (in K or in Ã) is suspected. Arguments as
    :func:`_residual_wild_points`."""
    omega, A, B, wts = data
    est, rf, num, den, curve, info = chosen
    if info.get("order_rule") == "lowest accepted order" or omega.size <= 2 * rf.order + 2:
        return data, chosen
    K = kernel_response(omega, A, B, est.ainf)
    r = np.abs(K - evaluate(num, den, omega))
    worst = set(np.argsort(r)[-3:].tolist()) | set(np.argsort(r / omega)[-3:].tolist())
    for m, side in ((0, "lowest"), (omega.size - 1, "highest")):
        if m not in worst:
            continue
        keep = np.ones(omega.size, bool)
        keep[m] = False
        try:
            trial = _select_order_joint(
                omega[keep], A[keep], B[keep],
                weights=coupling_weights(weights, key, omega[keep]), accepted_only=True,
                **opts,
            )
        except FitError:
            continue
        if trial is not None and trial[5].get("order_rule") == "lowest accepted order":
            dropped.append((float(omega[m]), (
                f"wild point at the {side} frequency of the band: with it no order up to "
                f"{max(curve.get('order', [rf.order]))} meets the acceptance criteria, "
                f"without it order {trial[1].order} does"
            )))
            omega, A, B = omega[keep], A[keep], B[keep]
            wts = coupling_weights(weights, key, omega)
            return (omega, A, B, wts), trial
    return data, chosen


# --------------------------------------------------------------------------------------------
# the A∞ matrix


def check_added_mass_inf(matrix: Any, dofs: Any = None) -> dict[str, Any]:
    """Is an A∞ matrix symmetric positive definite? (A∞ is a kinetic-energy form.)

    Parameters
    ----------
    matrix
        n×n A∞ [SI, mixed units kg, kg·m, kg·m²].
    dofs
        DOF names (for the message).

    Returns
    -------
    dict
        ``positive_definite``; ``min_eigenvalue`` of the matrix [SI]; ``min_normalised_eigenvalue``
        of D^{-1/2} A∞ D^{-1/2} with D = diag(A∞) (dimensionless, independent of the mixed
        units; PD-ness is the same for both when the diagonal is positive); ``asymmetry``
        max|A − Aᵀ| / max|diag|; ``non_positive_diagonal`` (DOF names).

    Notes
    -----
    DOFs whose row and column are entirely zero (hydrodynamically null, e.g. the yaw of a body
    of revolution) are left out of the test and listed in ``null_dofs``.
    """
    M = np.asarray(matrix, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1]:
        raise ModelError(f"A∞ must be a square matrix, got shape {M.shape}")
    names = [str(d) for d in (dofs if dofs is not None else range(M.shape[0]))]
    null = np.all(M == 0, axis=0) & np.all(M == 0, axis=1)
    idx = np.where(~null)[0]
    S = 0.5 * (M + M.T)[np.ix_(idx, idx)]
    d = np.diag(S)
    dmax = float(np.abs(d).max()) if d.size else 0.0
    asym = float(np.abs(M - M.T).max() / dmax) if dmax > 0 else 0.0
    bad_diag = [names[idx[k]] for k in range(d.size) if not d[k] > 0]
    if S.size == 0:
        return {"positive_definite": False, "min_eigenvalue": 0.0, "min_normalised_eigenvalue": 0.0,
                "asymmetry": 0.0, "non_positive_diagonal": [], "null_dofs": names}
    lam = float(np.linalg.eigvalsh(S).min())
    if bad_diag:
        lam_n = -np.inf
    else:
        r = 1.0 / np.sqrt(d)
        lam_n = float(np.linalg.eigvalsh(S * np.outer(r, r)).min())
    return {
        "positive_definite": bool(not bad_diag and lam_n > 0),
        "min_eigenvalue": lam,
        "min_normalised_eigenvalue": float(lam_n),
        "asymmetry": asym,
        "non_positive_diagonal": bad_diag,
        "null_dofs": [names[k] for k in np.where(null)[0]],
    }


def added_mass_inf_matrix(
    fit: RadiationFit | Mapping[tuple[str, str], CouplingFit],
    *,
    dofs: Any = None,
    warn: bool = True,
) -> np.ndarray:
    """The full A∞ matrix assembled from the per-coupling values of a fit.

    Parameters
    ----------
    fit
        A :class:`RadiationFit`, or a mapping ``{(influenced, radiating): CouplingFit}``.
    dofs
        DOF names in matrix order (default ``fit.dofs``; required for a mapping).
    warn
        Emit a :class:`cummins.errors.CumminsWarning` when the matrix is not positive definite.

    Returns
    -------
    numpy.ndarray
        n×n and symmetric (A∞ is a kinetic-energy form, reciprocity A∞_ij = A∞_ji): a coupling
        fitted in one triangle only is mirrored, one fitted in both is the mean of the two;
        couplings that were not fitted (identically zero) are zero. Use
        :func:`check_added_mass_inf` for the smallest eigenvalue.
    """
    if isinstance(fit, RadiationFit):
        couplings = fit.couplings
        names = list(fit.dofs) if dofs is None else [str(d) for d in dofs]
    else:
        couplings = fit
        if dofs is None:
            raise ModelError("dofs are required when a mapping of CouplingFits is given")
        names = [str(d) for d in dofs]
    n = len(names)
    total = np.zeros((n, n))
    count = np.zeros((n, n))
    for (a, b), f in couplings.items():
        if a not in names or b not in names:
            raise ModelError(f"coupling {(a, b)} names a DOF outside {names}")
        i, j = names.index(a), names.index(b)
        total[i, j] += f.added_mass_inf
        count[i, j] += 1
        if i != j:
            total[j, i] += f.added_mass_inf
            count[j, i] += 1
    M = np.divide(total, count, out=np.zeros((n, n)), where=count > 0)
    if warn:
        chk = check_added_mass_inf(M, names)
        if not chk["positive_definite"]:
            warnings.warn(
                "the assembled A∞ matrix is not positive definite (smallest eigenvalue of "
                f"D^-1/2 A∞ D^-1/2: {chk['min_normalised_eigenvalue']:.3g}; non-positive "
                f"diagonal: {chk['non_positive_diagonal'] or 'none'}): the Cummins model "
                "(M + A∞) may be wrong; look at the couplings flagged ainf_well_determined=False",
                CumminsWarning,
                stacklevel=2,
            )
    return M
