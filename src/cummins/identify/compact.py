"""Compact MIMO realisation: common poles for all couplings of a group of coupled DOFs.

The per-coupling fits of sections 8.1–8.4 give every K̂_ij its own poles, and the MIMO model
(20) is the block-diagonal union of their realisations (each off-diagonal coupling realised
twice, once per side of the diagonal). The couplings of one body radiate the same waves, so
their resonances are shared: fitting them jointly with one set of poles per group of coupled
DOFs (surge–heave–pitch, sway–roll–yaw, ...) needs n states per DOF of the group instead of
the sum of the per-coupling orders.

The poles are found by vector fitting (Gustavsen & Semlyen 1999, "relaxed" pole
relocation with the fast QR reduction per coupling), with the constraints of Table 2 kept:
every K̂_ij is strictly proper with relative degree one (K̂ = Σ r_k/(s − p_k), no direct
term), has its zero at s = 0 (Σ r_k/p_k = 0, built into the parametrisation), and is stable
(unstable poles are reflected). K̂_ij = K̂_ji exactly (one set of residues per pair).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import scipy.linalg
import xarray as xr

from .._threads import single_blas_thread
from ..conventions import DIM_INFLUENCED, DIM_OMEGA, DIM_RADIATING
from ..errors import FitError, HydroDataError
from ..hydro import nonzero_couplings
from ..kernels import kernel_response
from ..models import RadiationFit, RadiationModel
from ..realize import radiation_model
from ..records import ModelInfo
from ..validate.guard import peak_response
from ..validate.metrics import fit_metrics
from .core import GUARD_FACTOR

__all__ = ["fit_compact"]

log = logging.getLogger(__name__)

#: Peak guard: max|K̂(jω)| ≤ PEAK_GUARD max|K(jω_data)| per coupling, the peak found on the dense
#: grid, at the group's resonances and by local maximisation (:func:`.guard.peak_response`).
PEAK_GUARD = GUARD_FACTOR


# --------------------------------------------------------------------------------------------
# pole-residue basis in real form
# --------------------------------------------------------------------------------------------


def _sort_poles(p: np.ndarray) -> np.ndarray:
    """Real poles, then one representative (Im > 0) per complex pair."""
    tol = 1e-10 * max(np.abs(p).max(), 1.0)
    real = np.sort(p[np.abs(p.imag) <= tol].real).astype(complex)
    cplx = p[p.imag > tol]
    return np.concatenate([real, cplx[np.argsort(cplx.imag)]])


def _full(poles: np.ndarray) -> np.ndarray:
    """All poles, conjugates included."""
    return np.concatenate([poles, np.conj(poles[poles.imag != 0])])


def _n_states(poles: np.ndarray) -> int:
    return int(sum(1 if abs(q.imag) == 0 else 2 for q in poles))


def _basis(s: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Real basis functions φ_k(s), shape (len(s), n_states).

    A real pole a gives 1/(s − a); a pair a, ā gives 1/(s − a) + 1/(s − ā) and
    j/(s − a) − j/(s − ā), so K̂ = Σ c_k φ_k with real c has residues c1 − j c2 at a.
    """
    s = np.asarray(s)
    poles = np.asarray(poles)
    real = poles.imag == 0
    # column of each pole's first basis function (a pair takes two), in the poles' order
    width = np.where(real, 1, 2)
    at = np.concatenate([[0], np.cumsum(width)[:-1]]).astype(int)
    out = np.empty((s.size, int(width.sum())), dtype=complex)
    out[:, at[real]] = 1.0 / (s[:, None] - poles[real].real[None, :])
    pc = poles[~real]
    u, v = 1.0 / (s[:, None] - pc[None, :]), 1.0 / (s[:, None] - np.conj(pc)[None, :])
    out[:, at[~real]] = u + v
    out[:, at[~real] + 1] = 1j * u - 1j * v
    return out


