"""A fitted model judged against the requirements of Perez & Fossen (2009), Table 2, and the data.

:func:`check_model` decides again, from the stored coefficients alone, what a model file claims:
every coupling has its zero at s = 0 and relative degree one, is stable and (diagonal couplings)
passive, met the requirements it was fitted to, reproduces its stored relerrK on the data and
has no spike between or beyond the data points; and the assembled MIMO model is tested for
passivity (:func:`mimo_passivity`). ``cummins check`` prints its result.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from ..kernels import kernel_response
from ..models import CouplingFit, CumminsModel, RadiationFit

__all__ = ["check_model", "ModelCheck", "CouplingCheck", "Requirements", "mimo_passivity",
           "mimo_check", "PEAK_RATIO"]

#: Largest max|K̂(jω)| allowed relative to max|K| of the data (the guard against spikes between
#: or beyond the data points; :func:`cummins.validate.guard.peak_response`).
PEAK_RATIO = 1.1


@dataclass(frozen=True)
class Requirements:
    """What :func:`check_model` requires beyond Table 2's structure and stability."""

    passive: bool = True
    mimo_passive: bool = False
    min_r2: float | None = None
    max_relerr: float | None = None
    max_peak_ratio: float | None = PEAK_RATIO

    def __post_init__(self) -> None:
        if self.min_r2 is not None and not (0.0 <= self.min_r2 <= 1.0):
            raise ValueError(f"min_r2 = {self.min_r2:g}: R² is at most 1; give a value in "
                             "[0, 1]")
        for name in ("max_relerr", "max_peak_ratio"):
            v = getattr(self, name)
            if v is not None and not (v > 0 and math.isfinite(v)):
                raise ValueError(f"{name} = {v:g}: give a finite value > 0")

    def as_dict(self) -> dict[str, Any]:
        """The requirements as ``cummins check --json`` states them."""
        return {"stable": True, "passive": self.passive, "mimo_passive": self.mimo_passive,
                "min_r2": self.min_r2, "max_relerr": self.max_relerr,
                "max_peak_ratio": self.max_peak_ratio}


@dataclass(frozen=True)
class CouplingCheck:
    """One coupling judged again.

    Attributes
    ----------
    coupling
        (influenced DOF, radiating DOF).
    stable
        All eigenvalues of A in the open left half-plane (decided again, not read).
    passive
        Re K̂(jω) ≥ 0 for all ω (exact test) for a stable diagonal coupling; None when not
        required (off-diagonal) or not tested (unstable).
    passivity_test
        How ``passive`` was decided: ``"exact test"``, ``"not required"`` or
        ``"not tested (unstable)"``.
    failed
        The requirements not met, one phrase each (empty: all met).
    relerr_data
        relerrK of K̂ against the data on the fitted frequencies (None without data).
    peak_ratio
        max|K̂(jω)| over the guard grid, the data's frequencies and the model's resonances,
        relative to max|K| of the data on the fitted frequencies (None without data).
    """

    coupling: tuple[str, str]
    stable: bool
    passive: bool | None
    passivity_test: str
    failed: tuple[str, ...] = ()
    relerr_data: float | None = None
    peak_ratio: float | None = None

    @property
    def ok(self) -> bool:
        return not self.failed

    @property
    def label(self) -> str:
        """``"Heave–Heave"``: the coupling as messages name it."""
        return "–".join(self.coupling)


@dataclass(frozen=True)
class ModelCheck:
    """The result of :func:`check_model`.

    Attributes
    ----------
    couplings
        One :class:`CouplingCheck` per fitted coupling, in DOF order.
    mimo
        The exact passivity test of the assembled MIMO model as summaries state it
        (:func:`mimo_passivity`: ``checked``, ``passive``, ``text``, ...), or
        ``{"checked": False, "reason": ...}``; None when it was not asked for.
    failures
        Every requirement not met, one line each (``"Heave–Heave: unstable"``,
        ``"MIMO model: not passive"``).
    requirements
        What was required.
    data_checked
        Whether the model was compared with hydrodynamic data.
    """

    couplings: tuple[CouplingCheck, ...]
    mimo: Mapping[str, Any] | None
    failures: tuple[str, ...]
    requirements: Requirements = field(default_factory=Requirements)
    data_checked: bool = False

    @property
    def ok(self) -> bool:
        """True when every requirement is met."""
        return not self.failures

    @property
    def mimo_passive(self) -> bool | None:
        """The MIMO verdict: True/False when the test ran, None when it did not."""
        if not self.mimo or not self.mimo.get("checked"):
            return None
        return bool(self.mimo.get("passive"))


