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
perturb_residues(fit, ...)
    Fast MIMO enforcement: residue perturbation driven by the exact test (issue 16).
"""

from __future__ import annotations

import functools
import logging
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from .._parallel import run_items
from .._threads import single_blas_thread
from ..errors import FitError, HydroDataWarning, ModelError, PassivityWarning
from ..kernels import kernel_response
from ..realize import as_radiation_model

__all__ = [
    "SisoPassivity",
    "siso_passivity",
    "siso_passivity_ss",
    "enforce_siso_passivity",
    "PassivityReport",
    "check_passivity",
    "PassivityEnforcement",
    "enforce_passivity",
    "enforce_radiation_passivity",
    "perturb_residues",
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
    if n > 30:
        # large MIMO models: one eigendecomposition, cached (the tests evaluate the same A
        # hundreds of times); block-diagonal modal A is well conditioned
        lam, V, Vi = _eig_cached(A.tobytes(), n)
        if Vi is not None:
            ViB = Vi @ B
            CV = C @ V
            inv = 1.0 / (1j * w[:, None] - lam[None, :])
            return np.einsum("ok,wk,ki->woi", CV, inv, ViB)
    return C @ _resolvent(A, B, 1j * w)


def _resolvent(A: np.ndarray, B: np.ndarray, s: np.ndarray) -> np.ndarray:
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
            out = out + self.Cr[:, idx] @ _resolvent(self.Ar[np.ix_(idx, idx)], self.Br[idx], 1j * w)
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
    blocks = tuple(np.arange(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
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
        return self.C @ _resolvent(self.A, self.B, 1j * np.atleast_1d(np.asarray(omega, float)))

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
    decade, centred at ω₀ on a log scale spanning the poles (and a decade beyond), computes the eigenvalues μ of (M − jω₀E)⁻¹E (shift and invert, on the pencil
    normalised by ω₀ and by the peak gain): zeros near jω₀ become the largest μ and are
    accurate relative to ω₀, and E's infinite eigenvalues become μ = 0, where they are
    harmless. A final unshifted solve adds whatever lies outside every window.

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
    windows = np.geomspace(wmin / 10.0, wmax * 10.0, nwin) if wmax > WINDOW_SPREAD * wmin else []
    for w0 in windows:
        M = pencil(w0)
        try:
            T = np.linalg.solve(M - 1j * E, E)
        except np.linalg.LinAlgError:
            T = np.linalg.lstsq(M - 1j * E, E, rcond=None)[0]
        mu = np.linalg.eigvals(T)
        keep = np.abs(mu) > 1.0 / WINDOW_REACH
        sig = 1j + 1.0 / mu[keep]
        sig = sig[near_axis(sig) & (np.abs(sig) < WINDOW_REACH) & (np.abs(sig) > 1.0 / WINDOW_REACH)]
        found.append(sig.imag * w0)
    # outside every window (zeros far beyond the poles): one unshifted eigenvalue problem
    ws = np.sqrt(wmin * wmax)
    alpha, beta_ = scipy.linalg.eig(pencil(ws), E, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta_) > 1e-12 * np.abs(alpha)
    lam = alpha[finite] / beta_[finite]
    lam = lam[np.isfinite(lam)]
    far = (np.abs(lam) * ws > wmax * 10.0 * WINDOW_REACH) | (np.abs(lam) * ws < wmin / 10.0 / WINDOW_REACH)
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
    # from the poles and residues (Σ_k C_k B_k λ_k^j) where the modal form exists: accurate
    # however wide their spread, unlike A⁻³B by solves with a dense A
    md = _modal(A, B, C)
    G1, G2, G3, G4 = -md.moment(-2), md.moment(-3), md.moment(0), md.moment(1)
    return G1 - G1.T, G2 + G2.T, G3 - G3.T, -(G4 + G4.T)


def _find_bands(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, *, rtol: float, refine: bool = True,
) -> tuple[list[_Band], float, np.ndarray]:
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
        depth, wdepth = _band_minimum(sys_, lo, hi, mids[k : j + 1], vals[k : j + 1],
                                      refine=refine)
        if not refine and depth >= -tol:
            # the verdict on this interval needs its true minimum
            depth, wdepth = _band_minimum(sys_, lo, hi, mids[k : j + 1], vals[k : j + 1])
        if depth < -tol or (lo == 0.0 and low_bad) or (np.isinf(hi) and high_bad):
            bands.append(_Band(lo, hi, depth, wdepth))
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
        u, _ = scipy.optimize.nnls(G, e, maxiter=50 * (p + m + 1))
    except RuntimeError:
        # scipy 1.12-1.14's NNLS can stop at its iteration limit on a degenerate programme
        # (the hemisphere's heave, scipy 1.13); bounded-variable least squares solves the same
        # problem by another active-set method
        u = scipy.optimize.lsq_linear(G, e, bounds=(0.0, np.inf), method="bvls",
                                      tol=1e-14).x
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
    Gd = _resolvent(A, B[:, 0], 1j * w)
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
        Gp = _resolvent(A, B[:, 0], 1j * pts)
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


def _dof_scale(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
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
    A, B, C = _as_ss(m.A, m.B, m.C)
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
    bands: list[tuple[_Band, tuple[str, ...]]] = []
    peak = 0.0
    low_min, high_min = np.inf, np.inf
    rel: list[float] = []
    for di, si in comps:
        Ac, Bc, Cc = A[np.ix_(si, si)], B[np.ix_(si, di)], C[np.ix_(di, si)]
        sc = _dof_scale(Ac, Bc, Cc)
        Bs, Cs = Bc * sc[None, :], sc[:, None] * Cc
        bc, pk, _ = _find_bands(Ac, Bs, Cs, rtol=rtol)
        names = tuple(dofs[k] for k in di)
        for b in bc:
            # depth in SI: smallest eigenvalue of the unscaled K̂ + K̂^H at the worst point
            si_depth = float(_min_eig_phi(Ac, Bc, Cc, np.array([b.omega]))[0])
            bands.append((_Band(b.lo, b.hi, si_depth, b.omega), names))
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


# --------------------------------------------------------------------------------------------
# MIMO enforcement: cutting planes on the residues of every coupling
# --------------------------------------------------------------------------------------------

#: Per-coupling weights use max(relerrK_before, floor) so that an exact coupling does not get an
#: infinite weight (1e-3: below every relerrK reached on real data).
RELERR_FLOOR = 1e-3
#: Cap on the cutting-plane rounds decided by the dense-grid screen alone (each is a
#: least-distance solve and a batched eigvalsh; ``max_iter`` caps the rounds that end in the
#: exact test).
GRID_ROUNDS = 200
#: Extra states given to a coupling group whose enforcement costs too much with its own poles:
#: lightly damped pairs just above the band, (ω / ω_max, ζ). Violations beyond the data (the
#: fits' extrapolations disagree there) then cost little inside the band.
OUT_OF_BAND_PAIRS = ((1.1, 0.15), (1.4, 0.25), (2.0, 0.4), (3.0, 0.6))
#: Damping ratio of the pole pairs added at the centres of the violation bands inside the
#: data band (a broad pair: it lets the residues reshape the band, not one frequency).
VIOLATION_PAIR_DAMPING = 0.3
#: At most this many such pairs, at the lowest violation bands (each pair is 2 states per
#: coupling of the group; barge sway–roll has 2 bands in its data band, FPSO sway–roll–yaw 4).
MAX_VIOLATION_PAIRS = 4
#: Rounds of re-weighting (weights × ratio³) that make the enforcement cost minimax-like.
MINIMAX_ROUNDS = 6


@dataclass
class _Group:
    """One set of free residues c (a fitted coupling, or one block of a model)."""

    key: tuple[str, str]
    A: np.ndarray
    B: np.ndarray  # (n,)
    c0: np.ndarray  # (n,)
    terms: list[tuple[int, int]]  # (influenced index, radiating index) realised with c
    omega: np.ndarray
    target: np.ndarray  # complex, at omega
    weight: float = 1.0

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def basis(self, w: np.ndarray) -> np.ndarray:
        """(len(w), n): K̂(jω) = basis @ c."""
        return _resolvent(self.A, self.B, 1j * np.asarray(w, dtype=float))


def _assemble(groups: list[_Group], x: np.ndarray, nd: int) -> tuple[np.ndarray, ...]:
    """Block-diagonal (A, B, C): terms driven by the same DOF with identical (A, B) share
    their states (common-pole columns), every other term gets its own copy."""
    As: list[np.ndarray] = []
    Bcols: list[tuple[int, np.ndarray]] = []
    shared: dict[tuple[int, bytes, bytes], int] = {}
    outs: list[tuple[int, int, np.ndarray]] = []
    n = 0
    for g, c in zip(groups, _split_x(groups, x)):
        for i, j in g.terms:
            key = (j, g.A.tobytes(), g.B.tobytes())
            s0 = shared.get(key)
            if s0 is None:
                s0 = n
                shared[key] = s0
                As.append(g.A)
                Bcols.append((j, g.B))
                n += g.n
            outs.append((i, s0, c))
    A = scipy.linalg.block_diag(*As) if As else np.zeros((0, 0))
    B = np.zeros((n, nd))
    k = 0
    for (j, b), a in zip(Bcols, As):
        B[k : k + a.shape[0], j] = b
        k += a.shape[0]
    C = np.zeros((nd, n))
    for i, s0, c in outs:
        C[i, s0 : s0 + c.size] += c
    return A, B, C


def _split_x(groups: list[_Group], x: np.ndarray) -> list[np.ndarray]:
    out, k = [], 0
    for g in groups:
        out.append(x[k : k + g.n])
        k += g.n
    return out


def _offsets(groups: list[_Group]) -> list[int]:
    off, k = [], 0
    for g in groups:
        off.append(k)
        k += g.n
    return off


def _khat(groups: list[_Group], x: np.ndarray, nd: int, w: float) -> tuple[np.ndarray, list]:
    """K̂(jω) (nd×nd) and the per-group basis vectors at ω."""
    K = np.zeros((nd, nd), dtype=complex)
    bases = []
    for g, c in zip(groups, _split_x(groups, x)):
        b = np.linalg.solve(1j * w * np.eye(g.n) - g.A, g.B)
        bases.append(b)
        val = b @ c
        for i, j in g.terms:
            K[i, j] += val
    return K, bases


def _screen_grid(
    groups: list[_Group], wlo: float, whi: float, wmin: float, wmax: float
) -> np.ndarray:
    """Frequencies for the between-rounds screen of :func:`enforce_passivity`: a log grid over
    the poles' and the data's range and beyond, plus each pole's resonance ±1 half-width."""
    lo, hi = min(wlo, wmin) * 1e-2, max(whi, wmax) * 1e2
    pts = [np.geomspace(lo, hi, 600)]
    for g in groups:
        p = np.linalg.eigvals(g.A)
        p = p[p.imag > 0]
        pts.append(np.concatenate([p.imag, p.imag - np.abs(p.real), p.imag + np.abs(p.real)]))
    w = np.unique(np.concatenate(pts))
    return w[w > 0]


def _solve_cuts(
    R2: np.ndarray, Nc: np.ndarray, ytil: np.ndarray, rows: list[np.ndarray], rhs: list[float]
) -> np.ndarray | None:
    """x minimising the cost subject to rows·x ≥ rhs; x = Nc (ytil + R2⁻¹ z)."""
    Rw = np.array(rows) @ Nc
    E = scipy.linalg.solve_triangular(R2, Rw.T, trans="T").T
    f = np.asarray(rhs) - Rw @ ytil
    z = least_distance(E, f)
    if z is None:
        return None
    return Nc @ (ytil + scipy.linalg.solve_triangular(R2, z))


