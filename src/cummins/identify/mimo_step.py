"""The MIMO step of :func:`cummins.fit_radiation` (``passivity="mimo"``): which method makes
each coupled group of DOFs passive as a whole, within what cost.

:func:`apply_mimo_passivity` takes the per-coupling fits and, per decoupled group that is not
passive, tries residue perturbation on the per-coupling poles, then a common-pole refit with
residue perturbation, then the thorough enforcement
(:func:`cummins.identify.enforce_mimo.enforce_radiation_passivity`); the methods themselves
live in :mod:`cummins.identify.perturb`, :mod:`cummins.identify.compact` and
:mod:`cummins.identify.enforce_mimo`.
"""

from __future__ import annotations

import logging
from dataclasses import replace
from typing import Any

import numpy as np
import xarray as xr

from .._parallel import run_items
from .._threads import single_blas_thread
from ..conventions import DIM_INFLUENCED, DIM_RADIATING
from ..errors import FitError, HydroDataError
from ..hydro import fitted_hydro
from ..models import CouplingFit, RadiationFit
from .order import CAUSALITY_FACTOR

__all__ = ["apply_mimo_passivity", "MIMO_MAX_COST", "COMMON_POLE_ITERATIONS",
           "COMMON_POLE_MARGIN"]

log = logging.getLogger(__name__)


#: Largest growth of any coupling's relerrK that the fast MIMO step may cost (issue 8's
#: criterion); beyond it the thorough enforcement is run instead.
MIMO_MAX_COST = 1.10
#: The common-pole refit of a group the per-coupling poles cannot serve: 6 pole relocations
#: per order (two cylinders' surge-heave-pitch, the shared vessel that needs it: relerrK
#: x0.38 of the per-coupling fits at 132 states, against x0.45 at 126 with 15 relocations
#: in twice the time, x0.98 with 3).
COMMON_POLE_ITERATIONS = 6
#: Margin of the residue perturbation of a common-pole refit (relative to the DOF-scaled
#: K̂ + K̂ᴴ; 1e-6 on the per-coupling poles): the refit aims at half the per-coupling relerrK,
#: and the larger margin takes the two cylinders' surge-heave-pitch to passive in 6 rounds
#: of the exact test instead of 13, at relerrK x0.745 of the per-coupling fits instead of
#: x0.740 (sway-roll: x0.62 instead of x0.35).
COMMON_POLE_MARGIN = 1e-4