def check_model(
    fit: RadiationFit,
    hydro: xr.Dataset | None = None,
    *,
    passive: bool = True,
    mimo: bool = True,
    require_mimo: bool = False,
    min_r2: float | None = None,
    max_relerr: float | None = None,
    max_peak_ratio: float | None = PEAK_RATIO,
) -> ModelCheck:
    """Check a fitted model against the requirements, deciding every property again.

    Per coupling (Perez & Fossen 2009, Table 2): K̂(0) = 0 and relative degree exactly one;
    stable (the eigenvalues of A); diagonal couplings passive (exact test of Re K̂(jω) ≥ 0 over
    0 < ω < ∞ on the realisation A, B, C, :func:`cummins.validate.passivity.siso_passivity_ss`);
    the requirements the fit itself reported as not met (``as fitted: ...``); optional
    thresholds on R²A, R²B and relerrK. Against ``hydro`` (the data the model was fitted on):
    the stored relerrK is reproduced, and max|K̂(jω)| stays within ``max_peak_ratio`` · max|K|
    of the data, the peak sought on a dense grid, the data's frequencies and the model's own
    resonances, so that a spike between two data points is found. Then the assembled MIMO
    model is tested for passivity (K̂(jω) + K̂(jω)ᴴ ⪰ 0 for all ω; per-coupling passivity does
    not imply it).

    Parameters
    ----------
    fit
        The fitted model (:func:`cummins.fit_radiation`, :func:`cummins.read_model`).
    hydro
        The hydrodynamic data it was fitted on, as read (the upper triangle is symmetrised
        here when the fit was symmetric); None skips the comparison with the data.
    passive
        Require every diagonal coupling to be passive.
    mimo
        Run the exact MIMO passivity test (also run when ``require_mimo``).
    require_mimo
        Require the assembled MIMO model to be passive.
    min_r2, max_relerr
        Require R²A and R²B ≥ ``min_r2`` and relerrK ≤ ``max_relerr`` (None: no threshold).
    max_peak_ratio
        Largest max|K̂(jω)| / max|K data| allowed (None: no limit; needs ``hydro``).

    Returns
    -------
    ModelCheck
        ``ok`` when every requirement is met; ``failures`` says which were not.

    Raises
    ------
    ValueError
        A threshold out of range (``min_r2`` outside [0, 1], a ratio or error ≤ 0).

    References
    ----------
    T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of
    radiation-force models of ships and offshore structures", Modeling, Identification and
    Control 30(1):1-15 (Table 2; section 8.3.5 for the passivity test).

    Examples
    --------
    The heave coupling of the bundled semi-submersible (Perez & Fossen 2009, section 10.1):

    >>> import cummins
    >>> from cummins.validate import check_model
    >>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))
    >>> fit = cummins.fit_radiation(hydro, couplings=[("Heave", "Heave")], order=6, workers=1)
    >>> res = check_model(fit, hydro)
    >>> res.ok, res.failures
    (True, ())
    >>> [(c.coupling, c.stable, c.passive, c.passivity_test) for c in res.couplings]
    [(('Heave', 'Heave'), True, True, 'exact test')]
    >>> res.couplings[0].peak_ratio <= 1.1, res.mimo_passive
    (True, True)
    """
    req = Requirements(passive=passive, mimo_passive=require_mimo, min_r2=min_r2,
                       max_relerr=max_relerr, max_peak_ratio=max_peak_ratio)
    if hydro is not None:
        from ..hydro import fitted_hydro

        hydro = fitted_hydro(hydro, fit)  # the data as the fit saw them
    checks = tuple(_check_coupling(fit.couplings[key], hydro, req)
                   for key in _dof_order(fit))
    failures = [f"{c.label}: {', '.join(c.failed)}" for c in checks if c.failed]
    result: Mapping[str, Any] | None = None
    if mimo or require_mimo:
        if all(c.stable for c in checks):
            result = mimo_check(fit)
        else:
            result = {"checked": False, "reason": "a coupling is unstable"}
        if require_mimo and result.get("passive") is not True:
            failures.append("MIMO model: not passive" if result.get("checked")
                            else f"MIMO model: passivity not checked ({result.get('reason')})")
    return ModelCheck(couplings=checks, mimo=result, failures=tuple(failures),
                      requirements=req, data_checked=hydro is not None)


