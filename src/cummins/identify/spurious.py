"""Spurious resonances of a BEM solution: irregular frequencies that are several samples wide.

A BEM code run without irregular-frequency removal solves an integral equation that is
singular at the eigenfrequencies of the interior (Dirichlet) problem of the hull. Discretised,
the singularity becomes a pole pair p, p̄ of the computed K(s) very close to the imaginary axis,
and where the frequency grid is fine enough to resolve it, the data show a narrow resonance
several samples wide rather than a single bad point (a WAMIT 7.3 hemisphere sampled every
0.05 rad/s: heave at 5.02 rad/s with ζ = 0.0013, surge at 6.22 rad/s with ζ = 0.0033, each
spoiling A and B over ±0.3 rad/s by its Lorentzian tails).

Such a feature is recognised here by three properties that together a physical radiation
resonance of a floating body does not have:

- **one pole explains it**: a polynomial trend plus c/(jω − p) fits a window of ±6 to ±12
  samples around it with a residual below :data:`SPURIOUS_FIT` of what the trend alone leaves
  (hemisphere: below 0.002; no resonance of the semisub, FPSO, IEA 15 MW semi, barge, two
  cylinders or the Nemoh RM3 float comes near it — those are broad, and several poles shape
  them);
- **it is lightly damped**: ζ = σ/|p| ≤ :data:`SPURIOUS_DAMPING` (hemisphere 0.0013–0.0072;
  the broad resonances above 0.04–0.7);
- **it takes damping away**: on the diagonal coupling where it is strongest, its contribution
  at resonance, c/σ, points within :data:`SPURIOUS_DIP` of the negative real axis — a dip in
  B_ii (hemisphere: 153°–176°). A lightly damped physical resonance of the fluid (a moonpool's
  piston mode, a gap between hulls) radiates more at resonance, not less: the HAMS moonpool
  cylinder's heave mode at 2.70 rad/s (ζ = 0.013) points at −31° and is kept.

The pole is common to every coupling of a group of coupled DOFs (the irregular frequency
belongs to the hull, not to one DOF); each coupling has its own residue. The resonance is taken
out of the data, c/(jω − p) + c̄/(jω − p̄) subtracted from K(jω) of every coupling of the group,
and the points where that correction exceeds :data:`SPURIOUS_DROP` of the coupling's scale
(there the data are mostly the artefact) are dropped and reported.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

__all__ = [
    "SpuriousResonance",
    "find_spurious_resonances",
    "SPURIOUS_FIT",
    "SPURIOUS_DAMPING",
    "SPURIOUS_DIP",
    "SPURIOUS_DROP",
    "SPURIOUS_BEYOND",
]

#: Residual of trend + one pole over that of the trend alone, on the window, below which one
#: pole explains the feature (module docstring).
SPURIOUS_FIT = 0.05
#: Largest damping ratio of a spurious pole (module docstring).
SPURIOUS_DAMPING = 0.02
#: Largest angle [degrees] between the contribution at resonance and the negative real axis.
SPURIOUS_DIP = 60.0
#: A point whose correction exceeds this fraction of the coupling's scale is dropped.
SPURIOUS_DROP = 0.1
#: Half-widths of the windows tried, in samples (the best fit counts): wide enough for the
#: tails of a resonance one to three samples wide, narrow enough for a polynomial to follow the
#: physical curve beneath it (the barge's A and B bend within ±0.6 rad/s).
SPURIOUS_WINDOWS = (6, 9, 12)
#: Degree of the polynomial trend beneath the pole on a window.
SPURIOUS_TREND = 5


@dataclass(frozen=True)
class SpuriousResonance:
    """One spurious pole pair p = −σ + jν, p̄ of a group of couplings.

    ``residues`` maps each coupling (influenced, radiating) of the group to its residue c [SI,
    units of K], ``scales`` to its scale sqrt(max|K_ii| max|K_jj|); ``depth`` is |c|/σ over
    the scale on the diagonal where it is strongest (``strongest``), ``angle`` [degrees] the
    phase of c/σ there; ``fit_ratio`` the residual ratio of the window fit.
    """

    omega: float
    sigma: float
    residues: dict[tuple[str, str], complex] = field(repr=False)
    scales: dict[tuple[str, str], float] = field(repr=False)
    strongest: str
    depth: float
    angle: float
    fit_ratio: float
    #: The centre lies past the last frequency searched: only the tail was seen.
    beyond: bool = False

    @property
    def zeta(self) -> float:
        return self.sigma / float(np.hypot(self.sigma, self.omega))

    def term(self, key: tuple[str, str], omega: np.ndarray) -> np.ndarray:
        """c/(jω − p) + c̄/(jω − p̄) of coupling ``key`` (zero if not in the group)."""
        c = self.residues.get(key, self.residues.get((key[1], key[0]), 0j))
        p = -self.sigma + 1j * self.omega
        s = 1j * np.asarray(omega, dtype=float)
        return c / (s - p) + np.conj(c) / (s - np.conj(p))

    def describe(self) -> str:
        where = " (past the last frequency: its tail)" if self.beyond else ""
        return (f"a spurious resonance at {self.omega:.4g} rad/s{where} (ζ = {self.zeta:.2g}; "
                f"one pole leaves {100 * self.fit_ratio:.2g} % of the local trend's misfit; it "
                f"takes {self.depth:.1%} of the scale of {self.strongest} away at resonance, a dip "
                "no radiating body has): irregular frequency")


def _project(V: np.ndarray) -> np.ndarray:
    """Projector onto the complement of the columns of V."""
    Q, _ = np.linalg.qr(V)
    return np.eye(V.shape[0]) - Q @ Q.conj().T


def _window_fit(ww: np.ndarray, X: np.ndarray, P: np.ndarray, nu: np.ndarray,
                sg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Residual² of trend + c/(jω − p) per column for every (ν, σ) (broadcast), (..., c), and
    the residues c, (..., c)."""
    p = -sg[..., None] + 1j * nu[..., None]
    g = 1.0 / (1j * ww - p)  # (..., n)
    gp = g @ P.T  # projected basis function
    Xp = P @ X  # (n, c)
    num = gp.conj() @ Xp  # (..., c)
    den = np.sum(np.abs(gp) ** 2, axis=-1)[..., None]
    c = num / den
    r2 = np.sum(np.abs(Xp) ** 2, axis=0) - np.abs(num) ** 2 / den
    return np.maximum(r2, 0.0), c


