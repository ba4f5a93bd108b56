"""MIMO passivity enforcement on the output matrix C (appendix A.5, beyond the paper).

The smallest change of the residues of every coupling that makes K̂(jω) + K̂(jω)^H ⪰ 0 for
every ω, by exact cutting planes on the semi-infinite constraint, each round certified by the
exact test :func:`cummins.validate.passivity.check_passivity`; and the thorough ``"mimo"``
step on a RadiationFit, which falls back to a common-pole refit
(:func:`cummins.identify.compact.fit_compact`) or extra states where the per-coupling poles
cost too much.

Public functions
----------------
enforce_passivity(model_or_fit, ...)
    MIMO enforcement on the output matrix C.
enforce_radiation_passivity(fit, hydro, ...)
    The thorough MIMO-passive version of a RadiationFit.
compact_couplings(fit, hydro, group, factor)
    The couplings of a group of DOFs re-fitted with common poles.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import scipy.linalg

from .._parallel import run_items
from .._threads import single_blas_thread
from ..errors import FitError, ModelError, PassivityWarning
from ..kernels import kernel_response
from ..realize import as_radiation_model
from ..validate.passivity import (
    RTOL,
    PassivityReport,
    check_passivity,
    dof_scale,
    pole_scale,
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

__all__ = [
    "PassivityEnforcement",
    "enforce_passivity",
    "enforce_radiation_passivity",
    "compact_couplings",
]

log = logging.getLogger(__name__)


# --------------------------------------------------------------------------------------------
# MIMO enforcement: cutting planes on the residues of every coupling
# --------------------------------------------------------------------------------------------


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


def _khat(groups: list[ResidueGroup], x: np.ndarray, nd: int, w: float) -> tuple[np.ndarray, list]:
    """K̂(jω) (nd×nd) and the per-group basis vectors at ω."""
    K = np.zeros((nd, nd), dtype=complex)
    bases = []
    for g, c in zip(groups, split_residues(groups, x), strict=True):
        b = np.linalg.solve(1j * w * np.eye(g.n) - g.A, g.B)
        bases.append(b)
        val = b @ c
        for i, j in g.terms:
            K[i, j] += val
    return K, bases


def _screen_grid(
    groups: list[ResidueGroup], wlo: float, whi: float, wmin: float, wmax: float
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
    :func:`~cummins.validate.passivity.check_passivity` certifies the result.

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
    (see :func:`~cummins.validate.passivity.check_passivity`) get the same cuts. The objective is
    Σ_ij ||K̂_ij − K_ij||² / (||K_ij||² max(relerrK_ij, 10⁻³)²) — each coupling's squared
    relerrK in units of its own value, so the cost is shared in proportion to the accuracy
    each coupling had (the 10 % per-coupling criterion of issue 8). Equalities kept exactly
    (null-space elimination): K̂_ij(0) = 0 for every coupling; for couplings fitted separately
    on both sides of the diagonal also K̂'_ij(0) = K̂'_ji(0) and K̂_ij(t=0⁺) = K̂_ji(t=0⁺),
    without which Φ has a ± pair of eigenvalues of order ω (order 1/ω) at the ends of the axis
    and no passive model exists. A symmetric fit shares one set of residues between K̂_ij and
    K̂_ji, so the symmetry is exact. The programme is solved exactly per round by QR +
    least-distance programming (:func:`~cummins.identify.enforce_siso.enforce_siso_passivity`).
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
            "enforce_passivity: expected a RadiationFit or RadiationModel, got "
            f"{type(model_or_fit).__name__}"
        )
    model0 = as_radiation_model(model_or_fit)
    hydro = fitted_data(fit, hydro)
    before = check_passivity(model0, rtol=rtol)
    nd = len(dofs)
    index = {d: k for k, d in enumerate(dofs)}
    if fit is not None and not before.passive:
        part = _enforce_violating_groups(fit, hydro, before, {
            "max_iter": max_iter, "margin": margin, "rtol": rtol, "project_data": project_data,
            "on_failure": on_failure, "coupling_weights": coupling_weights})
        if part is not None:
            return part

    data, data_passive, data_min = _passivity_data(hydro, fit, dofs, project_data)
    groups = (_fit_groups(fit, index) if fit is not None
              else _model_groups(model_or_fit, index, nd))
    _set_targets(groups, data, fit, dofs, index, coupling_weights)
    cost0 = _costs(groups, None, data, dofs, index)
    if before.passive:
        res_model = with_passive(model0, before)
        return PassivityEnforcement(
            res_model, fit, before, before, cost0, data_passive, data_min, 0, False
        )

    R2, Nc, ytil = _reduced_least_squares(groups)
    x, rep, it, ok = _cutting_planes(groups, nd, dofs, before, R2, Nc, ytil,
                                     max_iter=max_iter, margin=margin, rtol=rtol)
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
            with_passive(model0, before), fit, before, before, cost0, data_passive, data_min,
            it, False
        )
    model1, new_fit, after, cost = _passive_result(model_or_fit, fit, groups, x, data, dofs,
                                                   index, before, rtol)
    return PassivityEnforcement(model1, new_fit, before, after, cost, data_passive, data_min, it,
                                True)


def _enforce_violating_groups(fit: Any, hydro: Any, before: PassivityReport,
                              opts: dict[str, Any]) -> PassivityEnforcement | None:
    """:func:`enforce_passivity` of a RadiationFit on the couplings of its decoupled groups
    that violate, the others kept with their residues; None when every coupling is in them."""
    # only the decoupled groups that violate are changed: the others keep their residues
    bad = set().union(*(set(b) for b in before.band_dofs))
    keep = {k: cf for k, cf in fit.couplings.items() if not (k[0] in bad and k[1] in bad)}
    if not keep:
        return None
    from dataclasses import replace as _replace

    sub = _replace(fit, couplings={k: cf for k, cf in fit.couplings.items() if k not in keep})
    r = enforce_passivity(sub, hydro, **opts)
    merged = _replace(r.fit, couplings={**keep, **r.fit.couplings})
    cost = dict(_costs_unchanged(keep, hydro, fit))
    cost.update(r.cost)
    after = check_passivity(merged, rtol=opts["rtol"]) if r.changed else before
    model1 = with_passive(as_radiation_model(merged), after, extra={
        "mimo_enforcement": {"bands_before": before.to_dict()["bands"], "cost": cost}})
    return PassivityEnforcement(
        model1, merged, before, after, cost, r.data_passive, r.data_min_eig,
        r.iterations, r.changed,
    )


def _passivity_data(hydro: Any, fit: Any, dofs: tuple[str, ...], project_data: bool,
                    ) -> tuple[Any, bool | None, float | None]:
    """(data, data_passive, data_min) of :func:`enforce_passivity`: data = (ω, K, K_target,
    A, B) on ``dofs``, K_target with B(ω) projected onto B ⪰ 0 when ``project_data``; data
    that are not passive are said (PassivityWarning, at the caller of enforce_passivity).
    (None, None, None) without data."""
    if hydro is None:
        return None, None, None
    ainf = None if fit is None else np.asarray(fit.added_mass_inf, dtype=float)
    wd, Kd, Ad, Bd = data_kernel(hydro, dofs, ainf)
    Bp, data_min, negw = psd_projection(Bd)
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
                msg + ("; fitting the nearest passive data (B projected onto B ⪰ 0)"
                       if project_data else ""),
                PassivityWarning,
                stacklevel=3,
            )
        log.info("enforce_passivity: %s", msg)
    Ainf = (
        np.asarray(fit.added_mass_inf, dtype=float)
        if fit is not None
        else np.asarray(hydro["added_mass_inf"].sel(influenced_dof=list(dofs),
                                                    radiating_dof=list(dofs)).values)
    )
    Kt = kernel_response(wd, Ad, Bp if project_data else Bd, Ainf)
    return (wd, Kd, Kt, Ad, Bd), data_passive, data_min


def _fit_groups(fit: Any, index: Mapping[str, int]) -> list[ResidueGroup]:
    """The free residues of a RadiationFit: one group per coupling (realising K̂_ji too when
    the fit is symmetric)."""
    groups: list[ResidueGroup] = []
    for (i, j), cf in fit.couplings.items():
        terms = [(index[i], index[j])]
        if fit.symmetric and i != j:
            terms.append((index[j], index[i]))
        groups.append(ResidueGroup((i, j), cf.A, cf.B[:, 0], cf.C[0].copy(), terms, cf.omega,
                                   np.zeros(0)))
    return groups


def _model_groups(m0: Any, index: Mapping[str, int], nd: int) -> list[ResidueGroup]:
    """The free residues of a RadiationModel: one group per block (i, j), blocks (i, j) and
    (j, i) with identical realisations tied; ModelError when the blocks do not reproduce the
    model."""
    groups: list[ResidueGroup] = []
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
        wmin, wmax = pole_scale(Ab)
        groups.append(
            ResidueGroup((i, j), Ab, Bb, cb, [(index[i], index[j])],
                         np.geomspace(wmin / 10, wmax * 10, 100), np.zeros(0))
        )
    # the groups must reproduce the model exactly (A block diagonal over the blocks' ranges,
    # nothing outside them); columns whose states are shared by several rows (compact
    # models) are fine: each row's part is its own group
    x_chk = np.concatenate([g.c0 for g in groups])
    Ag, Bg, Cg = assemble_groups(groups, x_chk, nd)
    wmin0, wmax0 = pole_scale(m0.A)
    wt = np.geomspace(wmin0 / 3, wmax0 * 3, 7)
    H0 = ss_response(m0.A, m0.B, m0.C, wt)
    Hg = ss_response(Ag, Bg, Cg, wt)
    if not np.allclose(Hg, H0, rtol=1e-8, atol=1e-10 * np.abs(H0).max()):
        raise ModelError(
            "enforce_passivity: this RadiationModel is not a union of per-coupling blocks "
            "(blocks do not reproduce K̂); pass the RadiationFit instead"
        )
    return groups


def _set_targets(groups: list[ResidueGroup], data: Any, fit: Any, dofs: tuple[str, ...],
                 index: Mapping[str, int],
                 coupling_weights: Mapping[tuple[str, str], float] | None) -> None:
    """Each group's frequencies, target K and weight (1 / (||K|| max(relerrK, floor)), times
    its ``coupling_weights`` factor): the data's (their nearest passive version) when there
    are data, the model's own response otherwise."""
    for g in groups:
        i, j = dofs[g.terms[0][0]], dofs[g.terms[0][1]]
        if data is not None:
            wd, Kd, Kt, _, _ = data
            if fit is None:
                g.omega = wd  # a model does not record its fitted band: use all the data
            sel = match_omega(wd, g.omega, g.key)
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


