"""Hand cummins models to other Python tools: python-control and scipy.signal.

Three kinds of object can be converted:

- one :class:`~cummins.models.CouplingFit`: the SISO fluid-memory model K̂_ij(s), input the
  velocity ξ̇_j [m/s or rad/s], output the force μ_i [N or N m];
- a :class:`~cummins.models.RadiationModel` (or a :class:`~cummins.models.RadiationFit`, which
  is first assembled with :func:`cummins.realize.radiation_model`): the MIMO model μ = K̂(s) ξ̇
  of eq. (20), inputs and outputs in DOF order;
- the whole :class:`~cummins.models.CumminsModel`, eq. (4) with the state-space radiation
  model, as built by :func:`cummins.timedomain.cummins_state_space`.

The sign convention is cummins' throughout: μ is the fluid-memory force and the radiation force
on the body is −μ. Nothing is rescaled: every matrix is in SI units.

The module also holds the small helpers the file exporters share (turning any model object
into a MIMO radiation model, or into its SISO couplings).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .models import CouplingFit, CumminsModel, RadiationFit
from .realize import as_radiation_model

__all__ = ["to_control", "to_scipy"]

#: One SISO realisation (A, B, C, D): n×n, n×1, 1×n, 1×1.
SISO = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def _structural_siso(A: np.ndarray, b: np.ndarray, c: np.ndarray) -> SISO:
    """Keep the states of (A, b, c) that are structurally reachable from b and observed by c.

    A state that no path of non-zero entries of A leads to from the input is always zero, and
    one from which no path leads to the output never shows; removing either kind leaves the
    transfer function exactly unchanged. For the block-structured realisations cummins builds
    this picks out exactly the states of one coupling.
    """
    G = A != 0.0  # G[k, l]: state l drives state k
    reach = b != 0.0
    frontier = reach.copy()
    while frontier.any():
        new = G[:, frontier].any(axis=1) & ~reach
        reach |= new
        frontier = new
    seen = c != 0.0
    frontier = seen.copy()
    while frontier.any():
        new = G[frontier, :].any(axis=0) & ~seen
        seen |= new
        frontier = new
    keep = np.flatnonzero(reach & seen)
    return (
        A[np.ix_(keep, keep)].copy(),
        b[keep].reshape(-1, 1).copy(),
        c[keep].reshape(1, -1).copy(),
        np.zeros((1, 1)),
    )


def siso_couplings(obj: Any) -> tuple[tuple[str, ...], dict[tuple[str, str], SISO]]:
    """Every non-zero coupling of ``obj`` as its own SISO realisation.

    Parameters
    ----------
    obj
        A :class:`RadiationFit` (each coupling's own realisation; for a symmetric fit the
        mirrored coupling reuses it, K̂_ji = K̂_ij), a :class:`RadiationModel` or a
        :class:`CumminsModel` (the states of the MIMO model that the velocity of DOF j reaches
        and the force on DOF i sees, which for cummins' block realisations are exactly the
        states of coupling (i, j)).

    Returns
    -------
    dofs, couplings
        The DOF names and ``{(influenced, radiating): (A, B, C, D)}``; couplings that are
        identically zero are left out.
    """
    out: dict[tuple[str, str], SISO] = {}
    if isinstance(obj, RadiationFit):
        for i in obj.dofs:
            for j in obj.dofs:
                fit = obj.get(i, j)
                if fit is not None:
                    out[(i, j)] = (fit.A, fit.B, fit.C, fit.D)
        return obj.dofs, out
    model = as_radiation_model(obj)
    for jj, j in enumerate(model.dofs):
        for ii, i in enumerate(model.dofs):
            sys = _structural_siso(model.A, model.B[:, jj], model.C[ii, :])
            if sys[0].shape[0] > 0:
                out[(i, j)] = sys
    return model.dofs, out


# --------------------------------------------------------------------------------------------
# python-control and scipy.signal


def _matrices(obj: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
    """(A, B, C, D) and naming information of a coupling, a radiation model or a Cummins model."""
    if isinstance(obj, CouplingFit):
        names = {
            "inputs": [f"v_{obj.radiating_dof}"],
            "outputs": [f"mu_{obj.influenced_dof}"],
            "name": f"K_{obj.influenced_dof}_{obj.radiating_dof}",
        }
        return obj.A, obj.B, obj.C, obj.D, names
    if isinstance(obj, CumminsModel):
        A, B, C, D, names = _cummins_matrices(obj)
        return A, B, C, D, names
    model = as_radiation_model(obj)
    names = {
        "inputs": [f"v_{d}" for d in model.dofs],
        "outputs": [f"mu_{d}" for d in model.dofs],
        "name": "radiation",
    }
    return model.A, model.B, model.C, model.D, names


def _cummins_matrices(
    model: CumminsModel,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
    """The whole-body state space of ``model`` from
    :func:`cummins.timedomain.cummins_state_space`."""
    from .timedomain import cummins_state_space

    ss = cummins_state_space(model)
    A, B, C, D = _unpack_ss(ss)
    n = len(model.dofs)
    names: dict[str, Any] = {"name": "cummins"}
    info = getattr(ss, "info", None)
    if isinstance(ss, Mapping):
        info = ss
    if isinstance(info, Mapping):
        for key in ("inputs", "outputs", "states"):
            if key in info:
                names[key] = list(info[key])
    # cummins_state_space: states [ξ, ξ̇, x_rad], input τ_exc, outputs [ξ; ξ̇].
    if "inputs" not in names and B.shape[1] == n:
        names["inputs"] = [f"tau_{d}" for d in model.dofs]
    if "outputs" not in names and C.shape[0] == 2 * n:
        names["outputs"] = [f"xi_{d}" for d in model.dofs] + [f"v_{d}" for d in model.dofs]
    nr = model.radiation.n_states
    if "states" not in names and A.shape[0] == 2 * n + nr:
        names["states"] = (
            [f"xi_{d}" for d in model.dofs]
            + [f"v_{d}" for d in model.dofs]
            + [f"x_rad{k}" for k in range(nr)]
        )
    return A, B, C, D, names


def _unpack_ss(ss: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Accept (A, B, C, D), a mapping with those keys, or an object with those attributes."""
    if isinstance(ss, Mapping):
        parts = [ss[k] for k in ("A", "B", "C", "D")]
    elif isinstance(ss, tuple) and len(ss) >= 4:
        parts = list(ss[:4])
    else:
        parts = [getattr(ss, k) for k in ("A", "B", "C", "D")]
    return tuple(np.asarray(p, dtype=float) for p in parts)  # type: ignore[return-value]