Pole = tuple[float, float, float, np.ndarray, int]


def _fit_one_pole(ww: np.ndarray, Xw: np.ndarray, centre: float, nu_grid: np.ndarray,
                  cols: np.ndarray, inside: Callable[[float], bool], dip_gate: bool
                  ) -> Pole | None:
    """Trend (about ``centre``) + one pole on the window (ww, Xw): the pole started from the
    best of ``nu_grid`` × a grid of σ and refined (Nelder–Mead); (residual ratio on the
    diagonal where the pole is strongest, ν, σ, residues per column, that column), or None
    when nothing there looks like one lightly damped pole, or the refined centre is not
    ``inside``. With ``dip_gate`` the coarse candidate must also take damping away."""
    d = float(np.median(np.diff(ww)))
    P = _project(np.vander((ww - centre) / (ww[-1] - ww[0]), SPURIOUS_TREND + 1).astype(complex))
    r0 = np.sum(np.abs(P @ Xw) ** 2, axis=0)
    nu, sg = np.meshgrid(nu_grid, d * np.geomspace(0.02, 3, 14))
    cost = _window_fit(ww, Xw, P, nu, sg)[0][..., cols].sum(axis=-1)
    k = np.unravel_index(np.argmin(cost), cost.shape)
    # a candidate must already look like one lightly damped pole (that takes damping away)
    # before it is refined (on the coarse grid of ν and σ: twice the bounds, 30° wider)
    if cost[k] > 0.3**2 * np.sum(r0[cols]) or sg[k] > 2 * SPURIOUS_DAMPING * nu[k]:
        return None
    if dip_gate:
        c = _window_fit(ww, Xw, P, nu[k], sg[k])[1]
        if 180.0 - abs(float(np.degrees(np.angle(c[cols][np.argmax(np.abs(c[cols]))])))) > (
                SPURIOUS_DIP + 30.0):
            return None
    res = scipy.optimize.minimize(
        lambda x: float(_window_fit(ww, Xw, P, np.array(x[0]), np.array(abs(x[1])))[0][cols].sum()),
        [nu[k], sg[k]], method="Nelder-Mead",
        options={"xatol": 1e-6 * d, "fatol": 1e-15 * float(np.sum(r0[cols]))},
    )
    nu_k, sg_k = float(res.x[0]), abs(float(res.x[1]))
    if not inside(nu_k) or sg_k == 0:
        return None
    r2, c = _window_fit(ww, Xw, P, np.array(nu_k), np.array(sg_k))
    q = int(cols[np.argmax(np.abs(c[cols]))])
    ratio = float(np.sqrt(r2[q] / r0[q])) if r0[q] > 0 else 1.0
    return ratio, nu_k, sg_k, c, q