def _dof_order(fit: RadiationFit) -> list[tuple[str, str]]:
    index = {d: k for k, d in enumerate(fit.dofs)}
    return sorted(fit.couplings, key=lambda k: (index[k[0]], index[k[1]]))


def _check_coupling(c: CouplingFit, hydro: xr.Dataset | None, req: Requirements
                    ) -> CouplingCheck:
    stable = bool(np.all(np.real(np.linalg.eigvals(c.A)) < 0))
    if not c.is_diagonal:
        passive, how = None, "not required"
    elif not stable:
        passive, how = None, "not tested (unstable)"  # passivity presumes stability
    else:
        passive, how = _passivity_of(c)
    failed = structure_failures(c)
    if c.info.requirements_met is False:  # what the fit reported
        failed += [f"as fitted: {why}" for why in
                   (c.info.requirements_not_met or ["requirements not met"])]
    if not stable:
        failed.append("unstable")
    if c.is_diagonal and stable and req.passive and passive is not True:
        failed.append("not passive")
    failed += _metric_failures(c.metrics, req)
    relerr = peak = None
    if hydro is not None:
        relerr, peak = against_data(c, hydro)
        if req.max_peak_ratio is not None and peak > req.max_peak_ratio:
            failed.append(f"max|K̂| = {peak:.3g} × max|K data| > {req.max_peak_ratio}")
        stored = c.metrics.get("relerrK")
        if stored is not None and not math.isclose(relerr, stored, rel_tol=1e-6,
                                                   abs_tol=1e-12):
            failed.append(f"stored relerrK {stored:.4g} != {relerr:.4g} on the data (fitted "
                          "on other data?)")
    return CouplingCheck(coupling=(c.influenced_dof, c.radiating_dof), stable=stable,
                         passive=passive, passivity_test=how, failed=tuple(failed),
                         relerr_data=relerr, peak_ratio=peak)


def _metric_failures(metrics: Mapping[str, Any], req: Requirements) -> list[str]:
    out = []
    for name in ("R2A", "R2B"):
        value = metrics.get(name)
        if req.min_r2 is not None and (value is None or value < req.min_r2):
            out.append(f"{name} < {req.min_r2}")
    err = metrics.get("relerrK")
    if req.max_relerr is not None and (err is None or err > req.max_relerr):
        out.append(f"relerrK > {req.max_relerr}")
    return out


def structure_failures(c: CouplingFit) -> list[str]:
    """Table 2, properties 1-3: K̂(0) = 0 and relative degree exactly one (D = 0 is checked by
    :class:`~cummins.models.CouplingFit` itself); the properties not met, one phrase each."""
    out = []
    scale = float(np.abs(c.num).max()) if c.num.size else 0.0
    if c.num.size and abs(float(c.num[-1])) > 1e-12 * max(scale, np.finfo(float).tiny):
        out.append("K̂(0) != 0 (no zero at s = 0)")
    if c.num.size != c.order or not scale or c.num[0] == 0:
        out.append(f"relative degree != 1 (deg num = {np.trim_zeros(c.num, 'f').size - 1}, "
                   f"deg den = {c.order})")
    return out


def _passivity_of(c: CouplingFit) -> tuple[bool | None, str]:
    """Passivity of one diagonal coupling decided again, exactly, on its realisation (A, B, C):
    the model that the MIMO assembly, the simulation and every export use. Not on num/den:
    at high orders the polynomial form is a worse-conditioned copy of it (a real Nemoh
    cylinder at order 34: the two differ by 3e-4 of the peak, and num/den dips to -1.8e-4 of
    it where the realisation stays positive)."""
    from .passivity import siso_passivity_ss

    res = siso_passivity_ss(c.A, c.B, c.C)
    passive = getattr(res, "passive", None)
    return (None if passive is None else bool(passive)), "exact test"


