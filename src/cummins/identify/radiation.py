"""fit_radiation / fit_coupling: the practical algorithm of section 8.4, every step automatic."""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import xarray as xr

from .. import __version__
from .._parallel import resolve_workers, run_items
from ..conventions import DIM_INFLUENCED, DIM_OMEGA
from ..errors import FitError, HydroDataError, HydroDataWarning
from ..hydro import fitted_hydro, nonzero_couplings, symmetrised
from ..io._files import file_sha256
from ..kernels import kernel_response
from ..models import CouplingFit, RadiationFit
from ..validate.metrics import fit_metrics, kernel_agreement
from . import core
from .core import evaluate, make_coupling_fit
from .joint import added_mass_inf_matrix, fit_coupling_joint
from .mimo_step import apply_mimo_passivity
from .options import (
    AINF_MODES,
    BAND_CUTS,
    DEFAULTS,
    NEGLIGIBLE_COUPLING,
    SPREAD_TOLERANCE,
    FitOptions,
    enforces_diagonal,
)
from .order import (
    RISE_PAST_BAND,
    OrderChoice,
    causality_check,
    rise_past_band,
    select_order,
)
from .prepare import (
    PreparedCoupling,
    coupling_weights,
    irregular_frequencies,
    noise_dofs,
    per_coupling,
    prepare_coupling,
    residual_outliers,
    wild_point_option,
)

__all__ = [
    "fit_radiation",
    "fit_coupling",
    "is_reciprocal",
    "symmetrised",
    "fitted_hydro",
    "negligible_couplings",
    "coupling_strength",
    "requirements_shortfalls",
    "with_requirements",
]

log = logging.getLogger(__name__)

#: Zero-speed radiation data are reciprocal (A_ij = A_ji, B_ij = B_ji); BEM codes break it
#: numerically by a few per cent of sqrt(max|X_ii| max|X_jj|) (FPSO B15/B51: 6.3 % at
#: 1.27 rad/s, Capytaine barge ~1 %). Up to this level the data are taken as reciprocal and
#: their symmetric part is fitted; beyond it each triangle is fitted on its own.
RECIPROCITY_TOLERANCE = 0.1


def coupling_strength(hydro: xr.Dataset) -> np.ndarray:
    """max_ω |K_ij(jω)| / sqrt(max_ω |K_ii| max_ω |K_jj|) for every pair (n × n; 1 on the
    diagonal of a DOF that has a kernel). K = B + jω(A − A∞), with A at the highest frequency
    standing for A∞ when the data have none."""
    w = hydro["omega"].values
    A = hydro["added_mass"].values
    B = hydro["radiation_damping"].values
    ainf = (hydro["added_mass_inf"].values if "added_mass_inf" in hydro
            else A[int(np.argmax(w))])
    K = np.abs(kernel_response(w, A, B, ainf))
    K = np.where(np.isfinite(K), K, 0.0).max(axis=0)
    d = np.diag(K)
    scale = np.sqrt(np.outer(d, d))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(scale > 0, K / scale, np.where(K > 0, np.inf, 0.0))


def negligible_couplings(hydro: xr.Dataset, *, tolerance: float = NEGLIGIBLE_COUPLING
                         ) -> list[tuple[str, str]]:
    """Off-diagonal couplings whose strength (:func:`coupling_strength`) is at most
    ``tolerance``: the kernel never exceeds that fraction of sqrt(max|K_ii| max|K_jj|); and
    (for a positive ``tolerance``) every coupling of a DOF that radiates nothing
    (:func:`cummins.identify.prepare.noise_dofs`), its diagonal included."""
    names = [str(d) for d in hydro[DIM_INFLUENCED].values]
    st = coupling_strength(hydro)
    noise = set(noise_dofs(hydro)) if tolerance > 0 else set()
    return [(p, q) for i, p in enumerate(names) for j, q in enumerate(names)
            if (i != j and st[i, j] <= tolerance) or p in noise or q in noise]


def negligible_strengths(hydro: xr.Dataset, pairs: list[tuple[str, str]],
                         noise: Mapping[str, float]) -> list[float]:
    """What made each of ``pairs`` negligible: the strength of the noise DOF it involves
    (``noise``, from :func:`cummins.identify.prepare.noise_dofs`), else the coupling's
    strength (:func:`coupling_strength`)."""
    if not pairs:
        return []
    names = [str(d) for d in hydro[DIM_INFLUENCED].values]
    st = coupling_strength(hydro)
    return [max(noise.get(p, 0.0), noise.get(q, 0.0)) if p in noise or q in noise
            else float(st[names.index(p), names.index(q)]) for p, q in pairs]