def _one_pole(w: np.ndarray, X: np.ndarray, m: int, half: int, cols: np.ndarray
              ) -> Pole | None:
    """:func:`_fit_one_pole` on the window of ``half`` samples each side of m (None when the
    window is cut by the ends of the data)."""
    lo, hi = m - half, m + half + 1
    if lo < 0 or hi > w.size:
        return None
    ww = w[lo:hi]
    d = float(np.median(np.diff(ww)))
    return _fit_one_pole(ww, X[lo:hi], float(w[m]), w[m] + d * np.linspace(-1.5, 1.5, 13),
                         cols, lambda x: bool(ww[0] < x < ww[-1]), dip_gate=True)


#: How far past the last frequency [grid steps] the centre of a resonance seen only by its
#: tail may lie: a pole further out bends the last window no more than the trend does.
SPURIOUS_BEYOND = 3.0


def _edge_pole(w: np.ndarray, X: np.ndarray, half: int, cols: np.ndarray) -> Pole | None:
    """:func:`_fit_one_pole` on the last 2·``half`` + 1 samples, the pole's centre between the
    point where the interior windows of :func:`_one_pole` end and :data:`SPURIOUS_BEYOND`
    steps past the last frequency. There the data show one flank of a resonance; its centre,
    and its width when it lies past the data, are extrapolated, so the same three properties
    are asked of it as of any other (the angle only of the refined pole: one flank does not
    fix the coarse candidate's)."""
    n = 2 * half + 1
    if w.size < n:
        return None
    ww = w[-n:]
    d = float(np.median(np.diff(ww)))
    lo, hi = float(w[-SPURIOUS_WINDOWS[0] - 1]), float(ww[-1] + SPURIOUS_BEYOND * d)
    grid = np.linspace(lo, hi, 4 * int(round((hi - lo) / d)) + 1)
    return _fit_one_pole(ww, X[-n:], float(ww[-1]), grid, cols,
                         lambda x: bool(lo < x <= hi), dip_gate=False)


def _candidates(w: np.ndarray, X: np.ndarray, diag: np.ndarray, tol: float,
                mask: np.ndarray) -> list[int]:
    """Where a narrow feature's core may lie: points that miss the cubic through two
    neighbours on each side (the nearest ones, or the next ones past them: a feature several
    samples wide spoils its nearest neighbours too) by half of ``tol`` in a diagonal coupling,
    and by more than both their neighbours do."""
    dev = np.zeros(w.size)
    m = np.arange(3, w.size - 3)
    Xd = X[:, diag]
    for off in ((-2, -1, 1, 2), (-3, -2, 2, 3)):
        nb = m[:, None] + np.array(off)[None, :]
        t = w[nb] - w[m][:, None]
        # the value at t = 0 of the cubic through the four points: Lagrange weights
        lw = np.ones_like(t)
        for a in range(4):
            for b in range(4):
                if a != b:
                    lw[:, a] *= -t[:, b] / (t[:, a] - t[:, b])
        trend = np.einsum("mk,mkc->mc", lw, Xd[nb])
        dev[m] = np.maximum(dev[m], np.abs(Xd[m] - trend).max(axis=1))
    peak = (dev[1:-1] >= dev[:-2]) & (dev[1:-1] >= dev[2:]) & (dev[1:-1] > 0.5 * tol)
    return [int(m) + 1 for m in np.flatnonzero(peak) if mask[m + 1]]


