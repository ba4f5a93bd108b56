"""Fast MIMO passivity enforcement: residue perturbation driven by the exact test (issue 16).

Per coupled group of DOFs the poles and states of the per-coupling fits stay; only output
residues move, by the first-order perturbation of the smallest eigenvalues of
K̂(jω) + K̂(jω)^H at the violation bands that the exact test
(:func:`cummins.validate.passivity.check_passivity`) finds, until it finds none.

Public functions
----------------
perturb_residues(fit, ...)
    The MIMO-passive version of a RadiationFit by residue perturbation.
perturbation_data(fit, hydro), perturb_groups(fit, data, groups)
    Its two steps, for callers that choose the groups (``passivity="mimo"``).
"""

from __future__ import annotations

import functools
import logging
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import scipy.linalg

from .._threads import single_blas_thread
from ..errors import FitError, HydroDataWarning, ModelError, PassivityWarning
from ..realize import as_radiation_model
from ..validate.passivity import (
    RTOL,
    SCREEN_POINTS,
    Band,
    check_passivity,
    dof_scale,
    find_bands,
    scan_bands,
    siso_passivity_ss,
    ss_response,
)
from .enforce_siso import least_distance
from .mimo_residues import (
    MINIMAX_ROUNDS,
    RELERR_FLOOR,
    PassivityEnforcement,
    ResidueGroup,
    assemble_groups,
    data_kernel,
    fitted_data,
    group_offsets,
    match_omega,
    numerator_of,
    psd_projection,
    split_residues,
    with_passive,
)

__all__ = ["perturb_residues", "perturbation_data", "perturb_groups"]

log = logging.getLogger(__name__)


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
#: Largest order of a diagonal coupling that takes terms on its neighbours' states
#: (:func:`_perturbation_parts`): its num/den reproduce the realisation to ≤ 3.4e-6 of the
#: peak up to it on the shared vessels (FPSO heave, order 29), to 1e-5…1 at orders 33–49.
MAX_COMPOSITE_ORDER = 30


def _perturbation_parts(fit: Any, keys: Sequence[tuple[str, str]],
                        index: Mapping[str, int]) -> list[ResidueGroup]:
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
    parts: list[ResidueGroup] = []
    for key in keys:
        cf = fit.couplings[key]
        i, j = index[key[0]], index[key[1]]
        terms = [(i, j)] + ([(j, i)] if fit.symmetric and i != j else [])
        b = cf.B[:, 0]
        parts.append(ResidueGroup(key, cf.A, b, cf.C[0].copy(), terms, cf.omega, np.zeros(0)))
        for d in feeds.get(key, []):
            parts.append(ResidueGroup(key, cf.A, b, np.zeros(b.size), [(index[d], index[d])],
                                cf.omega, np.zeros(0)))
    return parts


def _entry_parts(parts: Sequence[ResidueGroup], entry: tuple[int, int]) -> list[int]:
    return [k for k, g in enumerate(parts) if entry in g.terms]