@dataclass(frozen=True)
class PassivityEnforcement:
    """Result of :func:`enforce_passivity`.

    Attributes
    ----------
    model
        The passive MIMO model (``passive`` set from the exact test).
    fit
        The new :class:`~cummins.models.RadiationFit` when a fit was given (None otherwise):
        same poles, new numerators, metrics re-measured against the data when ``hydro`` was
        given.
    report_before, report_after
        :class:`PassivityReport` of the input and of the result.
    cost
        ``{"i,j": {"relerrK_before", "relerrK_after", "ratio"}}`` per fitted coupling, measured
        against the data (``hydro``); without data ``{"i,j": {"relative_change"}}``, the
        relative change of the coupling's response at its fitted frequencies. When the data are
        not passive and were projected (``project_data``), also
        ``relerrK_passive_data_before``/``_after`` (the same measure against the nearest passive
        data, the enforcement's target) and ``data_distance_to_passive`` (‖K − K_passive‖/‖K‖:
        what no passive model can avoid, in units of relerrK).
    data_passive
        Whether B(ω) ⪰ 0 at every data frequency (None without data); see ``data_min_eig``.
    data_min_eig
        Smallest eigenvalue of the DOF-scaled B(ω) over the data (relative; None without data).
    iterations
        Cutting-plane rounds used.
    changed
        False when the input was already passive.
    """

    model: Any
    fit: Any
    report_before: PassivityReport
    report_after: PassivityReport
    cost: dict[str, dict[str, float]]
    data_passive: bool | None
    data_min_eig: float | None
    iterations: int
    changed: bool

    @property
    def passive(self) -> bool:
        return self.report_after.passive

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable summary."""
        return {
            "passive": bool(self.passive),
            "changed": bool(self.changed),
            "iterations": int(self.iterations),
            "bands_before": self.report_before.to_dict()["bands"],
            "margin_before": self.report_before.margin,
            "cost": self.cost,
            "data_passive": self.data_passive,
            "data_min_eig": self.data_min_eig,
        }


def _with_out_of_band_states(cf: Any, pairs: Any = OUT_OF_BAND_PAIRS,
                             at: Sequence[float] = ()) -> Any:
    """The same K̂_ij with states for pole pairs just above its band (``pairs``: (ω/ω_max,
    ζ)) and at the frequencies ``at`` [rad/s] (ζ = :data:`VIOLATION_PAIR_DAMPING`), all with
    zero residues: the realisation grows by 2 per pair, the response is unchanged until the
    residues move."""
    from dataclasses import replace

    wtop = float(np.max(cf.omega))
    A, b, c = cf.A, cf.B[:, 0], cf.C[0]
    num, den = np.asarray(cf.num, dtype=float), np.asarray(cf.den, dtype=float)
    every = [(float(w), VIOLATION_PAIR_DAMPING) for w in at] + [
        (float(f) * wtop, float(z)) for f, z in pairs]
    for wc, z in every:
        A = scipy.linalg.block_diag(A, [[0.0, 1.0], [-wc * wc, -2.0 * z * wc]])
        b = np.concatenate([b, [0.0, wc]])
        c = np.concatenate([c, [0.0, 0.0]])
        poly = np.array([1.0, 2.0 * z * wc, wc * wc])
        num, den = np.polymul(num, poly), np.polymul(den, poly)
    info = dict(cf.info)
    info["mimo_out_of_band_pairs"] = [[wc, z] for wc, z in every]
    return replace(cf, order=int(A.shape[0]), A=A, B=b[:, None], C=c[None, :], num=num,
                   den=den, info=info)


def _fitted_data(fit: Any, hydro: Any) -> Any:
    """:func:`cummins.identify.radiation.fitted_hydro`, or ``hydro`` when there is no fit or
    no data."""
    if hydro is None or fit is None:
        return hydro
    from ..identify.radiation import fitted_hydro

    return fitted_hydro(hydro, fit)


def _data_kernel(hydro: Any, dofs: tuple[str, ...], ainf: np.ndarray | None) -> tuple[np.ndarray, ...]:
    """(ω, K(jω) (nω, nd, nd), A(ω), B(ω)) of the dataset restricted to ``dofs``."""
    from ..conventions import DIM_INFLUENCED, DIM_OMEGA, DIM_RADIATING

    try:
        sub = hydro.sel({DIM_INFLUENCED: list(dofs), DIM_RADIATING: list(dofs)})
    except (KeyError, ValueError) as exc:
        raise ModelError(f"enforce_passivity: hydro lacks some of the DOFs {dofs}: {exc}") from None
    w = np.asarray(sub[DIM_OMEGA].values, dtype=float)
    Am = sub["added_mass"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values
    Bm = sub["radiation_damping"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values
    if ainf is None:
        if "added_mass_inf" not in sub:
            raise ModelError("enforce_passivity: hydro has no added_mass_inf and none was given")
        ainf = np.asarray(sub["added_mass_inf"].values, dtype=float)
    K = kernel_response(w, Am, Bm, ainf)
    return w, K, Am, Bm


def _psd_projection(Bm: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """Nearest PSD B(ω) (Frobenius) at each ω, the worst scaled eigenvalue, and where it is < 0.

    The test and the projection use D B D with D = diag(max_ω B_ii)^{-1/2}, so "negative"
    is relative to each DOF's own damping scale.
    """
    Bs = 0.5 * (Bm + np.swapaxes(Bm, 1, 2))
    p = np.abs(np.diagonal(Bs, axis1=1, axis2=2)).max(axis=0)
    p[p <= 0] = 1.0
    d = 1.0 / np.sqrt(p)
    Bsc = d[None, :, None] * Bs * d[None, None, :]
    lam, V = np.linalg.eigh(Bsc)
    worst = float(lam[:, 0].min())
    neg_w = lam[:, 0] < 0
    proj = np.einsum("wik,wk,wjk->wij", V, np.maximum(lam, 0.0), V)
    Bp = proj / d[None, :, None] / d[None, None, :]
    # keep the asymmetric part of the data (reciprocity noise) untouched
    Bp = Bp + 0.5 * (Bm - np.swapaxes(Bm, 1, 2))
    return Bp, worst, neg_w


@single_blas_thread
def enforce_passivity(
    model_or_fit: Any,
    hydro: Any = None,
    *,
    max_iter: int = 40,
    margin: float = 1e-6,
    rtol: float = RTOL,
    project_data: bool = True,
    on_failure: str = "warn",
    coupling_weights: Mapping[tuple[str, str], float] | None = None,
) -> PassivityEnforcement:
    """The smallest change of the residues (output matrix C) that makes K̂ passive as a whole.

    Makes K̂(jω) + K̂(jω)^H ⪰ 0 for every ω (appendix A.5) with the poles of every coupling
    fixed, while the fit to the data changes as little as possible, iterating until
    :func:`check_passivity` certifies the result.

    Parameters
    ----------
    model_or_fit
        A :class:`~cummins.models.RadiationFit` (preferred: the couplings, their poles and
        reciprocity are known) or a :class:`~cummins.models.RadiationModel` (each block
        (influenced, radiating) is one coupling, and blocks may share the states of a column,
        as in :func:`cummins.identify.compact.fit_compact`; blocks (i, j) and (j, i) with
        identical realisations are kept identical).
    hydro
        Optional hydrodynamic dataset: the fit then stays closest to the data K(jω) at each
        coupling's fitted frequencies, and the cost is reported as relerrK before/after.
        Without it the change of the model's own response is minimised.
    max_iter
        Cap on the cutting-plane rounds that end in the exact test (rounds the dense-grid
        screen decides are capped by :data:`GRID_ROUNDS`).
    margin
        Smallest eigenvalue kept at the constraint points, relative to the DOF-scaled model.
    rtol
        Tolerance of the exact test.
    project_data
        If the data are not passive (B(ω) has negative eigenvalues — BEM noise, irregular
        frequencies), fit the nearest passive data instead (B(ω) projected onto the positive
        semidefinite cone, A(ω) unchanged). Always reported in ``data_passive``.
    on_failure
        ``"warn"`` (PassivityWarning, the input comes back unchanged) or ``"raise"``
        (FitError) when no passive model exists with these poles.
    coupling_weights
        Extra factors on the couplings' terms of the objective, keyed by coupling (default 1):
        :func:`enforce_radiation_passivity` raises those of the worst-treated couplings to
        share the cost more evenly.

    Returns
    -------
    PassivityEnforcement

    Notes
    -----
    Beyond the paper (its 8.3.5 stops at per-coupling checks). Φ(jω) = K̂ + K̂^H is linear in
    the residues c, and Φ ⪰ 0 at ω is the intersection of the half-spaces vᴴ Φ(jω; c) v ≥ 0
    over all vectors v — so each eigenvector v of a negative eigenvalue at a violation
    frequency gives an exact linear cut (a cutting-plane method for the semi-infinite
    constraint, in the spirit of residue perturbation, Gustavsen & Semlyen 2001, but without
    its first-order eigenvalue approximation). The asymptotic terms at ω → 0 and ω → ∞
    (see :func:`check_passivity`) get the same cuts. The objective is
    Σ_ij ||K̂_ij − K_ij||² / (||K_ij||² max(relerrK_ij, 10⁻³)²) — each coupling's squared
    relerrK in units of its own value, so the cost is shared in proportion to the accuracy
    each coupling had (the 10 % per-coupling criterion of issue 8). Equalities kept exactly
    (null-space elimination): K̂_ij(0) = 0 for every coupling; for couplings fitted separately
    on both sides of the diagonal also K̂'_ij(0) = K̂'_ji(0) and K̂_ij(t=0⁺) = K̂_ji(t=0⁺),
    without which Φ has a ± pair of eigenvalues of order ω (order 1/ω) at the ends of the axis
    and no passive model exists. A symmetric fit shares one set of residues between K̂_ij and
    K̂_ji, so the symmetry is exact. The programme is solved exactly per round by QR +
    least-distance programming (:func:`enforce_siso_passivity`).
    """
    from ..models import RadiationFit, RadiationModel

    if on_failure not in ("warn", "raise"):
        raise ModelError(f"on_failure must be 'warn' or 'raise', got {on_failure!r}")
    if isinstance(model_or_fit, RadiationFit):
        fit = model_or_fit
        dofs = tuple(fit.dofs)
    elif isinstance(model_or_fit, RadiationModel):
        fit = None
        dofs = tuple(model_or_fit.dofs)
    else:
        raise ModelError(
            f"enforce_passivity: expected a RadiationFit or RadiationModel, got {type(model_or_fit).__name__}"
        )
    model0 = as_radiation_model(model_or_fit)
    hydro = _fitted_data(fit, hydro)
    before = check_passivity(model0, rtol=rtol)
    nd = len(dofs)
    index = {d: k for k, d in enumerate(dofs)}
    if fit is not None and not before.passive:
        # only the decoupled groups that violate are changed: the others keep their residues
        bad = set().union(*(set(b) for b in before.band_dofs))
        keep = {k: cf for k, cf in fit.couplings.items() if not (k[0] in bad and k[1] in bad)}
        if keep:
            from dataclasses import replace as _replace

            sub = _replace(fit, couplings={k: cf for k, cf in fit.couplings.items() if k not in keep})
            r = enforce_passivity(
                sub, hydro, max_iter=max_iter, margin=margin, rtol=rtol,
                project_data=project_data, on_failure=on_failure,
                coupling_weights=coupling_weights,
            )
            merged = _replace(r.fit, couplings={**keep, **r.fit.couplings})
            cost = dict(_costs_unchanged(keep, hydro, fit))
            cost.update(r.cost)
            after = check_passivity(merged, rtol=rtol) if r.changed else before
            model1 = _with_passive(as_radiation_model(merged), after, extra={
                "mimo_enforcement": {"bands_before": before.to_dict()["bands"], "cost": cost}})
            return PassivityEnforcement(
                model1, merged, before, after, cost, r.data_passive, r.data_min_eig,
                r.iterations, r.changed,
            )

    # ---- data
    data = None
    data_passive: bool | None = None
    data_min: float | None = None
    if hydro is not None:
        ainf = None if fit is None else np.asarray(fit.added_mass_inf, dtype=float)
        wd, Kd, Ad, Bd = _data_kernel(hydro, dofs, ainf)
        Bp, data_min, negw = _psd_projection(Bd)
        data_passive = bool(data_min >= -1e-6)
        if not data_passive:
            where = wd[negw]
            msg = (
                f"the data are not passive: B(ω) has a negative eigenvalue ({data_min:.2e} of "
                f"the DOF-scaled damping) at {where.size} frequencies in "
                f"[{where.min():.3g}, {where.max():.3g}] rad/s"
            )
            if data_min < -1e-3:
                warnings.warn(
                    msg + ("; fitting the nearest passive data (B projected onto B ⪰ 0)" if project_data else ""),
                    PassivityWarning,
                    stacklevel=2,
                )
            log.info("enforce_passivity: %s", msg)
        Ainf = (
            np.asarray(fit.added_mass_inf, dtype=float)
            if fit is not None
            else np.asarray(hydro["added_mass_inf"].sel(influenced_dof=list(dofs), radiating_dof=list(dofs)).values)
        )
        Kt = kernel_response(wd, Ad, Bp if project_data else Bd, Ainf)
        data = (wd, Kd, Kt, Ad, Bd)

    # ---- groups of free residues
    groups: list[_Group] = []
    if fit is not None:
        for (i, j), cf in fit.couplings.items():
            terms = [(index[i], index[j])]
            if fit.symmetric and i != j:
                terms.append((index[j], index[i]))
            groups.append(_Group((i, j), cf.A, cf.B[:, 0], cf.C[0].copy(), terms, cf.omega, np.zeros(0)))
    else:
        m0 = model_or_fit
        for (i, j), (s0, s1) in m0.blocks.items():
            Ab = m0.A[s0:s1, s0:s1]
            Bb = m0.B[s0:s1, index[j]]
            cb = m0.C[index[i], s0:s1].copy()
            tied = None
            for gk, g in enumerate(groups):
                if (
                    g.key == (j, i)
                    and g.A.shape == Ab.shape
                    and np.array_equal(g.A, Ab)
                    and np.array_equal(g.B, Bb)
                    and np.allclose(g.c0, cb, rtol=1e-12, atol=0)
                ):
                    tied = gk
            if tied is not None:
                groups[tied].terms.append((index[i], index[j]))
                continue
            wmin, wmax = _pole_scale(Ab)
            groups.append(
                _Group((i, j), Ab, Bb, cb, [(index[i], index[j])], np.geomspace(wmin / 10, wmax * 10, 100), np.zeros(0))
            )
        # the groups must reproduce the model exactly (A block diagonal over the blocks' ranges,
        # nothing outside them); columns whose states are shared by several rows (compact
        # models) are fine: each row's part is its own group
        x_chk = np.concatenate([g.c0 for g in groups])
        Ag, Bg, Cg = _assemble(groups, x_chk, nd)
        wmin0, wmax0 = _pole_scale(m0.A)
        wt = np.geomspace(wmin0 / 3, wmax0 * 3, 7)
        H0 = _response(m0.A, m0.B, m0.C, wt)
        Hg = _response(Ag, Bg, Cg, wt)
        if not np.allclose(Hg, H0, rtol=1e-8, atol=1e-10 * np.abs(H0).max()):
            raise ModelError(
                "enforce_passivity: this RadiationModel is not a union of per-coupling blocks "
                "(blocks do not reproduce K̂); pass the RadiationFit instead"
            )

    # ---- targets and weights
    for g in groups:
        i, j = dofs[g.terms[0][0]], dofs[g.terms[0][1]]
        if data is not None:
            wd, Kd, Kt, _, _ = data
            if fit is None:
                g.omega = wd  # a model does not record its fitted band: use all the data
            sel = _match_omega(wd, g.omega, g.key)
            g.omega = wd[sel]
            g.target = Kt[sel, index[i], index[j]]
            Kraw = Kd[sel, index[i], index[j]]
        else:
            g.target = g.basis(g.omega) @ g.c0
            Kraw = g.target
        nK = float(np.linalg.norm(Kraw)) or 1.0
        rel0 = float(np.linalg.norm(g.basis(g.omega) @ g.c0 - g.target)) / nK
        g.weight = 1.0 / (nK * max(rel0, RELERR_FLOOR))
        if coupling_weights is not None:
            g.weight *= float(coupling_weights.get(g.key, 1.0))

    cost0 = _costs(groups, None, data, dofs, index)
    if before.passive:
        res_model = _with_passive(model0, before)
        return PassivityEnforcement(
            res_model, fit, before, before, cost0, data_passive, data_min, 0, False
        )

    # ---- least squares in the residues, reduced to the equality null space
    nvar = sum(g.n for g in groups)
    off = _offsets(groups)
    Rb = np.zeros((nvar, nvar))
    xstar = np.zeros(nvar)
    eq_rows = []
    for g, o in zip(groups, off):
        G = g.basis(g.omega) * g.weight
        M = np.vstack([G.real, G.imag])
        t = np.concatenate([(g.target * g.weight).real, (g.target * g.weight).imag])
        q, r = np.linalg.qr(M)
        Rb[o : o + g.n, o : o + g.n] = r
        xstar[o : o + g.n] = np.linalg.lstsq(r, q.T @ t, rcond=None)[0]
        row = np.zeros(nvar)
        row[o : o + g.n] = np.linalg.solve(g.A, g.B)  # K̂(0) = −C A⁻¹ B
        eq_rows.append(row / np.linalg.norm(row))
    # separately fitted mirror couplings: equal first-order terms at both ends of the axis
    term_group = {t: gi for gi, g in enumerate(groups) for t in g.terms}
    for (i, j), gi in term_group.items():
        if i < j and (j, i) in term_group and term_group[(j, i)] != gi:
            gj = term_group[(j, i)]
            for vec in (lambda g: np.linalg.solve(g.A, np.linalg.solve(g.A, g.B)), lambda g: g.B):
                row = np.zeros(nvar)
                row[off[gi] : off[gi] + groups[gi].n] = vec(groups[gi])
                row[off[gj] : off[gj] + groups[gj].n] -= vec(groups[gj])
                eq_rows.append(row / np.linalg.norm(row))
    Nsp = scipy.linalg.null_space(np.array(eq_rows))
    MN = Rb @ Nsp
    colscale = np.linalg.norm(MN, axis=0)
    colscale[colscale == 0] = 1.0
    Q2, R2 = np.linalg.qr(MN / colscale[None, :])
    Nc = Nsp / colscale[None, :]
    ytil = scipy.linalg.solve_triangular(R2, Q2.T @ (Rb @ xstar))

    # ---- cutting planes
    x0 = np.concatenate([g.c0 for g in groups])
    Af, Bf, Cf = _assemble(groups, x0, nd)
    scale = _dof_scale(Af, Bf, Cf)
    wmin_all, wmax_all = _pole_scale(Af)
    wlo = min(float(g.omega.min()) for g in groups)
    whi = max(float(g.omega.max()) for g in groups)
    rows: list[np.ndarray] = []
    rhs: list[float] = []

    # DOFs that some coupling touches (a DOF without any is K̂ = 0 there: Φ = 0 is allowed)
    act = np.array(sorted({k for g in groups for t in g.terms for k in t}), dtype=int)

    def cuts_at(x: np.ndarray, wpts: np.ndarray) -> None:
        for w in wpts:
            K, bases = _khat(groups, x, nd, float(w))
            Ks = scale[:, None] * K * scale[None, :]
            Ks = Ks[np.ix_(act, act)]
            lam, V = np.linalg.eigh(Ks + Ks.conj().T)
            shape = min(1.0, (w / wlo) ** 2, (whi / w) ** 2)
            for k in np.flatnonzero(lam < margin * shape)[:3]:
                u = np.zeros(nd, dtype=complex)
                u[act] = scale[act] * V[:, k]
                row = np.zeros(nvar)
                for g, o, b in zip(groups, off, bases):
                    coef = sum(np.conj(u[i]) * u[j] for i, j in g.terms)
                    row[o : o + g.n] += 2.0 * np.real(coef * b)
                rows.append(row)
                rhs.append(margin * shape)

    def asymptotic_cuts(x: np.ndarray) -> None:
        for which in ("low", "high"):
            Lm = np.zeros((nd, nd))
            vecs = []
            for g, c in zip(groups, _split_x(groups, x)):
                if which == "low":
                    v = np.linalg.solve(g.A, np.linalg.solve(g.A, np.linalg.solve(g.A, g.B)))
                else:
                    v = -(g.A @ g.B)
                vecs.append(v)
                for i, j in g.terms:
                    Lm[i, j] += v @ c
                    Lm[j, i] += v @ c
            Ls = (scale[:, None] * Lm * scale[None, :])[np.ix_(act, act)]
            lam, V = np.linalg.eigh(Ls)
            ref = margin / whi**2 if which == "low" else margin * wlo**2
            for k in np.flatnonzero(lam < ref):
                u = np.zeros(nd)
                u[act] = scale[act] * V[:, k]
                row = np.zeros(nvar)
                for g, o, v in zip(groups, off, vecs):
                    coef = sum(u[i] * u[j] for i, j in g.terms)
                    row[o : o + g.n] += 2.0 * coef * v
                rows.append(row)
                rhs.append(ref)

    def add_cuts(x: np.ndarray, rep: PassivityReport) -> None:
        asymptotic_cuts(x)
        for lo, hi in rep.bands:
            a = lo if lo > 0 else min(wlo, wmin_all) * 1e-3
            b = hi if np.isfinite(hi) else max(whi, wmax_all) * 1e3
            cuts_at(x, np.geomspace(a, b, 9)[1:-1])
        if np.isfinite(rep.worst_omega):
            cuts_at(x, np.array([rep.worst_omega]))

    # Dense-grid screen between rounds: K̂(jω) on a fixed grid is linear in the residues, so the
    # per-group bases are computed once and each round costs a batched eigvalsh; the exact test
    # (a 2n-state pencil: 0.4 s per call for two cylinders, 12 DOFs) runs only once the grid
    # finds no violation, and certifies or hands back the bands the grid missed.
    wgrid = _screen_grid(groups, wlo, whi, wmin_all, wmax_all)
    gbases = [g.basis(wgrid) for g in groups]

    def refine_grid(bands: Any) -> None:
        """Sample the bands the exact test found (narrow ones fall between grid points)."""
        nonlocal wgrid, gbases
        new = []
        for lo, hi in bands:
            a = lo if lo > 0 else wgrid[0]
            b = hi if np.isfinite(hi) else wgrid[-1]
            new.append(np.geomspace(a * 0.99, b * 1.01, 15))
        if new:
            extra = np.concatenate(new)
            wgrid = np.concatenate([wgrid, extra])
            gbases = [np.vstack([gb, g.basis(extra)]) for g, gb in zip(groups, gbases, strict=True)]

    def grid_violations(x: np.ndarray) -> np.ndarray:
        K = np.zeros((wgrid.size, nd, nd), dtype=complex)
        for g, b, c in zip(groups, gbases, _split_x(groups, x), strict=True):
            val = b @ c
            for i, j in g.terms:
                K[:, i, j] += val
        Ks = (scale[None, :, None] * K * scale[None, None, :])[:, act][:, :, act]
        lam = np.linalg.eigvalsh(Ks + np.conj(np.swapaxes(Ks, 1, 2)))[:, 0]
        shape = np.minimum(1.0, np.minimum((wgrid / wlo) ** 2, (whi / wgrid) ** 2))
        return wgrid[lam < 0.5 * margin * shape]

    x = x0
    rep = before
    add_cuts(x, rep)
    it = 0
    screened = 0
    ok = False
    while it < max_iter and screened < GRID_ROUNDS:
        xn = _solve_cuts(R2, Nc, ytil, rows, rhs)
        if xn is None:
            break
        x = xn
        bad_w = grid_violations(x)
        if bad_w.size:
            screened += 1
            log.debug("enforce_passivity: round %d, %d cuts, grid violations at %d points",
                      it, len(rows), bad_w.size)
            asymptotic_cuts(x)
            cuts_at(x, bad_w[:: max(1, bad_w.size // 40)])
            continue
        it += 1
        A1, B1, C1 = _assemble(groups, x, nd)
        rep = check_passivity(_plain_model(A1, B1, C1, dofs), rtol=rtol)
        log.debug("enforce_passivity: round %d, %d cuts, bands %s", it, len(rows), rep.bands)
        if rep.passive:
            ok = True
            break
        add_cuts(x, rep)
        refine_grid(rep.bands)
    if not ok:
        if on_failure == "raise":
            raise FitError(
                f"enforce_passivity: no passive model found with these poles after {it} rounds "
                f"(remaining bands {rep.bands}); refit with other orders"
            )
        warnings.warn(
            f"enforce_passivity: no passive model found with these poles after {it} rounds "
            f"(remaining bands {rep.bands}); the input is returned unchanged",
            PassivityWarning,
            stacklevel=2,
        )
        return PassivityEnforcement(
            _with_passive(model0, before), fit, before, before, cost0, data_passive, data_min, it, False
        )

    cs = _split_x(groups, x)
    cost = _costs(groups, cs, data, dofs, index)
    if fit is not None:
        new_fit = _rebuild_fit(fit, groups, cs, data, dofs, index, cost)
        model1 = as_radiation_model(new_fit)
    else:
        new_fit = None
        m0 = model_or_fit
        C1 = m0.C.copy()
        for g, c in zip(groups, cs):
            for i, j in g.terms:
                s0, s1 = m0.blocks[(dofs[i], dofs[j])]
                C1[i, s0:s1] = c
        from dataclasses import replace

        model1 = replace(m0, C=C1)
    after = check_passivity(model1, rtol=rtol)
    if not after.passive:
        raise FitError(
            "enforce_passivity: the certified residues lost passivity when re-realised "
            f"(bands {after.bands}); raise margin= and retry"
        )
    model1 = _with_passive(model1, after, extra={"mimo_enforcement": {"bands_before": before.to_dict()["bands"], "cost": cost}})
    return PassivityEnforcement(model1, new_fit, before, after, cost, data_passive, data_min, it, True)


def _costs_unchanged(keep: Mapping, hydro: Any, fit: Any) -> dict[str, dict[str, float]]:
    out = {}
    for (i, j), cf in keep.items():
        r = float(cf.metrics.get("relerrK", np.nan))
        out[f"{i},{j}"] = (
            {"relerrK_before": r, "relerrK_after": r, "ratio": 1.0}
            if hydro is not None
            else {"relative_change": 0.0}
        )
    return out


def _match_omega(wd: np.ndarray, wf: np.ndarray, key: Any) -> np.ndarray:
    idx = np.searchsorted(wd, wf)
    idx = np.clip(idx, 0, wd.size - 1)
    idx2 = np.clip(idx - 1, 0, wd.size - 1)
    best = np.where(np.abs(wd[idx] - wf) <= np.abs(wd[idx2] - wf), idx, idx2)
    if np.any(np.abs(wd[best] - wf) > 1e-9 * np.maximum(wf, 1e-12)):
        raise ModelError(
            f"enforce_passivity: coupling {key} was fitted at frequencies that are not in the "
            "given hydro data; pass the dataset that was fitted"
        )
    return best


def _costs(groups, cs, data, dofs, index) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for k, g in enumerate(groups):
        i, j = g.terms[0]
        Kt = None
        if data is not None:
            wd, Kd, Kproj, *_ = data
            sel = _match_omega(wd, g.omega, g.key)
            Kraw = Kd[sel, i, j]
            if not np.array_equal(Kproj[sel, i, j], Kraw):
                Kt = Kproj[sel, i, j]
        else:
            Kraw = g.basis(g.omega) @ g.c0
        Bm = g.basis(g.omega)
        nK = float(np.linalg.norm(Kraw)) or 1.0
        before = float(np.linalg.norm(Bm @ g.c0 - Kraw)) / nK
        after = before if cs is None else float(np.linalg.norm(Bm @ cs[k] - Kraw)) / nK
        if data is None:
            out[f"{g.key[0]},{g.key[1]}"] = {"relative_change": after}
            continue
        row = {
            "relerrK_before": before,
            "relerrK_after": after,
            "ratio": after / before if before > 0 else (1.0 if after == 0 else float("inf")),
        }
        if Kt is not None:
            # the data are not passive and the target was their nearest passive version: the
            # same measure against it, and how far the data themselves are from it
            nt = float(np.linalg.norm(Kt)) or 1.0
            row["relerrK_passive_data_before"] = float(np.linalg.norm(Bm @ g.c0 - Kt)) / nt
            row["relerrK_passive_data_after"] = (
                row["relerrK_passive_data_before"] if cs is None
                else float(np.linalg.norm(Bm @ cs[k] - Kt)) / nt)
            row["data_distance_to_passive"] = float(np.linalg.norm(Kraw - Kt)) / nK
        out[f"{g.key[0]},{g.key[1]}"] = row
    return out


def _plain_model(A, B, C, dofs):
    from ..models import RadiationModel

    nd = len(dofs)
    sd = np.argmax(B != 0, axis=1) if B.size else np.zeros(0, int)
    return RadiationModel(A=A, B=B, C=C, D=np.zeros((nd, nd)), dofs=dofs, state_dof=sd)


def _with_passive(model: Any, rep: PassivityReport, extra: dict | None = None) -> Any:
    from dataclasses import replace

    info = dict(model.info)
    info["passivity"] = rep.to_dict()
    if extra:
        info.update(extra)
    return replace(model, passive=bool(rep.passive), info=info)


def _num_of(A: np.ndarray, B: np.ndarray, c: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Numerator (length n, descending) of c (sI − A)⁻¹ B over the monic ``den``.

    num(s) = K̂(s)·den(s) is sampled at N ≥ n points s_k = ω_s e^{2πik/N} on a circle of the
    poles' radius and read off by an FFT: in σ = s/ω_s the Vandermonde matrix is unitary, so no
    cancellation (unlike det(sI − A + Bc) − det(sI − A)).
    """
    n = A.shape[0]
    lam = np.abs(np.linalg.eigvals(A))
    ws = float(np.exp(np.mean(np.log(lam[lam > 0])))) if np.any(lam > 0) else 1.0
    N = 2 * n + 2
    sig = np.exp(2j * np.pi * np.arange(N) / N)
    sk = ws * sig
    vals = (_resolvent(A, B, sk) @ c) * np.polyval(den, sk)
    beta = np.fft.fft(vals) / N  # beta[m] = coefficient of σ^m
    coef = np.real(beta[:n]) / ws ** np.arange(n)  # ascending in s
    return coef[::-1].copy()


