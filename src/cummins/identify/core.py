"""The constrained rational fit of one coupling (sections 8.1-8.3 of Perez & Fossen 2009).

Building blocks shared by :func:`cummins.identify.fit_radiation` and by the joint A∞
identification of :mod:`cummins.identify.joint`:

- :func:`fit_rational`: K̂(s) = s P'(s) / Q(s), deg P' = n − 2, Q monic of degree n, by a Levy
  start and Sanathanan–Koerner iterations (40);
- :func:`refit_numerator`: the numerator least squares for a fixed denominator (used after
  reflecting unstable poles, 8.3.4);
- :func:`stabilize`: reflect unstable poles, then re-fit the numerator;
- :func:`make_coupling_fit`: stabilise, realise, decide and enforce passivity, compute the
  metrics and build the :class:`cummins.models.CouplingFit`.

Every function is a pure function of its inputs (no state), so couplings can be fitted in any
order or in parallel.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import FitError
from ..lti import den_roots, evaluate, remember
from ..models import CouplingFit
from ..realize import realize
from ..records import FitInfo
from ..validate.guard import (  # noqa: F401  (their old home)
    GUARD_GRID,
    guard_frequencies,
    peak_response,
    rational_response,
    resonance_frequencies,
)
from ..validate.metrics import fit_metrics
from .basis import (
    basis_at_zero,
    lstsq,
    norm2,
    nullspace_row,
    pf_basis,
    poles_and_residues,
    split_poles,
    weighted_stack,
)

__all__ = [
    "RationalFit",
    "fit_rational",
    "refit_numerator",
    "stabilize",
    "make_coupling_fit",
    "rebuild_coupling_fit",
    "GUARD_GRID",
    "GUARD_FACTOR",
]

log = logging.getLogger(__name__)

#: A fit is usable only if max|K̂(jω)| (:func:`cummins.validate.guard.peak_response`: on
#: GUARD_GRID, at the model's resonances and maximised locally) <= GUARD_FACTOR * max|K(jω_data)|.
GUARD_FACTOR = 1.1


@dataclass(frozen=True)
class RationalFit:
    """A constrained rational approximation K̂(s) = num(s)/den(s) of one coupling.

    Attributes
    ----------
    num, den
        Coefficients in descending powers of s [SI]; ``den`` monic of degree n, ``num`` of
        length n (degree n − 1) with ``num[-1] == 0`` exactly (zero at s = 0, eq. (43)).
    iterations
        Sanathanan–Koerner iterations performed after the Levy start.
    converged
        True when the iteration met its convergence test before the cap.
    cost
        sqrt(Σ w |K − K̂|² / Σ w |K|²) on the data, with the weights used (relative, ≥ 0).
    poles, residues
        K̂(s) = Σ residues_k / (s − poles_k) [SI], complex, conjugate pairs adjacent.
    """

    num: np.ndarray
    den: np.ndarray
    iterations: int
    converged: bool
    cost: float
    poles: np.ndarray
    residues: np.ndarray

    @property
    def order(self) -> int:
        return int(self.den.size - 1)

    @property
    def stable(self) -> bool:
        return bool(np.all(self.poles.real < 0))


# --------------------------------------------------------------------------------------------
# input checks


def _check_data(omega: Any, K: Any, weights: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    try:
        w = np.asarray(omega, dtype=float)
        k = np.asarray(K, dtype=complex)
    except (TypeError, ValueError) as exc:
        raise FitError(f"omega must be real and K complex numbers: {exc}") from exc
    if w.ndim != 1 or k.shape != w.shape:
        raise FitError(
            f"omega and K must be 1-D arrays of the same length, got shapes {w.shape} and {k.shape}"
        )
    if w.size == 0:
        raise FitError("no frequencies to fit (the band or the wild-point removal left none)")
    if not (np.all(np.isfinite(w)) and np.all(w > 0)):
        raise FitError("omega must be finite and > 0 [rad/s]")
    if not np.all(np.isfinite(k)):
        raise FitError("K(jω) has non-finite values")
    if not np.any(k != 0):
        raise FitError("K(jω) is identically zero: there is nothing to fit (skip this coupling)")
    if weights is None:
        wt = np.ones(w.size)
    else:
        try:
            wt = np.asarray(weights, dtype=float)
        except (TypeError, ValueError) as exc:
            raise FitError(f"weights must be real numbers: {exc}") from exc
        if wt.shape != w.shape:
            raise FitError(f"weights must have one entry per frequency ({w.size}), got {wt.shape}")
        if not (np.all(np.isfinite(wt)) and np.all(wt >= 0) and np.any(wt > 0)):
            raise FitError("weights must be finite, >= 0 and not all zero")
    return w, k, wt


def check_order(order: Any, n_points: int) -> int:
    """The order n as an int, or a FitError if the data cannot determine it.

    The model K̂ = s P'/Q with deg P' = n − 2 and Q monic has 2n − 1 real unknowns; the data
    give 2 N real equations (real and imaginary parts). Fewer equations than unknowns leaves
    the fit undetermined, so 2n − 1 < 2N is required.
    """
    try:
        n = int(order)
    except (TypeError, ValueError) as exc:
        raise FitError(f"order must be an integer >= 2, got {order!r}") from exc
    if n != order or n < 2:
        raise FitError(
            f"order must be an integer >= 2 (the lowest order with a zero at s = 0 and relative "
            f"degree 1, section 8.3.3), got {order!r}"
        )
    if 2 * n - 1 >= 2 * n_points:
        raise FitError(
            f"order {n} needs {2 * n - 1} real parameters but {n_points} frequencies give only "
            f"{2 * n_points} real equations; lower the order to at most {n_points} or supply "
            "more frequencies"
        )
    return n


# --------------------------------------------------------------------------------------------
# residues for fixed poles (the numerator least squares), normalised variables


def _residues(
    s: np.ndarray,
    k: np.ndarray,
    sw: tuple[np.ndarray, np.ndarray],
    real: np.ndarray,
    upper: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Real basis coefficients c minimising Σ w |K − Σ c φ(s)|² subject to Σ c φ(0) = 0."""
    Phi = pf_basis(s, real, upper)
    Z = nullspace_row(basis_at_zero(real, upper))
    M = weighted_stack(Phi @ Z, sw)
    y = lstsq(M, weighted_stack(k, sw))
    c = Z @ y
    return c, Phi @ c