def _change_cost(fit: Any, keys: Sequence[tuple[str, str]], parts: Sequence[ResidueGroup],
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
    off = group_offsets(list(parts))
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
            sel = match_omega(wd, w, key)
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


def _equalities(fit: Any, keys: Sequence[tuple[str, str]], parts: Sequence[ResidueGroup],
                index: Mapping[str, int]) -> np.ndarray:
    """Rows E with E x = 0 for the residues x: K̂_ij(0) = 0 for every entry (Table 2
    property 1), and, for couplings fitted separately on both sides of the diagonal, equal
    first-order terms of K̂_ij and K̂_ji at both ends of the axis (C A⁻²B and C B), without
    which Φ has a ± pair of eigenvalues there."""
    off = group_offsets(list(parts))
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


def _r_and_qtb(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, Qᵀb) of the reduced QR A = QR (A with at least as many rows as columns), from the
    R factor of [A | b]: its first columns are A's own Householder factorisation, its last
    column Qᵀb, and Q is never formed (a third of the cost of forming it)."""
    n = A.shape[1]
    Ra = np.asarray(np.linalg.qr(np.column_stack([A, b]), mode="r"))
    return Ra[:n, :n], Ra[:n, n]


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
            if Mb.shape[0] >= Mb.shape[1]:
                Rb, qb = _r_and_qtb(Mb * self.d[cols][None, :], tb - Mb @ x0[cols])
            else:
                Qb, Rb = np.linalg.qr(Mb * self.d[cols][None, :])
                qb = Qb.T @ (tb - Mb @ x0[cols])
            full = np.zeros((Rb.shape[0], nvar))
            full[:, cols] = Rb
            Rs.append(full)
            qs.append(qb)
        # a ridge far below the cost's own scale: residues no frequency sees stay put
        Rs.append(1e-6 * np.eye(nvar))
        qs.append(np.zeros(nvar))
        # R of [A | b] holds R of A and Qᵀb: the two QRs below never form their Q
        R, qtr = _r_and_qtb(np.vstack(Rs), np.concatenate(qs))
        Es = Eeq * self.d[None, :]
        self.dp = np.linalg.lstsq(Es, -Eeq @ x0, rcond=None)[0]
        self.N = scipy.linalg.null_space(Es)
        self.R2, self.h = _r_and_qtb(R @ self.N, R @ self.dp - qtr)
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


def _bases(parts: Sequence[ResidueGroup], w: np.ndarray) -> list[np.ndarray]:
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


def _cut_rows(parts: Sequence[ResidueGroup], x: np.ndarray, nd: int, w: np.ndarray,
              scale: np.ndarray, act: np.ndarray, ref: np.ndarray) -> tuple[list, list]:
    """Linearised constraints at the frequencies w: for each eigenvalue λ < ref of the
    DOF-scaled Φ(jω) with eigenvector v, vᴴ Φ(jω; x) v ≥ ref — linear in x and exact for
    that v (∂λ/∂x = vᴴ (∂Φ/∂x) v, first-order eigenvalue perturbation; the eigenvalue itself
    can only be larger than vᴴ Φ v after the change, so the cut never loses a violation)."""
    off = group_offsets(list(parts))
    bases = _bases(parts, w)
    K = np.zeros((w.size, nd, nd), dtype=complex)
    for g, b, c in zip(parts, bases, split_residues(list(parts), x), strict=True):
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


@functools.lru_cache(maxsize=256)
def _end_vector(abytes: bytes, bbytes: bytes, n: int, which: str) -> np.ndarray:
    """A⁻³B (``which="low"``) or −AB (``"high"``) of one part: an end term's coefficient is
    this vector times the part's residues. Cached: the rounds ask for it at every optimum."""
    A = np.frombuffer(abytes, dtype=float).reshape(n, n)
    B = np.frombuffer(bbytes, dtype=float)
    if which == "low":
        return np.linalg.solve(A, np.linalg.solve(A, np.linalg.solve(A, B)))
    return -(A @ B)


def _asymptotic_rows(parts: Sequence[ResidueGroup], x: np.ndarray, nd: int, scale: np.ndarray,
                     act: np.ndarray, refs: tuple[float, float]) -> tuple[list, list]:
    """The same cuts on the exact end terms: Φ ≈ ω² L (ω → 0), Φ ≈ H/ω² (ω → ∞) (the
    asymptotic terms of :func:`~cummins.validate.passivity.check_passivity`);
    L = Σ (C A⁻³B + transpose), H = −Σ (C A B + transpose)."""
    off = group_offsets(list(parts))
    rows, rhs = [], []
    for which, ref in zip(("low", "high"), refs, strict=True):
        vecs = [_end_vector(np.asarray(g.A, dtype=float).tobytes(),
                            np.asarray(g.B, dtype=float).tobytes(), g.n, which) for g in parts]
        L = np.zeros((nd, nd))
        for g, v, c in zip(parts, vecs, split_residues(list(parts), x), strict=True):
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


def _band_points(bands: Sequence[Band], wlo: float, whi: float) -> np.ndarray:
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

    def __init__(self, parts: Sequence[ResidueGroup], nd: int, scale: np.ndarray, act: np.ndarray,
                 wlo: float, whi: float, margin: float) -> None:
        p = np.concatenate([np.linalg.eigvals(g.A) for g in parts])
        mag = np.abs(p)
        p = p[p.imag > 0]
        w = np.concatenate([np.geomspace(min(wlo, mag.min()) / 100, max(whi, mag.max()) * 100,
                                         SCREEN_POINTS),
                            p.imag, p.imag - np.abs(p.real), p.imag + np.abs(p.real)])
        self.w = np.unique(w[w > 0])
        self.parts, self.nd, self.scale, self.act = parts, nd, scale, act
        # the bases when first needed (a group given up at its first optimum never screens)
        self._bases: list[np.ndarray] | None = None
        self.ref = 0.5 * margin * np.minimum(1.0, np.minimum((self.w / wlo) ** 2,
                                                              (whi / self.w) ** 2))

    def violations(self, x: np.ndarray) -> np.ndarray:
        """Frequencies of the local minima of λ_min that lie below half the margin."""
        if self._bases is None:
            self._bases = _bases(self.parts, self.w)
        K = np.zeros((self.w.size, self.nd, self.nd), dtype=complex)
        for g, b, c in zip(self.parts, self._bases, split_residues(list(self.parts), x),
                           strict=True):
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
                   bands0: list[Band] | None = None, quick: bool = False,
                   ) -> tuple[list[ResidueGroup], np.ndarray | None, int]:
    """Residue perturbation of one coupled group until the exact test finds no band.

    Once it finds none, and while some coupling's relerrK grew by more than ``max_cost``, the
    worst-treated couplings are weighed more (× ratio³,
    :data:`~cummins.identify.mimo_residues.MINIMAX_ROUNDS` times at most) and the programme is
    solved again with every constraint found so far (each stays valid), so that the cost is
    shared rather than dumped on one coupling, until a round gains less than 0.5 %; the passive
    candidate whose worst ratio is smallest is kept. Returns the parts, their residues (None if
    no passive model was found) and the rounds."""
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
    A0, B0, C0 = assemble_groups(parts, x0, nd)
    scale = dof_scale(A0, B0, C0)
    wlo = min(float(fit.couplings[k].omega.min()) for k in keys)
    whi = max(float(fit.couplings[k].omega.max()) for k in keys)
    # the end terms kept as positive as the margin's shape asks at the band's edges
    # (Φ ≈ ω² L below ω_lo, H/ω² above ω_hi), well above the exact test's roundoff floor
    refs = (margin / wlo**2, margin * whi**2)
    Bs = B0 * scale[None, :]
    Cs = scale[:, None] * C0
    # the bands of the input, from the caller when it has them; else where a scan proves
    # violations (the exact test only if it proves none): they only place the first cuts
    bands = scan_bands(A0, Bs[:, act], Cs[act], rtol=rtol) if bands0 is None else bands0
    rows: list[np.ndarray] = []
    rhs: list[float] = []
    x = x0
    screen = _Screen(parts, nd, scale, act, wlo, whi, margin)
    factors = dict.fromkeys(keys, 1.0)
    best: tuple[float, np.ndarray] | None = None

    def give_up(x: np.ndarray) -> bool:
        # quick: a relaxed optimum before any passive candidate already costs too much
        return quick and best is None and hopeless_at(x)

    reweighted = 0
    for it in range(1, max_iter + 1):
        r1, f1 = _round_cuts(parts, x, nd, bands, scale, act, margin, (wlo, whi), refs)
        rows += r1
        rhs += f1
        xn = _screened_solve(solver, screen, rows, rhs, parts, nd, scale, act, margin,
                             (wlo, whi), give_up, refs)
        if xn is None:
            break
        if give_up(xn):
            # a relaxed optimum: every later one costs at least as much, passive or not
            log.debug("perturb_residues: group %s, round %d, relaxed optimum costs over "
                      "x%.3f before any exact test of it: giving up", dofs_of, it,
                      HOPELESS * max_cost)
            break
        x = xn
        A1, B1, C1 = assemble_groups(parts, x, nd)
        # the bands where the next cuts go
        bands = _round_bands(A1, B1, C1, act, rtol)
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


