"""The peak of a model's |K̂(jω)|, found where a model can peak: on a dense grid, at its own
resonances (from its poles) and by a local maximisation around the largest values.

One function serves every |K̂| bound of the package (the peak guard of order selection, of the
compact MIMO fit and of ``cummins check``), whatever form the model is in: it takes the
frequency response as a callable and the poles.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..lti import den_roots, model_response, response_function

__all__ = ["GUARD_GRID", "resonance_frequencies", "guard_frequencies", "peak_response",
           "rational_response"]

#: Dense grid [rad/s] on which a model's peak is judged and passivity is checked.
GUARD_GRID = np.logspace(-4, 3, 4000)
#: Local maximisation of :func:`peak_response`: the largest local maxima of the sampled
#: |K̂| (at most this many, and only those within REFINE_WITHIN of the largest sample: a
#: maximum sampled lower cannot be the peak, since the samples read every lightly damped pair
#: to within 3 % of its top and the grid a broad peak to within 1e-5) are each refined ...
REFINE_PEAKS = 3
REFINE_WITHIN = 0.9
#: ... over this many rounds, each sampling the bracket between the neighbours of the best
#: point at REFINE_SAMPLES points (the bracket shrinks 10-fold a round: three rounds take the
#: 0.4 % spacing of GUARD_GRID to ~4e-6 of ω, where |K̂| of a peak of relative width w is read
#: to within (4e-6/w)²/2; a pair from resonance_frequencies starts from a bracket of σ).
REFINE_ROUNDS = 3
REFINE_SAMPLES = 21


def resonance_frequencies(poles: Any) -> np.ndarray:
    """Frequencies [rad/s] where a model with these poles can peak between grid points.

    For each pole p = −σ + jν: ν and |p| (the peak of a lightly damped pair lies within O(σ)
    of ν, where its term alone reaches |r|/σ), and ν ± σ/2, ν ± σ, ν ± 2σ (its half-power
    neighbourhood, where a neighbouring term can move the maximum). A log grid cannot stand in
    for these: a pole with ζ = 3·10⁻⁵ at 4 rad/s is 2.4·10⁻⁴ rad/s wide, a hundredth of the
    spacing of :data:`GUARD_GRID` there.
    """
    p = np.atleast_1d(np.asarray(poles, dtype=complex))
    nu, sig = np.abs(p.imag), np.abs(p.real)
    off = np.array([-2.0, -1.0, -0.5, 0.5, 1.0, 2.0])
    w = np.concatenate([nu, np.abs(p), (nu[:, None] + off[None, :] * sig[:, None]).ravel()])
    return np.unique(w[np.isfinite(w) & (w > 0)])


def guard_frequencies(den: Any) -> np.ndarray:
    """:data:`GUARD_GRID` and the :func:`resonance_frequencies` of the poles of ``den``."""
    den = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=float)), "f")
    if den.size < 2:
        return GUARD_GRID
    return np.unique(np.concatenate([GUARD_GRID, resonance_frequencies(np.roots(den))]))


def rational_response(num: Any, den: Any) -> tuple[Callable[[np.ndarray], np.ndarray], np.ndarray]:
    """(ω -> num(jω)/den(jω), poles of den), the poles and the residues computed once
    (:func:`cummins.lti.den_roots`, :func:`cummins.lti.model_response`): for
    :func:`peak_response`, which evaluates a model several times."""
    num = np.asarray(num, dtype=float)
    den = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=float)), "f")
    if den.size < 2:
        p = np.zeros(0, dtype=complex)
        f = response_function(num, den, p)
    else:
        p, f = den_roots(den), model_response(num, den)
    return (lambda w: f(np.asarray(w, dtype=float))), p


def peak_response(
    response: Callable[[np.ndarray], np.ndarray],
    poles: Any,
    *,
    grid: Any = GUARD_GRID,
    extra: Any = (),
) -> tuple[float, float]:
    """max|K̂(jω)| over ω > 0, and the frequency [rad/s] where it is reached.

    Parameters
    ----------
    response
        ω [rad/s] (1-D array) -> K̂(jω) (array of the same length, or of shape (len(ω), ...):
        the maximum is then over every entry, a MIMO model's peak).
    poles
        The model's poles [rad/s] (complex; conjugates may be omitted).
    grid
        The dense grid [rad/s] (default :data:`GUARD_GRID`).
    extra
        More frequencies [rad/s] to include, e.g. the data's.

    Returns
    -------
    peak, omega_peak

    Notes
    -----
    |K̂| is sampled on ``grid`` ∪ ``extra`` ∪ :func:`resonance_frequencies` (which puts
    points within a quarter half-width of every lightly damped pair, however sharp), then the
    :data:`REFINE_PEAKS` largest local maxima of the samples are each refined by
    :data:`REFINE_ROUNDS` rounds of sampling between their neighbours (where two terms
    interfere, or a broad peak lies between grid points, the maximum is at none of the
    points above). The result is a true value of |K̂| (never above the peak) and, for a
    peak that the samples bracket, the peak to ~1e-7 of ω.
    """
    w = np.concatenate([np.ravel(np.asarray(grid, dtype=float)),
                        np.ravel(np.asarray(extra, dtype=float)), resonance_frequencies(poles)])
    w = np.unique(w[np.isfinite(w) & (w > 0)])

    def mag(x: np.ndarray) -> np.ndarray:
        a = np.abs(np.asarray(response(x)))
        return a.reshape(x.size, -1).max(axis=1) if a.ndim > 1 else a

    a = mag(w)
    a = np.where(np.isfinite(a), a, np.inf)
    k = int(np.argmax(a))
    best, where = float(a[k]), float(w[k])
    if w.size < 3 or not np.isfinite(best):
        return best, where
    inner = np.flatnonzero((a[1:-1] >= a[:-2]) & (a[1:-1] >= a[2:])) + 1
    inner = inner[a[inner] >= REFINE_WITHIN * best]
    inner = inner[np.argsort(a[inner])[::-1][:REFINE_PEAKS]]
    lo, hi = w[inner - 1], w[inner + 1]
    t = np.linspace(0.0, 1.0, REFINE_SAMPLES)
    for _ in range(REFINE_ROUNDS):
        if lo.size == 0:
            break
        x = lo[:, None] * (hi / lo)[:, None] ** t[None, :]  # log-spaced within each bracket
        ax = mag(x.ravel()).reshape(x.shape)
        ax = np.where(np.isfinite(ax), ax, np.inf)
        j = np.argmax(ax, axis=1)
        rows = np.arange(x.shape[0])
        top = ax[rows, j]
        m = int(np.argmax(top))
        if top[m] > best:
            best, where = float(top[m]), float(x[m, j[m]])
        lo = x[rows, np.maximum(j - 1, 0)]
        hi = x[rows, np.minimum(j + 1, REFINE_SAMPLES - 1)]
    return best, where