def _reduced_least_squares(groups: list[ResidueGroup]) -> tuple[np.ndarray, ...]:
    """(R2, Nc, ytil): the weighted least squares in the residues, reduced to the null space of
    the equalities (K̂(0) = 0 for every group; equal first-order terms at both ends of the axis
    for separately fitted mirror couplings), for :func:`_solve_cuts`."""
    nvar = sum(g.n for g in groups)
    off = group_offsets(groups)
    Rb = np.zeros((nvar, nvar))
    xstar = np.zeros(nvar)
    eq_rows = []
    for g, o in zip(groups, off, strict=True):
        G = g.basis(g.omega) * g.weight
        M = np.vstack([G.real, G.imag])
        t = np.concatenate([(g.target * g.weight).real, (g.target * g.weight).imag])
        if M.shape[0] < g.n:
            # fewer real equations than residues (a coupling fitted from a handful of
            # frequencies): the data leave some combinations free, and a ridge far below the
            # cost's scale keeps those at the fitted residues
            eps = 1e-6 * max(float(np.linalg.norm(M)), 1e-300)
            M = np.vstack([M, eps * np.eye(g.n)])
            t = np.concatenate([t, eps * np.asarray(g.c0, dtype=float)])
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
    return R2, Nc, ytil


class _Cuts:
    """The cuts of :func:`enforce_passivity` (rows · x ≥ rhs, x the residues of every group):
    exact linear cuts vᴴ Φ(jω; x) v ≥ margin at violation frequencies and on the end terms,
    and the dense-grid screen between rounds that finds where to add them."""

    def __init__(self, groups: list[ResidueGroup], nd: int, margin: float) -> None:
        self.groups, self.nd, self.margin = groups, nd, margin
        self.nvar = sum(g.n for g in groups)
        self.off = group_offsets(groups)
        x0 = np.concatenate([g.c0 for g in groups])
        Af, Bf, Cf = assemble_groups(groups, x0, nd)
        self.scale = dof_scale(Af, Bf, Cf)
        self.wmin_all, self.wmax_all = pole_scale(Af)
        self.wlo = min(float(g.omega.min()) for g in groups)
        self.whi = max(float(g.omega.max()) for g in groups)
        self.rows: list[np.ndarray] = []
        self.rhs: list[float] = []
        # DOFs that some coupling touches (a DOF without any is K̂ = 0 there: Φ = 0 is allowed)
        self.act = np.array(sorted({k for g in groups for t in g.terms for k in t}), dtype=int)
        # Dense-grid screen between rounds: K̂(jω) on a fixed grid is linear in the residues, so
        # the per-group bases are computed once and each round costs a batched eigvalsh; the
        # exact test (a 2n-state pencil: 0.4 s per call for two cylinders, 12 DOFs) runs only
        # once the grid finds no violation, and certifies or hands back the bands the grid
        # missed.
        self.wgrid = _screen_grid(groups, self.wlo, self.whi, self.wmin_all, self.wmax_all)
        self.gbases = [g.basis(self.wgrid) for g in groups]

    def cuts_at(self, x: np.ndarray, wpts: np.ndarray) -> None:
        groups, nd, scale, act, margin = self.groups, self.nd, self.scale, self.act, self.margin
        for w in wpts:
            K, bases = _khat(groups, x, nd, float(w))
            Ks = scale[:, None] * K * scale[None, :]
            Ks = Ks[np.ix_(act, act)]
            lam, V = np.linalg.eigh(Ks + Ks.conj().T)
            shape = min(1.0, (w / self.wlo) ** 2, (self.whi / w) ** 2)
            for k in np.flatnonzero(lam < margin * shape)[:3]:
                u = np.zeros(nd, dtype=complex)
                u[act] = scale[act] * V[:, k]
                row = np.zeros(self.nvar)
                for g, o, b in zip(groups, self.off, bases, strict=True):
                    coef = sum(np.conj(u[i]) * u[j] for i, j in g.terms)
                    row[o : o + g.n] += 2.0 * np.real(coef * b)
                self.rows.append(row)
                self.rhs.append(margin * shape)

    def asymptotic_cuts(self, x: np.ndarray) -> None:
        groups, nd, scale, act, margin = self.groups, self.nd, self.scale, self.act, self.margin
        for which in ("low", "high"):
            Lm = np.zeros((nd, nd))
            vecs = []
            for g, c in zip(groups, split_residues(groups, x), strict=True):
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
            ref = margin / self.whi**2 if which == "low" else margin * self.wlo**2
            for k in np.flatnonzero(lam < ref):
                u = np.zeros(nd)
                u[act] = scale[act] * V[:, k]
                row = np.zeros(self.nvar)
                for g, o, v in zip(groups, self.off, vecs, strict=True):
                    coef = sum(u[i] * u[j] for i, j in g.terms)
                    row[o : o + g.n] += 2.0 * coef * v
                self.rows.append(row)
                self.rhs.append(ref)

    def add_cuts(self, x: np.ndarray, rep: PassivityReport) -> None:
        self.asymptotic_cuts(x)
        for lo, hi in rep.bands:
            a = lo if lo > 0 else min(self.wlo, self.wmin_all) * 1e-3
            b = hi if np.isfinite(hi) else max(self.whi, self.wmax_all) * 1e3
            self.cuts_at(x, np.geomspace(a, b, 9)[1:-1])
        if np.isfinite(rep.worst_omega):
            self.cuts_at(x, np.array([rep.worst_omega]))

    def refine_grid(self, bands: Any) -> None:
        """Sample the bands the exact test found (narrow ones fall between grid points)."""
        new = []
        for lo, hi in bands:
            a = lo if lo > 0 else self.wgrid[0]
            b = hi if np.isfinite(hi) else self.wgrid[-1]
            new.append(np.geomspace(a * 0.99, b * 1.01, 15))
        if new:
            extra = np.concatenate(new)
            self.wgrid = np.concatenate([self.wgrid, extra])
            self.gbases = [np.vstack([gb, g.basis(extra)])
                           for g, gb in zip(self.groups, self.gbases, strict=True)]

    def grid_violations(self, x: np.ndarray) -> np.ndarray:
        groups, nd, scale, act, wgrid = self.groups, self.nd, self.scale, self.act, self.wgrid
        K = np.zeros((wgrid.size, nd, nd), dtype=complex)
        for g, b, c in zip(groups, self.gbases, split_residues(groups, x), strict=True):
            val = b @ c
            for i, j in g.terms:
                K[:, i, j] += val
        Ks = (scale[None, :, None] * K * scale[None, None, :])[:, act][:, :, act]
        lam = np.linalg.eigvalsh(Ks + np.conj(np.swapaxes(Ks, 1, 2)))[:, 0]
        shape = np.minimum(1.0, np.minimum((wgrid / self.wlo) ** 2, (self.whi / wgrid) ** 2))
        return wgrid[lam < 0.5 * self.margin * shape]