def _round_bands(A: np.ndarray, B: np.ndarray, C: np.ndarray, act: np.ndarray,
                 rtol: float) -> list[Band]:
    """The violation bands of a round's model, found by the exact test (a grid minimum per
    band serves as well as a bounded search) on the model's own DOF scale, as
    check_passivity judges it: the test's tolerance is relative to the peak of what it
    judges, and the scale of the start can be far off once the residues have moved (HAMS
    DeepCwind, three frequencies: surge fitted near zero, the start's scale made the peak
    9e4, and a band 2.9e-6 deep, -1.6e-6 of the model's own scale, passed as roundoff)."""
    sc = dof_scale(A, B, C)
    return find_bands(A, (B * sc[None, :])[:, act], (sc[:, None] * C)[act], rtol=rtol,
                      refine=False)[0]


def _round_cuts(parts: Sequence[ResidueGroup], x: np.ndarray, nd: int, bands: Sequence[Band],
                scale: np.ndarray, act: np.ndarray, margin: float, band: tuple[float, float],
                refs: tuple[float, float]) -> tuple[list, list]:
    """The cuts of one round of :func:`_perturb_group` (rows, rhs): at the points of the
    exact test's bands (:func:`_band_points`) and on the end terms."""
    wlo, whi = band
    w = _band_points(bands, wlo, whi)
    shape = np.minimum(1.0, np.minimum((w / wlo) ** 2, (whi / w) ** 2))
    r1, f1 = _cut_rows(parts, x, nd, w, scale, act, margin * shape)
    r2, f2 = _asymptotic_rows(parts, x, nd, scale, act, refs)
    rows = r1 + r2
    rhs = f1 + f2
    if bands and not (r1 or r2):
        # the bands lie where Φ's smallest eigenvalue is above the margin at every point
        # tried (a narrow band between them): the worst point with no margin at all
        r1, f1 = _cut_rows(parts, x, nd, np.array([b.omega for b in bands]), scale, act,
                           np.full(len(bands), np.inf))
        rows += r1
        rhs += [margin] * len(r1)
    return rows, rhs