def _rebuild_fit(fit, groups, cs, data, dofs, index, cost):
    """New CouplingFits: the same A, B (poles untouched, no re-realisation that could undo the
    certified margins), the new C, the numerator recomputed for the record, metrics re-measured
    against the data when there are data."""
    from dataclasses import replace

    from ..validate.metrics import fit_metrics

    new = {}
    for g, c in zip(groups, cs):
        cf = fit.couplings[g.key]
        num = _num_of(g.A, g.B, c, cf.den)
        num[-1] = 0.0
        extra = {"mimo_passivity": dict(cost[f"{g.key[0]},{g.key[1]}"])}
        Cn = np.asarray(c, dtype=float)[None, :]
        passive = siso_passivity_ss(cf.A, cf.B, Cn).passive if cf.is_diagonal else None
        info = dict(cf.info)
        info.update(extra)
        metrics = dict(cf.metrics)
        if data is not None:
            wd, Kd, _, Ad, Bd = data
            sel = _match_omega(wd, cf.omega, g.key)
            i, j = index[g.key[0]], index[g.key[1]]
            kh = _response(cf.A, cf.B, Cn, cf.omega)[:, 0, 0]
            metrics = fit_metrics(
                cf.omega, Ad[sel, i, j], Bd[sel, i, j], cf.added_mass_inf, kh, K=Kd[sel, i, j]
            )
        else:
            info["mimo_passivity"]["metrics_not_remeasured"] = True
        new[g.key] = replace(cf, num=num, C=Cn, metrics=metrics, passive=passive, info=info)
    return replace(fit, couplings=new)