def against_data(c: CouplingFit, hydro: xr.Dataset) -> tuple[float, float]:
    """relerrK on the frequencies the fit used, and max|K̂(jω)| relative to max|K| of the data.

    The peak is sought on the dense guard grid, the data's frequencies and the model's own
    resonances (:func:`cummins.validate.guard.peak_response`): a fit whose K̂ peaks above
    1.1 max|K| between or beyond the data points has spikes the data do not show.
    """
    from .guard import peak_response

    sel = {"influenced_dof": c.influenced_dof, "radiating_dof": c.radiating_dof}
    w_all = np.asarray(hydro["omega"].values, dtype=float)
    A = np.asarray(hydro["added_mass"].sel(sel).values, dtype=float)
    B = np.asarray(hydro["radiation_damping"].sel(sel).values, dtype=float)
    K = kernel_response(w_all, A, B, c.added_mass_inf)
    idx = np.abs(w_all[None, :] - np.asarray(c.omega)[:, None]).argmin(axis=1)
    Kd = K[idx]
    Kh = c.frequency_response(w_all[idx])
    peak, _ = peak_response(c.frequency_response, c.poles, extra=w_all)
    return (float(np.linalg.norm(Kd - Kh) / np.linalg.norm(Kd)),
            peak / float(np.abs(Kd).max()))


def mimo_check(fit: RadiationFit) -> dict[str, Any]:
    """:func:`mimo_passivity`, or not checked when a coupling is unstable (the exact test
    presumes stability)."""
    if not fit.all_stable:
        return {"checked": False, "passive": None, "reason": "a coupling is unstable",
                "text": "not checked (a coupling is unstable)"}
    return mimo_passivity(fit)


def mimo_passivity(fit: RadiationFit, model: CumminsModel | None = None) -> dict[str, Any]:
    """The exact passivity test of the whole radiation model, as summaries state it.

    Parameters
    ----------
    fit
        The fits; assembled with :func:`cummins.realize.radiation_model` unless ``model``
        (a Cummins model, whose radiation model is tested) is given.

    Returns
    -------
    dict
        ``checked`` (bool; ``reason`` when not), ``passive``, ``test`` (what was tested),
        ``n_states``, ``margin`` (worst violation relative to the DOF-scaled model, ≤ 0; 0 when
        passive), ``groups``: one entry per coupled group of DOFs with a violation, ``dofs``
        and its violation ``bands`` [rad/s] merged where they overlap, and ``text``: one line
        for people.
    """
    from .passivity import check_passivity

    target: Any = model.radiation if model is not None else fit
    test = "exact test of K̂(jω) + K̂(jω)ᴴ ⪰ 0 for all ω > 0 on the assembled MIMO model"
    try:
        res = check_passivity(target)
    except Exception as exc:  # a summary must not fail because one check could not run
        return {"checked": False, "passive": None, "test": test, "reason": str(exc),
                "text": f"not checked ({exc})"}
    by_group: dict[tuple[str, ...], list[tuple[float, float]]] = {}
    for band, dofs in zip(res.bands, res.band_dofs, strict=True):
        by_group.setdefault(tuple(dofs), []).append(band)
    groups: list[dict[str, Any]] = [
        {"dofs": list(g), "bands": _merge(b)} for g, b in by_group.items()
    ]
    margin = 0.0 if res.passive else float(res.margin)
    if res.passive:
        text = f"passive ({test}; {res.n_states} states)"
    else:
        where = "; ".join(
            "–".join(g["dofs"]) + ": " + ", ".join(_band_text(lo, hi) for lo, hi in g["bands"])
            for g in groups
        )
        text = (f"NOT passive ({test}; {res.n_states} states): K̂ + K̂ᴴ has a negative "
                f"eigenvalue in {where} rad/s; worst margin {margin:.2e}")
    return {"checked": True, "passive": bool(res.passive), "test": test,
            "n_states": int(res.n_states), "margin": margin, "groups": groups,
            "worst_omega": float(res.worst_omega), "text": text}


def _merge(bands: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    """Overlapping or touching frequency intervals joined, sorted."""
    out: list[list[float]] = []
    for lo, hi in sorted((float(a), float(b)) for a, b in bands):
        if out and lo <= out[-1][1]:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return [(a, b) for a, b in out]


def _band_text(lo: float, hi: float) -> str:
    return f"{lo:.3g}–{'∞' if math.isinf(hi) else format(hi, '.3g')}"