def _screened_solve(solver: _MinChange, screen: _Screen, rows: list, rhs: list,
                    parts: Sequence[ResidueGroup], nd: int, scale: np.ndarray, act: np.ndarray,
                    margin: float, band: tuple[float, float],
                    give_up: Callable[[np.ndarray], bool],
                    refs: tuple[float, float]) -> np.ndarray | None:
    """The least change under the cuts ``rows``/``rhs`` (None: infeasible), with the cuts
    the screen finds at it added (to ``rows``/``rhs``, in place), and those on the end
    terms where one is below half its margin ``refs``, and the programme solved again,
    :data:`SCREEN_ROUNDS` times at most or until ``give_up`` says so."""
    wlo, whi = band
    xn = solver.solve(rows, rhs)
    # between exact tests, a screen on fixed frequencies (a matrix product and a batched
    # eigvalsh per solve) adds the cuts it finds; the exact test runs once it finds none
    for _ in range(SCREEN_ROUNDS):
        if xn is None or give_up(xn):
            break
        wbad = screen.violations(xn)
        # the end terms as well (two m×m eigenproblems): an end term of 6 DOFs cut once per
        # exact test took two cylinders' surge-heave-pitch 6 exact tests, cut here 3
        low = _asymptotic_rows(parts, xn, nd, scale, act, (refs[0] / 2, refs[1] / 2))[0]
        if not wbad.size and not low:
            break
        r1, f1 = _asymptotic_rows(parts, xn, nd, scale, act, refs) if low else ([], [])
        if wbad.size:
            shape = np.minimum(1.0, np.minimum((wbad / wlo) ** 2, (whi / wbad) ** 2))
            r2, f2 = _cut_rows(parts, xn, nd, wbad, scale, act, margin * shape)
            r1, f1 = r2 + r1, f2 + f1
        rows += r1
        rhs += f1
        xn = solver.solve(rows, rhs)
    return xn


