"""Exact passivity tests of fluid-memory models (8.3.5, A.5).

Property 5 of Table 2: the map ξ̇ ↦ μ is passive, i.e. K̂(s) is positive real. For a stable
K̂ this is ``Φ(jω) = K̂(jω) + K̂(jω)^H ⪰ 0`` for every 0 < ω < ∞ (appendix A.5); for one
coupling it reads Re K̂_ii(jω) ≥ 0, the test (47) of the paper, which the paper only samples.

Here the test is exact over the whole axis: the frequencies where an eigenvalue of Φ(jω) can
change sign are the imaginary-axis zeros of det Φ(s), with Φ(s) = K̂(s) + K̂(−s)ᵀ, found as the
finite eigenvalues of a generalised (Hamiltonian-type) eigenvalue problem; between two
consecutive such frequencies the inertia of Φ(jω) is constant, so one evaluation per interval
decides the sign everywhere, including the two unbounded intervals next to ω = 0 and ω = ∞.

This module only judges. Passivity enforcement (the smallest change of a model that makes it
passive) is fitting, in :mod:`cummins.identify`: :mod:`~cummins.identify.enforce_siso` (one
coupling), :mod:`~cummins.identify.enforce_mimo` and :mod:`~cummins.identify.perturb` (the whole
model); they build on the pieces of the test below (:func:`as_ss`, :func:`ss_response`,
:func:`resolvent`, :func:`find_bands`, :func:`scan_bands`, :func:`dof_scale`,
:func:`pole_scale`).

Public functions
----------------
siso_passivity(num, den)
    Exact test of one coupling, violation bands of Re K̂(jω) < 0.
siso_passivity_ss(A, B, C)
    The same test of a coupling given as a realisation.
check_passivity(model)
    Exact test of the whole MIMO model (issue 8).
violated_groups(fit)
    The decoupled groups of DOFs of a model that are not passive, with their bands.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from ..errors import ModelError
from ..realize import as_radiation_model

__all__ = [
    "SisoPassivity",
    "siso_passivity",
    "siso_passivity_ss",
    "PassivityReport",
    "check_passivity",
    "violated_groups",
]

log = logging.getLogger(__name__)

#: A negative value of Re K̂ (or of an eigenvalue of K̂ + K̂^H) counts as a violation only below
#: ``-RTOL * peak`` with peak = max_ω |K̂(jω)|: evaluating a realisation in double precision
#: carries a relative error of ~1e-14…1e-12 of the peak (more for high orders), so a model that
#: touches zero exactly (K̂(0) = 0, tangency) must not be flagged by roundoff. 1e-10 keeps four
#: decades of headroom above that and is far below any violation that matters physically (the
#: violations found in BEM-based fits are 1e-4…1e-2 of the peak).
RTOL = 1e-10


# --------------------------------------------------------------------------------------------
# shared machinery: state-space responses, imaginary-axis zeros of Φ(s) = K̂(s) + K̂(−s)ᵀ
# --------------------------------------------------------------------------------------------


def as_ss(A: Any, B: Any, C: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def ss_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """C (jωI − A)^{-1} B at each ω, shape (n_ω, p, m), by one LU per frequency.

    A solve per frequency is used rather than an eigendecomposition so that nearly defective A
    (repeated poles of a compact realisation) cost accuracy nowhere.
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    n = A.shape[0]
    if n > 30:
        # large MIMO models: one eigendecomposition, cached (the tests evaluate the same A
        # hundreds of times); block-diagonal modal A is well conditioned
        lam, V, Vi = _eig_cached(A.tobytes(), n)
        if Vi is not None:
            ViB = Vi @ B
            CV = C @ V
            inv = 1.0 / (1j * w[:, None] - lam[None, :])
            return np.einsum("ok,wk,ki->woi", CV, inv, ViB)
    return C @ resolvent(A, B, 1j * w)