def is_reciprocal(
    hydro: xr.Dataset, *, tolerance: float = RECIPROCITY_TOLERANCE, omega_max: float | None = None
) -> bool:
    """A_ij = A_ji and B_ij = B_ji to ``tolerance`` × sqrt(max|X_ii| max|X_jj|).

    ``omega_max`` [rad/s] limits the test to the trusted frequencies (below the first
    irregular frequency: spikes there are not reciprocal).
    """
    w = hydro["omega"].values
    sel = np.ones(w.size, bool) if omega_max is None else w < omega_max
    if not sel.any():
        sel[:] = True
    for var in ("added_mass", "radiation_damping"):
        M = hydro[var].values[sel]
        d = np.abs(np.diagonal(M, axis1=1, axis2=2)).max(axis=0)
        scale = np.sqrt(np.outer(d, d))
        diff = np.abs(M - np.swapaxes(M, 1, 2)).max(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.where(scale > 0, diff / scale, np.where(diff > 0, np.inf, 0.0))
        if np.nanmax(rel) > tolerance:
            return False
    return True


def _ainf_value(hydro: xr.Dataset, mode: str) -> str:
    if mode not in AINF_MODES:
        raise FitError(f"ainf must be one of {AINF_MODES}, got {mode!r}")
    has = "added_mass_inf" in hydro
    if mode == "data" and not has:
        src = hydro.attrs.get("source_file") or "the dataset"
        raise HydroDataError(
            f"{src} has no infinite-frequency added mass A∞, so K(jω) = B + jω(A − A∞) cannot "
            "be formed; use ainf='estimate' (or 'auto') for joint identification of A∞ and the "
            "fluid-memory model (section 9)"
        )
    if mode == "auto":
        if has:
            return "data"
        log.info(
            "%s has no A∞: estimating it jointly with the fluid-memory models (section 9)",
            hydro.attrs.get("source_file") or "the dataset",
        )
        return "estimate"
    return mode


def fit_coupling(
    hydro: xr.Dataset,
    influenced: str,
    radiating: str,
    *,
    order: Any = DEFAULTS.order,
    band: Any = DEFAULTS.band,
    ainf: str = DEFAULTS.ainf,
    tolerance: float = DEFAULTS.tolerance,
    r2_min: float = DEFAULTS.r2_min,
    max_order: int = DEFAULTS.max_order,
    wild_points: Any = DEFAULTS.wild_points,
    passivity: str = "diagonal",
    weights: Any = DEFAULTS.weights,
    max_iter: int = DEFAULTS.max_iter,
    refine: bool = DEFAULTS.refine,
    keep_points: Any = DEFAULTS.keep_points,
    options: FitOptions | None = None,
) -> CouplingFit:
    """Identify K̂_ij(s) of one coupling (section 8.4).

    Parameters are those of :func:`fit_radiation`, for one coupling (``order``, ``band``,
    ``wild_points`` and ``weights`` may still be dicts keyed by coupling); ``passivity``
    defaults to ``"diagonal"``, which for one coupling means what ``"mimo"`` means
    (:class:`cummins.FitOptions`).

    Returns
    -------
    CouplingFit
        Stable; passive for a diagonal coupling unless ``passivity="check"`` found it not.

    References
    ----------
    T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of
    radiation-force models of ships and offshore structures", Modeling, Identification and
    Control 30(1):1-15.

    Examples
    --------
    Heave of the bundled semi-submersible at a fixed order:

    >>> import cummins
    >>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))
    >>> c = cummins.fit_coupling(hydro, "Heave", "Heave", order=6)
    >>> c.order, c.stable, c.passive
    (6, True, True)
    >>> c.metrics["R2A"] > 0.98 and c.metrics["R2B"] > 0.99
    True
    """
    o = FitOptions.of_call(options, fit_coupling, locals())
    mode = _ainf_value(hydro, o.ainf)
    key = (str(influenced), str(radiating))
    if mode == "estimate":
        return with_requirements(fit_coupling_joint(hydro, influenced, radiating, options=o),
                                 tolerance=o.tolerance, r2_min=o.r2_min, passivity=o.passivity)
    names = [str(d) for d in hydro[DIM_INFLUENCED].values]
    if key[0] not in names or key[1] not in names:
        raise FitError(f"unknown coupling {key}; the data have DOFs {names}")
    i, j = names.index(key[0]), names.index(key[1])
    ainf_ij = float(hydro["added_mass_inf"].values[i, j])
    prep = prepare_coupling(
        hydro, key[0], key[1], added_mass_inf=ainf_ij, band=o.band,
        wild_points=wild_point_option(o.wild_points, key)[0], keep_points=o.keep_points,
    )
    s, choice, dropped = _chosen_model(hydro, prep, key, ainf_ij, o)
    fit = make_coupling_fit(
        key[0], key[1], s.omega, s.K, choice.num, choice.den,
        added_mass=s.A, damping=s.B, added_mass_inf=ainf_ij, ainf_estimated=False,
        band=prep.band, dropped=sorted(dropped), order_selection=choice.curve,
        info=_choice_info(choice, prep, s, key, ainf_ij, o),
        enforce_passivity=o.enforce_diagonal, weights=s.weights,
    )
    return with_requirements(_with_band_metrics(_with_diagnostics(fit, s), hydro, i, j),
                             tolerance=o.tolerance, r2_min=o.r2_min, passivity=o.passivity)


class _Samples(NamedTuple):
    """The data one coupling is fitted to: ω [rad/s], K(jω), A(ω), B(ω) [SI] and the weights
    on K (None: uniform)."""

    omega: np.ndarray
    K: np.ndarray
    A: np.ndarray
    B: np.ndarray
    weights: np.ndarray | None


def _chosen_model(hydro: xr.Dataset, prep: PreparedCoupling, key: tuple[str, str],
                  ainf_ij: float, o: FitOptions
                  ) -> tuple[_Samples, OrderChoice, list[tuple[float, str]]]:
    """The order chosen for one coupling on its prepared data, after the model-based wild
    points (if ``wild_points="auto"``) are dropped: (the samples fitted, the choice, every
    dropped point with its reason)."""
    n_req = per_coupling(o.order, key, "auto")
    s = _Samples(prep.omega, prep.K, prep.added_mass, prep.damping,
                 coupling_weights(o.weights, key, prep.omega))
    wb = hydro["omega"].values
    # within one grid step of a dropped frequency: a pole with ζ < 0.01 there has a
    # half-power width 2ζω of about one step (IEA semi: 0.05 rad/s at 4.65 rad/s)
    half = float(np.median(np.diff(np.sort(wb)))) if wb.size > 1 else 0.0
    dropped = list(prep.dropped)

    def choose(s: _Samples) -> OrderChoice:
        return select_order(
            s.omega, s.K, s.A, s.B, ainf_ij, order=n_req, weights=s.weights,
            max_order=o.max_order, tolerance=o.tolerance, r2_min=o.r2_min, max_iter=o.max_iter,
            passive=(key[0] == key[1] and o.enforce_diagonal), refine=o.refine,
            avoid=([x for x, _ in dropped], half) if dropped else None)

    choice = choose(s)
    if not wild_point_option(o.wild_points, key)[1]:
        return s, choice, dropped
    out = _model_wild_points(s, choice, key, o)
    if out.size:
        num_o, den_o, n_o = choice.raw_model or (choice.num, choice.den, choice.fit.order)
        r = np.abs(s.K - evaluate(num_o, den_o, s.omega)) / np.abs(s.K).max()
        for m in out:
            dropped.append((float(s.omega[m]), f"wild point: the stable order-{n_o} fit "
                            f"misses it by {r[m]:.1%} of max|K|, far beyond the other points"))
        keep = np.ones(s.omega.size, bool)
        keep[out] = False
        s = _Samples(s.omega[keep], s.K[keep], s.A[keep], s.B[keep],
                     coupling_weights(o.weights, key, s.omega[keep]))
        choice = choose(s)
    return s, choice, dropped


def _model_wild_points(s: _Samples, choice: OrderChoice, key: tuple[str, str],
                       o: FitOptions) -> np.ndarray:
    """Model-based wild points: the indices of the points that the most accurate stable fit
    within the peak guard misses far more than every other point (before passivity
    enforcement: a passive model that misses a sharp resonance does not make its peak wild;
    FPSO 44), less those the user keeps; none where dropping them would leave too few points
    for the order."""
    num_o, den_o, n_o = choice.raw_model or (choice.num, choice.den, choice.fit.order)
    out = residual_outliers(s.K, evaluate(num_o, den_o, s.omega))
    if o.keep_points is not None and out.size:
        kept = {round(float(x), 9) for x in per_coupling(o.keep_points, key, [])}
        out = np.array([m for m in out if round(float(s.omega[m]), 9) not in kept], dtype=int)
    if out.size and s.omega.size - out.size >= 2 * max(n_o, choice.fit.order):
        return out
    return np.zeros(0, dtype=int)


def _choice_info(choice: OrderChoice, prep: PreparedCoupling, s: _Samples,
                 key: tuple[str, str], ainf_ij: float, o: FitOptions) -> dict[str, Any]:
    """What the order search records in the coupling's ``info``: its rule and convergence, the
    spurious resonances subtracted from the data, and, where no order met the tolerance,
    whether the data could have (:func:`cummins.identify.order.causality_check`; not asked
    when the chosen order met the tolerance and fell short on R² or the peak guard: the data
    are not at fault for those)."""
    info = dict(choice.info)
    info.pop("judged", None)
    if prep.corrections:
        info["spurious_resonances"] = [dict(c) for c in prep.corrections]
    if not (str(info.get("order_rule", "")).startswith("best") and choice.curve["relerrK"]
            and _chosen_relerr(choice) > o.tolerance):
        return info
    # the stable model's cost in the fit's own measure (weighted like fit_rational's)
    wc = np.ones(s.omega.size) if s.weights is None else np.asarray(s.weights, dtype=float)
    r = np.abs(s.K - evaluate(choice.num, choice.den, s.omega)) ** 2
    stable_cost = float(np.sqrt(np.sum(wc * r) / np.sum(wc * np.abs(s.K) ** 2)))
    c = causality_check(s.omega, s.K, choice.fit.order, stable_cost, weights=s.weights,
                        max_iter=o.max_iter)
    info["causality"] = c
    if c.get("consistent") is False:
        log.info(
            "coupling %s: the data are not consistent with a causal model (A∞ = %.6g): "
            "with free poles order %d fits them to %.2f%% with unstable poles %s, against "
            "%.2f%% for the stable model", key, ainf_ij, c["order"],
            100 * c["cost_free_poles"], c["unstable_poles"], 100 * c["cost_stable"])
    return info


def _with_diagnostics(fit: CouplingFit, s: _Samples) -> CouplingFit:
    """``fit`` with what is judged of the model beyond its metrics: the rise of |K̂| past the
    band (``rise_past_band``), its fastest pole over ω_max (``pole_max_over_omega_max``) and
    its retardation kernel against the data's (``kernel_time``)."""
    return replace(fit, info=replace(
        fit.info,
        rise_past_band=rise_past_band(fit.num, fit.den, s.omega, s.K),
        pole_max_over_omega_max=float(np.abs(fit.poles).max() / fit.band[1]),
        kernel_time=kernel_agreement(fit, s.omega, s.B),
    ))


def _with_band_metrics(fit: CouplingFit, hydro: xr.Dataset, i: int, j: int) -> CouplingFit:
    """``fit`` with ``info["metrics_all_band"]``: its metrics on every frequency of its band,
    the dropped ones included (what the model does where the data were judged bad)."""

    w = hydro["omega"].values
    sel = (w >= fit.band[0]) & (w <= fit.band[1])
    A = hydro["added_mass"].values[sel, i, j]
    B = hydro["radiation_damping"].values[sel, i, j]
    K = kernel_response(w[sel], A, B, fit.added_mass_inf)
    m = fit_metrics(w[sel], A, B, fit.added_mass_inf, evaluate(fit.num, fit.den, w[sel]), K=K)
    every: dict[str, Any] = {k: float(v) for k, v in m.items()
                             if isinstance(v, (int, float, np.floating))}
    every["points"] = int(sel.sum())
    return replace(fit, info=replace(fit.info, metrics_all_band=every))


def _chosen_relerr(choice: Any) -> float:
    """relerrK of the model select_order picked, in its own measure (the curve's entry)."""
    curve = choice.curve
    n = choice.fit.order
    if n in curve["order"]:
        return float(curve["relerrK"][curve["order"].index(n)])
    return float(min(curve["relerrK"]))


def requirements_shortfalls(fit: CouplingFit, *, tolerance: float = DEFAULTS.tolerance,
                            r2_min: float = DEFAULTS.r2_min, passivity: str = "diagonal"
                            ) -> list[str]:
    """What ``fit`` misses of the requirements of :func:`fit_radiation`, each with its number.

    The requirements are those an order must meet to be accepted (:mod:`.order`): stable,
    relerrK <= ``tolerance``, R²(A) and R²(B) >= ``r2_min``, max|K̂(jω)| <= GUARD_FACTOR ×
    max|K(jω_data)|, no rise of |K̂| past the band beyond RISE_PAST_BAND
    (:func:`cummins.identify.order.rise_past_band`), and for a diagonal coupling (unless
    ``passivity="check"``) passive. Empty when every one is met. The numbers are the fit's own
    metrics, so that what is printed as "not met" always agrees with the number beside it.
    Where the user gave the order (``info["order_rule"] == "given"``) the accuracy (relerrK,
    R²) is what that order gives, not a requirement: the tolerance is the rule that picks the
    order.
    """
    m = fit.metrics
    out = []
    if not fit.stable:
        out.append("not stable")
    given = fit.info.order_rule == "given"
    err = m.get("relerrK")
    if given:
        pass
    elif err is not None and not err <= tolerance:
        out.append(f"relerrK {err:.3%} > tolerance {tolerance:.3%}")
    for k in ("R2A", "R2B"):
        v = m.get(k)
        if v is not None and not given and not v >= r2_min:
            out.append(f"{k} {v:.5f} < {r2_min}")
    pk = fit.info.peak_ratio
    # the bound read where it is defined, when the fit is judged (as the order search does)
    if pk is not None and not pk <= core.GUARD_FACTOR:
        out.append(f"max|K̂(jω)| = {pk:.3g} max|K(jω_data)| > {core.GUARD_FACTOR} (peak guard)")
    rise = fit.info.rise_past_band
    if rise is not None and not rise <= RISE_PAST_BAND:
        out.append(f"|K̂(jω)| rises again past the band by {rise:.3g} max|K(jω_data)| > "
                   f"{RISE_PAST_BAND} (a resonance beyond the data)")
    if fit.is_diagonal and enforces_diagonal(passivity) and fit.passive is not True:
        out.append("diagonal model not certified passive")
    return out


def with_requirements(fit: CouplingFit, **kw: Any) -> CouplingFit:
    """``fit`` with ``info["requirements_met"]`` and ``info["requirements_not_met"]`` (the
    reasons, :func:`requirements_shortfalls`) set."""

    why = requirements_shortfalls(fit, **kw)
    return replace(fit, info=replace(fit.info, requirements_met=not why,
                                     requirements_not_met=why))


def fit_radiation(
    hydro: xr.Dataset,
    *,
    order: Any = DEFAULTS.order,
    band: Any = DEFAULTS.band,
    couplings: Sequence[tuple[str, str]] | None = None,
    ainf: str = DEFAULTS.ainf,
    tolerance: float = DEFAULTS.tolerance,
    r2_min: float = DEFAULTS.r2_min,
    max_order: int = DEFAULTS.max_order,
    wild_points: Any = DEFAULTS.wild_points,
    passivity: str = DEFAULTS.passivity,
    weights: Any = DEFAULTS.weights,
    symmetric: bool | None = DEFAULTS.symmetric,
    max_iter: int = DEFAULTS.max_iter,
    refine: bool = DEFAULTS.refine,
    negligible: float = DEFAULTS.negligible,
    workers: Any = "auto",
    keep_points: Any = DEFAULTS.keep_points,
    options: FitOptions | None = None,
) -> RadiationFit:
    """Identify the fluid-memory model of every non-zero coupling (sections 8.1-8.4).

    Parameters
    ----------
    hydro
        The data model (:func:`cummins.read_hydro`).
    order
        ``"auto"`` (8.3.3 with the rule of :mod:`cummins.identify.order`), an int for every
        coupling, or a dict ``{(influenced, radiating): n}`` (missing couplings: auto).
    band
        (ω_min, ω_max) [rad/s] for every coupling, or a dict per coupling; None: all data.
    couplings
        The (influenced, radiating) pairs to fit; default every non-zero coupling
        (:func:`cummins.nonzero_couplings`), the upper triangle only when ``symmetric``.
        Identically zero couplings are skipped.
    ainf
        ``"data"``: form K with the data's A∞; ``"estimate"``: identify A∞ jointly
        (section 9, :mod:`cummins.identify.joint`); ``"auto"``: data if present, else estimate.
    tolerance
        relerrK an order must reach to be accepted (default 1 %).
    r2_min
        R²(A) and R²(B) an order must reach to be accepted.
    max_order
        Highest order tried.
    wild_points
        ``"auto"`` (irregular frequencies from negative diagonal damping, an indefinite
        damping matrix and single-frequency excursions; spurious resonances several samples
        wide subtracted from the data, :mod:`cummins.identify.spurious`, recorded in
        ``info["spurious_resonances"]``; then points the fitted model misses far beyond all
        others), ``"none"`` (the data as they are), or frequencies [rad/s] to drop (a list, or
        a dict per coupling). Every dropped point is reported with its reason;
        ``info["metrics_all_band"]`` of each coupling gives the metrics on every frequency of
        its band, the dropped ones included.
    keep_points
        Frequencies [rad/s] (a list, or a dict per coupling) that ``wild_points="auto"`` must
        not drop: the user overrules the automatic rules point by point.
    passivity
        ``"mimo"`` (default): decide passivity of each diagonal K̂_ii exactly and enforce it,
        then make the whole K̂(s) passive (:func:`cummins.identify.apply_mimo_passivity`;
        the exact MIMO test certifies it); ``"diagonal"``: the per-coupling step only (each
        diagonal K̂_ii passive, the whole model not necessarily); ``"check"``: decide only.
    weights
        None (uniform on K), ``"paper"`` (1/ω² on K, the weighting of (46)), a callable of ω,
        or a dict per coupling.
    symmetric
        Fit only the upper triangle (K̂_ji = K̂_ij), on the symmetric part of the data
        (:func:`symmetrised`). Default: True when the data are reciprocal to
        :data:`RECIPROCITY_TOLERANCE` below the first irregular frequency.
    max_iter
        Cap on the SK iterations per fit.
    negligible
        Off-diagonal couplings whose kernel stays below this fraction of
        sqrt(max|K_ii| max|K_jj|) are skipped as numerical noise around a coupling that
        symmetry makes zero (:data:`NEGLIGIBLE_COUPLING`, 1e-2; 0 fits every non-zero
        coupling, and couplings named in ``couplings`` are always fitted); they are listed in
        ``options["negligible_couplings"]`` with their strengths in
        ``options["negligible_strengths"]``. With a positive value, a rigid-body DOF that
        radiates nothing (yaw of an axisymmetric body; roll and pitch of a sphere about its
        centre: below :data:`cummins.identify.prepare.NEGLIGIBLE_DOF` of its body's scale) is
        skipped with every coupling it has, and listed in ``options["negligible_dofs"]`` with
        its strength.
    refine
        (Off by default: 10-100 ms per coupling.) Refine the chosen order by minimising the
        true cost (30) over the poles (variable projection,
        :func:`cummins.identify.core.fit_rational`); SK alone stops at a fixed point that is
        not the least-squares optimum (semisub 44 at n = 6: 8.2 % vs 6.0 %).
    workers
        Processes to fit the couplings on: ``"auto"`` (one per available core, at most one
        per coupling; serial for fewer than three couplings or where ``fork`` is not
        available) or an int (1: serial). The result does not depend on it
        (:mod:`cummins._parallel`).
    options
        All the options above but ``couplings`` and ``workers`` as one
        :class:`cummins.FitOptions` (checked when it is made; what ``passivity`` means is
        its rule). A keyword left at its default defers to it; a keyword set to another
        value than ``options`` holds is a FitError.

    Returns
    -------
    RadiationFit

    References
    ----------
    T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of
    radiation-force models of ships and offshore structures", Modeling, Identification and
    Control 30(1):1-15.

    Examples
    --------
    Two couplings of the bundled semi-submersible at a fixed order (``order="auto"``, the
    default, chooses it per coupling; without ``couplings`` every non-zero one is fitted):

    >>> import cummins
    >>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))
    >>> fit = cummins.fit_radiation(hydro, couplings=[("Heave", "Heave"), ("Pitch", "Pitch")],
    ...                             order=6, workers=1)
    >>> sorted(fit.couplings)
    [('Heave', 'Heave'), ('Pitch', 'Pitch')]
    >>> fit.all_stable, fit.all_passive, fit.total_order
    (True, True, 12)
    """
    o = FitOptions.of_call(options, fit_radiation, locals())
    mode = _ainf_value(hydro, o.ainf)
    names = [str(d) for d in hydro[DIM_INFLUENCED].values]
    _warn_if_few_frequencies(hydro, o.band)
    sym = _symmetric(hydro, o)
    if sym:
        hydro = symmetrised(hydro)
    pairs, skipped, quiet = _pairs_to_fit(hydro, couplings, sym, o.negligible)
    try:
        n_proc = resolve_workers(workers, len(pairs))
    except ValueError as exc:
        raise FitError(str(exc)) from None

    per = replace(o, ainf=mode)  # (passivity "mimo" means "diagonal" per coupling)

    def one(p: tuple[str, str]) -> CouplingFit:
        return fit_coupling(hydro, p[0], p[1], options=per)

    fits: dict[tuple[str, str], CouplingFit] = dict(zip(pairs, run_items(one, pairs, n_proc),
                                                        strict=True))
    if mode == "data":
        ainf_mat = np.asarray(hydro["added_mass_inf"].values, dtype=float)
    else:
        # joint estimates (section 9): symmetric (mirrored, or the mean of both triangles),
        # zero for skipped couplings, checked for positive definiteness (warns if not)
        ainf_mat = added_mass_inf_matrix(fits, dofs=names)
    result = RadiationFit(
        couplings=fits, dofs=tuple(names), added_mass_inf=ainf_mat, ainf_mode=mode,
        symmetric=sym, options=_recorded(o, couplings, sym, skipped,
                                         negligible_strengths(hydro, skipped, quiet), quiet),
        source=_source(hydro), version=__version__,
    )
    if o.mimo:
        result = apply_mimo_passivity(result, hydro, workers=workers)
        # the MIMO step moves residues, hence the metrics: judge the requirements again
        result = replace(result, couplings={
            k: with_requirements(c, tolerance=o.tolerance, r2_min=o.r2_min,
                                 passivity=o.passivity)
            for k, c in result.couplings.items()})
    return result


def _symmetric(hydro: xr.Dataset, o: FitOptions) -> bool:
    """Whether :func:`fit_radiation` fits the upper triangle only: ``o.symmetric``, or (None)
    whether the data are reciprocal below their first irregular frequency (where
    ``wild_points="auto"`` finds one)."""
    if o.symmetric is not None:
        return bool(o.symmetric)
    auto = isinstance(o.wild_points, str) and o.wild_points == "auto"
    cut = irregular_frequencies(hydro, trend=False)[0] if auto else None
    return is_reciprocal(hydro, omega_max=cut)


def _pairs_to_fit(hydro: xr.Dataset, couplings: Sequence[tuple[str, str]] | None, sym: bool,
                  negligible: float
                  ) -> tuple[list[tuple[str, str]], list[tuple[str, str]], dict[str, float]]:
    """The couplings :func:`fit_radiation` fits: ``couplings`` (checked), or every non-zero
    coupling (its upper triangle when ``sym``) less the negligible ones
    (:func:`negligible_couplings`). Returns (the pairs to fit, the pairs skipped as negligible,
    the DOFs that radiate nothing with their strengths)."""
    names = [str(d) for d in hydro[DIM_INFLUENCED].values]
    if couplings is None:
        pairs = nonzero_couplings(hydro)
        if sym:
            pairs = [p for p in pairs if names.index(p[0]) <= names.index(p[1])]
    else:
        nz = set(nonzero_couplings(hydro))
        pairs = []
        for p in couplings:
            p = (str(p[0]), str(p[1]))
            if p[0] not in names or p[1] not in names:
                raise FitError(f"unknown coupling {p}; the data have DOFs {names}")
            if p not in nz:
                log.info("coupling %s is identically zero: skipped", p)
                continue
            pairs.append(p)
    auto = negligible > 0 and couplings is None
    tiny = set(negligible_couplings(hydro, tolerance=negligible)) if auto else set()
    skipped = [p for p in pairs if p in tiny]
    quiet = dict(noise_dofs(hydro)) if auto else {}
    if skipped:
        log.info("%d coupling(s) below %g of sqrt(max|K_ii| max|K_jj|) skipped as numerical "
                 "noise (negligible=0 fits them): %s", len(skipped), negligible, skipped)
    return [p for p in pairs if p not in tiny], skipped, quiet


def _recorded(o: FitOptions, couplings: Sequence[tuple[str, str]] | None, sym: bool,
              skipped: list[tuple[str, str]], strengths: list[float],
              quiet: Mapping[str, float]) -> dict[str, Any]:
    """``RadiationFit.options``: every choice of the fit (JSON-able; ``symmetric`` as decided)
    and the couplings and DOFs it found negligible. The A∞-sensitivity options are recorded
    only where they differ from their defaults (they change what ``info`` says about an
    estimated A∞, not the model)."""
    out = {
        "order": _jsonable_option(o.order),
        "band": _jsonable_option(o.band),
        "couplings": None if couplings is None else [list(p) for p in couplings],
        "ainf": o.ainf,
        "tolerance": float(o.tolerance),
        "r2_min": float(o.r2_min),
        "max_order": int(o.max_order),
        "wild_points": _jsonable_option(o.wild_points),
        "passivity": o.passivity,
        "weights": _jsonable_option(o.weights),
        "symmetric": sym,
        "max_iter": int(o.max_iter),
        "refine": bool(o.refine),
        "negligible": float(o.negligible),
        "negligible_couplings": [list(p) for p in skipped],
        "negligible_strengths": strengths,
        "negligible_dofs": dict(quiet),
        "keep_points": _jsonable_option(o.keep_points),
    }
    for k, default in (("spread_tolerance", SPREAD_TOLERANCE), ("band_cuts", BAND_CUTS)):
        if getattr(o, k) != default:
            out[k] = _jsonable_option(getattr(o, k))
    return out


#: Fewer frequencies than this in the band cannot determine a radiation model: an order-4 fit
#: of a diagonal coupling (the least that follows a damping peak with its rise and fall) has
#: 7 real parameters, and its misfit says something about the model only with about three
#: real equations per parameter, i.e. 10 complex samples.
MIN_FREQUENCIES = 10


def _warn_if_few_frequencies(hydro: xr.Dataset, band: Any) -> None:
    """A HydroDataWarning when the band (a global one; all the data otherwise) holds fewer
    than :data:`MIN_FREQUENCIES` wave frequencies."""
    import warnings

    w = np.asarray(hydro[DIM_OMEGA].values, dtype=float)
    if isinstance(band, (tuple, list)) and len(band) == 2:
        w = w[(w >= float(band[0])) & (w <= float(band[1]))]
    if 0 < w.size < MIN_FREQUENCIES:
        src = hydro.attrs.get("source_file") or "the data"
        warnings.warn(
            f"{src}: only {w.size} wave frequencies ({w.min():.4g}–{w.max():.4g} rad/s) to fit; "
            f"a radiation model is identified from the shape of A(ω) and B(ω) over the band, and "
            f"fewer than {MIN_FREQUENCIES} samples cannot determine it (expect every coupling to "
            "miss its requirements). Use BEM results with tens of frequencies spanning the rise "
            "and fall of the damping", HydroDataWarning, stacklevel=3)


def _jsonable_option(value: Any) -> Any:
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    if callable(value):
        return f"callable {getattr(value, '__name__', type(value).__name__)}"
    if isinstance(value, Mapping):
        return {
            (f"{k[0]},{k[1]}" if isinstance(k, tuple) else str(k)): _jsonable_option(v)
            for k, v in value.items()
        }
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_jsonable_option(v) for v in np.asarray(value, dtype=object).tolist()]
    return str(value)


def _source(hydro: xr.Dataset) -> dict[str, Any]:
    f = str(hydro.attrs.get("source_file", "") or "")
    out: dict[str, Any] = {"file": f, "format": str(hydro.attrs.get("source_format", "")),
                           "sha256": ""}
    if f and Path(f).exists():
        try:
            out["sha256"] = file_sha256(f)
        except OSError:
            pass
    return out