@single_blas_thread
def apply_mimo_passivity(fit: RadiationFit, hydro: xr.Dataset, *,
                         workers: Any = "auto") -> RadiationFit:
    """MIMO passivity of the whole K̂(s) (beyond the per-coupling test): a new RadiationFit.

    Per decoupled group of DOFs that is not passive (a grid scan proves it where it finds a
    negative eigenvalue of K̂ + K̂ᴴ; the exact test decides every other group), the first of
    these that makes it passive with no coupling's relerrK above :data:`MIMO_MAX_COST` × its
    per-coupling value:

    1. residue perturbation on the per-coupling poles and states (the method of
       :func:`cummins.identify.perturb.perturb_residues`), given up as soon as a relaxed
       optimum already costs too much;
    2. the group re-fitted with common poles (:func:`cummins.identify.compact.fit_compact`,
       more accurate than the per-coupling fits and with fewer states), then residue
       perturbation on them (margin :data:`COMMON_POLE_MARGIN`);
    3. the thorough :func:`cummins.identify.enforce_mimo.enforce_radiation_passivity` (common
       poles and extra states with the cost shared by re-weighting).

    ``options["mimo_method"]`` names the step used for each group. Each group's result is
    certified by the exact test of that group as the model realises it. A group none of them
    makes passive (one whose DOF has couplings but no diagonal coupling fitted, which no
    residues can mend) keeps its per-coupling fits, with a PassivityWarning, and
    ``mimo_method`` says "not passive".

    The groups are independent, so steps 1 and 2 of each run as one item of
    :func:`cummins._parallel.run_items` (``workers`` as in :func:`fit_radiation`): the same
    results on any number of processes.
    """
    import warnings

    from ..errors import PassivityWarning
    from ..validate.passivity import violated_groups
    from .perturb import perturbation_data

    # the data's own non-passivity is said here, once
    data = perturbation_data(fit, hydro, stacklevel=2)[0]
    couplings = dict(fit.couplings)
    method: dict[str, str] = {}
    items = []
    for g, bands in violated_groups(fit):
        missing = [d for d in g if (d, d) not in fit.couplings]
        if missing:
            # K̂_dd = 0 beside a non-zero K̂_dj: K̂ + K̂ᴴ has a negative eigenvalue wherever
            # K̂_dj(jω) ≠ 0, whatever the residues
            warnings.warn(
                f"MIMO passivity: {', '.join(g)} cannot be made passive as a whole: no "
                f"diagonal coupling fitted for {', '.join(missing)} (fit it too, or leave its "
                "couplings out); the model is passive per diagonal coupling only",
                PassivityWarning, stacklevel=2)
            method[",".join(g)] = f"not passive (no diagonal coupling for {', '.join(missing)})"
            continue
        items.append((g, bands))
    # the largest group first (it takes longest, and a pool hands out items in order); the
    # results are taken in the groups' own order
    first = sorted(items, key=lambda it: -sum(cf.order for k, cf in fit.couplings.items()
                                              if k[0] in it[0] and k[1] in it[0]))
    found = dict(zip([g for g, _ in first],
                     run_items(lambda it: _fast_mimo(fit, hydro, data, it[0], it[1]), first,
                               workers, min_items=2), strict=True))
    thorough = []
    for g, _ in items:
        mine, how = found[g]
        if mine is None:
            thorough.append(g)
        else:
            couplings.update(mine)
            method[",".join(g)] = how
    if thorough:
        done, how = _thorough_mimo(fit, hydro, thorough, workers)
        couplings.update(done)
        method.update(how)
    couplings = {k: cf if cf is fit.couplings[k] else _after_mimo(cf, fit.couplings[k], fit)
                 for k, cf in couplings.items()}
    # no test of the whole again: each group's couplings were certified by the exact test of a
    # model holding exactly these realisations, and the groups are decoupled (the exact test
    # itself decides them one by one)
    return replace(fit, couplings=couplings, options={**fit.options, "mimo_method": method})


def _fast_mimo(fit: RadiationFit, hydro: xr.Dataset, data: Any, g: tuple[str, ...],
               bands: Any) -> tuple[dict | None, str]:
    """Steps 1 and 2 of :func:`apply_mimo_passivity` on the group ``g`` (violation bands
    ``bands``): (its couplings made passive, the method), or (None, "") when neither serves
    within :data:`MIMO_MAX_COST`."""

    from ..errors import ModelError
    from ..validate.passivity import check_passivity
    from .enforce_mimo import compact_couplings
    from .perturb import perturb_groups

    base = {k: float(cf.metrics.get("relerrK", np.nan)) for k, cf in fit.couplings.items()}

    def group_of(couplings: Any) -> dict:
        return {k: cf for k, cf in couplings.items() if k[0] in g and k[1] in g}

    def worst(couplings: dict) -> float:
        r = [float(cf.metrics.get("relerrK", np.nan)) / base[k] for k, cf in couplings.items()
             if base[k] > 0]
        return max(r, default=1.0)

    def perturbed(start: RadiationFit, bands: Any, margin: float = 1e-6) -> dict | None:
        """The group's couplings made passive by residue perturbation (None if not found), the
        realisation of the model certified by the exact test of the group as assembled."""
        new, failed, _ = perturb_groups(start, data, [(g, bands)], reference=fit, quick=True,
                                         margin=margin)
        if failed:
            return None
        mine = group_of({**start.couplings, **new})
        rep = check_passivity(replace(start, couplings=mine))
        if not rep.passive:
            # the perturbation's own test and this one disagree (they judge the same K̂ in two
            # realisations): not a model to return, but no reason to lose the whole body
            # either; the next step (common poles, then the thorough enforcement) is tried
            log.warning("MIMO passivity of %s: the perturbed residues are not passive as the "
                        "couplings realise them (bands %s); trying the next method", g,
                        rep.bands)
            return None
        return mine

    mine = perturbed(fit, bands)
    if mine is not None and worst(mine) <= MIMO_MAX_COST:
        return mine, "residue perturbation"
    log.info("MIMO passivity of %s: residue perturbation %s; trying common poles", g,
             "found no passive model" if mine is None else f"costs relerrK x{worst(mine):.3f}")
    try:
        compact = compact_couplings(fit, _with_ainf(fitted_hydro(hydro, fit), fit), g, 0.5,
                                     iterations=COMMON_POLE_ITERATIONS)
    except (FitError, ModelError, HydroDataError) as exc:
        log.info("MIMO passivity of %s: common-pole refit failed: %s", g, exc)
        return None, ""
    sub = replace(fit, couplings={**group_of(fit.couplings), **compact})
    mine = perturbed(sub, None, margin=COMMON_POLE_MARGIN)
    if mine is not None and worst(mine) <= MIMO_MAX_COST:
        return mine, "common poles, residue perturbation"
    return None, ""