def to_control(obj: Any) -> Any:
    """A :class:`control.StateSpace` of a coupling, the MIMO radiation model or a Cummins model.

    Parameters
    ----------
    obj
        :class:`CouplingFit` (K̂_ij(s), 1 input ξ̇_j, 1 output μ_i), :class:`RadiationFit` or
        :class:`RadiationModel` (μ = K̂(s) ξ̇, eq. (20)) or :class:`CumminsModel` (eq. (4),
        as :func:`cummins.timedomain.cummins_state_space` defines its inputs and outputs).

    Returns
    -------
    control.StateSpace
        Continuous time, SI units, with input and output names (``v_Heave``, ``mu_Heave``,
        ...) so that python-control's interconnection tools can connect it by name.

    Raises
    ------
    ImportError
        If python-control is not installed (``pip install cummins[control]``).
    """
    try:
        import control
    except ImportError as exc:
        raise ImportError(
            "to_control needs python-control, an optional dependency of cummins; install it "
            "with `pip install cummins[control]` (or use cummins.to_scipy)"
        ) from exc
    A, B, C, D, names = _matrices(obj)
    kwargs: dict[str, Any] = {}
    if len(names.get("inputs", ())) == B.shape[1]:
        kwargs["inputs"] = names["inputs"]
    if len(names.get("outputs", ())) == C.shape[0]:
        kwargs["outputs"] = names["outputs"]
    if len(names.get("states", ())) == A.shape[0]:
        kwargs["states"] = names["states"]
    # python-control treats a 0-state system specially; every cummins model has states.
    return control.ss(A, B, C, D, name=names.get("name"), **kwargs)


def to_scipy(obj: Any) -> Any:
    """A :class:`scipy.signal.StateSpace` of a coupling, the radiation model or a Cummins model.

    Same objects and conventions as :func:`to_control` (continuous time, SI units); scipy's
    systems carry no signal names, so inputs and outputs are in DOF order.
    """
    import scipy.signal

    A, B, C, D, _ = _matrices(obj)
    return scipy.signal.StateSpace(A, B, C, D)


def added_mass_inf_of(model: Any, hydro: Any, dofs: list[str], *, needed_by: str) -> np.ndarray:
    """A∞ over the dataset's DOFs: the model's where it has one, the data's elsewhere.

    A model fitted with A∞ identified jointly carries its own A∞, which is the one its
    radiation states were fitted with; an exporter writes that one. ``needed_by`` names the
    format in the error raised when neither gives A∞ for every DOF.
    """
    from .errors import HydroDataError

    n = len(dofs)
    if "added_mass_inf" in hydro:
        ainf = np.array(hydro["added_mass_inf"].values, dtype=float)
    else:
        ainf = np.full((n, n), np.nan)
    if isinstance(model, (RadiationFit, CumminsModel)):
        idx = [dofs.index(d) for d in model.dofs]
        ainf[np.ix_(idx, idx)] = model.added_mass_inf
    if not np.all(np.isfinite(ainf)):
        raise HydroDataError(
            f"{needed_by} needs A∞: the data have none and the model gives none for every DOF; "
            "pass a RadiationFit or CumminsModel, or data with added_mass_inf"
        )
    return ainf