def _compact_couplings(fit: Any, hydro: Any, group: tuple[str, ...], factor: float, *,
                       iterations: int = 15) -> dict:
    """CouplingFits of ``group`` re-fitted with common poles (:func:`~cummins.identify.compact.fit_compact`,
    ``iterations`` pole relocations per order)."""
    from dataclasses import replace

    from ..identify.compact import fit_compact
    from ..validate.metrics import fit_metrics

    ref_orders = [cf.order for k, cf in fit.couplings.items() if k[0] in group and k[1] in group]
    m = fit_compact(
        hydro, reference=fit, dofs=list(group), reference_factor=factor,
        min_order=max(ref_orders), max_order=max(ref_orders) + 12, iterations=iterations,
        warn_targets=False, order_step=2,
    )
    idx = {d: k for k, d in enumerate(m.dofs)}
    ginfo = m.info["groups"][0]
    poles = np.array([complex(a, b) for a, b in ginfo["poles"]])
    full = np.concatenate([poles, np.conj(poles[poles.imag != 0])])
    den = np.real(np.poly(full))
    sel_dofs = [fit.dofs.index(d) for d in m.dofs]
    wd, Kd, Ad, Bd = _data_kernel(
        hydro, tuple(m.dofs), np.asarray(fit.added_mass_inf)[np.ix_(sel_dofs, sel_dofs)]
    )
    out = {}
    for key, cf in fit.couplings.items():
        if key[0] not in idx or key[1] not in idx:
            continue
        i, j = idx[key[0]], idx[key[1]]
        s0, s1 = m.blocks[(key[0], key[1])]
        A = m.A[s0:s1, s0:s1].copy()
        b = m.B[s0:s1, j].copy()
        c = m.C[i, s0:s1].copy()
        num = _num_of(A, b, c, den)
        num[-1] = 0.0
        sel = _match_omega(wd, cf.omega, key)
        kh = _response(A, b[:, None], c[None, :], cf.omega)[:, 0, 0]
        ainf = float(fit.added_mass_inf[fit.dofs.index(key[0]), fit.dofs.index(key[1])])
        K = kernel_response(wd[sel], Ad[sel, i, j], Bd[sel, i, j], ainf)
        met = fit_metrics(cf.omega, Ad[sel, i, j], Bd[sel, i, j], ainf, kh, K=K)
        info = dict(cf.info)
        info["compact"] = {"group": list(group), "order": int(ginfo["order"]),
                           "relerrK_per_coupling_fit": float(cf.metrics.get("relerrK", np.nan))}
        out[key] = replace(
            cf, order=int(den.size - 1), num=num, den=den, A=A, B=b[:, None], C=c[None, :],
            D=np.zeros((1, 1)), stable=True, metrics=met,
            passive=(siso_passivity_ss(A, b[:, None], c[None, :]).passive if cf.is_diagonal else None),
            info=info, order_selection={},
        )
    return out