def _cutting_planes(groups: list[ResidueGroup], nd: int, dofs: tuple[str, ...],
                    before: PassivityReport, R2: np.ndarray, Nc: np.ndarray, ytil: np.ndarray,
                    *, max_iter: int, margin: float, rtol: float,
                    ) -> tuple[np.ndarray, PassivityReport, int, bool]:
    """The rounds of :func:`enforce_passivity`: solve under the cuts so far, add cuts where
    the grid screen (or, once it finds nothing, the exact test) sees violations. Returns the
    last residues, the last exact test, the rounds that ended in it, and whether it passed."""
    x = np.concatenate([g.c0 for g in groups])
    cuts = _Cuts(groups, nd, margin)
    rep = before
    cuts.add_cuts(x, rep)
    it = 0
    screened = 0
    ok = False
    while it < max_iter and screened < GRID_ROUNDS:
        xn = _solve_cuts(R2, Nc, ytil, cuts.rows, cuts.rhs)
        if xn is None:
            break
        x = xn
        bad_w = cuts.grid_violations(x)
        if bad_w.size:
            screened += 1
            log.debug("enforce_passivity: round %d, %d cuts, grid violations at %d points",
                      it, len(cuts.rows), bad_w.size)
            cuts.asymptotic_cuts(x)
            cuts.cuts_at(x, bad_w[:: max(1, bad_w.size // 40)])
            continue
        it += 1
        A1, B1, C1 = assemble_groups(groups, x, nd)
        rep = check_passivity(_plain_model(A1, B1, C1, dofs), rtol=rtol)
        log.debug("enforce_passivity: round %d, %d cuts, bands %s", it, len(cuts.rows),
                  rep.bands)
        if rep.passive:
            ok = True
            break
        cuts.add_cuts(x, rep)
        cuts.refine_grid(rep.bands)
    return x, rep, it, ok


def _passive_result(model_or_fit: Any, fit: Any, groups: list[ResidueGroup], x: np.ndarray,
                    data: Any, dofs: tuple[str, ...], index: Mapping[str, int],
                    before: PassivityReport, rtol: float) -> tuple[Any, Any, PassivityReport, dict]:
    """(model, fit or None, its exact test, cost) of the certified residues ``x``: the fit
    rebuilt (:func:`_rebuild_fit`) or the model's C replaced, certified again as realised."""
    cs = split_residues(groups, x)
    cost = _costs(groups, cs, data, dofs, index)
    if fit is not None:
        new_fit = _rebuild_fit(fit, groups, cs, data, dofs, index, cost)
        model1 = as_radiation_model(new_fit)
    else:
        new_fit = None
        m0 = model_or_fit
        C1 = m0.C.copy()
        for g, c in zip(groups, cs, strict=True):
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
    model1 = with_passive(model1, after, extra={"mimo_enforcement": {
        "bands_before": before.to_dict()["bands"], "cost": cost}})
    return model1, new_fit, after, cost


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


def _costs(groups, cs, data, dofs, index) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for k, g in enumerate(groups):
        i, j = g.terms[0]
        Kt = None
        if data is not None:
            wd, Kd, Kproj, *_ = data
            sel = match_omega(wd, g.omega, g.key)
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


def _rebuild_fit(fit, groups, cs, data, dofs, index, cost):
    """New CouplingFits: the same A, B (poles untouched, no re-realisation that could undo the
    certified margins), the new C, the numerator recomputed for the record, metrics re-measured
    against the data when there are data."""
    from dataclasses import replace

    from ..validate.metrics import fit_metrics

    new = {}
    for g, c in zip(groups, cs, strict=True):
        cf = fit.couplings[g.key]
        num = numerator_of(g.A, g.B, c, cf.den)
        num[-1] = 0.0
        extra = {"mimo_passivity": dict(cost[f"{g.key[0]},{g.key[1]}"])}
        Cn = np.asarray(c, dtype=float)[None, :]
        passive = siso_passivity_ss(cf.A, cf.B, Cn).passive if cf.is_diagonal else None
        info = dict(cf.info)
        info.update(extra)
        metrics = dict(cf.metrics)
        if data is not None:
            wd, Kd, _, Ad, Bd = data
            sel = match_omega(wd, cf.omega, g.key)
            i, j = index[g.key[0]], index[g.key[1]]
            kh = ss_response(cf.A, cf.B, Cn, cf.omega)[:, 0, 0]
            metrics = fit_metrics(
                cf.omega, Ad[sel, i, j], Bd[sel, i, j], cf.added_mass_inf, kh, K=Kd[sel, i, j]
            )
        else:
            info["mimo_passivity"]["metrics_not_remeasured"] = True
        new[g.key] = replace(cf, num=num, C=Cn, metrics=metrics, passive=passive, info=info)
    return replace(fit, couplings=new)


def compact_couplings(fit: Any, hydro: Any, group: tuple[str, ...], factor: float, *,
                       iterations: int = 15) -> dict:
    """CouplingFits of ``group`` re-fitted with common poles
    (:func:`~cummins.identify.compact.fit_compact`, ``iterations`` pole relocations per
    order)."""
    from dataclasses import replace

    from ..validate.metrics import fit_metrics
    from .compact import fit_compact

    ref_orders = [cf.order for k, cf in fit.couplings.items() if k[0] in group and k[1] in group]
    m = fit_compact(
        hydro, reference=fit, dofs=list(group), reference_factor=factor,
        min_order=max(ref_orders), max_order=max(ref_orders) + 12, iterations=iterations,
        warn_targets=False, order_step=2, predict_order=True,
    )
    idx = {d: k for k, d in enumerate(m.dofs)}
    ginfo = m.info["groups"][0]
    poles = np.array([complex(a, b) for a, b in ginfo["poles"]])
    full = np.concatenate([poles, np.conj(poles[poles.imag != 0])])
    den = np.real(np.poly(full))
    sel_dofs = [fit.dofs.index(d) for d in m.dofs]
    wd, Kd, Ad, Bd = data_kernel(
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
        num = numerator_of(A, b, c, den)
        num[-1] = 0.0
        sel = match_omega(wd, cf.omega, key)
        kh = ss_response(A, b[:, None], c[None, :], cf.omega)[:, 0, 0]
        ainf = float(fit.added_mass_inf[fit.dofs.index(key[0]), fit.dofs.index(key[1])])
        K = kernel_response(wd[sel], Ad[sel, i, j], Bd[sel, i, j], ainf)
        met = fit_metrics(cf.omega, Ad[sel, i, j], Bd[sel, i, j], ainf, kh, K=K)
        info = dict(cf.info)
        info["compact"] = {"group": list(group), "order": int(ginfo["order"]),
                           "relerrK_per_coupling_fit": float(cf.metrics.get("relerrK", np.nan))}
        out[key] = replace(
            cf, order=int(den.size - 1), num=num, den=den, A=A, B=b[:, None], C=c[None, :],
            D=np.zeros((1, 1)), stable=True, metrics=met,
            passive=(siso_passivity_ss(A, b[:, None], c[None, :]).passive if cf.is_diagonal
                     else None),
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
    workers: Any = "auto",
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

    Each variant is enforced up to :data:`~cummins.identify.mimo_residues.MINIMAX_ROUNDS`
    times with the worst-treated couplings' weights raised (× ratio³), so the cost is shared
    rather than dumped on one coupling, and per group the variant whose worst relerrK ratio
    against the original fit is smallest is kept. The groups are independent and run on
    separate cores (:mod:`cummins._parallel`; ``workers`` as in
    :func:`cummins.fit_radiation`, 1: serial). FPSO sway–roll–yaw: x1.45 (common poles, one
    round) -> x1.24.

    Every coupling returned carries ``info["mimo_passivity"]`` (relerrK before/after of the
    enforcement step it went through) and, if re-fitted, ``info["compact"]``. The result is
    certified by :func:`~cummins.validate.passivity.check_passivity`. Raises
    :class:`~cummins.errors.FitError` when no passive model is found. Other options go to
    :func:`enforce_passivity`.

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
        raise ModelError("enforce_radiation_passivity: expected a RadiationFit, got "
                         f"{type(fit).__name__}")
    hydro = fitted_data(fit, hydro)
    base = {k: float(cf.metrics.get("relerrK", np.nan)) for k, cf in fit.couplings.items()}
    res_a = enforce_passivity(fit, hydro, on_failure="raise", **kwargs)
    if not res_a.changed:
        return fit

    ra = _ratios(res_a.fit, base) if hydro is not None else {k: 1.0 for k in fit.couplings}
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

    search = _Variants(fit, hydro, res_a, base, best, max_cost=max_cost, compact=compact,
                       out_of_band=out_of_band, kwargs=kwargs)

    # the groups are independent: each on its own core
    found = run_items(search.improve, bad, workers, min_items=2)
    for grp, (top, picked) in zip(bad, found, strict=True):
        if top < best[grp]:
            best[grp] = top
            chosen.update(picked)
    out = replace(fit, couplings=chosen)
    rep = check_passivity(out)
    if not rep.passive:  # cannot happen: passivity is decided per decoupled group
        raise FitError("enforce_radiation_passivity: the combined model is not passive "
                       f"({rep.bands})")
    return out


def _ratios(newfit: Any, base: Mapping) -> dict:
    """relerrK of each coupling of ``newfit`` over its ``base`` value."""
    out = {}
    for k, cf in newfit.couplings.items():
        b = base[k]
        a = float(cf.metrics.get("relerrK", np.nan))
        out[k] = a / b if b > 0 else (1.0 if a == 0 else np.inf)
    return out


class _Variants:
    """The groups of :func:`enforce_radiation_passivity` whose residue-only enforcement costs
    too much: their variants (common poles, extra states), each enforced with re-weighting,
    against the per-coupling relerrK ``base`` and the best worst ratio so far, ``best``."""

    def __init__(self, fit: Any, hydro: Any, res_a: PassivityEnforcement, base: dict,
                 best: dict, *, max_cost: float, compact: bool, out_of_band: bool,
                 kwargs: dict[str, Any]) -> None:
        self.fit, self.hydro, self.res_a, self.base, self.best = fit, hydro, res_a, base, best
        self.max_cost, self.compact, self.out_of_band = max_cost, compact, out_of_band
        self.kwargs = kwargs

    def minimax(self, grp: tuple[str, ...], couplings: dict, weights: dict, top: float,
                rounds: int) -> tuple[float, dict, dict | None]:
        """Enforce on one group's couplings up to ``rounds`` times, re-weighting the
        worst-treated (× ratio³) after each: (worst ratio, couplings) of the best round if
        below ``top`` (else ``top``, {}), and the weights for a next round (None: stop)."""
        from dataclasses import replace

        fit, hydro, kwargs, max_cost = self.fit, self.hydro, self.kwargs, self.max_cost
        sub = replace(fit, couplings=couplings)
        keys = list(couplings)
        wts = dict(weights)
        picked: dict = {}
        for _ in range(rounds):
            try:
                res = enforce_passivity(sub, hydro, on_failure="raise", coupling_weights=wts,
                                        **kwargs)
            except FitError as exc:
                log.info("enforce_radiation_passivity: a variant of %s: %s", grp, exc)
                return top, picked, None
            fc = res.fit if res.changed else sub
            rc = _ratios(fc, self.base)
            worst = max(rc[k] for k in keys)
            log.debug("enforce_radiation_passivity: %s, a variant with %d states: worst "
                      "relerrK ratio %.3f", grp, sum(fc.couplings[k].order for k in keys), worst)
            if worst < top:
                top, picked = worst, {k: fc.couplings[k] for k in keys}
            if worst <= max_cost:
                return top, picked, None
            wts = {k: wts.get(k, 1.0) * max(rc[k], 1.0) ** 3 for k in keys}
        return top, picked, wts

    def variants(self, grp: tuple[str, ...], keys: list, passed: Any) -> Any:
        """(couplings, starting weights) of each variant of a group, in the order tried;
        ``passed()`` says whether one tried so far met ``max_cost``."""
        fit, hydro, base, res_a = self.fit, self.hydro, self.base, self.res_a
        # common poles with some accuracy to spare (the enforcement spends part of it), with
        # two weightings: each coupling's misfit relative to the common-pole fit's own error
        # (enforce_passivity's default) or to the per-coupling fit's, the criterion's
        # measure. Neither wins everywhere: FPSO surge-heave-pitch x1.37 the first way,
        # x0.94 the second (the first protects surge-surge's 0.15 % against its 0.96 % and
        # spends the slack on surge-heave); two cylinders (factor 0.3) x0.84 the first way.
        for factor in (0.5, 0.3) if self.compact else ():
            try:
                new = compact_couplings(fit, hydro, grp, factor)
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
        if self.out_of_band and not passed():  # the biggest variant: not once another passed
            wtop = min(float(np.max(fit.couplings[k].omega)) for k in keys)
            at = [np.sqrt(lo * hi) if lo > 0 else hi / 2
                  for (lo, hi), d in zip(res_a.report_before.bands, res_a.report_before.band_dofs,
                                         strict=True)
                  if set(d) <= set(grp) and hi < wtop][:MAX_VIOLATION_PAIRS]
            yield {k: _with_out_of_band_states(fit.couplings[k], at=at) for k in keys}, {}

    def improve(self, grp: tuple[str, ...]) -> tuple[float, dict]:
        """The best variant of a group: one round of each common-pole variant (all of them:
        the first to meet ``max_cost`` is not always the best, two cylinders x1.10 against
        x0.84) and of the extra-states one if none met it, then, if still none did, the
        re-weighting rounds of each in the same order."""
        fit, max_cost = self.fit, self.max_cost
        keys = [k for k in fit.couplings if k[0] in grp and k[1] in grp]
        top, picked = self.best[grp], {}
        again = []

        def passed() -> bool:  # the current best, as the variants are tried
            return top <= max_cost

        for couplings, weights in self.variants(grp, keys, passed):
            t, p, nxt = self.minimax(grp, couplings, weights, top, 1)
            if p:
                top, picked = t, p
            if nxt is not None:
                again.append((couplings, nxt))
        if top <= max_cost:
            return top, picked
        for couplings, weights in again:
            t, p, _ = self.minimax(grp, couplings, weights, top, MINIMAX_ROUNDS - 1)
            if p:
                top, picked = t, p
            if top <= max_cost:
                break
        return top, picked
