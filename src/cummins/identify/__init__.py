"""Frequency-domain identification of fluid-memory models (sections 8-9 of Perez & Fossen 2009).

Public entry points: :func:`fit_radiation` (every non-zero coupling of a dataset) and
:func:`fit_coupling` (one coupling), their options defined once in :class:`FitOptions`
(:mod:`.options`). The building blocks are in :mod:`.core` (the constrained
rational fit, numerator re-fit, stabilisation, CouplingFit assembly), :mod:`.prepare` (band,
wild points; K(jω) itself is :func:`cummins.kernels.kernel_response`), :mod:`.order` (order
selection), :mod:`.joint` (joint A∞, section 9), :mod:`.compact` (common poles per DOF
group) and passivity enforcement: :mod:`.enforce_siso` (one coupling, poles kept),
:mod:`.enforce_mimo` (the whole model, on the output matrix C), :mod:`.perturb` (the fast
residue perturbation) with what the last two share in :mod:`.mimo_residues`. K̂(jω) of a fit
is :func:`cummins.lti.evaluate`.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "fit_radiation": "radiation",
    "fit_coupling": "radiation",
    "FitOptions": "options",
    "apply_mimo_passivity": "mimo_step",
    "fit_rational": "core",
    "refit_numerator": "core",
    "make_coupling_fit": "core",
    "rebuild_coupling_fit": "core",
    "RationalFit": "core",
    "fit_coupling_joint": "joint",
    "added_mass_inf_matrix": "joint",
    "fit_compact": "compact",
    "enforce_siso_passivity": "enforce_siso",
    "enforce_passivity": "enforce_mimo",
    "enforce_radiation_passivity": "enforce_mimo",
    "perturb_residues": "perturb",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'cummins.identify' has no attribute {name!r}")
    return getattr(importlib.import_module(f".{mod}", __name__), name)