def find_spurious_resonances(
    w: np.ndarray,
    K: np.ndarray,
    scale: np.ndarray,
    pairs: list[tuple[str, str]],
    *,
    mask: np.ndarray | None = None,
    tolerance: float = 0.03,
) -> list[SpuriousResonance]:
    """Spurious resonances of one group of couplings (module docstring).

    ``K`` is (nω, c) with the c couplings ``pairs`` of the group, ``scale`` (c,) their scales
    sqrt(max|K_ii| max|K_jj|); ``tolerance`` the smallest depth (fraction of the scale) that
    counts. Only frequencies where ``mask`` is True are searched.
    """
    w = np.asarray(w, dtype=float)
    X = np.asarray(K, dtype=complex) / np.asarray(scale, dtype=float)[None, :]
    diag = np.array([a == b for a, b in pairs])
    ok = np.ones(w.size, bool) if mask is None else np.asarray(mask, bool)
    if w.size < 2 * 4 + 1 or not diag.any():
        return []
    found: list[SpuriousResonance] = []
    cols = np.flatnonzero(diag)
    step = float(np.median(np.diff(w)))
    tried: list[float] = []  # poles already refined: the next candidates near one are its

    def windows(m: int | None) -> list[Pole]:
        # the narrowest window first: what does not look like one pole there is not one
        fit = (lambda half: _one_pole(w, X, m, half, cols)) if m is not None else (
            lambda half: _edge_pole(w[ok], X[ok], half, cols))
        first = fit(SPURIOUS_WINDOWS[0])
        if first is None:
            return []
        return [first] + [f for f in map(fit, SPURIOUS_WINDOWS[1:]) if f is not None]

    # the interior candidates, then the top end of the data (a resonance whose centre is too
    # close to the last frequency, or past it, for a window around it)
    for m in [*_candidates(w, X, diag, tolerance, ok), None]:
        if m is not None and (any(abs(w[m] - r.omega) < 4 * max(r.sigma, step) for r in found)
                              or any(abs(w[m] - nu) < 2 * step for nu in tried)):
            continue
        fits = windows(m)
        if not fits:
            continue
        ratio, nu_k, sg_k, c, q = min(fits, key=lambda f: f[0])
        if m is None and any(abs(nu_k - r.omega) < 4 * max(r.sigma, step) for r in found):
            continue
        tried.append(nu_k)
        at = c / sg_k  # contribution at resonance, per coupling (fraction of the scale)
        angle = float(np.degrees(np.angle(at[q])))
        zeta = sg_k / float(np.hypot(sg_k, nu_k))
        if (abs(at[q]) > tolerance and ratio < SPURIOUS_FIT and zeta <= SPURIOUS_DAMPING
                and 180.0 - abs(angle) <= SPURIOUS_DIP):
            found.append(SpuriousResonance(
                omega=nu_k, sigma=sg_k,
                residues={pr: complex(c[x] * scale[x]) for x, pr in enumerate(pairs)},
                scales={pr: float(scale[x]) for x, pr in enumerate(pairs)},
                strongest=f"{pairs[q][0]}–{pairs[q][1]}", depth=float(abs(at[q])), angle=angle,
                fit_ratio=ratio, beyond=bool(nu_k > w[ok][-1])))
    return sorted(found, key=lambda r: r.omega)