@single_blas_thread
def enforce_radiation_passivity(
    fit: Any,
    hydro: Any = None,
    *,
    max_cost: float = 1.1,
    compact: bool = True,
    compact_max_dofs: int = 6,
    out_of_band: bool = True,
    **kwargs: Any,
) -> Any:
    """The MIMO-passive version of a RadiationFit (the ``passivity="mimo"`` step).

    1. The residues of the given couplings are changed as little as possible
       (:func:`enforce_passivity`).
    2. Where that costs more than ``max_cost`` × the relerrK of a coupling of a group of
       coupled DOFs (and ``compact`` and ``hydro`` are given), the group is re-fitted with
       common poles (:func:`cummins.identify.compact.fit_compact`, at least as accurate as the
       per-coupling fits) and that model is made passive instead, each coupling weighed by
       its per-coupling relerrK (the criterion's measure). Groups of more than
       ``compact_max_dofs`` DOFs keep the residue-only result (the common-pole refit and its
       enforcement grow fast with the group: the two cylinders' 6-DOF group takes ~70 s, and
       gets every coupling within 0.84x its per-coupling relerrK, against up to 3.8x with
       residues only).
    3. Where a group still costs more than ``max_cost`` (and ``out_of_band``), its
       per-coupling fits get states for the pole pairs :data:`OUT_OF_BAND_PAIRS` just above
       the band. Barge sway–roll: roll x1.58 with its own poles, x1.11 this way.

    Each variant is enforced up to :data:`MINIMAX_ROUNDS` times with the worst-treated
    couplings' weights raised (× ratio³), so the cost is shared rather than dumped on one
    coupling, and per group the variant whose worst relerrK ratio against the original fit
    is smallest is kept. The groups are independent and run on separate cores
    (:mod:`cummins._parallel`). FPSO sway–roll–yaw: x1.45 (common poles, one round) -> x1.24.

    Every coupling returned carries ``info["mimo_passivity"]`` (relerrK before/after of the
    enforcement step it went through) and, if re-fitted, ``info["compact"]``. The result is
    certified by :func:`check_passivity`. Raises :class:`~cummins.errors.FitError` when no
    passive model is found. Other options go to :func:`enforce_passivity`.

    Notes
    -----
    Why the fallback: at low frequency the damping matrix of a body is close to singular
    (one radiated wave pattern dominates; semisub surge–pitch: λ_min(B) ~ 1e-6…1e-11 of the
    diagonal scale below 0.6 rad/s), so per-coupling fit errors of ~1e-3 make K̂ + K̂^H
    indefinite there, and with each coupling's poles fixed the residues cannot correct that
    without changing the fit near the peak (measured on the semisub: relerrK × 2.5–6). With
    common poles the same correction is nearly free.
    """
    from dataclasses import replace

    from ..models import RadiationFit

    if not isinstance(fit, RadiationFit):
        raise ModelError(f"enforce_radiation_passivity: expected a RadiationFit, got {type(fit).__name__}")
    hydro = _fitted_data(fit, hydro)
    base = {k: float(cf.metrics.get("relerrK", np.nan)) for k, cf in fit.couplings.items()}
    res_a = enforce_passivity(fit, hydro, on_failure="raise", **kwargs)
    if not res_a.changed:
        return fit

    def ratios(newfit: Any) -> dict:
        out = {}
        for k, cf in newfit.couplings.items():
            b = base[k]
            a = float(cf.metrics.get("relerrK", np.nan))
            out[k] = a / b if b > 0 else (1.0 if a == 0 else np.inf)
        return out

    ra = ratios(res_a.fit) if hydro is not None else {k: 1.0 for k in fit.couplings}
    comps = [c for c in res_a.report_before.components if len(c) > 1]
    bad = [
        c for c in comps
        if len(c) <= compact_max_dofs
        and any(ra[k] > max_cost for k in fit.couplings if k[0] in c and k[1] in c)
    ]
    if not ((compact or out_of_band) and hydro is not None and bad):
        return res_a.fit
    chosen = dict(res_a.fit.couplings)
    best = {grp: max(ra[k] for k in fit.couplings if k[0] in grp and k[1] in grp) for grp in bad}

    def minimax(grp: tuple[str, ...], couplings: dict, weights: dict, top: float,
                rounds: int) -> tuple[float, dict, dict | None]:
        """Enforce on one group's couplings up to ``rounds`` times, re-weighting the
        worst-treated (× ratio³) after each: (worst ratio, couplings) of the best round if
        below ``top`` (else ``top``, {}), and the weights for a next round (None: stop)."""
        sub = replace(fit, couplings=couplings)
        keys = list(couplings)
        wts, picked = dict(weights), {}
        for _ in range(rounds):
            try:
                res = enforce_passivity(sub, hydro, on_failure="raise", coupling_weights=wts,
                                        **kwargs)
            except FitError as exc:
                log.info("enforce_radiation_passivity: a variant of %s: %s", grp, exc)
                return top, picked, None
            fc = res.fit if res.changed else sub
            rc = ratios(fc)
            worst = max(rc[k] for k in keys)
            log.debug("enforce_radiation_passivity: %s, a variant with %d states: worst "
                      "relerrK ratio %.3f", grp, sum(fc.couplings[k].order for k in keys), worst)
            if worst < top:
                top, picked = worst, {k: fc.couplings[k] for k in keys}
            if worst <= max_cost:
                return top, picked, None
            wts = {k: wts.get(k, 1.0) * max(rc[k], 1.0) ** 3 for k in keys}
        return top, picked, wts

    def variants(grp: tuple[str, ...], keys: list, passed: Any) -> Any:
        """(couplings, starting weights) of each variant of a group, in the order tried;
        ``passed()`` says whether one tried so far met ``max_cost``."""
        # common poles with some accuracy to spare (the enforcement spends part of it), with
        # two weightings: each coupling's misfit relative to the common-pole fit's own error
        # (enforce_passivity's default) or to the per-coupling fit's, the criterion's
        # measure. Neither wins everywhere: FPSO surge-heave-pitch x1.37 the first way,
        # x0.94 the second (the first protects surge-surge's 0.15 % against its 0.96 % and
        # spends the slack on surge-heave); two cylinders (factor 0.3) x0.84 the first way.
        for factor in (0.5, 0.3) if compact else ():
            try:
                new = _compact_couplings(fit, hydro, grp, factor)
            except (FitError, ModelError) as exc:  # keep what the group has
                log.info("enforce_radiation_passivity: compact refit of %s failed: %s", grp, exc)
                break
            yield {k: new[k] for k in keys}, {}
            yield {k: new[k] for k in keys}, {
                k: max(float(new[k].metrics.get("relerrK", 0.0)), RELERR_FLOOR)
                / max(base[k], RELERR_FLOOR) for k in keys if base[k] > 0}
        # extra states: pole pairs just above the band (violations beyond the data, where
        # the fits' extrapolations disagree, then cost little inside the band) and at the
        # centre of each violation band below the top of the data (at low frequency B(ω) is
        # nearly singular and the per-coupling poles leave the residues no room there)
        if out_of_band and not passed():  # the biggest variant: not once another passed
            wtop = min(float(np.max(fit.couplings[k].omega)) for k in keys)
            at = [np.sqrt(lo * hi) if lo > 0 else hi / 2
                  for (lo, hi), d in zip(res_a.report_before.bands, res_a.report_before.band_dofs,
                                         strict=True)
                  if set(d) <= set(grp) and hi < wtop][:MAX_VIOLATION_PAIRS]
            yield {k: _with_out_of_band_states(fit.couplings[k], at=at) for k in keys}, {}

    def improve(grp: tuple[str, ...]) -> tuple[float, dict]:
        """The best variant of a group: one round of each common-pole variant (all of them:
        the first to meet ``max_cost`` is not always the best, two cylinders x1.10 against
        x0.84) and of the extra-states one if none met it, then, if still none did, the
        re-weighting rounds of each in the same order."""
        keys = [k for k in fit.couplings if k[0] in grp and k[1] in grp]
        top, picked = best[grp], {}
        again = []
        for couplings, weights in variants(grp, keys, lambda: top <= max_cost):
            t, p, nxt = minimax(grp, couplings, weights, top, 1)
            if p:
                top, picked = t, p
            if nxt is not None:
                again.append((couplings, nxt))
        if top <= max_cost:
            return top, picked
        for couplings, weights in again:
            t, p, _ = minimax(grp, couplings, weights, top, MINIMAX_ROUNDS - 1)
            if p:
                top, picked = t, p
            if top <= max_cost:
                break
        return top, picked

    # the groups are independent: each on its own core
    for grp, (top, picked) in zip(bad, run_items(improve, bad, min_items=2), strict=True):
        if top < best[grp]:
            best[grp] = top
            chosen.update(picked)
    out = replace(fit, couplings=chosen)
    rep = check_passivity(out)
    if not rep.passive:  # cannot happen: passivity is decided per decoupled group
        raise FitError(f"enforce_radiation_passivity: the combined model is not passive ({rep.bands})")
    return out


# --------------------------------------------------------------------------------------------
# fast MIMO enforcement: residue perturbation driven by the exact test (issue 16)
# --------------------------------------------------------------------------------------------

#: Rounds of linearised constraints + exact test before the fast enforcement gives up.
PERTURB_ROUNDS = 40
#: Screening rounds between two exact tests, and the most violations each adds (its worst
#: local minima): every cut enlarges the least-distance programme, so the screen only
#: spares exact tests where a few points suffice.
SCREEN_ROUNDS = 5
#: A group whose optimum so far costs a coupling more than HOPELESS × max_cost is given up
#: (re-weighting gained 8-10 % where it was needed; two cylinders' surge-heave-pitch groups
#: cost x2-3 with the per-coupling poles, where common poles cost nothing).
HOPELESS = 1.5
SCREEN_CUTS = 20
#: Weight of the model's change just outside each coupling's data band (two decades on each
#: side), relative to the change on it: the data do not measure it, but an unpenalised change
#: there is free to grow far beyond the data (the spikes the fit's guard rejects).
OUT_OF_BAND_WEIGHT = 0.1
#: Weight of each part's own change on the band (:func:`_change_cost`), relative to the
#: change of the coupling it feeds.
PART_WEIGHT = 1e-3
OUT_OF_BAND_POINTS = 12
SCREEN_POINTS = 400
#: Largest order of a diagonal coupling that takes terms on its neighbours' states
#: (:func:`_perturbation_parts`): its num/den reproduce the realisation to ≤ 3.4e-6 of the
#: peak up to it on the shared vessels (FPSO heave, order 29), to 1e-5…1 at orders 33–49.
MAX_COMPOSITE_ORDER = 30


def _perturbation_parts(fit: Any, keys: Sequence[tuple[str, str]],
                        index: Mapping[str, int]) -> list[_Group]:
    """The free residues of one coupled group, realised on the per-coupling states.

    Each coupling (i, j) is realised with its own poles in column j (driven by ξ̇_j) and, by
    reciprocity, in column i. Its output residues are free (K̂_ij, and K̂_ji when the fit is
    symmetric), and so are new output rows that reuse the same states: from its copy in
    column j into μ_j (a term of K̂_jj) and from its copy in column i into μ_i (a term of
    K̂_ii). The residue matrix of each such pole then spans the whole symmetric 2×2 block
    {i, j} instead of its off-diagonal entries only, at no cost in states: the diagonal
    couplings can follow the near-singular structure of B(ω) that per-coupling fits miss.

    A diagonal coupling takes such terms from its strongest couplings first (peak |K̂_ij|
    relative to √(peak |K̂_ii| peak |K̂_jj|)) while its order stays within
    :data:`MAX_COMPOSITE_ORDER`: its num/den, which the per-coupling tools read, lose
    accuracy beyond it.
    """
    peak = {k: float(np.abs(fit.couplings[k].frequency_response(fit.couplings[k].omega)).max())
            for k in keys}
    diag = {k[0]: k for k in keys if k[0] == k[1]}
    room = {d: MAX_COMPOSITE_ORDER - fit.couplings[k].order for d, k in diag.items()}
    cands = []
    for k in keys:
        if k[0] != k[1]:
            ref = np.sqrt(peak.get(diag.get(k[0], k), 0.0) * peak.get(diag.get(k[1], k), 0.0))
            cands.append((peak[k] / ref if ref > 0 else 0.0, k))
    feeds: dict[tuple[str, str], list[str]] = {}
    for _, k in sorted(cands, key=lambda t: -t[0]):
        cf = fit.couplings[k]
        n = cf.order
        for d in (k[1], k[0]) if fit.symmetric else (k[1],):
            own = fit.couplings[diag[d]] if d in diag else None
            if own is not None and np.array_equal(own.A, cf.A) and np.array_equal(own.B, cf.B):
                continue  # common poles (a compact fit): the diagonal has these states already
            if d in room and room[d] >= n:
                room[d] -= n
                feeds.setdefault(k, []).append(d)
    parts: list[_Group] = []
    for key in keys:
        cf = fit.couplings[key]
        i, j = index[key[0]], index[key[1]]
        terms = [(i, j)] + ([(j, i)] if fit.symmetric and i != j else [])
        b = cf.B[:, 0]
        parts.append(_Group(key, cf.A, b, cf.C[0].copy(), terms, cf.omega, np.zeros(0)))
        for d in feeds.get(key, []):
            parts.append(_Group(key, cf.A, b, np.zeros(b.size), [(index[d], index[d])],
                                cf.omega, np.zeros(0)))
    return parts


def _entry_parts(parts: Sequence[_Group], entry: tuple[int, int]) -> list[int]:
    return [k for k, g in enumerate(parts) if entry in g.terms]