def _peak(poles: np.ndarray, c: np.ndarray, ws: float) -> float:
    """max|K̂(jω)| [SI] of Σ c_k φ_k(jω/ws) over ω > 0 (:func:`.guard.peak_response`)."""
    pk, _ = peak_response(lambda w: _basis(1j * w / ws, poles) @ c, _full(poles) * ws)
    return pk


def _realisation(poles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) with c (sI − A)⁻¹ b = Σ c_k φ_k(s) for the real basis of :func:`_basis`."""
    n = _n_states(poles)
    A = np.zeros((n, n))
    b = np.zeros(n)
    k = 0
    for a in poles:
        if a.imag == 0:
            A[k, k] = a.real
            b[k] = 1.0
            k += 1
        else:
            # φ1 = 2(s − σ)/((s−σ)² + ω²), φ2 = −2ω/((s−σ)² + ω²) with a = σ + jω
            s_, w_ = a.real, a.imag
            A[k : k + 2, k : k + 2] = [[s_, w_], [-w_, s_]]
            b[k : k + 2] = [2.0, 0.0]
            k += 2
    return A, b


def _start_poles(n: int, w_lo: float, w_hi: float) -> np.ndarray:
    """n/2 lightly damped pairs log-spaced over the band (one real pole if n is odd)."""
    m = n // 2
    wi = np.geomspace(w_lo, w_hi, m) if m > 1 else np.array([np.sqrt(w_lo * w_hi)])
    p = list(-wi / 10.0 + 1j * wi)
    if n % 2:
        p = [complex(-np.sqrt(w_lo * w_hi), 0.0)] + p
    return np.array(p, dtype=complex)


def _stabilise(p: np.ndarray) -> np.ndarray:
    p = p.copy()
    bad = p.real >= 0
    p[bad] = -np.abs(p[bad].real) - 1e-6 * np.abs(p[bad]) + 1j * p[bad].imag
    return p


# --------------------------------------------------------------------------------------------
# vector fitting of one group of couplings
# --------------------------------------------------------------------------------------------


def _zero_nullspace(poles: np.ndarray) -> np.ndarray:
    """Basis N of the residues c with K̂(0) = Σ c_k φ_k(0) = 0 (Table 2, property 1)."""
    row = _basis(np.array([0.0 + 0.0j]), poles).real
    return scipy.linalg.null_space(row / np.linalg.norm(row))


def _relocate(
    s: np.ndarray, data: list[tuple[np.ndarray, np.ndarray]], poles: np.ndarray
) -> np.ndarray:
    """One relaxed vector-fitting step: new common poles from all couplings at once.

    For each coupling c, σ(s) K_c(s) ≈ Σ r_ck φ_k(s) with σ(s) = d̃ + Σ r̃_k φ_k(s); the rows of
    the QR factor belonging to the σ unknowns are stacked over couplings (fast VF), with the
    relaxation Σ Re σ(jω_l) = N_ω fixing the scale. The new poles are the zeros of σ.
    """
    Phi = _basis(s, poles)
    n = Phi.shape[1]
    N = _zero_nullspace(poles)
    PhiN = Phi @ N
    k = PhiN.shape[1]
    mats = []
    for idx, K in data:
        w = 1.0 / max(float(np.linalg.norm(K)), 1e-300)
        Kc = K * w
        # unknowns: y (n−1, numerator in the null space), r̃ (n), d̃ (1)
        M = np.hstack([PhiN[idx], -Kc[:, None] * Phi[idx], -Kc[:, None]])
        mats.append(np.vstack([M.real, M.imag]))
    # only R (Q is never formed), one batched QR per size of the couplings' frequency sets:
    # the same factorisations as one by one, in fewer calls
    Rs: list[np.ndarray] = [np.zeros(0)] * len(mats)
    for size in sorted({m.shape[0] for m in mats}):
        same = [c for c, m in enumerate(mats) if m.shape[0] == size]
        for c, R in zip(same, np.linalg.qr(np.stack([mats[c] for c in same]), mode="r"),
                        strict=True):
            Rs[c] = R
    rows = [R[k:, k:] for R in Rs]
    rhs = [np.zeros(R.shape[0] - k) for R in Rs]
    # relaxation row: Σ_l Re σ(jω_l) = len(s), scaled like the rest
    scale = np.sqrt(sum(np.sum(r**2) for r in rows)) / len(s)
    relax = np.concatenate([Phi.real.sum(axis=0), [float(len(s))]]) * scale
    Mall = np.vstack(rows + [relax[None, :]])
    ball = np.concatenate(rhs + [[len(s) * scale]])
    sol, *_ = np.linalg.lstsq(Mall, ball, rcond=None)
    rt, d = sol[:n], sol[n]
    if abs(d) < 1e-8:
        d = 1e-8 if d >= 0 else -1e-8
    A, b = _realisation(poles)
    Z = A - np.outer(b, rt) / d
    newp = np.linalg.eigvals(Z)
    return _sort_poles(_stabilise(newp))


def _residues(s: np.ndarray, K: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Least-squares residues c (real basis) with K̂(0) = 0, for fixed poles."""
    Phi = _basis(s, poles)
    N = _zero_nullspace(poles)
    M = Phi @ N
    Mr = np.vstack([M.real, M.imag])
    y, *_ = np.linalg.lstsq(Mr, np.concatenate([K.real, K.imag]), rcond=None)
    return N @ y