def _composed_couplings(fit: Any, parts: Sequence[ResidueGroup], x: np.ndarray,
                        index: Mapping[str, int], data: Any) -> dict:
    """New CouplingFits from perturbed residues: off-diagonal couplings keep their states
    with new residues; a diagonal coupling K̂_dd becomes its own realisation followed by the
    states of every coupling of column d that now feeds μ_d, recorded in
    ``info["mimo_shared_states"]`` as ``[start, stop, influenced, radiating]`` so that
    :func:`cummins.realize.radiation_model` realises them once."""
    from dataclasses import replace

    from ..validate.metrics import fit_metrics

    dofs = fit.dofs
    cs = split_residues(list(parts), x)
    own: dict[tuple[str, str], np.ndarray] = {}
    extra: dict[int, list[tuple[ResidueGroup, np.ndarray]]] = {}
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
        num = numerator_of(A, b, cc, den)
        num[-1] = 0.0
        Cn = cc[None, :]
        kh = ss_response(A, b[:, None], Cn, cf.omega)[:, 0, 0]
        metrics = dict(cf.metrics)
        if data is not None:
            wd, Kd, Ad, Bd, _ = data
            sel = match_omega(wd, cf.omega, key)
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


def perturbation_data(fit: Any, hydro: Any, *, stacklevel: int = 2) -> tuple[Any, ...]:
    """(data, data_passive, data_min) for :func:`perturb_groups`: data = (ω, K, A, B, K_p) of
    the fitted dataset, K_p with B(ω) replaced by its nearest PSD matrix; (None, None, None)
    without data. Data that are not passive are said (HydroDataWarning: a fact of the data,
    which the MIMO step of every default fit meets)."""
    hydro = fitted_data(fit, hydro)
    if hydro is None:
        return None, None, None
    ainf = np.asarray(fit.added_mass_inf, dtype=float)
    wd, Kd, Ad, Bd = data_kernel(hydro, tuple(fit.dofs), ainf)
    Bp, data_min, negw = psd_projection(Bd)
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

    Per coupled group of DOFs the poles stay where the per-coupling fits put them, and so do the
    states: only output residues move (:func:`_perturbation_parts`: the residue matrix of each
    off-diagonal coupling's poles may fill the symmetric 2×2 block of its two DOFs). Each round
    the exact test (the pencil of :func:`~cummins.validate.passivity.check_passivity`) locates
    the violation bands and their worst frequencies; there the smallest eigenvalues of
    Φ(jω) = K̂ + K̂^H are linearised in the residues, λ + vᴴ ΔΦ v ≥ margin, and with the end
    terms at ω → 0 and ω → ∞ (the asymptotic terms of the exact test) and K̂(0) = 0 kept
    exactly, the change of K̂ on each coupling's data band (weighted by its relerrK) is
    minimised; rounds repeat until the exact test finds no band.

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
        return PassivityEnforcement(with_passive(as_radiation_model(fit), before), fit, before,
                                    before, unchanged, data_passive, data_min, 0, False)
    bad = {tuple(b) for b in before.band_dofs}
    groups = [(tuple(comp), [Band(lo, hi, d, w) for (lo, hi), d, w, g in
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
    failed_set = set(failed)
    if any(tuple(d) not in failed_set for d in after.band_dofs):
        raise FitError("perturb_residues: the certified residues lost passivity when the "
                       f"couplings were re-assembled (bands {after.bands})")
    cost = dict(unchanged)
    for k, cf in new.items():
        if "mimo_passivity" in cf.info and cf is not fit.couplings[k]:
            cost[f"{k[0]},{k[1]}"] = {q: cf.info["mimo_passivity"][q]
                                      for q in ("relerrK_before", "relerrK_after", "ratio")}
    model = with_passive(model, after, extra={"mimo_enforcement": {
        "method": "residue perturbation", "bands_before": before.to_dict()["bands"],
        "cost": cost}})
    return PassivityEnforcement(model, out, before, after, cost, data_passive, data_min, rounds,
                                len(failed_set) < len(bad))