def _change_cost(fit: Any, keys: Sequence[tuple[str, str]], parts: Sequence[_Group],
                 index: Mapping[str, int], data: Any,
                 factors: Mapping[tuple[str, str], float] | None = None,
                 base_rel: Mapping[tuple[str, str], float] | None = None) -> tuple[Any, ...]:
    """(blocks, measure): ||M x − t||² = Σ_ij w_ij² ||K̂_ij(x) − K_ij||² on the coupling's fitted
    frequencies (K the data, their nearest passive version where they are not passive; the
    current model without data), plus :data:`OUT_OF_BAND_WEIGHT` times the change of K̂_ij
    over two decades beyond them, as one block (cols, M_ij, t_ij) per coupling: M_ij holds the
    columns ``cols`` of M that K̂_ij depends on (the residues of its entry's parts), the only
    ones not zero in its rows.

    w_ij = 1 / (||K_ij|| max(relerrK_ij, RELERR_FLOOR)): the change of each coupling counts
    in units of its own misfit (``base_rel[ij]`` when given), the measure of the 10 %
    criterion, times ``factors[ij]``.
    ||K_ij|| is the data's norm (the model's without data). ``measure[ij]`` = (cols, G, K, ||K||)
    with relerrK_ij(x) = ||G x[cols] − K|| / ||K|| against the data as given (the change of
    the model without data).
    """
    off = _offsets(list(parts))
    x0 = np.concatenate([g.c0 for g in parts])
    blocks = []
    measure = {}
    for key in keys:
        cf = fit.couplings[key]
        entry = (index[key[0]], index[key[1]])
        mine = _entry_parts(parts, entry)
        cols = np.concatenate([np.arange(off[k], off[k] + parts[k].n) for k in mine])
        w = cf.omega
        kh = cf.frequency_response(w)
        target = raw = kh
        if data is not None:
            wd, Kd, Kt = data
            sel = _match_omega(wd, w, key)
            raw = Kd[sel, entry[0], entry[1]]
            target = Kt[sel, entry[0], entry[1]]
        nK = float(np.linalg.norm(raw))
        rel = float(cf.metrics.get("relerrK", np.nan)) if base_rel is None else base_rel[key]
        rel = rel if np.isfinite(rel) else 1.0
        wt = 1.0 / ((nK or 1.0) * max(rel, RELERR_FLOOR))
        if factors is not None:
            wt *= float(factors.get(key, 1.0))
        lo, hi = float(w.min()), float(w.max())
        wo = np.concatenate([np.geomspace(lo / 100.0, lo, OUT_OF_BAND_POINTS, endpoint=False),
                             np.geomspace(hi * 100.0, hi, OUT_OF_BAND_POINTS, endpoint=False)])
        wo_wt = OUT_OF_BAND_WEIGHT * np.sqrt(w.size / wo.size)
        rows, tgt = [], []
        for pts, scale, t in ((w, wt, target), (wo, wt * wo_wt, cf.frequency_response(wo))):
            G = np.hstack(_bases([parts[k] for k in mine], pts))
            rows += [scale * G.real, scale * G.imag]
            tgt += [scale * t.real, scale * t.imag]
            if pts is w:
                measure[key] = (cols, G, raw, nK or 1.0)
                # each part's own change, lightly: the poles of a coupling and of its
                # neighbours can represent nearly the same functions, and without this the
                # optimum may be two large changes that cancel on the band
                at = 0
                for k in mine:
                    Gk = np.zeros_like(G)
                    Gk[:, at: at + parts[k].n] = G[:, at: at + parts[k].n]
                    at += parts[k].n
                    tk = Gk @ x0[cols]
                    rows += [PART_WEIGHT * scale * Gk.real, PART_WEIGHT * scale * Gk.imag]
                    tgt += [PART_WEIGHT * scale * tk.real, PART_WEIGHT * scale * tk.imag]
        blocks.append((cols, np.vstack(rows), np.concatenate(tgt)))
    return blocks, measure


def _equalities(fit: Any, keys: Sequence[tuple[str, str]], parts: Sequence[_Group],
                index: Mapping[str, int]) -> np.ndarray:
    """Rows E with E x = 0 for the residues x: K̂_ij(0) = 0 for every entry (Table 2
    property 1), and, for couplings fitted separately on both sides of the diagonal, equal
    first-order terms of K̂_ij and K̂_ji at both ends of the axis (C A⁻²B and C B), without
    which Φ has a ± pair of eigenvalues there."""
    off = _offsets(list(parts))
    nvar = sum(g.n for g in parts)
    entries = sorted({t for g in parts for t in g.terms})
    out = []

    def row_of(entry: tuple[int, int], vec: Any) -> np.ndarray:
        r = np.zeros(nvar)
        for k in _entry_parts(parts, entry):
            r[off[k]: off[k] + parts[k].n] = vec(parts[k])
        return r

    for e in entries:
        out.append(row_of(e, lambda g: np.linalg.solve(g.A, g.B)))
    if not fit.symmetric:
        for i, j in entries:
            if i < j and (j, i) in entries:
                for vec in (lambda g: np.linalg.solve(g.A, np.linalg.solve(g.A, g.B)),
                            lambda g: g.B):
                    out.append(row_of((i, j), vec) - row_of((j, i), vec))
    E = np.array(out)
    return E / np.linalg.norm(E, axis=1, keepdims=True)


class _MinChange:
    """min ||M x − t|| subject to E_eq x = 0 and rows · x ≥ rhs, x = x0 + Δ (least-distance
    programming after null-space elimination and a QR of the reduced cost).

    The cost comes in column blocks (:func:`_change_cost`): each is reduced by its own QR, and
    the stacked triangular factors by one more, which gives the triangular factor of the
    whole cost without a QR of all its rows. The constraints only grow between calls (the
    cuts of :func:`_perturb_group` accumulate), so their reduced rows are kept, and each
    least-distance programme is solved on a working set — the constraints active at the last
    optimum and the new ones — then checked on all the others, which join it when violated
    until none is: the optimum of a relaxation that satisfies every constraint is the
    optimum (the programme is strictly convex), found with a programme the size of the
    active set instead of every cut so far."""

    def __init__(self, blocks: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]],
                 nvar: int, Eeq: np.ndarray, x0: np.ndarray) -> None:
        self.x0 = x0
        d2 = np.zeros(nvar)
        for cols, Mb, _ in blocks:
            np.add.at(d2, cols, np.sum(Mb**2, axis=0))
        d = np.sqrt(d2)
        d[d == 0] = 1.0
        self.d = 1.0 / d  # Δ = d ⊙ δ: unit columns
        Rs, qs = [], []
        for cols, Mb, tb in blocks:
            Qb, Rb = np.linalg.qr(Mb * self.d[cols][None, :])
            full = np.zeros((Rb.shape[0], nvar))
            full[:, cols] = Rb
            Rs.append(full)
            qs.append(Qb.T @ (tb - Mb @ x0[cols]))
        # a ridge far below the cost's own scale: residues no frequency sees stay put
        Rs.append(1e-6 * np.eye(nvar))
        qs.append(np.zeros(nvar))
        Q, R = np.linalg.qr(np.vstack(Rs))
        qtr = Q.T @ np.concatenate(qs)
        Es = Eeq * self.d[None, :]
        self.dp = np.linalg.lstsq(Es, -Eeq @ x0, rcond=None)[0]
        self.N = scipy.linalg.null_space(Es)
        Q2, self.R2 = np.linalg.qr(R @ self.N)
        self.h = Q2.T @ (R @ self.dp - qtr)
        self._E = np.zeros((0, self.N.shape[1]))
        self._f = np.zeros(0)
        self._active = np.zeros(0, dtype=int)

    def _reduce(self, rows: Sequence[np.ndarray], rhs: Sequence[float]) -> None:
        """Reduced rows E, f of the constraints not yet seen (rows only grow between calls)."""
        k = self._E.shape[0]
        if len(rows) == k:
            return
        Rn = np.array(rows[k:])
        G = Rn * self.d[None, :]
        f = np.asarray(rhs[k:], dtype=float) - Rn @ self.x0 - G @ self.dp
        E = scipy.linalg.solve_triangular(self.R2, (G @ self.N).T, trans="T").T
        self._E = np.vstack([self._E, E])
        self._f = np.concatenate([self._f, f + E @ self.h])

    def solve(self, rows: Sequence[np.ndarray], rhs: Sequence[float]) -> np.ndarray | None:
        if not rows:
            return self.x0 + self.d * (self.dp + self.N @ scipy.linalg.solve_triangular(
                self.R2, -self.h))
        if len(rows) < self._E.shape[0]:
            raise ValueError("_MinChange.solve: the constraints may only grow between calls")
        new = np.arange(self._E.shape[0], len(rows))
        self._reduce(rows, rhs)
        E, f = self._E, self._f
        norm = np.linalg.norm(E, axis=1)
        work = np.union1d(self._active, new)
        while True:
            z = least_distance(E[work], f[work])
            if z is None:
                return None
            # slack relative to each row's size at z: NNLS's roundoff is far below 1e-9
            slack = E @ z - f
            tol = 1e-9 * (norm * float(np.linalg.norm(z)) + np.abs(f))
            out = np.setdiff1d(np.flatnonzero(slack < -tol), work)
            if not out.size:
                break
            work = np.union1d(work, out)
        self._active = work[slack[work] <= 1e-6 * (norm[work] * float(np.linalg.norm(z))
                                                   + np.abs(f[work]))]
        y = scipy.linalg.solve_triangular(self.R2, z - self.h)
        return self.x0 + self.d * (self.dp + self.N @ y)


def _bases(parts: Sequence[_Group], w: np.ndarray) -> list[np.ndarray]:
    """Each part's basis at w, computed once per distinct (A, B) (the couplings of a
    common-pole group share theirs)."""
    memo: dict[tuple[bytes, bytes], np.ndarray] = {}
    out = []
    for g in parts:
        key = (g.A.tobytes(), g.B.tobytes())
        if key not in memo:
            memo[key] = g.basis(w)
        out.append(memo[key])
    return out


def _cut_rows(parts: Sequence[_Group], x: np.ndarray, nd: int, w: np.ndarray,
              scale: np.ndarray, act: np.ndarray, ref: np.ndarray) -> tuple[list, list]:
    """Linearised constraints at the frequencies w: for each eigenvalue λ < ref of the
    DOF-scaled Φ(jω) with eigenvector v, vᴴ Φ(jω; x) v ≥ ref — linear in x and exact for
    that v (∂λ/∂x = vᴴ (∂Φ/∂x) v, first-order eigenvalue perturbation; the eigenvalue itself
    can only be larger than vᴴ Φ v after the change, so the cut never loses a violation)."""
    off = _offsets(list(parts))
    bases = _bases(parts, w)
    K = np.zeros((w.size, nd, nd), dtype=complex)
    for g, b, c in zip(parts, bases, _split_x(list(parts), x), strict=True):
        val = b @ c
        for i, j in g.terms:
            K[:, i, j] += val
    Ks = (scale[None, :, None] * K * scale[None, None, :])[:, act][:, :, act]
    lam, V = np.linalg.eigh(Ks + np.conj(np.swapaxes(Ks, 1, 2)))
    rows, rhs = [], []
    nvar = x.size
    for p in range(w.size):
        for k in np.flatnonzero(lam[p] < ref[p])[:3]:
            u = np.zeros(nd, dtype=complex)
            u[act] = scale[act] * V[p][:, k]
            row = np.zeros(nvar)
            for g, o, b in zip(parts, off, bases, strict=True):
                coef = sum(np.conj(u[i]) * u[j] for i, j in g.terms)
                row[o: o + g.n] += 2.0 * np.real(coef * b[p])
            rows.append(row)
            rhs.append(float(ref[p]))
    return rows, rhs


def _asymptotic_rows(parts: Sequence[_Group], x: np.ndarray, nd: int, scale: np.ndarray,
                     act: np.ndarray, refs: tuple[float, float]) -> tuple[list, list]:
    """The same cuts on the exact end terms: Φ ≈ ω² L (ω → 0), Φ ≈ H/ω² (ω → ∞)
    (:func:`_asymptotic_matrices`); L = Σ (C A⁻³B + transpose), H = −Σ (C A B + transpose)."""
    off = _offsets(list(parts))
    rows, rhs = [], []
    for which, ref in zip(("low", "high"), refs, strict=True):
        vecs = [np.linalg.solve(g.A, np.linalg.solve(g.A, np.linalg.solve(g.A, g.B)))
                if which == "low" else -(g.A @ g.B) for g in parts]
        L = np.zeros((nd, nd))
        for g, v, c in zip(parts, vecs, _split_x(list(parts), x), strict=True):
            for i, j in g.terms:
                L[i, j] += v @ c
                L[j, i] += v @ c
        lam, V = np.linalg.eigh((scale[:, None] * L * scale[None, :])[np.ix_(act, act)])
        # when one eigenvalue is below its margin, a cut on every eigenvector: a cut on the
        # low ones alone lets the next optimum push another direction negative (two
        # cylinders' λ_min(H): -8e-4, -3e-4, -1e-4, ... over five exact tests)
        for k in (range(lam.size) if np.any(lam < ref) else ()):
            u = np.zeros(nd)
            u[act] = scale[act] * V[:, k]
            row = np.zeros(x.size)
            for g, o, v in zip(parts, off, vecs, strict=True):
                row[o: o + g.n] += 2.0 * sum(u[i] * u[j] for i, j in g.terms) * v
            rows.append(row)
            rhs.append(ref)
    return rows, rhs