def _fit_group(
    s: np.ndarray, data: list[tuple[np.ndarray, np.ndarray]], n: int, w_lo: float, w_hi: float,
    iterations: int,
) -> tuple[np.ndarray, list[np.ndarray]]:
    poles = _sort_poles(_start_poles(n, w_lo, w_hi))
    for it in range(iterations):
        newp = _relocate(s, data, poles)
        if _n_states(newp) != n:
            break
        moved = float(
            np.max(np.abs(np.sort_complex(_full(newp)) - np.sort_complex(_full(poles))))
            / np.abs(poles).max()
        )
        poles = newp
        log.debug("fit_compact: order %d, iteration %d, pole change %.2e", n, it, moved)
        if moved < 1e-10:
            break
    res = [_residues(s[idx], K, poles) for idx, K in data]
    return poles, res


# --------------------------------------------------------------------------------------------
# public entry point
# --------------------------------------------------------------------------------------------


def _components(nz: np.ndarray) -> list[list[int]]:
    import scipy.sparse.csgraph

    ncomp, lab = scipy.sparse.csgraph.connected_components(nz | nz.T)
    return [sorted(np.flatnonzero(lab == k).tolist()) for k in range(ncomp)]


@single_blas_thread
def fit_compact(
    hydro: xr.Dataset,
    *,
    reference: RadiationFit | None = None,
    order: int | Mapping[tuple[str, ...], int] | str = "auto",
    tolerance: float = 0.01,
    max_order: int = 40,
    iterations: int = 30,
    band: tuple[float, float] | None = None,
    dofs: Sequence[str] | None = None,
    reference_factor: float = 1.0,
    min_order: int = 2,
    warn_targets: bool = True,
    order_step: int = 1,
    predict_order: bool = False,
) -> RadiationModel:
    """MIMO fluid-memory model with common poles per group of coupled DOFs (issue 8).

    Parameters
    ----------
    hydro
        Hydrodynamic data with ``added_mass_inf`` (A∞ known).
    reference
        A per-coupling :class:`RadiationFit` to compare with: each coupling is then fitted on
        the frequencies that coupling used, and ``order="auto"`` raises the common order of a
        group until every coupling of it is at least as accurate (relerrK) as the reference.
        Its A∞ is used.
    order
        ``"auto"``, an int (real states per DOF, the same for every group) or a dict
        ``{group DOF names (tuple): n}``.
    tolerance
        Without a reference, the relerrK every coupling must reach for ``"auto"``.
    max_order
        Highest common order tried per group.
    iterations
        Cap on vector-fitting pole relocations per order.
    band
        (ω_min, ω_max) [rad/s] of the data used when there is no reference.
    dofs
        DOFs to model (default all).
    min_order
        Lowest common order tried by ``"auto"``.
    reference_factor
        With a reference, ``"auto"`` aims at ``reference_factor`` × the reference's relerrK
        per coupling (< 1 leaves room for a later passivity enforcement).
    warn_targets
        Log a warning when a group misses its targets (False: a debug message, for callers
        that try several variants and keep the best, as the MIMO passivity step does).
    order_step
        With ``"auto"``, try every ``order_step``-th order from ``min_order``, then the
        orders skipped below the first that meets the targets (the same order as trying
        every one wherever meeting the targets is monotone in the order, in fewer fits).
    predict_order
        With ``"auto"``, after two orders that miss their targets, jump to the order where
        the worst relerrK / target, taken as geometric in the order, reaches 1 (at most four
        ``order_step`` steps on), then bisect the orders skipped below the first that meets
        the targets: the same order as without, in fewer fits, wherever meeting the targets
        is monotone in the order.

    Returns
    -------
    RadiationModel
        States grouped by radiating DOF (n per DOF of its group), ``blocks[(i, j)]`` the
        state range of column j read by row i, ``info`` with ``groups`` (DOFs, order, poles),
        ``per_coupling`` metrics (R2A, R2B, relerrK, relerrA, relerrB, and the reference's
        relerrK and order when given), ``n_states`` and ``reference_states`` (the states of
        the per-coupling realisation, :func:`cummins.realize.radiation_model`).

    Notes
    -----
    Goes beyond the paper, which fits each K̂_ik on its own (12). Only the upper triangle is
    fitted (K_ij, i <= j, or (K_ij + K_ji)/2 when the reference fitted both sides): a compact
    model is reciprocal by construction. Metrics are measured against the raw data of each
    side that the reference fitted.
    Each coupling's residual is weighted by 1/||K_ij|| so that the common poles serve the
    relative accuracy of all couplings. Orders are counted in real states per DOF; complex
    pole pairs make even orders the natural steps.
    """
    sub, use, w_all, Am, Bm, ainf, Ks = _compact_data(hydro, reference, dofs)
    nd = len(use)
    pairs = _compact_pairs(sub, use, w_all, reference, band)
    nz = np.zeros((nd, nd), dtype=bool)
    for i, j in pairs:
        nz[i, j] = True
    groups = [g for g in _components(nz) if any((i, j) in pairs for i in g for j in g)]

    wl = [w_all[idx] for idx in pairs.values()]
    w_lo = min(float(x.min()) for x in wl)
    w_hi = max(float(x.max()) for x in wl)
    ws = float(np.sqrt(w_lo * w_hi))  # frequency normalisation: s̃ = s / ws

    group_results = []
    for g in groups:
        gp = [(i, j) for (i, j) in pairs if i in g and j in g]
        gname = tuple(use[k] for k in g)
        target = _targets(gp, use, reference, reference_factor, tolerance)
        # union of the frequencies of the group, each coupling with its own subset
        gidx = np.unique(np.concatenate([pairs[p] for p in gp]))
        s = 1j * w_all[gidx] / ws
        data = [(np.searchsorted(gidx, pairs[p]), Ks[pairs[p], p[0], p[1]]) for p in gp]
        orders = _group_orders(order, gname, [tuple(use[k] for k in gg) for gg in groups],
                               min_order, max_order)
        # per coupling, 2n real unknowns in each relocation (numerator in the null space of
        # K̂(0) = 0, σ's residues and constant) against 2 N_ω real equations
        n_data = min(int(np.size(li)) for li, _ in data)
        if not any(n <= n_data for n in orders):
            raise FitError(
                f"common-pole fit of {', '.join(gname)}: its couplings have only {n_data} "
                f"frequencies, which cannot determine a common order of {min(orders)} or more "
                "per DOF; supply more frequencies or a lower order")
        orders = [n for n in orders if n <= n_data]
        n, poles, res, errs, ok, peak_ok = _fit_group_order(
            s, data, gp, gname, target, orders, (w_lo / ws, w_hi / ws, ws), iterations,
            order_step, predict_order)
        if not ok:
            (log.warning if warn_targets else log.debug)(
                "fit_compact: group %s did not reach its targets by order %d (relerrK %s)",
                gname, n, errs,
            )
        group_results.append((g, gname, gp, n, poles, res, data, gidx, errs, ok, peak_ok))

    A, B, col_range, col_real, state_dof = _assemble_columns(group_results, nd, ws)
    C = np.zeros((nd, A.shape[0]))
    blocks: dict[tuple[str, str], tuple[int, int]] = {}
    per: dict[str, dict[str, Any]] = {}
    for _g, _gname, gp, n, _poles, res, _data, _gidx, _errs, _ok, _peak_ok in group_results:
        for (i, j), c in zip(gp, res, strict=True):
            # basis in s̃ = s/ws: φ_k(s̃) = ws φ_k(s) with the physical poles ⇒ c_phys = ws c
            cphys = c * ws
            for a, b in ((i, j), (j, i)):
                s0, s1 = col_range[b]
                C[a, s0:s1] = cphys
                blocks[(use[a], use[b])] = (s0, s1)
            per.update(_coupling_metrics((i, j), n, cphys, col_real[j], pairs[(i, j)], use,
                                         w_all, Am, Bm, ainf, reference))
    ref_states = int(radiation_model(reference).n_states) if reference is not None else None
    info = ModelInfo(
        method="compact (common poles per DOF group, vector fitting)",
        groups=_group_info(group_results, ws), per_coupling=per, n_states=int(A.shape[0]),
        reference_states=ref_states, frequency_scale=ws,
    )
    return RadiationModel(
        A=A, B=B, C=C, D=np.zeros((nd, nd)), dofs=tuple(use),
        state_dof=np.array(state_dof, dtype=int), blocks=blocks, passive=None, info=info,
    )