def _thorough_mimo(fit: RadiationFit, hydro: xr.Dataset, groups: list[tuple[str, ...]],
                   workers: Any = "auto"
                   ) -> tuple[dict[tuple[str, str], CouplingFit], dict[str, str]]:
    """Step 3 of :func:`apply_mimo_passivity` on the groups the first two left: their
    couplings made passive by the thorough enforcement, and the method per group (with a
    PassivityWarning and the per-coupling fits kept where it finds no passive model)."""
    import warnings

    from ..errors import PassivityWarning
    from .enforce_mimo import enforce_radiation_passivity

    dofs = set().union(*(set(g) for g in groups))
    sub = replace(fit, couplings={k: cf for k, cf in fit.couplings.items()
                                  if k[0] in dofs and k[1] in dofs})
    try:
        done = dict(enforce_radiation_passivity(sub, _with_ainf(hydro, fit),
                                                workers=workers).couplings)
        return done, {",".join(g): "thorough" for g in groups}
    except (FitError, HydroDataError) as exc:
        # stacklevel: where apply_mimo_passivity was called from, as for its own warnings
        warnings.warn(f"MIMO passivity: no passive model found for {sorted(dofs)} ({exc}); "
                      "the model is passive per diagonal coupling only", PassivityWarning,
                      stacklevel=3)
        return {}, {",".join(g): "not passive (no passive model found)" for g in groups}


def _with_ainf(hydro: xr.Dataset, fit: RadiationFit) -> xr.Dataset:
    """``hydro`` with the fit's A∞ where the data have none (estimated jointly): what the
    common-pole refit, which takes the per-coupling fit's A∞, reads."""
    if "added_mass_inf" in hydro:
        return hydro
    dofs = list(fit.dofs)
    ainf = xr.DataArray(np.asarray(fit.added_mass_inf, dtype=float),
                        coords={DIM_INFLUENCED: dofs, DIM_RADIATING: dofs},
                        dims=(DIM_INFLUENCED, DIM_RADIATING))
    return hydro.assign(added_mass_inf=ainf)


def _after_mimo(cf: CouplingFit, before: CouplingFit, fit: RadiationFit) -> CouplingFit:
    """A coupling the MIMO step changed, with what the per-coupling step recorded about it
    brought up to date: the order it had there (``info["order_per_coupling_fit"]``: a run
    config pins that one, and the MIMO step then repeats itself), and the causality verdict
    on its data, which compares a free-pole fit with the stable model's cost: against the
    model now returned when that cost is its relerrK (an unweighted fit)."""

    info = replace(cf.info, order_per_coupling_fit=int(before.order))
    caus = info.causality
    if (caus is not None and "cost_free_poles" in caus and fit.options.get("weights") is None
            and np.isfinite(cf.metrics.get("relerrK", np.nan))):
        new = float(cf.metrics["relerrK"])
        free = float(caus["cost_free_poles"])
        info = replace(info, causality={
            **caus, "cost_stable": new,
            "anticausal_share": float(1.0 - (free / new) ** 2) if new > 0 else 0.0,
            "consistent": not (bool(caus.get("unstable_poles")) and free * CAUSALITY_FACTOR < new)})
    return replace(cf, info=info)