def _band_points(bands: Sequence[_Band], wlo: float, whi: float) -> np.ndarray:
    """Where to linearise: the worst frequency of each band the exact test found, and five
    points spread over it (log), so one round covers the band and not only its bottom."""
    pts = []
    for b in bands:
        lo = b.lo if b.lo > 0 else min(b.hi, wlo) * 1e-3
        hi = b.hi if np.isfinite(b.hi) else max(b.lo, whi) * 1e3
        pts.append(np.geomspace(lo, hi, 7)[1:-1])
        if np.isfinite(b.omega) and b.omega > 0:
            pts.append(np.array([b.omega]))
    return np.concatenate(pts) if pts else np.zeros(0)


class _Screen:
    """λ_min of the DOF-scaled Φ(jω) on fixed frequencies, for residues x: a log grid over
    the data and the poles and two decades beyond, and every pole's resonance ±1 half-width
    (the bases are computed once; a round costs a product and a batched eigvalsh)."""

    def __init__(self, parts: Sequence[_Group], nd: int, scale: np.ndarray, act: np.ndarray,
                 wlo: float, whi: float, margin: float) -> None:
        p = np.concatenate([np.linalg.eigvals(g.A) for g in parts])
        mag = np.abs(p)
        p = p[p.imag > 0]
        w = np.concatenate([np.geomspace(min(wlo, mag.min()) / 100, max(whi, mag.max()) * 100,
                                         SCREEN_POINTS),
                            p.imag, p.imag - np.abs(p.real), p.imag + np.abs(p.real)])
        self.w = np.unique(w[w > 0])
        self.parts, self.nd, self.scale, self.act = parts, nd, scale, act
        self.bases = _bases(parts, self.w)
        self.ref = 0.5 * margin * np.minimum(1.0, np.minimum((self.w / wlo) ** 2,
                                                              (whi / self.w) ** 2))

    def violations(self, x: np.ndarray) -> np.ndarray:
        """Frequencies of the local minima of λ_min that lie below half the margin."""
        K = np.zeros((self.w.size, self.nd, self.nd), dtype=complex)
        for g, b, c in zip(self.parts, self.bases, _split_x(list(self.parts), x), strict=True):
            val = b @ c
            for i, j in g.terms:
                K[:, i, j] += val
        sc, act = self.scale, self.act
        Ks = (sc[None, :, None] * K * sc[None, None, :])[:, act][:, :, act]
        lam = np.linalg.eigvalsh(Ks + np.conj(np.swapaxes(Ks, 1, 2)))[:, 0]
        bad = lam < self.ref
        if not bad.any():
            return np.zeros(0)
        left = np.concatenate([[np.inf], lam[:-1]])
        right = np.concatenate([lam[1:], [np.inf]])
        k = np.flatnonzero(bad & (lam <= left) & (lam <= right))
        return self.w[k[np.argsort(lam[k])][:SCREEN_CUTS]]


def _perturb_group(fit: Any, keys: list[tuple[str, str]], index: Mapping[str, int],
                   data: Any, *, margin: float, rtol: float, max_iter: int,
                   max_cost: float, base_rel: Mapping[tuple[str, str], float] | None = None,
                   bands0: list[_Band] | None = None, quick: bool = False,
                   ) -> tuple[list[_Group], np.ndarray | None, int]:
    """Residue perturbation of one coupled group until the exact test finds no band.

    Once it finds none, and while some coupling's relerrK grew by more than ``max_cost``, the
    worst-treated couplings are weighed more (× ratio³, :data:`MINIMAX_ROUNDS` times at most)
    and the programme is solved again with every constraint found so far (each stays valid),
    so that the cost is shared rather than dumped on one coupling, until a round gains less
    than 0.5 %; the passive candidate whose worst ratio is smallest is kept. Returns the
    parts, their residues (None if no passive model was found) and the rounds."""
    nd = len(fit.dofs)
    dofs_of = sorted({d for k in keys for d in k}, key=index.__getitem__)
    parts = _perturbation_parts(fit, keys, index)
    x0 = np.concatenate([g.c0 for g in parts])
    eq = _equalities(fit, keys, parts, index)
    blocks, measure = _change_cost(fit, keys, parts, index, data, base_rel=base_rel)
    solver = _MinChange(blocks, x0.size, eq, x0)

    def relerr(x: np.ndarray) -> dict:
        return {k: float(np.linalg.norm(G @ x[cols] - K)) / nK
                for k, (cols, G, K, nK) in measure.items()}

    rel0 = relerr(x0) if base_rel is None else dict(base_rel)
    judged = data is not None or base_rel is not None

    def hopeless_at(x: np.ndarray) -> bool:
        return judged and max(r / rel0[k] if rel0[k] > 0 else 1.0
                              for k, r in relerr(x).items()) > HOPELESS * max_cost
    act = np.array(sorted({k for g in parts for t in g.terms for k in t}), dtype=int)
    A0, B0, C0 = _assemble(parts, x0, nd)
    scale = _dof_scale(A0, B0, C0)
    wlo = min(float(fit.couplings[k].omega.min()) for k in keys)
    whi = max(float(fit.couplings[k].omega.max()) for k in keys)
    # the end terms kept as positive as the margin's shape asks at the band's edges
    # (Φ ≈ ω² L below ω_lo, H/ω² above ω_hi), well above the exact test's roundoff floor
    refs = (margin / wlo**2, margin * whi**2)
    Bs = B0 * scale[None, :]
    Cs = scale[:, None] * C0
    # the bands of the input, from the caller's exact test when it has them
    bands = _find_bands(A0, Bs[:, act], Cs[act], rtol=rtol)[0] if bands0 is None else bands0
    rows: list[np.ndarray] = []
    rhs: list[float] = []
    x = x0
    screen = _Screen(parts, nd, scale, act, wlo, whi, margin)
    factors = dict.fromkeys(keys, 1.0)
    best: tuple[float, np.ndarray] | None = None
    reweighted = 0
    for it in range(1, max_iter + 1):
        w = _band_points(bands, wlo, whi)
        shape = np.minimum(1.0, np.minimum((w / wlo) ** 2, (whi / w) ** 2))
        r1, f1 = _cut_rows(parts, x, nd, w, scale, act, margin * shape)
        r2, f2 = _asymptotic_rows(parts, x, nd, scale, act, refs)
        rows += r1 + r2
        rhs += f1 + f2
        if bands and not (r1 or r2):
            # the bands lie where Φ's smallest eigenvalue is above the margin at every point
            # tried (a narrow band between them): the worst point with no margin at all
            r1, f1 = _cut_rows(parts, x, nd, np.array([b.omega for b in bands]), scale, act,
                               np.full(len(bands), np.inf))
            rows += r1
            rhs += [margin] * len(r1)
        xn = solver.solve(rows, rhs)
        # between exact tests, a screen on fixed frequencies (a matrix product and a batched
        # eigvalsh per solve) adds the cuts it finds; the exact test runs once it finds none
        for _ in range(SCREEN_ROUNDS):
            if xn is None or (quick and best is None and hopeless_at(xn)):
                break
            wbad = screen.violations(xn)
            if not wbad.size:
                break
            shape = np.minimum(1.0, np.minimum((wbad / wlo) ** 2, (whi / wbad) ** 2))
            r1, f1 = _cut_rows(parts, xn, nd, wbad, scale, act, margin * shape)
            rows += r1
            rhs += f1
            xn = solver.solve(rows, rhs)
        if xn is None:
            break
        if quick and best is None and hopeless_at(xn):
            # a relaxed optimum: every later one costs at least as much, passive or not
            log.debug("perturb_residues: group %s, round %d, relaxed optimum costs over "
                      "x%.3f before any exact test of it: giving up", dofs_of, it,
                      HOPELESS * max_cost)
            break
        x = xn
        A1, B1, C1 = _assemble(parts, x, nd)
        # the bands where the next cuts go: a grid minimum serves as well as a bounded search
        bands = _find_bands(A1, (B1 * scale[None, :])[:, act], (scale[:, None] * C1)[act],
                            rtol=rtol, refine=False)[0]
        ends = _asymptotic_rows(parts, x, nd, scale, act, (refs[0] / 2, refs[1] / 2))[0]
        log.debug("perturb_residues: group %s, round %d, %d cuts, %d bands, %d end terms "
                  "below half their margin", dofs_of, it, len(rows), len(bands), len(ends))
        # without data (nor a reference) there is no relerrK to protect: the smallest change
        # is all the programme asks for, and the first passive candidate is the answer
        ratio = ({k: r / rel0[k] if rel0[k] > 0 else 1.0 for k, r in relerr(x).items()}
                 if judged else dict.fromkeys(keys, 1.0))
        worst = max(ratio.values())
        if bands or ends:
            # the optimum under the constraints found so far: later rounds only add some (its
            # cost only grows), so one far above max_cost already is not expected to end
            # under it
            if worst > HOPELESS * max_cost:
                log.debug("perturb_residues: group %s, round %d, relaxed optimum costs x%.3f: "
                          "giving up", dofs_of, it, worst)
                break
            continue
        log.debug("perturb_residues: group %s passive, worst relerrK ratio %.3f", dofs_of,
                  worst)
        stalled = best is not None and worst > 0.995 * best[0]
        # re-weighting has gained 8-10 % on the shared vessels (semisub, FPSO x1.18 -> 1.09,
        # 1.08): far above max_cost it cannot get there, and the caller has better options
        hopeless = best is None and worst > HOPELESS * max_cost
        if best is None or worst < best[0]:
            best = (worst, x)
        if worst <= max_cost or reweighted >= MINIMAX_ROUNDS or stalled or hopeless:
            break
        reweighted += 1
        factors = {k: factors[k] * max(ratio[k], 1.0) ** 3 for k in keys}
        blocks, _ = _change_cost(fit, keys, parts, index, data, factors, base_rel)
        solver = _MinChange(blocks, x0.size, eq, x0)
    return parts, (None if best is None else best[1]), it


def _composed_couplings(fit: Any, parts: Sequence[_Group], x: np.ndarray,
                        index: Mapping[str, int], data: Any) -> dict:
    """New CouplingFits from perturbed residues: off-diagonal couplings keep their states
    with new residues; a diagonal coupling K̂_dd becomes its own realisation followed by the
    states of every coupling of column d that now feeds μ_d, recorded in
    ``info["mimo_shared_states"]`` as ``[start, stop, influenced, radiating]`` so that
    :func:`cummins.realize.radiation_model` realises them once."""
    from dataclasses import replace

    from .metrics import fit_metrics

    dofs = fit.dofs
    cs = _split_x(list(parts), x)
    own: dict[tuple[str, str], np.ndarray] = {}
    extra: dict[int, list[tuple[_Group, np.ndarray]]] = {}
    for g, c in zip(parts, cs, strict=True):
        if (index[g.key[0]], index[g.key[1]]) in g.terms:
            own[g.key] = c
        elif np.any(c != 0):
            extra.setdefault(g.terms[0][0], []).append((g, c))
    out = {}
    for key, c in own.items():
        cf = fit.couplings[key]
        A, b, cc, den = cf.A, cf.B[:, 0], c, np.asarray(cf.den, dtype=float)
        info = dict(cf.info)
        shared = []
        if cf.is_diagonal and index[key[0]] in extra:
            d = index[key[0]]
            blocks, bs, ccs, n = [A], [b], [c], A.shape[0]
            for g, cx in extra[d]:
                other = g.key[1] if g.key[0] == dofs[d] else g.key[0]
                shared.append([n, n + g.n, other, dofs[d]])
                blocks.append(g.A)
                bs.append(g.B)
                ccs.append(cx)
                den = np.polymul(den, fit.couplings[g.key].den)
                n += g.n
            A, b, cc = scipy.linalg.block_diag(*blocks), np.concatenate(bs), np.concatenate(ccs)
        if shared:
            info["mimo_shared_states"] = shared
        else:
            info.pop("mimo_shared_states", None)
        num = _num_of(A, b, cc, den)
        num[-1] = 0.0
        Cn = cc[None, :]
        kh = _response(A, b[:, None], Cn, cf.omega)[:, 0, 0]
        metrics = dict(cf.metrics)
        if data is not None:
            wd, Kd, Ad, Bd, _ = data
            sel = _match_omega(wd, cf.omega, key)
            i, j = index[key[0]], index[key[1]]
            metrics = fit_metrics(cf.omega, Ad[sel, i, j], Bd[sel, i, j], cf.added_mass_inf, kh,
                                  K=Kd[sel, i, j])
        passive = siso_passivity_ss(A, b[:, None], Cn).passive if cf.is_diagonal else None
        r0 = float(cf.metrics.get("relerrK", np.nan))
        r1 = float(metrics.get("relerrK", np.nan))
        nk = float(np.linalg.norm(cf.frequency_response(cf.omega))) or 1.0
        info["mimo_passivity"] = {
            "method": "residue perturbation",
            "relerrK_before": r0, "relerrK_after": r1,
            "ratio": r1 / r0 if r0 > 0 else 1.0,
            "relative_change": float(np.linalg.norm(kh - cf.frequency_response(cf.omega))) / nk,
            "extra_poles": int(A.shape[0] - cf.order),
        }
        out[key] = replace(cf, order=int(A.shape[0]), num=num, den=den, A=A, B=b[:, None], C=Cn,
                           metrics=metrics, passive=passive, info=info)
    return out