def _group_info(group_results: list[tuple[Any, ...]], ws: float) -> list[dict[str, Any]]:
    """``info["groups"]`` of :func:`fit_compact`: DOFs, order, targets met and poles [rad/s]."""
    return [
        {
            "dofs": list(gname),
            "order": int(n),
            "targets_met": bool(ok),
            "peak_guard": bool(peak_ok),
            "poles": [[float(p.real * ws), float(p.imag * ws)] for p in poles],
        }
        for _g, gname, _gp, n, poles, _res, _data, _gidx, _errs, ok, peak_ok in group_results
    ]


def _compact_data(
    hydro: xr.Dataset, reference: RadiationFit | None, dofs: Sequence[str] | None
) -> tuple[Any, ...]:
    """(the data of the DOFs used, their names, ω, A, B, A∞, K with K reciprocal)."""
    if "added_mass_inf" not in hydro:
        raise HydroDataError(
            "fit_compact needs A∞ in the data (added_mass_inf); identify it first "
            "(fit_radiation(ainf='estimate'))"
        )
    names = [str(d) for d in hydro[DIM_INFLUENCED].values]
    use = list(names) if dofs is None else [str(d) for d in dofs]
    for d in use:
        if d not in names:
            raise HydroDataError(f"fit_compact: DOF {d!r} not in the data {names}")
    sub = hydro.sel({DIM_INFLUENCED: use, DIM_RADIATING: use})
    w_all = np.asarray(sub[DIM_OMEGA].values, dtype=float)
    Am = sub["added_mass"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values
    Bm = sub["radiation_damping"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values
    ainf = (
        np.asarray(reference.added_mass_inf, dtype=float)[np.ix_(
            [reference.dofs.index(d) for d in use], [reference.dofs.index(d) for d in use]
        )]
        if reference is not None
        else np.asarray(sub["added_mass_inf"].values, dtype=float)
    )
    # the model is reciprocal: it fits the upper triangle K_ij (i <= j) as a symmetric
    # per-coupling fit does, or the symmetric part (K_ij + K_ji)/2 when the reference fitted
    # both sides separately (non-reciprocal data)
    if reference is not None and not reference.symmetric:
        As = 0.5 * (Am + np.swapaxes(Am, 1, 2))
        Bs = 0.5 * (Bm + np.swapaxes(Bm, 1, 2))
    else:
        As, Bs = Am, Bm
    Ks = kernel_response(w_all, As, Bs, ainf)
    return sub, use, w_all, Am, Bm, ainf, Ks


def _compact_pairs(
    sub: xr.Dataset, use: list[str], w_all: np.ndarray, reference: RadiationFit | None,
    band: tuple[float, float] | None,
) -> dict[tuple[int, int], np.ndarray]:
    """Which couplings (i <= j) are fitted, on which frequencies (indices into ``w_all``)."""
    nd = len(use)
    if reference is not None:
        pairs = {}
        for i in range(nd):
            for j in range(i, nd):
                cf = reference.get(use[i], use[j])
                if cf is None:
                    cf = reference.couplings.get((use[j], use[i]))
                if cf is not None:
                    idx = np.flatnonzero(np.isin(np.round(w_all, 12), np.round(cf.omega, 12)))
                    if idx.size < cf.omega.size:
                        raise HydroDataError(
                            f"fit_compact: the reference coupling {cf.key} used frequencies that "
                            "are not in hydro; pass the dataset the reference was fitted to"
                        )
                    pairs[(i, j)] = idx
    else:
        nzp = set(nonzero_couplings(sub))
        lo, hi = (w_all.min(), w_all.max()) if band is None else band
        idx = np.flatnonzero((w_all >= lo) & (w_all <= hi))
        pairs = {
            (i, j): idx
            for i in range(nd)
            for j in range(i, nd)
            if (use[i], use[j]) in nzp or (use[j], use[i]) in nzp
        }
    if not pairs:
        raise FitError("fit_compact: no non-zero coupling to fit")
    return pairs


def _targets(gp: list[tuple[int, int]], use: list[str], reference: RadiationFit | None,
             reference_factor: float, tolerance: float) -> dict[tuple[int, int], float]:
    """The relerrK each coupling of a group must reach: the reference's (both sides), or
    ``tolerance``."""
    target = {}
    for i, j in gp:
        if reference is not None:
            sided = [reference.couplings.get((use[a], use[b])) for a, b in ((i, j), (j, i))]
            cfs = [c for c in sided if c is not None]
            if not cfs:
                fallback = reference.get(use[i], use[j])
                # pairs holds only the couplings the reference fitted (built above)
                assert fallback is not None
                cfs = [fallback]
            # the symmetric model must beat the reference on both sides of the diagonal;
            # against the symmetrised data the asymmetry of the data is not counted, so
            # the target is tightened by it below when the data are checked
            target[(i, j)] = reference_factor * float(
                min(c.metrics.get("relerrK", tolerance) for c in cfs)
            )
        else:
            target[(i, j)] = tolerance
    return target


def _group_orders(order: Any, gname: tuple[str, ...], known: list[tuple[str, ...]],
                  min_order: int, max_order: int) -> list[int]:
    """The orders to try for the group ``gname`` (``known``: the names of every group)."""
    if isinstance(order, str):
        if order != "auto":
            raise FitError(f"order must be 'auto', an int or a dict, got {order!r}")
        return list(range(max(2, int(min_order)), max_order + 1))
    if isinstance(order, Mapping):
        if gname not in order:
            raise FitError(f"order: no entry for the DOF group {gname}; groups are {known}")
        return [int(order[gname])]
    return [int(order)]


def _fit_group_order(
    s: np.ndarray, data: list[tuple[np.ndarray, np.ndarray]], gp: list[tuple[int, int]],
    gname: tuple[str, ...], target: dict[tuple[int, int], float], orders: list[int],
    scales: tuple[float, float, float], iterations: int, step: int = 1,
    predict: bool = False,
) -> tuple[Any, ...]:
    """(n, poles, residues, relerrK per coupling, targets met, peak guard met) of the lowest
    of ``orders`` that meets every target and the peak guard, else of the last one.
    ``scales`` = (ω_lo/ws, ω_hi/ws, ws).

    With ``step`` > 1 every ``step``-th order is tried, then the ones skipped below the first
    that meets its targets, lowest first: the same order as trying them all wherever meeting
    the targets is monotone in the order (each order is fitted from its own cold start, so a
    fit does not depend on which orders were tried before it). ``predict``: see
    :func:`_search_orders`."""
    lo, hi, ws = scales

    def peak_ok(poles: np.ndarray, res: list[np.ndarray]) -> bool:
        return all(_peak(poles, c, ws) <= PEAK_GUARD * np.abs(K).max()
                   for (_, K), c in zip(data, res, strict=True))

    def judged(n: int) -> tuple[Any, ...]:
        poles, res = _fit_group(s, data, n, lo, hi, iterations)
        errs = {}
        for p, (li, K), c in zip(gp, data, res, strict=True):
            kh = _basis(s[li], poles) @ c
            errs[p] = float(np.linalg.norm(kh - K) / np.linalg.norm(K))
        # the peak guard (a dense-grid search per coupling, a third of an order's cost) only
        # for an order that meets every target, or for the last one, whose verdict is reported
        met = all(errs[p] <= target[p] for p in gp)
        pk = peak_ok(poles, res) if met else None
        log.info("fit_compact: group %s order %d relerrK %s peak_ok %s", gname, n, errs,
                 "not needed" if pk is None else pk)
        return (n, poles, res, errs, bool(met and pk), pk)

    def worst(r: tuple[Any, ...]) -> float:
        # a target of 0 (an exact reference) is met only by an exact fit
        return max(r[3][p] / target[p] if target[p] > 0 else (np.inf if r[3][p] > 0 else 0.0)
                   for p in gp)

    best = _search_orders(judged, orders, max(1, int(step)), predict, worst)
    assert best is not None
    if best[5] is None:
        best = (*best[:5], peak_ok(best[1], best[2]))
    return best


def _search_orders(judged: Any, orders: list[int], step: int, predict: bool,
                   worst: Any) -> tuple[Any, ...]:
    """The result of ``judged(n)`` for the lowest of ``orders`` that meets its targets
    (element 4 true), else for the last one: every ``step``-th order from the first, then
    the ones skipped below the first that meets them, by bisection (the same order as trying
    all wherever meeting the targets is monotone in the order).

    ``predict``: after two orders that miss, the next is where the worst relerrK / target
    (``worst(result)``), taken as geometric in the order through the last two, reaches 1 (at
    most 4 steps on): two cylinders' surge-heave-pitch reads 30, 12, 5.2, 3.7, 1.3, 0.77 at
    orders 12-22 (step 2), and the prediction after 12 and 14 is 19.6, then after 14 and 20
    20.6: 5 fits (12, 14, 20, 22, 21) instead of 7 for the same order 22."""
    grid = list(range(0, len(orders), step))
    if grid[-1] != len(orders) - 1:
        grid.append(len(orders) - 1)
    seen: dict[int, tuple[Any, ...]] = {}
    hist: list[tuple[int, float]] = []
    at = 0
    while True:
        k = grid[at]
        seen[k] = best = judged(orders[k])
        if best[4] or at == len(grid) - 1:
            break
        r = worst(best)
        hist.append((orders[k], r))
        nxt = at + 1
        if predict and len(hist) >= 2 and hist[-2][1] > r > 1.0:
            (n1, r1), (n2, r2) = hist[-2:]
            target_n = n2 + np.log(r2) * (n2 - n1) / np.log(r1 / r2)
            while (nxt < len(grid) - 1 and nxt < at + 4
                   and orders[grid[nxt]] < target_n):
                nxt += 1
        at = nxt
    if best[4]:
        # the orders skipped between the last that missed and it: bisection
        lo, hi = max((i for i in seen if i < k), default=-1), k
        while hi - lo > 1:
            mid = (lo + hi) // 2
            alt = judged(orders[mid])
            if alt[4]:
                best, hi = alt, mid
            else:
                lo = mid
    return best


def _assemble_columns(group_results: list[tuple[Any, ...]], nd: int, ws: float) -> tuple[Any, ...]:
    """(A, B, state range per radiating DOF, (A_j, b_j) per radiating DOF, DOF of each state):
    per radiating DOF j (DOF order), the n states of its group's poles."""
    A_blocks, B_cols, state_dof = [], [], []
    col_range: dict[int, tuple[int, int]] = {}
    col_real: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    n_tot = 0
    gof = {k: gr for gr in group_results for k in gr[0]}
    for j in range(nd):
        if j not in gof:
            continue
        _, _, _, n, poles, *_ = gof[j]
        Ar, br = _realisation(poles * ws)  # back to physical frequency
        col_range[j] = (n_tot, n_tot + Ar.shape[0])
        col_real[j] = (Ar, br)
        A_blocks.append(Ar)
        B_cols.append((j, br))
        state_dof += [j] * Ar.shape[0]
        n_tot += Ar.shape[0]
    A = scipy.linalg.block_diag(*A_blocks) if A_blocks else np.zeros((0, 0))
    B = np.zeros((n_tot, nd))
    for j, br in B_cols:
        s0, s1 = col_range[j]
        B[s0:s1, j] = br
    return A, B, col_range, col_real, state_dof


def _coupling_metrics(
    ij: tuple[int, int], n: int, cphys: np.ndarray, real: tuple[np.ndarray, np.ndarray],
    idx: np.ndarray, use: list[str], w_all: np.ndarray, Am: np.ndarray, Bm: np.ndarray,
    ainf: np.ndarray, reference: RadiationFit | None,
) -> dict[str, dict[str, Any]]:
    """The metrics of the model of coupling ``ij`` (residues ``cphys`` on the column
    realisation ``real``), measured against the raw data of each side (what a per-coupling
    fit is judged on): ``{"influenced,radiating": entry}``."""
    i, j = ij
    Ar, br = real
    per: dict[str, dict[str, Any]] = {}
    sides = [(i, j)] if i == j else [(i, j), (j, i)]
    for a, b in sides:
        if reference is not None:
            cf = reference.couplings.get((use[a], use[b]))
            if cf is None and (a, b) != (i, j):
                continue  # a symmetric reference reports the upper triangle only
            if cf is None:
                # (a, b) == (i, j) here; a non-symmetric reference may hold only the
                # (j, i) side, which is the one pairs[(i, j)] was built from
                cf = reference.get(use[a], use[b]) or reference.couplings.get(
                    (use[b], use[a])
                )
            assert cf is not None  # pairs holds only couplings the reference fitted
            wa = cf.omega
            ia = np.flatnonzero(np.isin(np.round(w_all, 12), np.round(wa, 12)))
        else:
            ia = idx
        # one batched LU solve per frequency (the same solves as one by one)
        wk = w_all[ia]
        eye = np.eye(Ar.shape[0])
        M = 1j * wk[:, None, None] * eye[None] - Ar[None]
        kha = np.linalg.solve(M, np.broadcast_to(br.astype(complex)[:, None],
                                                 (wk.size, br.size, 1)))[..., 0] @ cphys
        met = fit_metrics(w_all[ia], Am[ia, a, b], Bm[ia, a, b], ainf[a, b], kha)
        entry: dict[str, Any] = {k: float(v) for k, v in met.items()}
        entry["order"] = int(n)
        entry["CB"] = float(cphys @ br)
        if reference is not None:
            assert cf is not None  # set for this side in the branch above
            entry["reference_relerrK"] = float(cf.metrics.get("relerrK", np.nan))
            entry["reference_order"] = int(cf.order)
        per[f"{use[a]},{use[b]}"] = entry
    return per