def _poly_from_pr(poles: np.ndarray, res: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """num, den (real, descending) of Σ r/(s − p); num has length n and num[-1] forced to 0."""
    n = poles.size
    den = np.real(np.poly(poles))
    # Π_{j≠k} (s − p_j) as (product of the factors before k) * (product after k): 3n
    # convolutions instead of the n² of expanding each product anew
    pre = [np.ones(1, dtype=complex)]
    for k in range(n - 1):
        pre.append(np.convolve(pre[-1], [1.0, -poles[k]]))
    num = np.zeros(n, dtype=complex)
    suf = np.ones(1, dtype=complex)
    for k in range(n - 1, -1, -1):
        num += res[k] * np.convolve(pre[k], suf)
        suf = np.convolve(suf, [1.0, -poles[k]])
    num = np.real(num)
    # The zero at s = 0 holds to rounding by construction (Σ r/p = 0); make it exact (43).
    num[-1] = 0.0
    return num, den


def _monomial_refit(
    s: np.ndarray, k: np.ndarray, sw: tuple[np.ndarray, np.ndarray], den: np.ndarray
) -> np.ndarray:
    """Numerator s·P'(s) for a fixed den when poles repeat: basis s^m / Q(s), m = 1..n−1."""
    n = den.size - 1
    q = np.polyval(den, s)
    V = np.stack([s**m / q for m in range(n - 1, 0, -1)], axis=1)
    b = lstsq(weighted_stack(V, sw), weighted_stack(k, sw))
    return np.concatenate([b, [0.0]])


# --------------------------------------------------------------------------------------------
# the fit


def _row_weights(wt: np.ndarray, re_weights: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Square roots of the weights of the real and imaginary rows."""
    if re_weights is None:
        sw = np.sqrt(wt)
        return sw, sw
    rw = np.asarray(re_weights, dtype=float)
    if rw.shape != (n,) or not (np.all(np.isfinite(rw)) and np.all(rw >= 0)):
        raise FitError(f"re_weights must be {n} finite values >= 0")
    return np.sqrt(wt * rw), np.sqrt(wt)


def _normalise(w: np.ndarray, k: np.ndarray) -> tuple[float, float]:
    # Frequency normalisation s' = s/ω_ref with ω_ref the geometric centre of the band keeps
    # the basis functions and the poles of order one; scaling (49) does the same for |K|.
    w_ref = float(np.sqrt(w.min() * w.max()))
    alpha = 1.0 / float(np.abs(k).max())
    return w_ref, alpha


def _levy(s: np.ndarray, k: np.ndarray, sw: tuple[np.ndarray, np.ndarray], n: int) -> np.ndarray:
    """Levy's linearised fit (33)-(37) with W = I: roots of Q (normalised variable)."""
    # unknowns: b_1..b_{n-1} of s·P'(s) = Σ b_m s^m, and q_0..q_{n-1} of Q = s^n + Σ q_m s^m
    num_cols = np.stack([s**m for m in range(1, n)], axis=1)
    den_cols = np.stack([-k * s**m for m in range(n)], axis=1)
    M = weighted_stack(np.concatenate([num_cols, den_cols], axis=1), sw)
    x = lstsq(M, weighted_stack(k * s**n, sw))
    q = np.concatenate([[1.0], x[n - 1 :][::-1]])
    return np.roots(q)


def _start_poles(n: int, w_lo: float, w_hi: float) -> np.ndarray:
    """Vector-fitting starting poles: lightly damped pairs spread log-uniformly over the band."""
    npair = n // 2
    beta = np.logspace(np.log10(w_lo), np.log10(w_hi), max(npair, 1))[:npair]
    poles = [complex(-b / 100.0, b) for b in beta]
    out = []
    for p in poles:
        out += [p, np.conj(p)]
    if n % 2:
        out.append(complex(-np.sqrt(w_lo * w_hi), 0.0))
    return np.array(out)


def _clean_poles(p: np.ndarray, stable: bool) -> np.ndarray:
    p = np.asarray(p, dtype=complex)
    if stable:
        # Reflect unstable poles about the imaginary axis (8.3.4) at every relocation, so the
        # iteration converges to a stable model instead of being reflected afterwards.
        up = p.real > 0
        if up.any():  # (else np.where would return the same values)
            p = np.where(up, -np.conj(p), p)
    # poles exactly on the imaginary axis or at 0 make the basis singular on the data
    tiny = 1e-10 * max(float(np.abs(p).max()), 1.0)
    on_axis = np.abs(p.real) < tiny
    if on_axis.any():
        p = np.where(on_axis, p - tiny, p)
    return p


def fit_rational(
    omega: Any,
    K: Any,
    order: int,
    *,
    weights: Any = None,
    max_iter: int = 20,
    tol: float = 1e-10,
    cost_rtol: float = 1e-3,
    stable: bool = True,
    start: str | np.ndarray = "levy",
    refine: bool = False,
    re_weights: Any = None,
) -> RationalFit:
    """Fit K̂(s) = s P'(s)/Q(s), deg P' = n − 2, Q monic of degree n, to K(jω) (8.3.2).

    The constraints of Table 2 / 8.3.2 are in the parametrisation: zero at s = 0 (num = s·P',
    eq. (43)), strictly proper and relative degree one (deg num = n − 1), D = 0.

    Parameters
    ----------
    omega
        Frequencies [rad/s], > 0.
    K
        K(jω) = B(ω) + jω(A(ω) − A∞) at ``omega`` [SI], eq. (48).
    order
        n = deg Q ≥ 2.
    weights
        w_l ≥ 0 per frequency on |K − K̂|² (default: all ones, i.e. the relerrK measure).
    max_iter
        Cap on the Sanathanan–Koerner iterations after the Levy start.
    tol
        Convergence test: stop when max_l |Q_new(jω_l)/Q_prev(jω_l) − 1| ≤ tol
        (θ_n ≈ θ_{n−1}, section 8.2) ...
    cost_rtol
        ... or when the cost has changed by less than ``cost_rtol`` (relative) over two
        successive iterations (the fixed point is reached to the precision that matters).
    stable
        Reflect unstable poles at each iteration (default). With False the poles are left
        where the iteration puts them (the paper's SK, reflected later by :func:`stabilize`).
    start
        ``"levy"``: start from Levy's linearised fit (33)-(38); ``"poles"``: from lightly
        damped poles spread over the band (vector-fitting start); ``"both"``: run both and
        keep the lower cost (SK fixed points depend on the start); or an array of n
        starting poles [rad/s] (e.g. the poles of the order below plus one: a warm start).
    re_weights
        Extra factor per frequency on the weight of the real part, Re(K − K̂) = B − B̂ (default
        1). Weighting B relative to its own size where it is tiny (low frequencies) keeps the
        sign of B̂ there, which passivity needs.
    refine
        After SK, minimise the true non-linear cost (30) over the poles, the residues being
        the exact constrained least squares for each set of poles (variable projection,
        Golub & Pereyra 1973), with the poles kept stable by the parametrisation
        Re p = −e^a. SK's fixed point is not the minimum of (30) in general; this is.

    Returns
    -------
    RationalFit

    Raises
    ------
    FitError
        Bad input, or an order the data cannot determine (2n − 1 ≥ 2N).

    Notes
    -----
    Each iteration solves (40),
    min Σ_l w_l |Q(s_l) K_l − N(s_l)|² / |Q_prev(s_l)|², N = s·P',
    but in the basis where Q_prev is factored: Q/Q_prev = 1 + Σ c̃_k φ_k(s) and
    N/Q_prev = Σ c_k φ_k(s), with φ_k the partial fractions of the poles of Q_prev. This is the
    same problem (an exact re-parametrisation; Hendrickx & Dhaene 2006 show that vector fitting
    is this SK iteration) but its conditioning does not grow like a Vandermonde matrix with n,
    and the new poles are the eigenvalues of a small real matrix rather than the roots of a
    polynomial. The zero at s = 0 is the linear constraint Σ c_k φ_k(0) = 0, eliminated exactly
    through its null space. After the last relocation the numerator is re-fitted for the final
    poles (:func:`refit_numerator`), which is the exact least squares for that denominator.
    The system is solved by QR/SVD (``numpy.linalg.lstsq``) on the real-stacked, column-scaled
    matrix, never by the normal equations (38). Frequencies are normalised by
    ω_ref = sqrt(ω_min ω_max) and K by α = 1/max|K| (49).

    The paper fits K/(jω) (46), which weights |K − K̂|² by 1/ω²; the default here weights K
    uniformly (the measure relerrK = ‖K − K̂‖₂ / ‖K‖₂); pass ``weights = 1/omega**2`` for (46).
    """
    if isinstance(start, str) and start == "both":
        kw = dict(weights=weights, max_iter=max_iter, tol=tol, cost_rtol=cost_rtol,
                  stable=stable, refine=refine, re_weights=re_weights)
        a = fit_rational(omega, K, order, start="levy", **kw)
        b = fit_rational(omega, K, order, start="poles", **kw)
        return a if a.cost <= b.cost else b
    w, k, wt = _check_data(omega, K, weights)
    n = check_order(order, w.size)
    if max_iter < 0:
        raise FitError(f"max_iter must be >= 0, got {max_iter}")
    w_ref, alpha = _normalise(w, k)
    s = 1j * w / w_ref
    kn = alpha * k
    sw = _row_weights(wt, re_weights, w.size)
    norm_k = float(np.linalg.norm(weighted_stack(kn, sw)))
    p = _clean_poles(_first_poles(start, s, kn, sw, n, w, w_ref), stable)
    sk = _SK(s, kn, sw, weighted_stack(kn, sw), norm_k, n)
    best, it, converged = sk.iterate(p, max_iter=max_iter, tol=tol, cost_rtol=cost_rtol,
                                     stable=stable)
    cost, real, upper, c = best[:4]
    if refine:
        ref = _varpro_refine(s, kn, sw, wt, norm_k, real, upper)
        if ref is not None and ref[0] < cost:
            cost, real, upper, c = ref
    poles_n, res_n = poles_and_residues(c, real, upper)
    poles = poles_n * w_ref
    res = res_n * w_ref / alpha
    num, den = _poly_from_pr(poles, res)
    return RationalFit(
        num=num, den=den, iterations=it, converged=converged, cost=cost, poles=poles, residues=res
    )


def _first_poles(
    start: str | np.ndarray, s: np.ndarray, kn: np.ndarray, sw: tuple[np.ndarray, np.ndarray],
    n: int, w: np.ndarray, w_ref: float,
) -> np.ndarray:
    """The n starting poles of :func:`fit_rational` (normalised by ω_ref), before cleaning."""
    if not isinstance(start, str):
        # starting poles given [rad/s] (e.g. those of the order below, plus one): n of them
        p = np.asarray(start, dtype=complex).ravel() / w_ref
        if p.size != n or not np.all(np.isfinite(p)):
            raise FitError(f"start must be 'levy', 'poles', 'both' or {n} finite poles")
    elif start == "levy":
        with np.errstate(all="ignore"):
            p = _levy(s, kn, sw, n)
        if not np.all(np.isfinite(p)):
            p = _start_poles(n, w.min() / w_ref, w.max() / w_ref)
    elif start == "poles":
        p = _start_poles(n, w.min() / w_ref, w.max() / w_ref)
    else:
        raise FitError(f"start must be 'levy' or 'poles', got {start!r}")
    return p


@dataclass(frozen=True)
class _SK:
    """The Sanathanan–Koerner iteration of :func:`fit_rational` on normalised data (40).

    ``s`` = jω/ω_ref, ``kn`` = αK, ``sw`` the row weights, ``swk`` the weighted, real-stacked
    ``kn``, ``norm_k`` its norm, ``n`` the order.
    """

    s: np.ndarray
    kn: np.ndarray
    sw: tuple[np.ndarray, np.ndarray]
    swk: np.ndarray
    norm_k: float
    n: int

    def residue_fit(self, poles: np.ndarray) -> tuple[Any, ...]:
        """(cost, real, upper, c, Phi, PZ, WPZ): the residues for these poles under the zero at
        s = 0 (WPZ: the weighted, real-stacked PZ).

        The basis of the poles serves both the residue fit and the next relocation.
        """
        real, upper = split_poles(poles)
        Phi = pf_basis(self.s, real, upper)
        Z = nullspace_row(basis_at_zero(real, upper))
        PZ = Phi @ Z
        WPZ = weighted_stack(PZ, self.sw)
        y = lstsq(WPZ, self.swk)
        c = Z @ y
        cost = norm2(weighted_stack(self.kn - PZ @ y, self.sw)) / self.norm_k
        return cost, real, upper, c, Phi, PZ, WPZ

    def relocate(self, cur: tuple[Any, ...]) -> tuple[np.ndarray, float]:
        """The zeros of σ(s) = 1 + Σ c̃ φ(s) (the next poles) and max|σ − 1| on the data."""
        n = self.n
        _, real, upper, _, Phi, _, WPZ = cur
        # unknowns: y (numerator, n − 1 after the constraint) and c̃ (σ − 1, n); the weighted
        # columns of y are the residue fit's (weighting is elementwise: the same numbers as
        # weighting the joined matrix)
        M = np.concatenate([WPZ, weighted_stack(-self.kn[:, None] * Phi, self.sw)], axis=1)
        x = lstsq(M, self.swk)
        ct = x[n - 1 :]
        # zeros of σ: eigenvalues of A − b c̃ᵀ in the real realisation
        nr = real.size
        Am = np.zeros((n, n))
        bv = np.zeros(n)
        Am[np.arange(nr), np.arange(nr)] = real
        bv[:nr] = 1.0
        if upper.size:
            i = nr + 2 * np.arange(upper.size)
            Am[i, i] = Am[i + 1, i + 1] = upper.real
            Am[i, i + 1] = upper.imag
            Am[i + 1, i] = -upper.imag
            bv[i] = 2.0
        sigma_dev = float(np.abs(Phi @ ct).max())
        with np.errstate(all="ignore"):
            p_new = np.linalg.eigvals(Am - np.outer(bv, ct))
        return p_new, sigma_dev

    def iterate(
        self, p: np.ndarray, *, max_iter: int, tol: float, cost_rtol: float, stable: bool
    ) -> tuple[tuple[Any, ...], int, bool]:
        """(best residue fit, iterations, converged) of the relocations from the poles ``p``."""
        n = self.n
        cur = self.residue_fit(p)
        best = cur
        prev_cost = best[0]
        small_before = False
        converged = False
        it = 0
        for it in range(1, max_iter + 1):
            p_new, sigma_dev = self.relocate(cur)
            if not np.all(np.isfinite(p_new)):
                log.debug("order %d: relocation gave non-finite poles at iteration %d", n, it)
                break
            p = _clean_poles(p_new, stable)
            cur = self.residue_fit(p)
            log.debug("order %d iteration %d: cost %.3e, max|σ−1| %.2e", n, it, cur[0],
                      sigma_dev)
            if cur[0] <= best[0]:
                best = cur
            small = abs(cur[0] - prev_cost) <= cost_rtol * max(cur[0], 1e-300)
            if sigma_dev <= tol or (small and small_before):
                converged = True
                break
            small_before = small
            prev_cost = cur[0]
        return best, it, converged


def _varpro_refine(s, kn, sw, wt, norm_k, real, upper):
    """Variable-projection Gauss-Newton on the poles (normalised variables); None on failure."""
    import scipy.optimize

    nr = real.size
    if np.any(real >= 0) or np.any(upper.real >= 0):
        return None
    x0 = np.concatenate([np.log(-real), np.log(-upper.real), np.log(upper.imag)])

    def poles_of(x):
        x = np.clip(x, -700.0, 700.0)
        r = -np.exp(x[:nr])
        u = -np.exp(x[nr : nr + upper.size]) + 1j * np.exp(x[nr + upper.size :])
        return r, u

    def resid(x):
        r, u = poles_of(x)
        try:
            _, fitted = _residues(s, kn, sw, r, u)
        except np.linalg.LinAlgError:
            return np.full(2 * s.size, 1e3)
        return weighted_stack(kn - fitted, sw)

    try:
        with np.errstate(all="ignore"):
            sol = scipy.optimize.least_squares(resid, x0, method="lm", xtol=1e-10, ftol=1e-12,
                                               max_nfev=15 * (x0.size + 1))
    except (ValueError, np.linalg.LinAlgError):
        return None
    if not np.all(np.isfinite(sol.x)):
        return None
    r, u = poles_of(sol.x)
    r = np.sort(r)
    allp = np.concatenate([r, u])
    if not np.all(np.isfinite(allp)) or np.abs(allp).max() > 1e6 or np.abs(allp).min() < 1e-8:
        return None
    with np.errstate(all="ignore"):
        c, fitted = _residues(s, kn, sw, r, u)
    cost = float(np.linalg.norm(weighted_stack(kn - fitted, sw))) / norm_k
    if not (np.isfinite(cost) and np.all(np.isfinite(c))):
        return None
    return cost, r, u, c


def refit_numerator(
    omega: Any, K: Any, den: Any, *, weights: Any = None, re_weights: Any = None
) -> np.ndarray:
    """Least-squares numerator s·P'(s) (deg P' = n − 2) for a fixed denominator.

    Parameters
    ----------
    omega
        Frequencies [rad/s].
    K
        K(jω) [SI].
    den
        Monic denominator, descending [SI] (e.g. after reflecting unstable poles, 8.3.4).
    weights
        w_l ≥ 0 on |K − K̂|² (default ones).

    Returns
    -------
    numpy.ndarray
        ``num`` of length n, descending, ``num[-1] == 0`` (zero at s = 0).

    Notes
    -----
    The paper only reflects unstable poles; keeping the old numerator with a reflected
    denominator wrecks high orders (measured: relerrK from < 1 % to 30–120 %). Re-fitting is
    linear (the denominator is fixed) and solved in the partial-fraction basis of the poles,
    with the monomial basis s^m/Q(s) as a fallback when poles repeat.
    """
    w, k, wt = _check_data(omega, K, weights)
    den = np.asarray(den, dtype=float)
    if den.ndim != 1 or den.size < 3 or den[0] == 0:
        raise FitError(f"den must be a 1-D polynomial of degree >= 2, got {den}")
    den = den / den[0]
    n = check_order(den.size - 1, w.size)
    w_ref, alpha = _normalise(w, k)
    s = 1j * w / w_ref
    kn = alpha * k
    sw = _row_weights(wt, re_weights, w.size)
    dn = den * w_ref ** -np.arange(n + 1)  # Q(s) = w_ref^n Q'(s/w_ref)
    p = np.roots(dn)
    sep = np.abs(p[:, None] - p[None, :]) + np.diag(np.full(n, np.inf))
    if sep.min() > 1e-6 * max(np.abs(p).max(), 1e-300) and np.all(np.abs(p) > 0):
        # np.roots of a real polynomial returns exact conjugate pairs only up to rounding:
        # symmetrise before building the real basis.
        real, upper = split_poles(_symmetrise(p))
        c, _ = _residues(s, kn, sw, real, upper)
        poles_n, res_n = poles_and_residues(c, real, upper)
        num, _ = _poly_from_pr(poles_n * w_ref, res_n * w_ref / alpha)
        return num
    numn = _monomial_refit(s, kn, sw, dn)
    # back to SI: num(s) = w_ref^n num'(s/w_ref) / α
    return numn * w_ref ** (n - np.arange(1, n + 1)) / alpha


def _symmetrise(p: np.ndarray) -> np.ndarray:
    scale = max(float(np.abs(p).max()), 1e-300)
    out = p.copy()
    real = np.abs(p.imag) <= 1e-9 * scale
    out[real] = p[real].real
    up = np.where(~real & (p.imag > 0))[0]
    lo = list(np.where(~real & (p.imag < 0))[0])
    for i in up:
        j = min(lo, key=lambda m: abs(p[m] - np.conj(p[i])))
        lo.remove(j)
        avg = 0.5 * (p[i] + np.conj(p[j]))
        out[i], out[j] = avg, np.conj(avg)
    return out


def stabilize(
    omega: Any, K: Any, num: Any, den: Any, *, weights: Any = None
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Reflect unstable poles (8.3.4) and re-fit the numerator for the new denominator.

    Returns
    -------
    num, den, changed
        The stable model and whether anything was reflected.
    """
    den = np.asarray(den, dtype=float)
    p = den_roots(den)
    if np.all(p.real < 0):
        return np.asarray(num, dtype=float), den, False
    p = np.where(p.real >= 0, -np.conj(p) - 1e-12 * max(np.abs(p).max(), 1.0), p)
    new_den = np.real(np.poly(p))
    new_num = refit_numerator(omega, K, new_den, weights=weights)
    log.info(
        "reflected %d unstable pole(s) and re-fitted the numerator",
        int(np.sum(np.roots(den).real >= 0)),
    )
    return new_num, new_den, True


# --------------------------------------------------------------------------------------------
# the CouplingFit


def peak_ratio(num: np.ndarray, den: np.ndarray, K: np.ndarray) -> float:
    """max|K̂(jω)| over max|K(jω_data)|, the maximum found by
    :func:`cummins.validate.guard.peak_response` (on :data:`GUARD_GRID`, at the model's own
    resonances, where a grid can miss a sharp peak, and maximised locally)."""
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    key = (num.shape, num.tobytes(), den.shape, den.tobytes())
    pk = _PEAKS.get(key)
    if pk is None:
        pk = remember(_PEAKS, key, peak_response(*rational_response(num, den))[0])
    return float(pk / np.abs(K).max())


#: max|K̂(jω)| of the last few models :func:`peak_ratio` was asked about: the order search
#: judges one model up to three times (its candidate, the raw model it records, the chosen
#: coupling's final metrics), and the peak is a deterministic function of num and den alone.
_PEAKS: dict[tuple[Any, ...], float] = {}


def _ss_to_num(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Numerator of C (sI − A)^{-1} B (D = 0) for the poles of A, through the residues.

    det(sI − A + BC) − det(sI − A) is exact in theory but the eigenvalues of A − BC are of the
    size of C (~|K|, 1e9 for a ship) and expanding them cancels catastrophically; the residues
    r_k = (C V)_k (V⁻¹ B)_k of the (well-conditioned, modal) realisation do not.
    """
    lam, V = np.linalg.eig(A)
    r = (C.astype(complex) @ V)[0] * np.linalg.solve(V, B.astype(complex))[:, 0]
    num, _ = _poly_from_pr(lam, r)
    return num


def _passivity_info(num: np.ndarray, den: np.ndarray, min_key: str) -> dict[str, Any]:
    from ..validate.passivity import siso_passivity

    res = siso_passivity(num, den)
    out: dict[str, Any] = {"passive_after": bool(res.passive), min_key: float(res.min_value)}
    if not out["passive_after"]:
        out["passivity_violation_bands"] = [[float(a), float(b)] for a, b in res.bands]
    return out


#: Dense grid [rad/s] relative to the data band on which :func:`grid_passive_numerator` screens
#: passivity: 1e-3 ω_min … 1e3 ω_max. Re K̂ grows like ω² below the band and decays like 1/ω²
#: above it, so three decades either side reach the asymptotic regime of every fit seen here.
SCREEN_POINTS = 400
#: Grid points (besides the data) of :func:`refine_passive`, evaluated ~100 times per refinement.
REFINE_POINTS = 120
#: Trust-region iterations of :func:`refine_passive` (each one Jacobian of n + 1 residuals), and
#: the relative forward-difference step of that Jacobian. A short polish, not a minimisation:
#: the passive refit is non-convex and its outcome still moves with the budget (MIMO worst
#: ratios barge/FPSO x1.045/x1.030 at 5, x1.096/x1.53 at 10, x1.15/x1.06 at 20), so the budget
#: is fixed here rather than left to a solver's defaults.
REFINE_ITERATIONS = 5
REFINE_STEP = 1e-6
#: Relative margin (× max|K|) kept at the screening points (as in the exact enforcement).
SCREEN_MARGIN = 1e-7
#: Weight of the peak-guard penalty in :func:`refine_passive` (per grid point, on the excess of
#: |K̂| over GUARD_FACTOR max|K|, against the weighted data residual): large, so that the guard
#: acts as a constraint.
PEAK_PENALTY = 10.0
#: Smallest damping ratio (−Re p / Im p, approximately) the poles of :func:`refine_passive` may
#: take: the lightest physical radiation poles seen in the data here have ζ ≈ 0.006 (FPSO roll).
ZETA_MIN = 1e-3


def _screen_grid(w: np.ndarray, points: int = SCREEN_POINTS) -> np.ndarray:
    lo, hi = float(w.min()), float(w.max())
    return np.unique(np.concatenate([np.geomspace(lo * 1e-3, hi * 1e3, points), w]))


def _ldp_nnls(E: np.ndarray, f: np.ndarray) -> np.ndarray | None:
    """min ||z|| subject to E z ≥ f, None if infeasible or if NNLS does not converge (then the
    caller keeps its current model): :func:`cummins.identify.enforce_siso.least_distance`."""
    from .enforce_siso import least_distance

    try:
        return least_distance(E, f)
    except RuntimeError:
        return None


def _passive_residues(s, kn, sw, Pg, h, real, upper):
    """Residues minimising Σ w |K − K̂|² with K̂(0) = 0 and Re K̂ ≥ h at the rows of ``Pg``.

    (Normalised variables.) Returns (c, weighted residual vector) or None. An active-set loop:
    the violated grid points (and their neighbours) are constrained, then the points the new
    solution violates are added, until there are none (a handful of rounds, not 400 rows).
    """
    Phi = pf_basis(s, real, upper)
    Z = nullspace_row(basis_at_zero(real, upper))
    M = weighted_stack(Phi @ Z, sw)
    rhs = weighted_stack(kn, sw)
    cs = np.linalg.norm(M, axis=0)
    cs[cs == 0] = 1.0
    Q, R = np.linalg.qr(M / cs)
    if not np.all(np.isfinite(R)) or np.abs(np.diag(R)).min() < 1e-13 * np.abs(np.diag(R)).max():
        return None
    ystar = np.linalg.solve(R, Q.T @ rhs)
    Gz = (Pg @ Z).real / cs  # rows of Re K̂ at the grid in the scaled unknowns
    E = np.linalg.solve(R.T, Gz.T).T
    f = h - Gz @ ystar
    act = np.zeros(f.size, bool)
    viol = f > 0
    z = np.zeros(E.shape[1])
    for _ in range(12):
        if not viol.any():
            break
        act |= viol | np.roll(viol, 1) | np.roll(viol, -1)
        z = _ldp_nnls(E[act], f[act])
        if z is None:
            return None
        viol = (E @ z < f - 1e-9 * np.abs(f).max()) & ~act
    y = (ystar + np.linalg.solve(R, z)) / cs
    return Z @ y, rhs - M @ y


def grid_passive_numerator(
    omega: Any, K: Any, num: Any, den: Any, *, weights: Any = None
) -> tuple[np.ndarray, bool]:
    """Cheap screen of passivity enforcement: the constraint Re K̂ ≥ 0 on a dense grid only.

    The same convex programme as the exact enforcement
    (:func:`cummins.identify.enforce_siso.enforce_siso_passivity`: min Σ w |K − K̂|² over the
    residues, poles kept, K̂(0) = 0 kept), but with the constraints imposed at once on the
    points of :func:`_screen_grid` instead of being added where the exact test finds
    violations. It estimates what enforcement will cost, so that order selection runs the
    exact test only on candidates that can be accepted. Nothing it returns is certified.

    Returns
    -------
    num, changed
        The numerator [SI] (``num`` itself when the model is already ≥ 0 on the grid) and
        whether it was changed.
    """
    w, k, wt = _check_data(omega, K, weights)
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    den = den / den[0]
    n = den.size - 1
    g = _screen_grid(w)
    w_ref, alpha = _normalise(w, k)
    p = np.roots(den * w_ref ** -np.arange(n + 1))
    sep = np.abs(p[:, None] - p[None, :]) + np.diag(np.full(n, np.inf))
    if not (sep.min() > 1e-6 * max(np.abs(p).max(), 1e-300) and np.all(p.real < 0)):
        return num, False  # repeated poles: leave it to the exact enforcement
    real, upper = split_poles(_symmetrise(p))
    Pg = pf_basis(1j * g / w_ref, real, upper)
    # the current model in this basis: its residues in normalised units
    numn = alpha * num * w_ref ** -(n - np.arange(1, n + 1))
    c0 = _coef_in_basis(p, numn, den * w_ref ** -np.arange(n + 1), real, upper)
    peak = float(np.abs(alpha * k).max())
    shape = np.minimum(1.0, np.minimum((g / w.min()) ** 2, (w.max() / g) ** 2))
    h = SCREEN_MARGIN * peak * shape
    if np.all((Pg @ c0).real >= h - 1e-10 * peak * shape):
        return num, False
    sw = _row_weights(wt, None, w.size)
    out = _passive_residues(1j * w / w_ref, alpha * k, sw, Pg, h, real, upper)
    if out is None:
        return num, False
    c = out[0]
    poles_n, res_n = poles_and_residues(c, real, upper)
    num_p, _ = _poly_from_pr(poles_n * w_ref, res_n * w_ref / alpha)
    return num_p, True


def _coef_in_basis(p, numn, denn, real, upper) -> np.ndarray:
    """Real basis coefficients (see :func:`pf_basis`) of numn/denn with simple poles p."""
    r_real = np.polyval(numn, real) / np.polyval(np.polyder(denn), real)
    r_up = np.polyval(numn, upper) / np.polyval(np.polyder(denn), upper)
    return np.concatenate([r_real.real, np.column_stack([r_up.real, r_up.imag]).ravel()])


def passive_on_grid(num: Any, den: Any, omega: Any) -> bool:
    """Re K̂(jω) ≥ −1e-10 max|K̂| on the screening grid of the band ``omega`` (not a proof)."""
    g = _screen_grid(np.asarray(omega, dtype=float))
    kh = evaluate(num, den, g)
    return bool(kh.real.min() >= -1e-10 * np.abs(kh).max())


def refine_passive(
    omega: Any, K: Any, num: Any, den: Any, *, weights: Any = None, max_nfev: int | None = None
) -> tuple[np.ndarray, np.ndarray] | None:
    """Passive fit with the poles free: min over poles and residues of Σ w |K − K̂|², Re K̂ ≥ 0.

    Enforcement with the poles kept (8.3.5) can cost several times the fit's own error when
    a pole sits just outside the band (FPSO roll: 1.2 % -> 4.7 %). Here the poles move too:
    variable projection (Golub & Pereyra 1973) over stable poles (Re p = −e^a), the residues
    for each set of poles being the passivity-constrained least squares of
    :func:`grid_passive_numerator` (K̂(0) = 0, Re K̂ ≥ 0 on the dense screening grid). Starts
    from ``num/den``. The result is not certified: pass it through the exact enforcement.
    ``max_nfev`` caps the trust-region iterations (default ``REFINE_ITERATIONS``).

    Returns
    -------
    (num, den) [SI] or None when the refinement failed or did not improve on the start.
    """
    import scipy.optimize

    w, k, wt = _check_data(omega, K, weights)
    den = np.asarray(den, dtype=float) / float(den[0])
    num = np.asarray(num, dtype=float) / float(np.asarray(den)[0])
    n = den.size - 1
    w_ref, alpha = _normalise(w, k)
    p = np.roots(den * w_ref ** -np.arange(n + 1))
    if not np.all(p.real < 0):
        return None
    real, upper = split_poles(_symmetrise(p))
    nr = real.size
    # a coarser grid than the screen's: the exact enforcement that follows removes what slips
    # between its points (a small change, the poles being right)
    g = _screen_grid(w, REFINE_POINTS)
    sg = 1j * g / w_ref
    s = 1j * w / w_ref
    kn = alpha * k
    sw = _row_weights(wt, None, w.size)
    peak = float(np.abs(kn).max())
    shape = np.minimum(1.0, np.minimum((g / w.min()) ** 2, (w.max() / g) ** 2))
    h = SCREEN_MARGIN * peak * shape
    x0 = np.concatenate([np.log(-real), np.log(np.maximum(-upper.real - ZETA_MIN * upper.imag,
                                                          1e-8 * upper.imag)), np.log(upper.imag)])
    bad = np.full(2 * w.size, 10.0 * float(np.linalg.norm(weighted_stack(kn, sw))))

    def poles_of(x):
        # damping ratio kept above ZETA_MIN: nearly undamped poles are the spurious "wins" of
        # of unconstrained refinement, and on the imaginary axis the model is no longer stable
        x = np.clip(x, -20.0, 20.0)
        im = np.exp(x[nr + upper.size :])
        return -np.exp(x[:nr]), -(np.exp(x[nr : nr + upper.size]) + ZETA_MIN * im) + 1j * im

    bad = np.concatenate([bad, np.zeros(g.size)])
    cap = GUARD_FACTOR * peak

    def resid(x):
        r, u = poles_of(x)
        with np.errstate(all="ignore"):
            try:
                Pg = pf_basis(sg, r, u)
                out = _passive_residues(s, kn, sw, Pg, h, r, u)
            except (np.linalg.LinAlgError, ValueError):
                return bad
            if out is None or not np.all(np.isfinite(out[1])):
                return bad
            # the peak guard as a penalty: free poles must not buy relerrK with a
            # spike between or beyond the data
            over = np.maximum(np.abs(Pg @ out[0]) - cap, 0.0)
        return np.concatenate([out[1], PEAK_PENALTY * over])

    def jac(x):
        # forward differences with a step fixed here (relative to the log-parameters): the
        # residual is only piecewise smooth (the active set of the constrained residues), and
        # a solver's built-in difference scheme made the outcome move with the scipy version
        # (MINPACK's LM from 1.16 on: barge roll 3.07 % -> 2.29 %); trust-region reflective
        # steps on this Jacobian give the same poles to 8 digits on scipy 1.15 and 1.17
        return scipy.optimize.approx_fprime(x, resid, REFINE_STEP * np.maximum(1.0, np.abs(x)))

    r0 = resid(x0)
    try:
        sol = scipy.optimize.least_squares(resid, x0, jac=jac, method="trf", xtol=1e-8,
                                           ftol=1e-8, max_nfev=max_nfev or REFINE_ITERATIONS)
    except (ValueError, np.linalg.LinAlgError):
        return None
    if not np.all(np.isfinite(sol.x)) or np.linalg.norm(sol.fun) >= np.linalg.norm(r0):
        return None
    r, u = poles_of(sol.x)
    out = _passive_residues(s, kn, sw, pf_basis(sg, r, u), h, r, u)
    if out is None:
        return None
    poles_n, res_n = poles_and_residues(out[0], r, u)
    return _poly_from_pr(poles_n * w_ref, res_n * w_ref / alpha)


def enforce_passive_numerator(
    omega: Any, K: Any, num: Any, den: Any, *, weights: Any = None, prefer: Any = None
) -> tuple[np.ndarray, dict[str, Any]]:
    """Decide passivity of a diagonal K̂ = num/den exactly and enforce it if needed.

    Uses :func:`cummins.validate.passivity.siso_passivity` (exact over 0 < ω < ∞) and
    :func:`cummins.identify.enforce_siso.enforce_siso_passivity` (minimal change of the residues,
    poles kept, zero at s = 0 kept).

    ``prefer``: a numerator for the same ``den`` already made passive on a dense grid
    (:func:`grid_passive_numerator`, the same programme with its constraints imposed at once).
    It is put to the exact test first; when it passes, it is the result (one exact test instead
    of one per round of the enforcement, and a relerrK within 3-4 digits of the exact
    enforcement's: FPSO and semisub diagonals); when it does not, ``num`` is enforced as usual.

    Returns
    -------
    num, info
        The (possibly new) numerator [SI] and ``passive_after`` (certified by the exact test),
        ``passivity_enforced``, ``passivity_min_before``, ``passivity_violation_bands``,
        ``passivity_enforcement`` (the enforcement's own report), ``passivity_min_after``.
    """
    w, k, wt = _check_data(omega, K, weights)
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    from .enforce_siso import enforce_siso_passivity

    if prefer is not None:
        num_g = np.asarray(prefer, dtype=float).copy()
        num_g[-1] = 0.0
        after = _passivity_info(num_g, den, "passivity_min_after")
        if after["passive_after"]:
            # (num itself is not put to the exact test: it was found below −1e-10 max|K̂| on
            # the dense grid, the exact test's own threshold, so it fails that test too)
            kg = evaluate(num, den, _screen_grid(w))
            return num_g, {
                "passivity_min_before": float(kg.real.min()),
                "passivity_enforced": True,
                "passivity_enforcement": {"method": "dense-grid programme "
                                          "(grid_passive_numerator), certified by the exact test"},
                "passive_after": True,
                "passivity_min_after": after["passivity_min_after"],
            }
    Ar, Br, Cr, _ = realize(num, den)
    n = den.size - 1
    # enforce_siso_passivity decides passivity exactly first and returns C unchanged when the
    # model is passive, so no separate test is needed before it.
    Cn, pinfo = enforce_siso_passivity(
        Ar, Br, Cr, w, k, weights=None if weights is None else np.sqrt(wt)
    )
    info: dict[str, Any] = {"passivity_min_before": float(pinfo.get("min_before", 0.0))}
    if not pinfo.get("changed", True):
        info["passive_after"] = bool(pinfo.get("passive", False))
        info["passivity_enforced"] = False
        if not info["passive_after"]:
            info["passivity_violation_bands"] = _jsonable(pinfo.get("bands_before", []))
        return num, info
    info["passivity_violation_bands"] = _jsonable(pinfo.get("bands_before", []))
    Cn = np.asarray(Cn, dtype=float).reshape(1, n)
    num_new = _ss_to_num(Ar, Br, Cn)
    num_new[-1] = 0.0
    after = _passivity_info(num_new, den, "passivity_min_after")
    info["passivity_enforced"] = True
    info["passivity_enforcement"] = _jsonable(pinfo)
    info["passive_after"] = after["passive_after"]
    info["passivity_min_after"] = after["passivity_min_after"]
    if not after["passive_after"]:
        info["passivity_violation_bands_after"] = after["passivity_violation_bands"]
    return num_new, info


def make_coupling_fit(
    influenced: str,
    radiating: str,
    omega: Any,
    K: Any,
    num: Any,
    den: Any,
    *,
    added_mass: Any,
    damping: Any,
    added_mass_inf: float,
    ainf_estimated: bool = False,
    band: tuple[float, float] | None = None,
    dropped: Sequence[tuple[float, str]] = (),
    order_selection: Mapping[str, list[Any]] | None = None,
    info: Mapping[str, Any] | None = None,
    enforce_passivity: bool = True,
    weights: Any = None,
) -> CouplingFit:
    """Stabilise, realise, decide/enforce passivity, measure, and build a CouplingFit.

    Parameters
    ----------
    influenced, radiating
        DOF names (force on ``influenced`` due to the velocity of ``radiating``).
    omega, K
        The fitted data: frequencies [rad/s] and K(jω) [SI] (after band and wild points).
    num, den
        The rational fit [SI] (e.g. :attr:`RationalFit.num`, :attr:`RationalFit.den`).
    added_mass, damping
        A(ω), B(ω) at ``omega`` [SI], for the metrics (52)-(53).
    added_mass_inf
        A∞ used to form K [SI] (data value or joint estimate).
    ainf_estimated
        True for a joint estimate (section 9).
    band
        (ω_min, ω_max) [rad/s] of the data considered (default: the range of ``omega``).
    dropped
        ((ω, reason), ...) of the points removed.
    order_selection
        The cost-versus-order curve (see :class:`CouplingFit`).
    info
        Extras to keep (JSON-serialisable). ``info["passive_after"] = True`` certifies that
        ``num/den`` already passed the exact passivity test (it is then not repeated).
    enforce_passivity
        For a diagonal coupling that is not passive, make it passive by a minimal change of
        its residues (:func:`cummins.identify.enforce_siso.enforce_siso_passivity`).
    weights
        Weights used in the fit (for the numerator re-fit after reflection).

    Returns
    -------
    CouplingFit
        Stable always; for a diagonal coupling ``passive`` is decided exactly over 0 < ω < ∞.
    """
    w, k, wt = _check_data(omega, K, weights)
    A_data, B_data = _per_frequency(w, added_mass, damping)
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    den_lead = den[0]
    num, den = num / den_lead, den / den_lead
    n = den.size - 1
    extra: dict[str, Any] = dict(info or {})

    num, den, reflected = stabilize(w, k, num, den, weights=wt)
    if reflected:
        extra["reflected_poles"] = True
    Ar, Br, Cr, Dr = realize(num, den)
    poles = np.linalg.eigvals(Ar)
    stable = bool(np.all(poles.real < 0))
    if not stable:
        raise FitError(
            f"coupling ({influenced}, {radiating}), order {n}: could not obtain a stable model "
            f"(poles {poles[poles.real >= 0]}); try another order"
        )

    passive: bool | None = None
    # ``info["passive_after"] is True`` says the caller certified exactly this num/den with the
    # exact test (order selection does); it is not repeated.
    certified = extra.pop("passive_after", None) is True and not reflected
    if influenced == radiating and certified:
        passive = True
        extra.setdefault("enforcement_cost_relerrK", 0.0)
    elif influenced == radiating:
        num_p, passive = _diagonal_passivity(w, k, wt, num, den, A_data, B_data, added_mass_inf,
                                             extra, enforce_passivity)
        if num_p is not num:
            num = num_p
            Ar, Br, Cr, Dr = realize(num, den)

    kh = evaluate(num, den, w)
    metrics = fit_metrics(w, A_data, B_data, added_mass_inf, kh, K=k)
    extra["peak_ratio"] = peak_ratio(num, den, k)
    if band is None:
        band = (float(w.min()), float(w.max()))
    return CouplingFit(
        influenced_dof=str(influenced),
        radiating_dof=str(radiating),
        order=n,
        num=num,
        den=den,
        A=Ar,
        B=Br,
        C=Cr,
        D=Dr,
        stable=stable,
        passive=passive,
        metrics=metrics,
        band=band,
        omega=w,
        dropped=tuple((float(a), str(b)) for a, b in dropped),
        order_selection=dict(order_selection or {}),
        added_mass_inf=float(added_mass_inf),
        ainf_estimated=bool(ainf_estimated),
        info=FitInfo.of(extra),
    )


def _per_frequency(w: np.ndarray, added_mass: Any, damping: Any) -> tuple[np.ndarray, np.ndarray]:
    """A(ω), B(ω) as float arrays of one value per frequency of ``w`` (else FitError)."""
    A_data = np.asarray(added_mass, dtype=float)
    B_data = np.asarray(damping, dtype=float)
    if A_data.shape != w.shape or B_data.shape != w.shape:
        raise FitError(
            f"added_mass and damping must have one value per frequency ({w.size}), got "
            f"{A_data.shape} and {B_data.shape}"
        )
    return A_data, B_data


def _diagonal_passivity(
    w: np.ndarray, k: np.ndarray, wt: np.ndarray, num: np.ndarray, den: np.ndarray,
    A_data: np.ndarray, B_data: np.ndarray, added_mass_inf: float, extra: dict[str, Any],
    enforce: bool,
) -> tuple[np.ndarray, bool]:
    """(numerator, passive) of a diagonal coupling for :func:`make_coupling_fit`.

    Decides passivity exactly and, with ``enforce``, makes the model passive; the numerator is
    ``num`` itself unless enforcement changed it. The record of the enforcement goes into
    ``extra`` (what an earlier enforcement, in order selection, put there is kept).
    """
    if enforce:
        num_p, pinfo = enforce_passive_numerator(w, k, num, den, weights=wt)
    else:
        num_p, pinfo = num, _passivity_info(num, den, "passivity_min_before")
    passive = bool(pinfo.pop("passive_after"))
    out = num
    if pinfo.get("passivity_enforced"):
        before = fit_metrics(w, A_data, B_data, added_mass_inf, evaluate(num, den, w), K=k)
        after = fit_metrics(w, A_data, B_data, added_mass_inf, evaluate(num_p, den, w), K=k)
        pinfo["relerrK_before_enforcement"] = float(before["relerrK"])
        pinfo["enforcement_cost_relerrK"] = float(after["relerrK"] - before["relerrK"])
        out = num_p
    # information from an earlier enforcement (order selection) is kept
    for key_, val_ in pinfo.items():
        extra.setdefault(key_, val_)
    extra.setdefault("enforcement_cost_relerrK", 0.0)
    return out, passive


def rebuild_coupling_fit(
    fit: CouplingFit,
    num: Any,
    *,
    K: Any,
    added_mass: Any,
    damping: Any,
    passive: bool | None = None,
    info: Mapping[str, Any] | None = None,
) -> CouplingFit:
    """A copy of ``fit`` with a new numerator (same poles), re-realised and re-measured.

    The hook for MIMO passivity enforcement (:mod:`cummins.identify.enforce_mimo`,
    :mod:`cummins.identify.perturb`), which changes residues of several couplings at once and
    must hand back CouplingFits.

    Parameters
    ----------
    fit
        The coupling fit to change.
    num
        New numerator [SI], length ``fit.order``; ``num[-1]`` is forced to 0.
    K, added_mass, damping
        The fitted data at ``fit.omega`` (for the metrics).
    passive
        The new passivity verdict (None keeps ``fit.passive``).
    info
        Entries to add to ``fit.info``.
    """
    from dataclasses import replace

    num = np.asarray(num, dtype=float).copy()
    if num.size != fit.order:
        raise FitError(f"num must have {fit.order} coefficients, got {num.size}")
    num[-1] = 0.0
    Ar, Br, Cr, Dr = realize(num, fit.den)
    kh = evaluate(num, fit.den, fit.omega)
    metrics = fit_metrics(fit.omega, added_mass, damping, fit.added_mass_inf, kh, K=K)
    new_info = FitInfo.of({**fit.info, **(info or {})})
    return replace(
        fit, num=num, A=Ar, B=Br, C=Cr, D=Dr, metrics=metrics,
        passive=fit.passive if passive is None else bool(passive), info=new_info,
    )


def _jsonable(obj: Any) -> Any:
    """A JSON-serialisable copy (numpy scalars and arrays to Python floats and lists)."""
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        return float(obj)
    if isinstance(obj, complex):
        return [obj.real, obj.imag]
    if obj is None or isinstance(obj, (int, str)):
        return obj
    return str(obj)
