"""The Cummins equation (4) as one model: M, A∞, G, the radiation model K̂ and extra
linear terms gathered (:func:`cummins_model`) and written as one LTI system
(:func:`cummins_state_space`, states [ξ, ξ̇, x_rad], input τ_exc, outputs [ξ; ξ̇]).

(M + A∞) ξ̈ + ∫_0^t K(t − t') ξ̇(t') dt' + B_e ξ̇ + (G + G_e) ξ = τ_exc        (4)
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from ..errors import ModelError
from ..models import CumminsModel, RadiationFit, RadiationModel
from ..records import CumminsInfo
from ._common import hydro_matrix, matrix_arg

__all__ = ["cummins_model", "cummins_state_space"]


def cummins_model(
    fit_or_radiation_model: RadiationFit | RadiationModel,
    hydro: xr.Dataset | None = None,
    *,
    mass: Any = None,
    added_mass_inf: Any = None,
    stiffness: Any = None,
    extra_damping: Any = None,
    extra_stiffness: Any = None,
) -> CumminsModel:
    """The Cummins equation (4) with the identified radiation model.

    Parameters
    ----------
    fit_or_radiation_model
        A :class:`RadiationFit` (assembled with :func:`cummins.realize.radiation_model`; its A∞
        is used) or an assembled :class:`RadiationModel`.
    hydro
        Hydrodynamic dataset supplying ``inertia_matrix`` (M), ``hydrostatic_stiffness`` (G)
        and, for a RadiationModel, ``added_mass_inf``, when they are not given.
    mass
        Rigid-body inertia M [kg | kg m | kg m²], (n, n).
    added_mass_inf
        A∞ [SI]; default the fit's, else the data's.
    stiffness
        Hydrostatic restoring G [N/m | N | N m/rad].
    extra_damping, extra_stiffness
        Additional linear damping B_e (viscous) and stiffness G_e (moorings) [SI].

    Returns
    -------
    CumminsModel
    """
    if isinstance(fit_or_radiation_model, RadiationFit):
        from ..realize import radiation_model

        rad = radiation_model(fit_or_radiation_model)
        ainf_default: np.ndarray | None = fit_or_radiation_model.added_mass_inf
        source = "fit"
    elif isinstance(fit_or_radiation_model, RadiationModel):
        rad = fit_or_radiation_model
        ainf_default = None
        source = "radiation model"
    else:
        raise ModelError(
            "cummins_model: expected a RadiationFit or RadiationModel, got "
            f"{type(fit_or_radiation_model).__name__}"
        )
    dofs = list(rad.dofs)
    n = len(dofs)
    shape = f" for the DOFs {dofs}"
    if mass is None:
        mass = hydro_matrix(hydro, "inertia_matrix", dofs)
        if mass is None:
            raise ModelError(
                "no rigid-body inertia: the hydrodynamic data have no inertia_matrix"
                + ("" if hydro is not None else " (no data given)")
                + f"; pass mass= (an ({n}, {n}) matrix [kg | kg m | kg m^2])"
            )
    if added_mass_inf is None:
        added_mass_inf = ainf_default
        if added_mass_inf is None:
            added_mass_inf = hydro_matrix(hydro, "added_mass_inf", dofs)
        if added_mass_inf is None:
            raise ModelError(
                f"no infinite-frequency added mass: the {source} carries none and the data have no "
                f"added_mass_inf; pass added_mass_inf= (an ({n}, {n}) matrix)"
            )
    if stiffness is None:
        stiffness = hydro_matrix(hydro, "hydrostatic_stiffness", dofs)
        if stiffness is None:
            raise ModelError(
                "no restoring stiffness: the hydrodynamic data have no hydrostatic_stiffness"
                + ("" if hydro is not None else " (no data given)")
                + f"; pass stiffness= (an ({n}, {n}) matrix [N/m | N | N m/rad])"
            )
    M = matrix_arg("mass", mass, n, what=shape)
    Ainf = matrix_arg("added_mass_inf", added_mass_inf, n, what=shape)
    G = matrix_arg("stiffness", stiffness, n, what=shape)
    Be = Ge = None
    if extra_damping is not None:
        Be = matrix_arg("extra_damping", extra_damping, n, what=shape)
    if extra_stiffness is not None:
        Ge = matrix_arg("extra_stiffness", extra_stiffness, n, what=shape)
    Mt = M + Ainf
    if not np.all(np.isfinite(np.linalg.cond(Mt))) or np.linalg.cond(Mt) > 1e14:
        raise ModelError(
            "M + A∞ is singular (condition number "
            f"{np.linalg.cond(Mt):.3g}); check mass= and added_mass_inf= (every DOF needs inertia)"
        )
    info = CumminsInfo(radiation_source=source, n_radiation_states=rad.n_states,
                       hydro_source_file=None if hydro is None
                       else str(hydro.attrs.get("source_file", "")))
    return CumminsModel(
        dofs=tuple(dofs),
        mass=M,
        added_mass_inf=Ainf,
        stiffness=G,
        radiation=rad,
        extra_damping=Be,
        extra_stiffness=Ge,
        info=info,
    )


def cummins_state_space(
    model: CumminsModel,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The Cummins model (4) as one LTI system: :meth:`CumminsModel.state_space` of ``model``.

    States z = [ξ, ξ̇, x_rad] (n + n + n_rad), input τ_exc (n), outputs [ξ; ξ̇] (2n).

    Returns
    -------
    A, B, C, D
        (n_z, n_z), (n_z, n), (2n, n_z), (2n, n) with D = 0.
    """
    if not isinstance(model, CumminsModel):
        raise ModelError(f"expected a CumminsModel, got {type(model).__name__}")
    return model.state_space()