#: A frequency where the smallest eigenvalue of the DOF-scaled K̂ + K̂ᴴ (each DOF's peak
#: |K̂_ii| scaled to 1) is below −SCREEN_DEPTH proves a violation band: the exact test calls
#: a band one deeper than RTOL × the peak, 100 times less, and the modal responses are
#: accurate to ~1e-13 of the peak.
SCREEN_DEPTH = 1e-8


def _group_bands(A: np.ndarray, B: np.ndarray, C: np.ndarray, *, rtol: float = RTOL,
                 ) -> list[_Band]:
    """The violation bands of one decoupled, DOF-scaled group, or [] when it is passive.

    A scan of a log grid over the poles (two decades beyond) and every pole's resonance comes
    first: a point below −:data:`SCREEN_DEPTH` proves the group is not passive, and the runs
    of such points, widened to the grid points around them, serve as its bands (where the
    perturbation linearises; it certifies its result with the exact test). Only a group the
    scan finds nothing wrong with needs the exact test (:func:`_find_bands`) for its
    verdict."""
    sys_ = _System(A, B, C)
    w = np.unique(np.concatenate([
        np.geomspace(sys_.wmin / 100.0, sys_.wmax * 100.0, SCREEN_POINTS), sys_.resonances()]))
    lam = sys_.min_eig(w)
    neg = lam < -SCREEN_DEPTH
    if not neg.any():
        return _find_bands(A, B, C, rtol=rtol)[0]
    bands = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], neg.astype(int), [0]])))
    for k0, k1 in zip(edges[::2], edges[1::2], strict=True):
        i = k0 + int(np.argmin(lam[k0:k1]))
        lo = float(w[k0 - 1]) if k0 > 0 else 0.0
        hi = float(w[k1]) if k1 < w.size else np.inf
        bands.append(_Band(lo, hi, float(lam[i]), float(w[i])))
    return bands


def violated_groups(fit: Any, *, rtol: float = RTOL) -> list[tuple[tuple[str, ...], list]]:
    """(DOF names, bands) of every decoupled group of the assembled model that is not
    passive (:func:`_group_bands`; the groups of :func:`check_passivity`)."""
    m = as_radiation_model(fit)
    A, B, C = _as_ss(m.A, m.B, m.C)
    out = []
    for di, si in _components(A, B, C):
        Ac, Bc, Cc = A[np.ix_(si, si)], B[np.ix_(si, di)], C[np.ix_(di, si)]
        sc = _dof_scale(Ac, Bc, Cc)
        bands = _group_bands(Ac, Bc * sc[None, :], sc[:, None] * Cc, rtol=rtol)
        if bands:
            out.append((tuple(m.dofs[k] for k in di), bands))
    return out


def perturbation_data(fit: Any, hydro: Any, *, stacklevel: int = 2) -> tuple[Any, ...]:
    """(data, data_passive, data_min) for :func:`perturb_groups`: data = (ω, K, A, B, K_p) of
    the fitted dataset, K_p with B(ω) replaced by its nearest PSD matrix; (None, None, None)
    without data. Data that are not passive are said (HydroDataWarning: a fact of the data,
    which the MIMO step of every default fit meets)."""
    hydro = _fitted_data(fit, hydro)
    if hydro is None:
        return None, None, None
    ainf = np.asarray(fit.added_mass_inf, dtype=float)
    wd, Kd, Ad, Bd = _data_kernel(hydro, tuple(fit.dofs), ainf)
    Bp, data_min, negw = _psd_projection(Bd)
    Kt = Bp + 1j * wd[:, None, None] * (Ad - ainf[None])
    data_passive = bool(data_min >= -1e-6)
    if not data_passive and data_min < -1e-3:
        where = wd[negw]
        warnings.warn(
            f"the data are not passive: B(ω) has a negative eigenvalue ({data_min:.2e} of "
            f"the DOF-scaled damping) at {where.size} frequencies in [{where.min():.3g}, "
            f"{where.max():.3g}] rad/s; the model is made passive, closest to its fit",
            HydroDataWarning, stacklevel=stacklevel + 1)
    return (wd, Kd, Ad, Bd, Kt), data_passive, data_min


def perturb_groups(fit: Any, data: Any, groups: Sequence[tuple[tuple[str, ...], Any]], *,
                    margin: float = 1e-6, rtol: float = RTOL, max_iter: int = PERTURB_ROUNDS,
                    max_cost: float = 1.08, reference: Any = None, quick: bool = False,
                    ) -> tuple[dict, list[tuple[str, ...]], int]:
    """Residue perturbation (:func:`_perturb_group`) of each (DOF group, its bands or None):
    the new couplings of the groups made passive (certified by the exact test of their
    residues), the groups for which none was found, and the most rounds taken."""
    index = {d: k for k, d in enumerate(fit.dofs)}
    kern = None if data is None else (data[0], data[1], data[4])
    new: dict = {}
    failed = []
    rounds = 0
    for comp, bands0 in groups:
        keys = [k for k in fit.couplings if k[0] in comp and k[1] in comp]
        base_rel = None if reference is None else {
            k: float(reference.couplings[k].metrics.get("relerrK", np.nan)) for k in keys}
        parts, x, it = _perturb_group(fit, keys, index, kern, margin=margin, rtol=rtol,
                                      max_iter=max_iter, max_cost=max_cost, base_rel=base_rel,
                                      bands0=bands0, quick=quick)
        rounds = max(rounds, it)
        if x is None:
            failed.append(tuple(comp))
        else:
            new.update(_composed_couplings(fit, parts, x, index, data))
    return new, failed, rounds


@single_blas_thread
def perturb_residues(
    fit: Any,
    hydro: Any = None,
    *,
    margin: float = 1e-6,
    rtol: float = RTOL,
    max_iter: int = PERTURB_ROUNDS,
    max_cost: float = 1.08,
    on_failure: str = "raise",
    reference: Any = None,
) -> PassivityEnforcement:
    """The MIMO-passive version of a RadiationFit by residue perturbation (the fast method).

    Per coupled group of DOFs the poles stay where the per-coupling fits put them, and so do
    the states: only output residues move (:func:`_perturbation_parts`: the residue matrix of
    each off-diagonal coupling's poles may fill the symmetric 2×2 block of its two DOFs). Each
    round the exact test (the pencil of :func:`check_passivity`) locates the violation bands
    and their worst frequencies; there the smallest eigenvalues of Φ(jω) = K̂ + K̂^H are
    linearised in the residues, λ + vᴴ ΔΦ v ≥ margin, and with the end terms at ω → 0 and
    ω → ∞ (:func:`_asymptotic_matrices`) and K̂(0) = 0 kept exactly, the change of K̂ on each
    coupling's data band (weighted by its relerrK) is minimised; rounds repeat until the exact
    test finds no band.

    Parameters
    ----------
    fit
        A :class:`~cummins.models.RadiationFit`.
    hydro
        The dataset fitted (optional): relerrK is then re-measured, the change is weighted by
        the data's norms, and data that are not passive (B(ω) with a negative eigenvalue) are
        reported.
    margin
        Smallest eigenvalue kept at the linearisation points, relative to the DOF-scaled model.
    rtol
        Tolerance of the exact test.
    max_iter
        Rounds per group before giving up.
    max_cost
        Relative growth of a coupling's relerrK above which the cost is re-shared among the
        group's couplings (:func:`_perturb_group`).
    on_failure
        ``"raise"`` (FitError) or ``"warn"`` (PassivityWarning; a group for which no passive
        model was found comes back unchanged, and the result's ``passive`` is False).
    reference
        A RadiationFit with the same couplings whose relerrK is the yardstick of the changes
        and of ``max_cost`` (default ``fit`` itself): the per-coupling fit when ``fit`` is a
        common-pole refit of it.

    Returns
    -------
    PassivityEnforcement
        ``fit`` holds the new couplings; a diagonal coupling that gained terms carries them in
        its realisation and lists the states it shares in ``info["mimo_shared_states"]``.

    Notes
    -----
    The linearisation is the first-order eigenvalue perturbation of the Hamiltonian-driven
    methods (Grivet-Talocia 2004; Gustavsen's fast residue perturbation): ∂λ/∂x = vᴴ(∂Φ/∂x)v.
    As Φ is linear in the residues, each such constraint is also a valid cut for every later
    round (vᴴΦv ≥ 0 is necessary for Φ ⪰ 0), so the constraints accumulate and the rounds
    cannot cycle. The bands, their worst frequencies and the final verdict come from the
    exact test on 0 < ω < ∞, not from a grid: a band found between the points of one round
    brings its own points to the next. Between two exact tests a screen on fixed frequencies
    (:class:`_Screen`) adds cuts where it sees violations, which only spares exact tests.
    Groups the per-coupling poles cannot serve within ``max_cost`` (two cylinders'
    surge-heave-pitch: relerrK x2-3) are given up early (:data:`HOPELESS`); the ``"mimo"``
    step of :func:`cummins.identify.fit_radiation` then re-fits them with common poles.
    """
    from dataclasses import replace

    from ..models import RadiationFit

    if not isinstance(fit, RadiationFit):
        raise ModelError(f"perturb_residues: expected a RadiationFit, got {type(fit).__name__}")
    if on_failure not in ("warn", "raise"):
        raise ModelError(f"on_failure must be 'warn' or 'raise', got {on_failure!r}")
    before = check_passivity(fit, rtol=rtol)
    data, data_passive, data_min = perturbation_data(fit, hydro, stacklevel=3)
    unchanged = {f"{k[0]},{k[1]}": {"relerrK_before": float(cf.metrics.get("relerrK", np.nan)),
                                   "relerrK_after": float(cf.metrics.get("relerrK", np.nan)),
                                   "ratio": 1.0} for k, cf in fit.couplings.items()}
    if before.passive:
        return PassivityEnforcement(_with_passive(as_radiation_model(fit), before), fit, before, before,
                                    unchanged, data_passive, data_min, 0, False)
    bad = {tuple(b) for b in before.band_dofs}
    groups = [(tuple(comp), [_Band(lo, hi, d, w) for (lo, hi), d, w, g in
                             zip(before.bands, before.depths, before.band_omegas,
                                 before.band_dofs, strict=True) if tuple(g) == tuple(comp)])
              for comp in before.components if tuple(comp) in bad]
    new, failed, rounds = perturb_groups(fit, data, groups, margin=margin, rtol=rtol,
                                          max_iter=max_iter, max_cost=max_cost,
                                          reference=reference)
    for comp in failed:
        msg = (f"perturb_residues: no passive model found for {comp} with the "
               f"per-coupling poles within {max_iter} rounds and {HOPELESS} x max_cost")
        if on_failure == "raise":
            raise FitError(msg)
        warnings.warn(msg + "; that group is returned unchanged", PassivityWarning,
                      stacklevel=2)
    new = {**fit.couplings, **new}
    out = replace(fit, couplings=new)
    model = as_radiation_model(out)
    after = check_passivity(model, rtol=rtol)
    failed = set(failed)
    if any(tuple(d) not in failed for d in after.band_dofs):
        raise FitError("perturb_residues: the certified residues lost passivity when the "
                       f"couplings were re-assembled (bands {after.bands})")
    cost = dict(unchanged)
    for k, cf in new.items():
        if "mimo_passivity" in cf.info and cf is not fit.couplings[k]:
            cost[f"{k[0]},{k[1]}"] = {q: cf.info["mimo_passivity"][q]
                                      for q in ("relerrK_before", "relerrK_after", "ratio")}
    model = _with_passive(model, after, extra={"mimo_enforcement": {
        "method": "residue perturbation", "bands_before": before.to_dict()["bands"],
        "cost": cost}})
    return PassivityEnforcement(model, out, before, after, cost, data_passive, data_min, rounds,
                                len(failed) < len(bad))
