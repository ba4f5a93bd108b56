"""Data preparation for one coupling (8.3.1, step 1 of 8.4): K(jω), band, wild points.

Nothing here needs a mouse: wild points and irregular-frequency spikes are found by rules that
are stated with each dropped point, and can be overridden (``wild_points="none"`` or an
explicit list of frequencies).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from ..conventions import BODY_SEPARATOR, DIM_INFLUENCED, DIM_OMEGA, is_rotation, rigid_dof_index
from ..errors import FitError
from ..hydro import nonzero_couplings, scaled_damping_eig
from ..kernels import kernel_response
from ..lti import remember

__all__ = [
    "PreparedCoupling",
    "irregular_frequencies",
    "noise_dofs",
    "prepare_coupling",
    "residual_outliers",
    "NEGATIVE_DAMPING_TOLERANCE",
    "OUTLIER_SIGMAS",
    "OUTLIER_FLOOR",
]

#: Diagonal damping below −tol × max_ω B_kk is unphysical (a passive body radiates energy):
#: BEM noise is ~1e-3 of the peak where B ~ 0 (Capytaine README), irregular-frequency spikes are
#: 5–30 % of it (FPSO, MSS README), so 1 % separates the two.
NEGATIVE_DAMPING_TOLERANCE = 1e-2
#: A damping matrix whose B_ij and B_ji differ by more than this fraction of
#: sqrt(max B_ii max B_jj) (the tolerance of reciprocity in :mod:`cummins.identify.radiation`),
#: or by more than twice the matrix test's violation (both between the two DOFs the violating
#: eigenvector is mostly made of), is not reciprocal there, and its
#: failing the matrix test is said to be that (FPSO at 1.27 rad/s: B15/B51 differ by 6.3 %,
#: the eigenvalue is −3.3 %: an irregular frequency that spoils reciprocity too).
RECIPROCITY_BREAK = 0.1
#: Share of the frequencies from a negative diagonal damping up that must be flagged for the
#: data above it to be distrusted as a whole (see :func:`irregular_frequencies`).
CUT_DENSITY = 0.25
#: A point is an outlier of the fitted model when its residual exceeds this many robust
#: standard deviations (1.4826 × median |residual|) of the other points ...
OUTLIER_SIGMAS = 8.0
#: ... and this fraction of max|K| (so that near-exact fits do not flag rounding).
OUTLIER_FLOOR = 0.02


@dataclass(frozen=True)
class PreparedCoupling:
    """The data of one coupling ready to fit.

    Attributes
    ----------
    omega, added_mass, damping, K
        Retained frequencies [rad/s] and A, B, K there [SI].
    band
        (ω_min, ω_max) [rad/s] of the band asked for (clipped to the data).
    dropped
        ((ω, reason), ...) of the points of the band that were removed.
    corrections
        One record per spurious resonance taken out of the data
        (:mod:`cummins.identify.spurious`): its ω, σ and ζ (pole −σ + jω), this coupling's
        residue c as [Re, Im] (the correction subtracted from K is c/(jω − p) + c̄/(jω − p̄)),
        its depth, the largest correction
        of this coupling's K at a retained point (fraction of the coupling's scale) and how
        many retained points it moved by more than 0.1 % of the scale.
    """

    omega: np.ndarray
    added_mass: np.ndarray
    damping: np.ndarray
    K: np.ndarray
    band: tuple[float, float]
    dropped: tuple[tuple[float, str], ...]
    corrections: tuple[dict[str, Any], ...] = ()


#: A rigid-body DOF radiates nothing (numerical noise of a symmetry, e.g. yaw of an
#: axisymmetric body, roll and pitch of a sphere about its centre) when neither its damping nor
#: its added mass reaches this fraction of its body's strongest translation at the body's own
#: length scale L, L³ = max A_translation / ρ (rotations: that translation × L²). Measured:
#: noise 1e-33 (Capytaine two cylinders' yaw), 2e-12 (Nemoh sphere yaw), 1.4e-5 (Nemoh RM3
#: float yaw), 2e-6 (WAMIT hemisphere roll and pitch); the weakest physical DOF of the data
#: here 6.8e-3 (FPSO roll, its added mass; 6.4e-4 its damping), then 1.2e-2 and up.
NEGLIGIBLE_DOF = 1e-4


def noise_dofs(hydro: xr.Dataset, *, tolerance: float = NEGLIGIBLE_DOF,
               damping_only: bool = False) -> dict[str, float]:
    """Rigid-body DOFs whose radiation is numerical noise (:data:`NEGLIGIBLE_DOF`): {DOF:
    strength}, the strength being the larger of the damping and added-mass ratios (with
    ``damping_only``, the damping ratio alone: DOFs whose damping is noise, whatever their
    added mass)."""
    names = _dofs(hydro)
    A = np.abs(np.diagonal(hydro["added_mass"].values, axis1=1, axis2=2))
    B = np.abs(np.diagonal(hydro["radiation_damping"].values, axis1=1, axis2=2))
    A = np.where(np.isfinite(A), A, 0.0).max(axis=0)
    B = np.where(np.isfinite(B), B, 0.0).max(axis=0)
    rho = float(hydro.attrs.get("rho", 1025.0))
    bodies: dict[str, list[int]] = {}
    for k, d in enumerate(names):
        if rigid_dof_index(d) is not None:
            bodies.setdefault(d.rsplit(BODY_SEPARATOR, 1)[0] if BODY_SEPARATOR in d else "",
                              []).append(k)
    out: dict[str, float] = {}
    for idx in bodies.values():
        tr = [k for k in idx if not is_rotation(names[k])]
        if not tr or A[tr].max() <= 0 or B[tr].max() <= 0 or not rho > 0:
            continue
        L2 = (A[tr].max() / rho) ** (2.0 / 3.0)
        for k in idx:
            f = L2 if is_rotation(names[k]) else 1.0
            st = B[k] / (B[tr].max() * f)
            if not damping_only:
                st = max(A[k] / (A[tr].max() * f), st)
            if st <= tolerance:
                out[names[k]] = float(st)
    return out


def _dofs(hydro: xr.Dataset) -> list[str]:
    return [str(d) for d in hydro[DIM_INFLUENCED].values]


def irregular_frequencies(
    hydro: xr.Dataset,
    *,
    dofs: Sequence[str] | None = None,
    tolerance: float = NEGATIVE_DAMPING_TOLERANCE,
    omega_mask: np.ndarray | None = None,
    coupling: tuple[str, str] | None = None,
    trend: bool = True,
) -> tuple[float | None, list[tuple[float, str]]]:
    """Frequencies where the damping is not that of a passive body, beyond ``tolerance``.

    Two tests, both relative to each DOF's peak damping: a diagonal B_kk(ω) below
    −``tolerance`` × max_ω B_kk, and (for two or more DOFs) a damping matrix whose smallest
    eigenvalue, each DOF scaled by its peak (:func:`cummins.hydro.scaled_damping_eig`), is
    below −``tolerance`` while every diagonal passes — the energy radiated by the motion along
    that eigenvector would be negative (appendix A.5 of the paper), which no body does. WAMIT
    runs without irregular-frequency removal show both (FPSO: pitch B55 −0.5 % of its peak
    at 1.27 rad/s, between 7.6e9 and 2.6e9, with the heave-pitch damping changing sign there:
    the matrix's eigenvalue is −3.3 % of the scale). The matrix test runs on each group of
    DOFs that the non-zero couplings connect: a hull symmetric about a plane has symmetric and
    antisymmetric interior eigenmodes, and each spoils the data of its own group only (the
    FPSO's point at 1.27 rad/s is in surge–heave–pitch, not in sway–roll–yaw).

    Parameters
    ----------
    hydro
        The data model.
    dofs
        DOFs whose diagonal damping is examined (default all).
    tolerance
        Relative tolerance (see :data:`NEGATIVE_DAMPING_TOLERANCE`).
    omega_mask
        Only frequencies where this is True are considered (the band).
    coupling
        If given, the matrix test's flags are those of the group of DOFs of this coupling
        only (default: every group).
    trend
        Also flag single-frequency (and two-frequency) excursions from the local trend of
        the group's couplings (:func:`excursions`): irregular frequencies that do not make
        the damping negative (IEA 15 MW semi, WAMIT 7.3: B11, B33, B44 jump at single
        frequencies between 4.1 and 4.7 rad/s and stay positive).

    Returns
    -------
    cut, flagged
        ``cut`` is the lowest frequency flagged by a negative diagonal when two or more are
        at and above it and the flagged frequencies make :data:`CUT_DENSITY` of those —
        irregular frequencies come in a sequence that grows denser with ω, and their spikes in
        the diagonal damping mark where it starts, so the data above the first one are not
        trusted — otherwise None; ``flagged`` lists (ω, reason). A frequency flagged by the
        matrix test alone is dropped by itself and does not move ``cut``: it is an isolated
        point whose neighbours pass both tests.
    """
    names = _dofs(hydro)
    w = hydro[DIM_OMEGA].values
    B = hydro["radiation_damping"].values
    mask = np.ones(w.size, bool) if omega_mask is None else np.asarray(omega_mask, bool)
    # a DOF whose damping is noise is noise relative to its own peak too: it says nothing
    # about irregular frequencies (Nemoh RM3 float: yaw at 1.4e-5 of the body's scale dips
    # to -9 % of its own peak and sank every coupling of the body; Nemoh's verification
    # cylinder: yaw damping at 1e-10 of the body's, alternating in sign, beside a spurious
    # added mass of 1.3-2.7e-4 of it, dropped 22 of the 40 frequencies of every coupling)
    noise = set(noise_dofs(hydro, damping_only=True))
    groups = [[d for d in g if d not in noise] for g in _coupled_groups(hydro, names)]
    found: dict[int, list[str]] = {}
    for d in dofs if dofs is not None else names:
        if d in noise:
            continue
        k = names.index(d)
        bkk = B[:, k, k]
        peak = np.abs(bkk).max()
        if peak == 0:
            continue
        bad = np.where(mask & (bkk < -tolerance * peak))[0]
        for m in bad:
            found.setdefault(int(m), []).append(f"B[{d},{d}] = {bkk[m] / peak:.1%} of its peak")
    diag_idx = sorted(found)
    matrix = _matrix_flags(hydro, B, mask, groups, coupling, found, tolerance)
    trend_found: dict[int, str] = {}
    if trend:
        for group in groups:
            if not group or (coupling is not None and coupling[0] not in group):
                continue
            Kc, scale, pairs, finite = _group_kernel(hydro, names, group)
            if not pairs:
                continue
            labels = [f"{a}–{b}" for a, b in pairs]
            for run, why in excursions(w, Kc, scale, labels, mask=mask & finite):
                for m in run:
                    if m not in found and m not in matrix:
                        trend_found[m] = why
    flagged = sorted(
        [
            (
                float(w[m]),
                "negative diagonal damping (" + "; ".join(found[m]) + "): irregular frequency",
            )
            for m in diag_idx
        ]
        + [(float(w[m]), why) for m, why in matrix.items()]
        + [(float(w[m]), why) for m, why in trend_found.items()]
    )
    # The cut starts at the lowest negative diagonal above which two or more are and the
    # flagged frequencies make at least CUT_DENSITY of the band: the sequence of irregular
    # frequencies grows denser with ω (FPSO: 6 of the 11 frequencies from 3.16 rad/s up),
    # while a few isolated bad points spread over the band (a single excursion here and
    # there) are dropped by themselves.
    bad_idx = np.array(sorted(set(found) | set(matrix) | set(trend_found)), dtype=int)
    return _cut(w, mask, diag_idx, bad_idx), flagged


def _matrix_flags(hydro: xr.Dataset, B: np.ndarray, mask: np.ndarray, groups: list[list[str]],
                  coupling: tuple[str, str] | None, found: dict[int, list[str]],
                  tolerance: float) -> dict[int, str]:
    """The damping-matrix test of :func:`irregular_frequencies`: frequency index -> reason,
    for the frequencies no negative diagonal (``found``) flags already."""
    names = _dofs(hydro)
    matrix: dict[int, str] = {}
    for group in groups:
        if len(group) < 2 or (coupling is not None and coupling[0] not in group):
            continue
        g = [names.index(d) for d in group]
        Bg = B[:, g][:, :, g]
        lam, V, idx, finite, _ = scaled_damping_eig(Bg)
        if idx.size < 2:
            continue
        # asymmetry of the damping, scaled like the eigenvalues: zero-speed data are
        # reciprocal, and a matrix that is not says more about the file (inter-body terms,
        # a sign or layout convention) than about an irregular frequency
        pk = np.abs(np.diagonal(Bg, axis1=1, axis2=2)).max(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            sq = np.sqrt(np.outer(pk, pk))
            asym = np.nan_to_num(np.abs(Bg - np.swapaxes(Bg, 1, 2)) / np.where(sq > 0, sq, np.inf))
        for m in np.where(mask & finite & (lam[:, 0] < -tolerance))[0]:
            if int(m) in found:
                continue
            tq = [int(idx[q]) for q in np.argsort(np.abs(V[m, :, 0]))[::-1][:2]]
            top = [group[q] for q in tq]
            asym_m = float(asym[m][np.ix_(tq, tq)].max())
            head = (f"damping matrix of {'–'.join(group)} not positive semidefinite (smallest "
                    f"eigenvalue {lam[m, 0]:.1%} of the damping scaled by each DOF's peak, mostly "
                    f"{' and '.join(top)})")
            if asym_m > min(RECIPROCITY_BREAK, 2.0 * abs(lam[m, 0])):
                matrix[int(m)] = (
                    f"{head} and not reciprocal there (B_ij and B_ji differ by {asym_m:.1%} of "
                    "sqrt(max B_ii max B_jj)): inconsistent coupling or inter-body terms in the "
                    "data, not an irregular frequency")
            else:
                matrix[int(m)] = f"{head}: irregular frequency"
    return matrix


def _cut(w: np.ndarray, mask: np.ndarray, diag_idx: list[int], bad_idx: np.ndarray
         ) -> float | None:
    """The cut of :func:`irregular_frequencies` from the negative diagonals (``diag_idx``) and
    every flagged index (``bad_idx``)."""
    cut = None
    for q, m in enumerate(diag_idx):
        if len(diag_idx) - q < 2:
            break
        above = int(np.count_nonzero(mask & (w >= w[m])))
        if np.count_nonzero(bad_idx >= m) >= CUT_DENSITY * above:
            cut = float(w[m])
            break
    return cut


#: A point stands out of its neighbours' trend when |K − trend|, the trend being the cubic
#: through the two nearest neighbours on each side, exceeds this fraction of the coupling's
#: scale sqrt(max|K_ii| max|K_jj|) ... (IEA 15 MW semi, WAMIT without irregular-frequency
#: removal: the single-frequency jumps at 4.15, 4.35 and 4.65 rad/s are 0.037, 0.17-0.23 and
#: 0.16 of it; the wiggles of clean Capytaine data reach 0.02, the cylinder in finite depth)
EXCURSION_TOLERANCE = 0.03
#: ... and this many times what its neighbours miss their own trend by (the point left out):
#: a smooth but coarsely sampled curve makes its neighbours miss as much (0.2-1.6 at the
#: resonance peaks of the semisub, the FPSO and the IEA semi, up to 4 at FPSO roll sampled
#: every 0.1 rad/s); 5-10 at the IEA semi's irregular frequencies ...
EXCURSION_ISOLATION = 3.0
#: ... and both its damping B (Re K) and its added mass ω(A − A∞) (Im K) stand out by this
#: factor: an irregular frequency spoils the whole radiation solution at that frequency (IEA
#: semi: 2.3-76 in B, 4.7-9.3 in ωA), while coarse sampling of a genuine curve shows in one
#: of them (FPSO roll at 1.27 rad/s: 1.9 and 3.6; heave at 1.06 rad/s: 2.1 and 3.6).
EXCURSION_COMPONENTS = 2.5
#: Longest run of adjacent frequencies judged as one excursion.
EXCURSION_RUN = 2


def _trend_residuals(w: np.ndarray, X: np.ndarray, out: np.ndarray, m: int) -> np.ndarray | None:
    """X[m] minus the cubic through the two nearest points not in ``out`` on each side
    (four on one side at an edge is an extrapolation: None), for every column of X."""
    left = [k for k in range(m - 1, -1, -1) if not out[k]][:2]
    right = [k for k in range(m + 1, w.size) if not out[k]][:2]
    if len(left) < 2 or len(right) < 2:
        return None
    nb = np.array(left[::-1] + right)
    t = (w[nb] - w[m]) / (w[right[-1]] - w[left[-1]])
    V = np.vander(t, 4)
    coef = np.linalg.solve(V, X[nb])
    return X[m] - coef[-1]


def excursions(
    w: np.ndarray,
    K: np.ndarray,
    scale: np.ndarray,
    labels: Sequence[str],
    *,
    mask: np.ndarray | None = None,
    tolerance: float = EXCURSION_TOLERANCE,
    isolation: float = EXCURSION_ISOLATION,
    components: float = EXCURSION_COMPONENTS,
    max_run: int = EXCURSION_RUN,
) -> list[tuple[list[int], str]]:
    """Single-frequency (and short-run) excursions from the local trend, judged on a group.

    ``K`` is (nω, c): the c couplings of a group of DOFs, ``scale`` (c,) their scales. A run
    of up to ``max_run`` adjacent frequencies is an excursion when, with the run left out,
    the cubic trend through the nearest two points on each side misses it (|K − trend|) by
    more than ``tolerance`` × scale in some coupling, and by more than ``isolation`` times
    what the run's two neighbours miss by on the same kind of trend with the run left out (a
    curve that is merely sampled coarsely makes its neighbours miss as much), in its damping
    (Re K) and its added mass (Im K) both by ``components`` times. Each frequency
    is judged against the data as they are (no cascade: leaving one point out does not
    widen the trend of the next). A run of two is judged only where neither of its points
    is an excursion alone, and needs twice the isolation in at least two couplings (FPSO
    heave sampled every 0.1 rad/s falls from 0.12 to 0.03 of its peak over two steps).
    Points at the ends of the data are not judged (their trend would be an extrapolation);
    nor are frequencies where ``mask`` is False.

    Returns ``[(indices, reason), ...]`` in frequency order.
    """
    w = np.asarray(w, dtype=float)
    X = np.asarray(K, dtype=complex) / np.asarray(scale, dtype=float)[None, :]
    ok = np.ones(w.size, bool) if mask is None else np.asarray(mask, bool)
    none = np.zeros(w.size, bool)
    found: list[tuple[list[int], str]] = []
    taken = np.zeros(w.size, bool)
    for L in range(1, max_run + 1):
        for m in range(w.size - L + 1):
            run = list(range(m, m + L))
            if not ok[run].all() or taken[max(m - 1, 0):m + L + 1].any():
                continue
            o = none.copy()
            o[run] = True
            per_run = [_trend_residuals(w, X, o, k) for k in run]
            if any(r is None for r in per_run):
                continue
            res = np.array(per_run)
            dev = np.max(np.abs(res), axis=0)
            dre, dim = np.max(np.abs(res.real), axis=0), np.max(np.abs(res.imag), axis=0)
            ref = np.zeros(X.shape[1])
            rre, rim = ref.copy(), ref.copy()
            for k in (m - 1, m + L):
                o2 = o.copy()
                o2[k] = True
                r2 = _trend_residuals(w, X, o2, k)
                if r2 is None:
                    r2 = np.full(X.shape[1], np.inf + 1j * np.inf)
                ref = np.maximum(ref, np.abs(r2))
                rre, rim = np.maximum(rre, np.abs(r2.real)), np.maximum(rim, np.abs(r2.imag))
            # a run of two leaves a wider gap to bridge: twice the evidence is asked of it
            f = 1.0 if L == 1 else 2.0
            big = ((dev > tolerance) & (dev > f * isolation * ref) & (dre > f * components * rre)
                   & (dim > f * components * rim))
            if not big.any() or (L > 1 and np.count_nonzero(big) < 2):
                continue
            cols = sorted(np.flatnonzero(big).tolist(), key=lambda q: -dev[q])
            parts = [f"{labels[q]} by {dev[q]:.1%} of its scale ({dev[q] / ref[q]:.0f}× its "
                     "neighbours' deviation)" if ref[q] > 0 else
                     f"{labels[q]} by {dev[q]:.1%} of its scale" for q in cols[:4]]
            more = f" and {len(cols) - 4} more" if len(cols) > 4 else ""
            what = "a single frequency" if L == 1 else f"a run of {L} frequencies"
            found.append((run, f"{what} out of the trend of its neighbours in {len(cols)} "
                          f"coupling(s): {'; '.join(parts)}{more}: irregular frequency"))
            taken[run] = True
    return sorted(found)


#: Results of :func:`irregular_frequencies` per (data, tolerance, band, group of DOFs): every
#: coupling of a group asks the same question of the same data (the semisub's eight couplings
#: ask it of four groups), and the trend test costs 10-80 ms per group. Keyed by the content of
#: the arrays, so a changed dataset is never served an old answer; a few entries suffice.
_IRREGULAR_CACHE: dict[tuple[Any, ...], tuple[float | None, list[tuple[float, str]]]] = {}
_IRREGULAR_CACHE_SIZE = 16


def _digest(hydro: xr.Dataset) -> bytes:
    import hashlib

    h = hashlib.blake2b(digest_size=16)
    h.update(repr(_dofs(hydro)).encode())
    for v in (DIM_OMEGA, "added_mass", "radiation_damping", "added_mass_inf"):
        if v in hydro.variables:
            a = np.ascontiguousarray(hydro[v].values)
            h.update(f"{v}{a.dtype}{a.shape}".encode())
            h.update(a.tobytes())
    return h.digest()


def _group_memo(cache: dict[tuple[Any, ...], Any], hydro: xr.Dataset, mask: np.ndarray,
                key: tuple[str, str], extra: tuple[Any, ...], compute: Any) -> Any:
    """``compute(group)`` for the group of DOFs of ``key``, memoised in ``cache`` by the
    content of the data, the band mask, ``extra`` and the group (oldest entry evicted first,
    at most _IRREGULAR_CACHE_SIZE)."""
    names = _dofs(hydro)
    group = next((tuple(g) for g in _coupled_groups(hydro, names) if key[0] in g), (key[0],))
    ck = (_digest(hydro), *extra, np.asarray(mask, bool).tobytes(), group)
    hit = cache.get(ck)
    if hit is None:
        hit = remember(cache, ck, compute(group), _IRREGULAR_CACHE_SIZE)
    return hit


def _irregular_for_coupling(hydro: xr.Dataset, tolerance: float, mask: np.ndarray,
                            key: tuple[str, str]) -> tuple[float | None, list[tuple[float, str]]]:
    """:func:`irregular_frequencies` of the group of ``key`` (memoised, see _IRREGULAR_CACHE)."""
    hit = _group_memo(_IRREGULAR_CACHE, hydro, mask, key, (float(tolerance),), lambda _: (
        irregular_frequencies(hydro, tolerance=tolerance, omega_mask=mask, coupling=key)))
    return hit[0], list(hit[1])


def _group_kernel(hydro: xr.Dataset, names: list[str], group: Sequence[str]
                  ) -> tuple[np.ndarray, np.ndarray, list[tuple[str, str]], np.ndarray]:
    """K(jω) of the non-zero couplings (upper triangle) of one group of DOFs, (nω, c), their
    scales sqrt(max|K_ii| max|K_jj|), the couplings and the frequencies where K is finite.
    A∞ is the data's, or A(ω_max) where they have none (it only shifts K by jω·const, which
    the local trends of the rules absorb)."""
    w = hydro[DIM_OMEGA].values
    A = hydro["added_mass"].values
    B = hydro["radiation_damping"].values
    ainf = (hydro["added_mass_inf"].values if "added_mass_inf" in hydro
            else A[int(np.argmax(w))])
    K = kernel_response(w, A, B, ainf)
    sc = np.abs(np.diagonal(K, axis1=1, axis2=2)).max(axis=0)
    finite = np.all(np.isfinite(K), axis=(1, 2))
    g = [names.index(d) for d in group if sc[names.index(d)] > 0]
    idx = [(a, b) for x, a in enumerate(g) for b in g[x:] if np.any(K[:, a, b] != 0)]
    Kc = (np.stack([K[:, a, b] for a, b in idx], axis=1) if idx
          else np.zeros((w.size, 0), complex))
    scale = np.array([np.sqrt(sc[a] * sc[b]) for a, b in idx])
    return (np.where(finite[:, None], Kc, 0.0), scale,
            [(names[a], names[b]) for a, b in idx], finite)


_SPURIOUS_CACHE: dict[tuple[Any, ...], list[Any]] = {}


def spurious_for_coupling(hydro: xr.Dataset, mask: np.ndarray, key: tuple[str, str]) -> list[Any]:
    """The spurious resonances (:func:`cummins.identify.spurious.find_spurious_resonances`)
    of the group of DOFs of ``key`` within ``mask`` (memoised like the irregular-frequency
    rules: every coupling of a group asks the same question)."""
    from .spurious import find_spurious_resonances

    def search(group: tuple[str, ...]) -> list[Any]:
        Kc, scale, pairs, finite = _group_kernel(hydro, _dofs(hydro), group)
        return (find_spurious_resonances(hydro[DIM_OMEGA].values, Kc, scale, pairs,
                                         mask=np.asarray(mask, bool) & finite,
                                         tolerance=EXCURSION_TOLERANCE) if pairs else [])

    return list(_group_memo(_SPURIOUS_CACHE, hydro, mask, key, (), search))


_CLEANED_CACHE: dict[tuple[Any, ...], xr.Dataset] = {}
#: A spurious resonance narrower than this fraction of the grid step (σ) touches one sample:
#: the single-frequency rule judges that sample on the data as they are.
RESOLVED_WIDTH = 0.1


def _without_spurious(hydro: xr.Dataset, mask: np.ndarray) -> xr.Dataset:
    """The data with the resolved spurious resonances of every group of DOFs (searched within
    ``mask``) subtracted from A and B of each coupling of the group; ``hydro`` itself where
    there is none. The irregular-frequency rules judge these data: a resonance that is taken
    out must not also have its flanks dropped as negative damping or cut the band there."""
    ck = (_digest(hydro), np.asarray(mask, bool).tobytes())
    hit = _CLEANED_CACHE.get(ck)
    if hit is not None:
        return hit
    names = _dofs(hydro)
    w = hydro[DIM_OMEGA].values
    step = float(np.median(np.diff(w))) if w.size > 1 else 0.0
    found = [r for g in _coupled_groups(hydro, names)
             for r in spurious_for_coupling(hydro, mask, (g[0], g[0]))
             if r.sigma >= RESOLVED_WIDTH * step]
    out = hydro
    if found:
        A = hydro["added_mass"].values.copy()
        B = hydro["radiation_damping"].values.copy()
        for r in found:
            for a, b in r.residues:
                t = r.term((a, b), w)
                for i, j in {(names.index(a), names.index(b)), (names.index(b), names.index(a))}:
                    A[:, i, j], B[:, i, j] = _minus_term(w, A[:, i, j], B[:, i, j], t)
        out = hydro.copy()
        out["added_mass"] = hydro["added_mass"].copy(data=A)
        out["radiation_damping"] = hydro["radiation_damping"].copy(data=B)
    return remember(_CLEANED_CACHE, ck, out, _IRREGULAR_CACHE_SIZE)


def _coupled_groups(hydro: xr.Dataset, names: list[str]) -> list[list[str]]:
    """The DOFs that the non-zero couplings connect, as groups in DOF order."""
    parent = list(range(len(names)))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for i, j in nonzero_couplings(hydro):
        parent[root(names.index(i))] = root(names.index(j))
    groups: dict[int, list[str]] = {}
    for k, d in enumerate(names):
        groups.setdefault(root(k), []).append(d)
    return list(groups.values())


def band_of(band: Any, key: tuple[str, str]) -> tuple[float, float] | None:
    """The band (ω_min, ω_max) [rad/s] of coupling ``key`` (None: all data), or a FitError for a
    band that is not two increasing numbers."""
    if band is None:
        return None
    if isinstance(band, Mapping):
        b = band.get(key, band.get((key[1], key[0])))
        return None if b is None else band_of(b, key)
    try:
        lo, hi = (float(x) for x in band)
    except (TypeError, ValueError) as exc:
        raise FitError(
            f"band must be (omega_min, omega_max) in rad/s or a dict of them, got {band!r}"
        ) from exc
    if not lo < hi:
        raise FitError(f"band {band!r}: omega_min must be below omega_max")
    return lo, hi


def _explicit_points(w: np.ndarray, points: Any, key: tuple[str, str]) -> list[int]:
    if isinstance(points, Mapping):
        points = points.get(key, points.get((key[1], key[0]), []))
    out = []
    for p in points:
        p = float(p)
        m = int(np.argmin(np.abs(w - p)))
        if abs(w[m] - p) > 1e-6 * max(abs(p), 1e-12):
            raise FitError(
                f"wild point omega = {p} rad/s for coupling {key} is not a frequency of the data "
                f"(nearest {w[m]:.6g} rad/s)"
            )
        out.append(m)
    return out


def per_coupling(value: Any, key: tuple[str, str], default: Any) -> Any:
    """The entry of a per-coupling option dict for ``key`` (or its transpose), else ``value``."""
    if isinstance(value, Mapping):
        return value.get(key, value.get((key[1], key[0]), default))
    return value


def coupling_weights(weights: Any, key: tuple[str, str], omega: np.ndarray) -> np.ndarray | None:
    """The weights w_l on |K − K̂|² of one coupling at ``omega`` [rad/s] (None: uniform)."""
    w = per_coupling(weights, key, None)
    if w is None:
        return None
    if callable(w):
        return np.asarray(w(omega), dtype=float)
    if isinstance(w, str):
        if w == "paper":  # the weighting of (46): |K/(jω) − P'/Q|², i.e. 1/ω² on K
            return 1.0 / omega**2
        if w == "uniform":
            return None
        raise FitError(f"weights must be None, 'uniform', 'paper', a callable or a dict, got {w!r}")
    raise FitError(
        "weights must be None, 'uniform', 'paper', a callable of omega [rad/s] or a dict of "
        f"them per coupling, got {type(w).__name__}"
    )


def _is_point_dict(wild_points: Any) -> bool:
    """A dict of explicit frequency lists per coupling (as opposed to per-coupling modes)."""
    return isinstance(wild_points, Mapping) and all(
        not isinstance(v, str) for v in wild_points.values()
    )


def wild_point_option(wild_points: Any, key: tuple[str, str]) -> tuple[Any, bool]:
    """``wild_points`` of a fit for one coupling: what :func:`prepare_coupling` takes, and
    whether the model-based wild-point search runs after the fit: only where this coupling's
    mode is ``"auto"`` (a dict of per-coupling modes defaults to ``"auto"`` for couplings it
    does not name)."""
    modes = isinstance(wild_points, Mapping) and not _is_point_dict(wild_points)
    wp = per_coupling(wild_points, key, "auto") if modes else wild_points
    return wp, isinstance(wp, str) and wp == "auto"


def prepare_coupling(
    hydro: xr.Dataset,
    influenced: str,
    radiating: str,
    *,
    added_mass_inf: float,
    band: Any = None,
    wild_points: Any = "auto",
    negative_damping_tolerance: float = NEGATIVE_DAMPING_TOLERANCE,
    keep_points: Any = None,
) -> PreparedCoupling:
    """Band, wild points and K(jω) of one coupling.

    Parameters
    ----------
    hydro
        The data model (:mod:`cummins.hydro`).
    influenced, radiating
        DOF names.
    added_mass_inf
        A∞ of this coupling [SI].
    band
        (ω_min, ω_max) [rad/s], a dict of them per coupling, or None (all data).
    wild_points
        ``"auto"``: drop the irregular frequencies found in the diagonal damping of every DOF
        (:func:`irregular_frequencies`; from the first one up when there are several);
        ``"none"``: keep every point of the band; a sequence of frequencies [rad/s] (or a
        dict of them per coupling): drop exactly those.
    keep_points
        Frequencies [rad/s] (a list, or a dict of them per coupling) that the automatic
        rules of ``"auto"`` never drop (the user's judgement over the rules').

    Returns
    -------
    PreparedCoupling
    """
    names = _dofs(hydro)
    for d in (influenced, radiating):
        if d not in names:
            raise FitError(f"unknown DOF {d!r}; the data have {names}")
    i, j = names.index(influenced), names.index(radiating)
    w = hydro[DIM_OMEGA].values
    A = hydro["added_mass"].values[:, i, j]
    B = hydro["radiation_damping"].values[:, i, j]
    key = (influenced, radiating)
    b = band_of(band, key)
    in_band = np.ones(w.size, bool) if b is None else (w >= b[0]) & (w <= b[1])
    if not in_band.any():
        raise FitError(
            f"coupling {key}: no data frequency lies in the band {b} rad/s (the data cover "
            f"{w.min():.4g}..{w.max():.4g} rad/s)"
        )
    keep = in_band.copy()
    dropped: list[tuple[float, str]] = []
    corrections: list[dict[str, Any]] = []
    if isinstance(wild_points, str):
        if wild_points == "auto":
            # Irregular frequencies belong to the body (the interior eigen-frequencies of its
            # waterplane), not to one DOF: every diagonal damping is examined.
            cut, flagged = _irregular_for_coupling(_without_spurious(hydro, in_band),
                                                   negative_damping_tolerance, in_band, key)
            reasons = dict(flagged)
            kept = set(_explicit_points(w, keep_points, key)) if keep_points is not None else set()
            for m in np.where(in_band)[0]:
                if m in kept:
                    continue
                wm = float(w[m])
                if cut is not None and wm >= cut:
                    why = reasons.get(wm, f"above the first irregular frequency {cut:.4g} rad/s "
                                      "(several found; data above it are not trusted)")
                elif wm in reasons:
                    why = reasons[wm]
                else:
                    continue
                keep[m] = False
                dropped.append((wm, why))
            A, B, corrections = _take_out_spurious(hydro, w, A, B, in_band, keep, kept, key,
                                                   dropped)
            if 2 * len(dropped) > int(in_band.sum()):
                # the rules are for a few bad points: when they would take most of the band,
                # the data are wrong in a way they do not describe, and saying "irregular
                # frequency" for it would hide that
                first = "; ".join(f"{a:.4g} rad/s: {b}" for a, b in sorted(dropped)[:3])
                raise FitError(
                    f"coupling {key}: the automatic data checks would drop {len(dropped)} of "
                    f"the {int(in_band.sum())} frequencies of the band, a majority, so they "
                    f"are not describing a few bad points (first: {first}); check the data "
                    "(reciprocity, inter-body terms, units), or choose the points yourself: "
                    "wild_points='none', a list of frequencies to drop, a band, or keep_points")
        elif wild_points != "none":
            raise FitError(
                f"wild_points must be 'auto', 'none' or a list of frequencies, got {wild_points!r}"
            )
    else:
        for m in _explicit_points(w, wild_points, key):
            if keep[m]:
                keep[m] = False
                dropped.append((float(w[m]), "given by the user"))
    if keep.sum() < 2:
        raise FitError(f"coupling {key}: fewer than 2 frequencies left after band and wild points")
    bw = w[in_band]
    return PreparedCoupling(
        omega=w[keep],
        added_mass=A[keep],
        damping=B[keep],
        K=kernel_response(w[keep], A[keep], B[keep], added_mass_inf),
        band=(float(bw.min()), float(bw.max())),
        dropped=tuple(sorted(dropped)),
        corrections=tuple(corrections),
    )


def _take_out_spurious(hydro: xr.Dataset, w: np.ndarray, A: np.ndarray, B: np.ndarray,
                       in_band: np.ndarray, keep: np.ndarray, kept: set[int],
                       key: tuple[str, str], dropped: list[tuple[float, str]]
                       ) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """A and B of one coupling with its group's spurious resonances subtracted from K; the
    points where a correction exceeds SPURIOUS_DROP of the scale are dropped (``keep`` and
    ``dropped`` are updated in place, except for the user's ``kept`` points)."""
    from .spurious import SPURIOUS_DROP

    found = spurious_for_coupling(hydro, in_band, key)
    pk = key if found and key in found[0].scales else (key[1], key[0])
    if not found or pk not in found[0].scales:
        return A, B, []
    sc = found[0].scales[pk]
    reasons = dict(dropped)
    total = np.zeros(w.size, complex)
    records = []
    for r in found:
        t = r.term(key, w)
        total += t
        big = in_band & (np.abs(t) > SPURIOUS_DROP * sc)
        for m in np.flatnonzero(big):
            if m in kept:
                continue
            reasons[float(w[m])] = (f"{r.describe()}; the correction here is "
                                    f"{abs(t[m]) / sc:.0%} of the coupling's scale, more than "
                                    "the data can be trusted with")
            keep[m] = False
        rest = keep & (np.abs(t) > 1e-3 * sc)
        c = r.residues[pk]
        records.append({"omega": r.omega, "sigma": r.sigma, "zeta": r.zeta,
                        "residue": [float(c.real), float(c.imag)], "depth": r.depth,
                        "strongest": r.strongest, "beyond_data": r.beyond,
                        "max_correction": float(np.abs(t[keep]).max() / sc) if keep.any() else 0.0,
                        "points_corrected": int(rest.sum())})
    dropped[:] = sorted(reasons.items())
    A, B = _minus_term(w, A, B, total)
    return A, B, records


def _minus_term(w: np.ndarray, A: np.ndarray, B: np.ndarray, t: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """A and B of one coupling with a term t(jω) of K = B + jω(A − A∞) taken out."""
    dA = np.where(w > 0, t.imag / np.where(w > 0, w, 1.0), 0.0)
    return A - dA, B - t.real


def residual_outliers(
    K: np.ndarray,
    K_hat: np.ndarray,
    *,
    sigmas: float = OUTLIER_SIGMAS,
    floor: float = OUTLIER_FLOOR,
    max_fraction: float = 0.05,
) -> np.ndarray:
    """Indices of points that the fitted model misses far more than all the others.

    A point is an outlier when |K − K̂| exceeds ``sigmas`` robust standard deviations
    (1.4826 × median |K − K̂|, which a few wild points do not inflate) and ``floor`` × max|K|.
    A wild point or a narrow spike (an irregular frequency that did not make the damping
    negative) is not representable by a stable low-order model, while a genuine resonance is.
    """
    r = np.abs(np.asarray(K) - np.asarray(K_hat))
    scale = 1.4826 * float(np.median(r))
    thr = max(sigmas * scale, floor * float(np.abs(K).max()))
    bad = r > thr
    # A wild point is isolated: a run of flagged neighbours means the model, not the data,
    # is at fault there, and those points are kept. At most max_fraction of the points go.
    isolated = bad.copy()
    isolated[1:] &= ~bad[:-1]
    isolated[:-1] &= ~bad[1:]
    idx = np.where(isolated)[0]
    cap = max(1, int(max_fraction * r.size))
    return np.sort(idx[np.argsort(r[idx])[::-1][:cap]])