def resolvent(A: np.ndarray, B: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(s_k I − A)^{-1} B at each complex s_k, stacked on a first axis of len(s).

    One batched LU solve for all points (the same LAPACK factorisation per point as a loop of
    solves, without the Python loop); B may be a vector (n,) or a matrix (n, m).
    """
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    n = A.shape[0]
    M = s[:, None, None] * np.eye(n) - A
    rhs = B[:, None] if B.ndim == 1 else B
    out = np.linalg.solve(M, np.broadcast_to(rhs, (s.size, *rhs.shape)))
    return out[..., 0] if B.ndim == 1 else out


@functools.lru_cache(maxsize=16)
def _eig_cached(abytes: bytes, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    A = np.frombuffer(abytes, dtype=float).reshape(n, n)
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) >= 1e6:
        return lam, V, None
    return lam, V, np.linalg.inv(V)


def pole_scale(A: np.ndarray) -> tuple[float, float]:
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


#: Largest condition number of the eigenvector matrix of a diagonal block of A for which the
#: exact tests work on its modal (diagonal) form (the modal response then carries a relative
#: error of ~ε·cond ≤ 2e-10, as for the LU solves of any realisation); above it (nearly
#: repeated poles with cancelling residues) they work on the balanced block itself.
MODAL_COND = 1e6
#: Ratio between the centres of consecutive shift-and-invert windows of the zero search (one
#: decade): the zeros of Φ found in a window are trusted within a factor WINDOW_REACH of its
#: centre, so consecutive windows overlap.
WINDOW_RATIO = 10.0
WINDOW_REACH = 10.0
#: Pole spread max|p| / min|p| above which the zero search uses the windows; below it one
#: eigenvalue problem of the frequency-normalised pencil resolves every zero to ~ε·spread
#: relative, far inside the near-axis tolerance (1e-3), as the fits of BEM data need.
WINDOW_SPREAD = 1e4


@dataclass(frozen=True)
class _Modal:
    """K̂(s) = Cm diag(1/(s − λ_k)) Bm + Cr (sI − Ar)⁻¹ Br, per-mode scaled.

    A realisation is split into its decoupled diagonal blocks (connected components of A); a
    block whose eigenvectors are well conditioned (cond ≤ :data:`MODAL_COND`) is diagonalised,
    any other (nearly repeated poles with cancelling residues) is kept as it is, balanced, in
    the raw part (Ar, Br, Cr). Each mode k is scaled so that row k of Bm and column k of Cm
    have equal norms (√|residue| for one coupling): the transfer function is unchanged, and
    every pole enters the pencils below with entries of its own size instead of those of the
    realisation it came from (a companion form of poles spread over decades is useless for
    eigenvalues)."""

    lam: np.ndarray  # (n,) complex
    B: np.ndarray  # (n, m) complex
    C: np.ndarray  # (p, n) complex
    Ar: np.ndarray  # (k, k) real, the blocks left undiagonalised
    Br: np.ndarray  # (k, m)
    Cr: np.ndarray  # (p, k)
    raw_blocks: tuple[np.ndarray, ...] = ()  # index sets of Ar's diagonal blocks

    def response(self, omega: np.ndarray) -> np.ndarray:
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        inv = 1.0 / (1j * w[:, None] - self.lam[None, :])
        # C diag(inv) B per frequency as batched products (BLAS), in chunks of ~2e6 entries
        p, n = self.C.shape
        step = max(1, int(2e6 // max(p * n, 1)))
        out = np.concatenate([(inv[a: a + step, None, :] * self.C[None]) @ self.B
                              for a in range(0, w.size, step)]) if w.size else \
            np.zeros((0, p, self.B.shape[1]), dtype=complex)
        # the undiagonalised blocks one by one (Ar is block diagonal over them): batched LU
        # solves of each block's size, not of their sum
        for idx in self.raw_blocks:
            out = out + self.Cr[:, idx] @ resolvent(self.Ar[np.ix_(idx, idx)], self.Br[idx], 1j * w)
        return out

    def poles(self) -> np.ndarray:
        if not self.Ar.shape[0]:
            return self.lam
        return np.concatenate([self.lam, np.linalg.eigvals(self.Ar)])

    def pencil_parts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C), real: the scaled modes as 1×1 and 2×2 blocks, and Ar, on the diagonal.

        A pair λ = σ + jν, λ̄ (with conjugate rows b, b̄ and columns c, c̄, as the eigenvectors
        of a real matrix come) is x = (Re z, Im z) of its mode z: [[σ, −ν], [ν, σ]],
        B = [Re b; Im b], C = [2 Re c, −2 Im c]. Real, so that the pencils cost a real QZ."""
        blocks, Bs, Cs = [], [], []
        for k in np.flatnonzero(self.lam.imag >= 0):
            lam, b, c = self.lam[k], self.B[k], self.C[:, k]
            if lam.imag == 0:
                blocks.append(np.array([[lam.real]]))
                Bs.append(b.real[None, :])
                Cs.append(c.real[:, None])
            else:
                blocks.append(np.array([[lam.real, -lam.imag], [lam.imag, lam.real]]))
                Bs.append(np.vstack([b.real, b.imag]))
                Cs.append(np.column_stack([2.0 * c.real, -2.0 * c.imag]))
        A = scipy.linalg.block_diag(*blocks, self.Ar)
        B = np.vstack(Bs + [self.Br])
        C = np.hstack(Cs + [self.Cr])
        return A, B, C

    def moment(self, j: int) -> np.ndarray:
        """Σ_k C_k B_k λ_k^j (j = 1, 0, −2, −3): C A^j B, accurate however wide the spread."""
        out = ((self.C * self.lam[None, :] ** float(j)) @ self.B).real
        if self.Ar.shape[0]:
            if j >= 0:
                x = self.Br
                for _ in range(j):
                    x = self.Ar @ x
            else:
                x = self.Br
                for _ in range(-j):
                    x = np.linalg.solve(self.Ar, x)
            out = out + self.Cr @ x
        return out


def _modal(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> _Modal:
    """The split, per-mode scaled diagonal form of (A, B, C) (:class:`_Modal`)."""
    A = np.ascontiguousarray(A, dtype=float)
    B = np.ascontiguousarray(B, dtype=float)
    comps, raw = _modal_ab(A.tobytes(), B.tobytes(), A.shape[0], B.shape[1])
    lams, Bs, Cs = [], [], []
    for idx, lam, V, VB in comps:
        lams.append(lam)
        Bs.append(VB)
        Cs.append(C[:, idx].astype(complex) @ V)
    m, p = B.shape[1], C.shape[0]
    lam = np.concatenate(lams) if lams else np.zeros(0, complex)
    Bm = np.vstack(Bs) if Bs else np.zeros((0, m), complex)
    Cm = np.hstack(Cs) if Cs else np.zeros((p, 0), complex)
    rb = np.linalg.norm(Bm, axis=1)
    cc = np.linalg.norm(Cm, axis=0)
    d = np.ones(lam.size)
    ok = (rb > 0) & (cc > 0)
    d[ok] = np.sqrt(cc[ok] / rb[ok])
    ridx = np.concatenate(raw) if raw else np.zeros(0, int)
    Ar, Br, Cr = A[np.ix_(ridx, ridx)], B[ridx], C[:, ridx]
    if ridx.size:
        Ar, Br, Cr = _balance_io(Ar, Br, Cr)
    sizes = np.cumsum([0] + [r.size for r in raw])
    blocks = tuple(np.arange(a, b) for a, b in zip(sizes[:-1], sizes[1:], strict=True))
    return _Modal(lam, Bm * d[:, None], Cm / d[None, :], Ar, Br, Cr, blocks)


@functools.lru_cache(maxsize=32)
def _modal_ab(abytes: bytes, bbytes: bytes, n: int, m: int) -> tuple[list, list]:
    """The part of :func:`_modal` that depends on (A, B) only: per connected block of A its
    state indices, eigenvalues, eigenvectors V and V⁻¹B (or the block's indices when V is
    too ill-conditioned). Cached: the enforcement tests one (A, B) with many C."""
    import scipy.sparse
    import scipy.sparse.csgraph

    A = np.frombuffer(abytes, dtype=float).reshape(n, n)
    B = np.frombuffer(bbytes, dtype=float).reshape(n, m)
    ncomp, labels = scipy.sparse.csgraph.connected_components(
        scipy.sparse.csr_matrix(A != 0), directed=False
    )
    comps, raw = [], []
    for k in range(ncomp):
        idx = np.flatnonzero(labels == k)
        Ak = A[np.ix_(idx, idx)]
        lam, V = np.linalg.eig(Ak)
        with np.errstate(all="ignore"):
            cond = np.linalg.cond(V)
        if not np.isfinite(cond) or cond > MODAL_COND:
            raw.append(idx)
            continue
        comps.append((idx, lam, V, np.linalg.solve(V, B[idx].astype(complex))))
    return comps, raw


class _System:
    """A stable realisation (D = 0) with what the exact tests need of it: its poles, their
    range, and accurate responses (from the modal form when it exists)."""

    def __init__(self, A: np.ndarray, B: np.ndarray, C: np.ndarray) -> None:
        self.A, self.B, self.C = A, B, C
        self.modal = _modal(A, B, C) if A.shape[0] else None
        self.poles = self.modal.poles() if self.modal is not None else np.zeros(0, complex)
        mag = np.abs(self.poles)
        mag = mag[mag > 0]
        self.wmin = float(mag.min()) if mag.size else 1.0
        self.wmax = float(mag.max()) if mag.size else 1.0

    def response(self, omega: np.ndarray) -> np.ndarray:
        if self.modal is not None:
            return self.modal.response(omega)
        return self.C @ resolvent(self.A, self.B, 1j * np.atleast_1d(np.asarray(omega, float)))

    def min_eig(self, omega: np.ndarray) -> np.ndarray:
        """Smallest eigenvalue of K̂(jω) + K̂(jω)^H at each ω (2 Re K̂ for one coupling)."""
        H = self.response(omega)
        P = H + np.conj(np.swapaxes(H, 1, 2))
        if P.shape[1] == 1:
            return P[:, 0, 0].real
        return np.linalg.eigvalsh(P)[:, 0]

    def resonances(self) -> np.ndarray:
        """Frequencies [rad/s] where |K̂(jω)| can peak between grid points: |Im p| and |p| of
        every pole, and ±1/2, ±1, ±2 half-widths (|Re p|) around each |Im p|."""
        p = self.poles
        im, re = np.abs(p.imag), np.abs(p.real)
        off = np.array([-2.0, -1.0, -0.5, 0.5, 1.0, 2.0])
        w = np.concatenate([im, np.abs(p), (im[:, None] + off[None, :] * re[:, None]).ravel()])
        return w[w > 0]

    def peak(self, refine: bool = True) -> float:
        """max_ω ||K̂(jω)||₂: a log grid around the poles, every pole's resonance, then (if
        ``refine``) a bounded search around the largest values."""
        w = np.unique(np.concatenate([np.geomspace(self.wmin * 1e-2, self.wmax * 1e2, 200),
                                      self.resonances()]))

        def gain(x: np.ndarray) -> np.ndarray:
            H = self.response(x)
            if H.shape[1] == 1 and H.shape[2] == 1:
                return np.abs(H[:, 0, 0])
            return np.linalg.norm(H, ord=2, axis=(1, 2))

        g = gain(w)
        best = float(g.max())
        for i in np.argsort(g)[::-1][:3 if refine else 0]:
            lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
            if hi > lo:
                res = scipy.optimize.minimize_scalar(
                    lambda u: -float(gain(np.array([u]))[0]), bounds=(lo, hi), method="bounded",
                    options={"xatol": 1e-12 * hi},
                )
                best = max(best, -float(res.fun))
        return best


def _axis_zero_candidates(sys_: _System, peak: float) -> np.ndarray:
    """Positive frequencies [rad/s] at which det(K̂(jω) + K̂(jω)^H) may vanish.

    Φ(s) = K̂(s) + K̂(−s)ᵀ = [C, Bᵀ] (sI − diag(A, −Aᵀ))^{-1} [B; −Cᵀ] has D = 0, so its zeros
    are the finite eigenvalues of the pencil (M, E) = ([[Â, B̂], [Ĉ, 0]], diag(I, 0)) (the
    Rosenbrock system matrix, an extended Hamiltonian pencil). Zeros on the imaginary axis are
    exactly the frequencies where an eigenvalue of K̂(jω) + K̂(jω)^H crosses or touches zero.

    The pencil is built on the per-mode scaled diagonal form (:class:`_Modal`) when it exists.
    When the poles spread over more than :data:`WINDOW_SPREAD`, its eigenvalues are not
    computed once: QZ is normwise backward stable, so a zero at ω is resolved only to
    ~ε·max|p|, which is little at ω = 10⁻³ when poles reach 10⁶. Instead each window of one
    decade, centred at ω₀ on a log scale spanning the poles (and a decade beyond), computes
    the eigenvalues μ of (M − jω₀E)⁻¹E (shift and invert, on the pencil normalised by ω₀ and
    by the peak gain): zeros near jω₀ become the largest μ and are accurate relative to ω₀,
    and E's infinite eigenvalues become μ = 0, where they are harmless. A final unshifted
    solve adds whatever lies outside every window.

    Every eigenvalue close to the axis is returned (a loose tolerance): extra candidates only
    split the axis into more intervals, whose signs are then evaluated, so they cannot cause a
    wrong answer, while a missed one could.
    """
    if sys_.modal is not None:
        A, B, C = sys_.modal.pencil_parts()
    else:
        A, B, C = _balance_io(sys_.A, sys_.B, sys_.C)
    n, m = B.shape
    wmin, wmax = sys_.wmin, sys_.wmax
    Ah = scipy.linalg.block_diag(A, -A.T)
    Bh = np.vstack([B, -C.T])
    Ch = np.hstack([C, B.T])
    E = scipy.linalg.block_diag(np.eye(2 * n), np.zeros((m, m)))
    found: list[np.ndarray] = []

    def pencil(w0: float) -> np.ndarray:
        # s = w0·σ, and B̂, Ĉ scaled so that the Schur complement of M − jE is Φ(jω0)/peak
        beta = np.sqrt(max(w0 * peak, 1e-300))
        return np.block([[Ah / w0, Bh / beta], [Ch / beta, np.zeros((m, m))]])

    def near_axis(lam: np.ndarray) -> np.ndarray:
        return (np.abs(lam.real) <= 1e-3 * np.abs(lam)) & (lam.imag > 0)

    nwin = max(1, int(np.ceil(np.log(wmax / wmin * 100.0) / np.log(WINDOW_RATIO))) + 1)
    windows: Any = (np.geomspace(wmin / 10.0, wmax * 10.0, nwin) if wmax > WINDOW_SPREAD * wmin
                    else [])
    for w0 in windows:
        M = pencil(w0)
        try:
            T = np.linalg.solve(M - 1j * E, E)
        except np.linalg.LinAlgError:
            T = np.linalg.lstsq(M - 1j * E, E, rcond=None)[0]
        mu = np.linalg.eigvals(T)
        keep = np.abs(mu) > 1.0 / WINDOW_REACH
        sig = 1j + 1.0 / mu[keep]
        sig = sig[near_axis(sig) & (np.abs(sig) < WINDOW_REACH)
                  & (np.abs(sig) > 1.0 / WINDOW_REACH)]
        found.append(sig.imag * w0)
    # outside every window (zeros far beyond the poles): one unshifted eigenvalue problem
    ws = np.sqrt(wmin * wmax)
    alpha, beta_ = scipy.linalg.eig(pencil(ws), E, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta_) > 1e-12 * np.abs(alpha)
    lam = alpha[finite] / beta_[finite]
    lam = lam[np.isfinite(lam)]
    far = ((np.abs(lam) * ws > wmax * 10.0 * WINDOW_REACH)
           | (np.abs(lam) * ws < wmin / 10.0 / WINDOW_REACH))
    if not len(windows):
        far[:] = True
    # |σ| > 1e8 relative to the pole scale: numerically infinite eigenvalues of the pencil;
    # zeros within 1e-9 of the pole scale from s = 0 are the (double) zero of Φ at s = 0 that
    # the constraint K̂(0) = 0 puts there: the interval (0, first crossing) decides the sign.
    lam = lam[far & near_axis(lam) & (np.abs(lam) < 1e8) & (np.abs(lam) > 1e-9 * wmin / ws)]
    found.append(lam.imag * ws)
    w = np.sort(np.concatenate(found))
    return w[w > 0]


def _min_eig_phi(A: np.ndarray, B: np.ndarray, C: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Smallest eigenvalue of K̂(jω) + K̂(jω)^H at each ω (2 Re K̂ for one coupling)."""
    return _System(A, B, C).min_eig(omega)


def _peak(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    """max_ω ||K̂(jω)||₂ over a log grid around the poles, the poles' resonances and a bounded
    search around the largest values (:meth:`_System.peak`)."""
    return _System(A, B, C).peak()


@dataclass(frozen=True)
class Band:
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
    # from the poles and residues (Σ_k C_k B_k λ_k^j) where the modal form exists: accurate
    # however wide their spread, unlike A⁻³B by solves with a dense A
    md = _modal(A, B, C)
    G1, G2, G3, G4 = -md.moment(-2), md.moment(-3), md.moment(0), md.moment(1)
    return G1 - G1.T, G2 + G2.T, G3 - G3.T, -(G4 + G4.T)


def find_bands(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, *, rtol: float, refine: bool = True,
) -> tuple[list[Band], float, np.ndarray]:
    """Violation bands of K̂(jω) + K̂(jω)^H ⪰ 0 over 0 < ω < ∞; also the peak and crossings.

    ``refine=False`` takes each band's depth and worst frequency from a grid over it without
    the bounded search (:func:`_band_minimum`) wherever the grid already proves the band
    deeper than the tolerance: the verdict and the band edges are the same.

    A negative interval is a violation when its depth is below −rtol·peak, or when it touches
    ω = 0 (ω = ∞) and the exact asymptotic term there is negative beyond roundoff: a violation
    that starts as c ω² with c < 0 is real however shallow it is on the computed interval.
    """
    sys_ = _System(A, B, C)
    # without ``refine`` the peak of the grid alone (≤ the true peak: the tolerance is only
    # stricter, so no band the refined test reports is missed)
    peak = sys_.peak(refine=refine)
    if peak == 0.0:
        return [], 0.0, np.zeros(0)
    wc = _axis_zero_candidates(sys_, peak)
    # merge candidates closer than 1e-9 relative (one zero found in two windows, or a double
    # root computed as two): the interval between them is too narrow to hold a violation
    if wc.size:
        keep = np.concatenate([[True], np.diff(wc) > 1e-9 * wc[1:]])
        wc = wc[keep]
    edges = np.concatenate([[0.0], wc, [np.inf]])
    # one test point inside each interval; the unbounded ends use a factor 2 off the last edge
    wmin, wmax = sys_.wmin, sys_.wmax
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
    vals = sys_.min_eig(mids)
    tol = rtol * peak
    S_low, L, S_high, H = _asymptotic_matrices(A, B, C)
    low_bad = (
        np.linalg.eigvalsh(L)[0] * wmin**2 < -tol or np.abs(S_low).max() * wmin > tol
    )
    high_bad = (
        np.linalg.eigvalsh(H)[0] / wmax**2 < -tol or np.abs(S_high).max() / wmax > tol
    )
    neg = vals < 0.0
    bands: list[Band] = []
    k = 0
    while k < neg.size:
        if not neg[k]:
            k += 1
            continue
        j = k
        while j + 1 < neg.size and neg[j + 1]:
            j += 1
        lo, hi = float(edges[k]), float(edges[j + 1])
        depth, wdepth = _band_minimum(sys_, lo, hi, mids[k : j + 1], vals[k : j + 1],
                                      refine=refine)
        if not refine and depth >= -tol:
            # the verdict on this interval needs its true minimum
            depth, wdepth = _band_minimum(sys_, lo, hi, mids[k : j + 1], vals[k : j + 1])
        if depth < -tol or (lo == 0.0 and low_bad) or (np.isinf(hi) and high_bad):
            bands.append(Band(lo, hi, depth, wdepth))
        k = j + 1
    return bands, peak, wc


def _band_minimum(
    sys_: _System,
    lo: float,
    hi: float,
    w0: np.ndarray,
    v0: np.ndarray,
    refine: bool = True,
) -> tuple[float, float]:
    """Minimum of λ_min(K̂ + K̂^H) over (lo, hi), by a bounded search in log ω (on the grid
    only when not ``refine``)."""
    wmin, wmax = sys_.wmin, sys_.wmax
    a = lo if lo > 0 else min(hi, wmin) * 1e-4
    b = hi if np.isfinite(hi) else max(lo, wmax) * 1e4
    grid = np.geomspace(a * (1 + 1e-12), b * (1 - 1e-12), 64)
    res_w = sys_.resonances()
    grid = np.unique(np.concatenate([grid, res_w[(res_w > a) & (res_w < b)]]))
    gv = sys_.min_eig(grid)
    allw = np.concatenate([grid, w0])
    allv = np.concatenate([gv, v0])
    i = int(np.argmin(allv))
    best_w, best_v = float(allw[i]), float(allv[i])
    if not refine:
        return best_v, best_w
    # refine around the best grid point
    j = int(np.argmin(np.abs(grid - best_w)))
    la = np.log(grid[max(j - 1, 0)])
    lb = np.log(grid[min(j + 1, grid.size - 1)])
    if lb > la:
        res = scipy.optimize.minimize_scalar(
            lambda u: float(sys_.min_eig(np.array([np.exp(u)]))[0]),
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
    A, B, C = as_ss(A, B, C)
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise ModelError("siso_passivity_ss needs one input and one output, got "
                         f"B{B.shape}, C{C.shape}")
    lam = np.linalg.eigvals(A)
    if lam.size and lam.real.max() >= 0:
        raise ModelError(
            f"passivity is only defined here for stable models; pole {lam[np.argmax(lam.real)]} "
            "is not in the open left half-plane (stabilise the fit first, 8.3.4)"
        )
    bands, peak, wc = find_bands(A, B, C, rtol=rtol)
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
# the whole MIMO model (issue 8, appendix A.5)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PassivityReport:
    """Exact passivity verdict of a MIMO radiation model μ = K̂(s) ξ̇.

    Attributes
    ----------
    passive
        K̂(jω) + K̂(jω)^H ⪰ 0 for every 0 < ω < ∞ (to within ``RTOL`` × ``peak``).
    bands
        ``((ω_lo, ω_hi), ...)`` [rad/s] of the violations, sorted; ω_lo may be 0, ω_hi inf.
    depths
        Smallest eigenvalue of K̂(jω) + K̂(jω)^H in each band [SI] (negative).
    band_dofs
        The DOFs of the decoupled sub-model in which each band lies.
    worst_omega, worst_value
        Frequency [rad/s] and value [SI] of the relatively deepest violation (nan, 0.0 when
        passive).
    peak
        max_ω ||K̂(jω)||₂ [SI].
    margin
        Depth of the worst violation relative to the DOF-scaled model (≤ 0; see Notes of
        :func:`check_passivity`): −1e-3 means 0.1 % of the diagonal terms' peaks.
    components
        The groups of DOFs that the model couples (K̂ is block diagonal over them; each is
        tested on its own); DOFs without any coupling are left out (K̂ = 0 there).
    low_min_eig, high_min_eig
        Smallest eigenvalue of the ω → 0 term (Φ ≈ ω² L) and of the ω → ∞ term (Φ ≈ H/ω²) —
        both must be ≥ 0 [SI·s², SI/s²].
    n_states
        States of the model tested.
    band_omegas
        Where the smallest eigenvalue of each band is reached [rad/s].
    """

    passive: bool
    bands: tuple[tuple[float, float], ...]
    depths: tuple[float, ...]
    band_dofs: tuple[tuple[str, ...], ...]
    worst_omega: float
    worst_value: float
    peak: float
    margin: float
    components: tuple[tuple[str, ...], ...]
    low_min_eig: float
    high_min_eig: float
    n_states: int
    band_omegas: tuple[float, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form (inf as the string "inf")."""

        def f(x: float) -> float | str:
            return "inf" if np.isinf(x) else float(x)

        return {
            "passive": bool(self.passive),
            "bands": [[f(a), f(b)] for a, b in self.bands],
            "depths": [float(d) for d in self.depths],
            "band_dofs": [list(d) for d in self.band_dofs],
            "worst_omega": None if np.isnan(self.worst_omega) else float(self.worst_omega),
            "worst_value": float(self.worst_value),
            "peak": float(self.peak),
            "margin": float(self.margin),
            "components": [list(c) for c in self.components],
            "low_min_eig": float(self.low_min_eig),
            "high_min_eig": float(self.high_min_eig),
            "n_states": int(self.n_states),
        }


def _components(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Decoupled sub-models: [(dof indices, state indices), ...] of the connected components.

    States and DOFs are linked by non-zero entries of A (state–state), B (state–input DOF) and
    C (output DOF–state); K̂ is block diagonal over the components, so Φ's eigenvalues are the
    union of theirs. Testing them apart keeps the pencil small and regular (a DOF without any
    coupling would make det Φ ≡ 0).
    """
    import scipy.sparse
    import scipy.sparse.csgraph

    ns, nd = B.shape
    adj = np.zeros((ns + nd, ns + nd), dtype=bool)
    adj[:ns, :ns] = A != 0
    adj[:ns, ns:] = B != 0
    adj[ns:, :ns] = C != 0
    adj |= adj.T
    ncomp, labels = scipy.sparse.csgraph.connected_components(scipy.sparse.csr_matrix(adj))
    out = []
    for k in range(ncomp):
        states = np.flatnonzero(labels[:ns] == k)
        dofs = np.flatnonzero(labels[ns:] == k)
        if states.size and dofs.size:
            out.append((dofs, states))
    return out


def dof_scale(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """S_i = p_i^{-1/2}, p_i = max_ω |K̂_ii(jω)| (or the row's largest entry if K̂_ii = 0).

    The maximum is taken over a log grid and every pole's resonance (:meth:`_System.resonances`):
    a lightly damped pole peaks far above what a grid between its samples reads."""
    sys_ = _System(A, B, C)
    w = np.unique(np.concatenate([np.geomspace(sys_.wmin * 1e-1, sys_.wmax * 1e1, 120),
                                  sys_.resonances()]))
    H = np.abs(sys_.response(w)).max(axis=0)
    p = np.diag(H).copy()
    bad = p <= 0
    p[bad] = H.max(axis=1)[bad]
    p[p <= 0] = 1.0
    return 1.0 / np.sqrt(p)


def check_passivity(model: Any, *, rtol: float = RTOL) -> PassivityReport:
    """Exact passivity test of the whole radiation model over 0 < ω < ∞ (appendix A.5).

    Parameters
    ----------
    model
        A :class:`~cummins.models.RadiationModel`, or a :class:`~cummins.models.RadiationFit`
        (assembled with :func:`cummins.realize.radiation_model`). Must be stable, D = 0.
    rtol
        Violations shallower than ``rtol`` × max||K̂|| are roundoff (default :data:`RTOL`).

    Returns
    -------
    PassivityReport

    Notes
    -----
    Passivity of ξ̇ ↦ μ (A.5) for a stable LTI model is positive realness,
    Φ(jω) = K̂(jω) + K̂(jω)^H ⪰ 0 for all ω. The classical Hamiltonian-matrix test needs
    (D + Dᵀ)^{-1}, and D = 0 here (relative degree one, Table 2 property 3). Regularising with
    D + Dᵀ = εI would move the crossings by O(ε) and needs a limit argument at ω → ∞ where
    Φ → 0. Instead the zeros of Φ(s) = K̂(s) + K̂(−s)ᵀ are computed directly as the finite
    generalised eigenvalues of its Rosenbrock system matrix (the "extended Hamiltonian pencil",
    well defined for singular D + Dᵀ). Between consecutive imaginary-axis zeros the inertia of
    Φ(jω) cannot change, so one eigenvalue evaluation per interval is exact; the ends of the
    axis are decided by the exact asymptotic terms Φ ≈ jω(G1 − G1ᵀ) + ω²(G2 + G2ᵀ) (ω → 0) and
    Φ ≈ −j(G3 − G3ᵀ)/ω − (G4 + G4ᵀ)/ω² (ω → ∞), G1 = −CA⁻²B, G2 = CA⁻³B, G3 = CB, G4 = CAB.
    DOFs mix units (kg/s against kg m²/s), so the test runs on S K̂ S with S = diag(p_i^{-1/2}),
    p_i = max_ω |K̂_ii(jω)|: a congruence, which leaves the inertia of Φ — and so passivity
    and the bands — unchanged, and makes the tolerance ``rtol`` relative to each DOF's own
    scale. The model is first split into decoupled sub-models (K̂ is block diagonal over them, e.g.
    surge–heave–pitch and sway–roll–yaw of a symmetric hull). The tests compare the verdict
    with a dense eigenvalue scan.

    References
    ----------
    T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of
    radiation-force models of ships and offshore structures", Modeling, Identification and
    Control 30(1):1-15.

    Examples
    --------
    >>> import cummins
    >>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))
    >>> fit = cummins.fit_radiation(hydro, couplings=[("Heave", "Heave"), ("Pitch", "Pitch")],
    ...                             order=6, workers=1)
    >>> report = cummins.check_passivity(fit)
    >>> report.passive, report.n_states
    (True, 12)
    """
    m = as_radiation_model(model)
    A, B, C = as_ss(m.A, m.B, m.C)
    if np.any(m.D != 0):
        raise ModelError("check_passivity: D must be zero (relative degree one)")
    lam = np.linalg.eigvals(A) if A.size else np.zeros(0)
    if lam.size and lam.real.max() >= 0:
        raise ModelError(
            f"check_passivity: the model is not stable (pole {lam[np.argmax(lam.real)]}); "
            "passivity is only tested for stable models"
        )
    dofs = tuple(m.dofs)
    comps = _components(A, B, C)
    bands: list[tuple[Band, tuple[str, ...]]] = []
    peak = 0.0
    low_min, high_min = np.inf, np.inf
    rel: list[float] = []
    for di, si in comps:
        Ac, Bc, Cc = A[np.ix_(si, si)], B[np.ix_(si, di)], C[np.ix_(di, si)]
        sc = dof_scale(Ac, Bc, Cc)
        Bs, Cs = Bc * sc[None, :], sc[:, None] * Cc
        bc, pk, _ = find_bands(Ac, Bs, Cs, rtol=rtol)
        names = tuple(dofs[k] for k in di)
        for b in bc:
            # depth in SI: smallest eigenvalue of the unscaled K̂ + K̂^H at the worst point
            si_depth = float(_min_eig_phi(Ac, Bc, Cc, np.array([b.omega]))[0])
            bands.append((Band(b.lo, b.hi, si_depth, b.omega), names))
            rel.append(b.depth / pk)
        peak = max(peak, _peak(Ac, Bc, Cc))
        _, L, _, H = _asymptotic_matrices(Ac, Bc, Cc)
        low_min = min(low_min, float(np.linalg.eigvalsh(L)[0]))
        high_min = min(high_min, float(np.linalg.eigvalsh(H)[0]))
    order = np.argsort([b.lo for b, _ in bands]) if bands else np.zeros(0, int)
    bands = [bands[k] for k in order]
    rel = [rel[k] for k in order]
    if bands:
        k = int(np.argmin(rel))
        worst = bands[k][0]
        wv, ww, wr = worst.depth, worst.omega, rel[k]
    else:
        wv, ww, wr = 0.0, float("nan"), 0.0
    return PassivityReport(
        passive=not bands,
        bands=tuple((b.lo, b.hi) for b, _ in bands),
        depths=tuple(b.depth for b, _ in bands),
        band_dofs=tuple(n for _, n in bands),
        worst_omega=float(ww),
        worst_value=float(wv),
        peak=float(peak),
        margin=float(wr),
        components=tuple(tuple(dofs[k] for k in di) for di, _ in comps),
        low_min_eig=float(low_min) if np.isfinite(low_min) else 0.0,
        high_min_eig=float(high_min) if np.isfinite(high_min) else 0.0,
        n_states=int(A.shape[0]),
        band_omegas=tuple(float(b.omega) for b, _ in bands),
    )


#: Points of the log grid of the scan of :func:`violated_groups` (over the poles, two decades
#: beyond), and of the screen between two exact tests of the residue perturbation
#: (:mod:`cummins.identify.perturb`).
SCREEN_POINTS = 400
#: A frequency where the smallest eigenvalue of the DOF-scaled K̂ + K̂ᴴ (each DOF's peak
#: |K̂_ii| scaled to 1) is below −SCREEN_DEPTH proves a violation band: the exact test calls
#: a band one deeper than RTOL × the peak, 100 times less, and the modal responses are
#: accurate to ~1e-13 of the peak.
SCREEN_DEPTH = 1e-8


def scan_bands(A: np.ndarray, B: np.ndarray, C: np.ndarray, *, rtol: float = RTOL,
                 ) -> list[Band]:
    """The violation bands of one decoupled, DOF-scaled group, or [] when it is passive.

    A scan of a log grid over the poles (two decades beyond) and every pole's resonance comes
    first: a point below −:data:`SCREEN_DEPTH` proves the group is not passive, and the runs
    of such points, widened to the grid points around them, serve as its bands (where the
    perturbation linearises; it certifies its result with the exact test). Only a group the
    scan finds nothing wrong with needs the exact test (:func:`find_bands`) for its
    verdict."""
    sys_ = _System(A, B, C)
    w = np.unique(np.concatenate([
        np.geomspace(sys_.wmin / 100.0, sys_.wmax * 100.0, SCREEN_POINTS), sys_.resonances()]))
    lam = sys_.min_eig(w)
    neg = lam < -SCREEN_DEPTH
    if not neg.any():
        return find_bands(A, B, C, rtol=rtol)[0]
    bands = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], neg.astype(int), [0]])))
    for k0, k1 in zip(edges[::2], edges[1::2], strict=True):
        i = k0 + int(np.argmin(lam[k0:k1]))
        lo = float(w[k0 - 1]) if k0 > 0 else 0.0
        hi = float(w[k1]) if k1 < w.size else np.inf
        bands.append(Band(lo, hi, float(lam[i]), float(w[i])))
    return bands


def violated_groups(fit: Any, *, rtol: float = RTOL) -> list[tuple[tuple[str, ...], list]]:
    """(DOF names, bands) of every decoupled group of the assembled model that is not
    passive (:func:`scan_bands`; the groups of :func:`check_passivity`)."""
    m = as_radiation_model(fit)
    A, B, C = as_ss(m.A, m.B, m.C)
    out = []
    for di, si in _components(A, B, C):
        Ac, Bc, Cc = A[np.ix_(si, si)], B[np.ix_(si, di)], C[np.ix_(di, si)]
        sc = dof_scale(Ac, Bc, Cc)
        bands = scan_bands(Ac, Bc * sc[None, :], sc[:, None] * Cc, rtol=rtol)
        if bands:
            out.append((tuple(m.dofs[k] for k in di), bands))
    return out
