"""WAMIT numeric output (``.1``, ``.3``, ``.hst``) written from the cummins data model.

OpenFAST's HydroDyn reads a platform's potential-flow data from ``<WAMITFile>.1``, ``.3`` and
``.hst`` beside the ``.ss`` of its state-space radiation model, and refuses a ``.1`` that lacks
either limit of the added mass (ω = 0 and ω = ∞). Many BEM outputs lack one of them (Capytaine,
HAMS and Nemoh give neither; WAMIT runs often give only A∞), and when A∞ was identified jointly
the one HydroDyn must use is the model's. This writer fills the limits from the model:

- A∞: the model's (:func:`cummins.interop.added_mass_inf_of`), else the data's;
- A(0): the data's when they have it, else the model's own low-frequency limit
  A(0) = A∞ + dK̂/ds(0) = A∞ − C A⁻² B (the fitted K̂(s) has its zero at s = 0, so
  A(ω) − A∞ = Im K̂(jω)/ω tends to the slope of K̂ there).

Layouts (WAMIT manual ch. 4, as HydroDyn and :func:`cummins.read_wamit` read them), written
non-dimensional with ULEN = 1 m, so that every power of the length scale is 1:

- ``.1``: ``PER I J Ā B̄`` with Ā = A/ρ, B̄ = B/(ρω); ``PER = −1`` is ω = 0 and ``PER = 0``
  is ω = ∞, both with Ā only; then the periods in increasing order.
- ``.3``: ``PER BETA I |X̄| phase Re(X̄) Im(X̄)``, X̄ = conj(X)/(ρg) (WAMIT's e^{+iωt}),
  BETA and the phase in degrees.
- ``.hst``: ``I J C̄`` with C̄ = C/(ρg).

Every file holds all 6·NBody modes of the bodies (mode index = rigid-body slot, zero where the
data have no DOF). HydroDyn must then run with ``WAMITULEN = 1`` and ``WtrDens``/``Gravity``
equal to the data's ρ and g (the values are printed in the returned note and written to the
model file).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..conventions import DIM_INFLUENCED, DIM_OMEGA, DIM_RADIATING
from ..errors import HydroDataError, ModelError
from ._files import atomic_output
from .hydrodyn import body_layout

#: Significant digits of every value written (WAMIT itself writes 7; more costs nothing and
#: keeps a round trip through the reader exact to ~1e-12).
DIGITS = 13


def _e(x: float) -> str:
    return f"{x: .{DIGITS - 1}E}"


def model_low_frequency_limit(model: Any) -> np.ndarray:
    """dK̂/ds at s = 0 of a radiation model: A(0) − A∞ in its DOFs' order.

    For K̂(s) = C (sI − A)⁻¹ B + D with D = 0, dK̂/ds(0) = −C A⁻² B.
    """
    from ..realize import as_radiation_model

    rad = as_radiation_model(model)
    if rad.n_states == 0:
        return np.zeros((len(rad.dofs), len(rad.dofs)))
    x = np.linalg.solve(rad.A, rad.B)
    return -rad.C @ np.linalg.solve(rad.A, x)


def wamit_limits(hydro: xr.Dataset, model: Any = None) -> tuple[np.ndarray, np.ndarray, dict]:
    """(A(0), A∞, sources) over the data's DOFs, as :func:`write_wamit` writes them."""
    from ..interop import added_mass_inf_of
    from ..realize import as_radiation_model

    dofs = [str(d) for d in hydro[DIM_INFLUENCED].values]
    n = len(dofs)
    sources: dict[str, str] = {}
    if model is None:
        if "added_mass_inf" not in hydro:
            raise HydroDataError(
                "a WAMIT .1 for HydroDyn needs A∞ and the data have none: pass the model "
                "(its A∞ was identified with it)"
            )
        ainf = np.array(hydro["added_mass_inf"].values, dtype=float)
        sources["added_mass_inf"] = "data"
    else:
        ainf = added_mass_inf_of(model, hydro, dofs, needed_by="a WAMIT .1 for HydroDyn")
        has_own = getattr(model, "added_mass_inf", None) is not None
        sources["added_mass_inf"] = "model" if has_own else "data"
    if "added_mass_zero" in hydro:
        a0 = np.array(hydro["added_mass_zero"].values, dtype=float)
        sources["added_mass_zero"] = "data"
    elif model is not None:
        rad = as_radiation_model(model)
        idx = [dofs.index(d) for d in rad.dofs]
        a0 = ainf.copy()
        a0[np.ix_(idx, idx)] += model_low_frequency_limit(rad)
        sources["added_mass_zero"] = "model: A∞ + dK̂/ds(0)"
    else:
        raise HydroDataError(
            "a WAMIT .1 for HydroDyn needs A(0) and the data have none: pass the model, whose "
            "low-frequency limit gives it"
        )
    if a0.shape != (n, n) or ainf.shape != (n, n):
        raise ModelError(f"A(0) and A∞ must be ({n}, {n}) over the data's DOFs")
    return a0, ainf, sources


def write_wamit(
    hydro: xr.Dataset,
    root: str | Path,
    *,
    model: Any = None,
    overwrite: bool = False,
) -> dict[str, Path]:
    """Write ``root.1`` (with both added-mass limits), ``root.3`` and ``root.hst``.

    Parameters
    ----------
    hydro
        Hydrodynamic data (any reader's). ``.3`` is written when they hold
        ``excitation_force``, ``.hst`` when they hold ``hydrostatic_stiffness``.
    root
        Path without suffix (a suffix given is replaced): HydroDyn's ``PotFile``.
    model
        The radiation model that will run beside these files (a RadiationFit, RadiationModel
        or CumminsModel): it supplies A∞ (its own, if identified jointly) and, when the data
        lack it, A(0). Without a model the data must hold both limits.
    overwrite
        Replace existing files.

    Returns
    -------
    dict
        ``{"1": path, "3": path, "hst": path}`` for the files written (see
        :func:`hydrodyn_note` for the HydroDyn settings they need).

    References
    ----------
    T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of
    radiation-force models of ships and offshore structures", Modeling, Identification and
    Control 30(1):1-15.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import cummins
    >>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))
    >>> fit = cummins.fit_radiation(hydro, couplings=[("Heave", "Heave")], order=6, workers=1)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> files = cummins.write_wamit(hydro, pathlib.Path(tmp.name) / "platform", model=fit)
    >>> sorted(files), files["1"].name
    (['1', '3', 'hst'], 'platform.1')
    >>> back = cummins.read_hydro(files["1"], rho=hydro.attrs["rho"], g=hydro.attrs["g"], ulen=1.0)
    >>> "added_mass_zero" in back and "added_mass_inf" in back  # both limits HydroDyn needs
    True
    >>> tmp.cleanup()
    """
    base = Path(root)
    if base.suffix.lower() in (".1", ".3", ".hst", ".ss"):
        base = base.with_suffix("")
    rho, g = float(hydro.attrs["rho"]), float(hydro.attrs["g"])
    w = np.asarray(hydro[DIM_OMEGA].values, dtype=float)
    if w.size == 0 or np.any(w <= 0):
        raise HydroDataError("the data need frequencies > 0 to be written as WAMIT periods")
    a0, ainf, sources = wamit_limits(hydro, model)
    order = np.argsort(-w)  # increasing period, as WAMIT writes them
    dofs = [str(d) for d in hydro[DIM_INFLUENCED].values]
    bodies, slots = body_layout(dofs)
    # WAMIT's mode index is the rigid-body slot (Heave is 3 whatever else the data hold); the
    # files hold every mode of every body, zero where the data have no DOF, so that the reader
    # (and HydroDyn) see complete 6·NBody blocks.
    n = 6 * len(bodies)

    def full(m: np.ndarray) -> np.ndarray:
        out = np.zeros(m.shape[:-2] + (n, n), dtype=m.dtype)
        out[..., slots[:, None], slots[None, :]] = m
        return out

    a0, ainf = full(a0), full(ainf)
    A = full(hydro["added_mass"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values)
    B = full(hydro["radiation_damping"].transpose(DIM_OMEGA, DIM_INFLUENCED,
                                                  DIM_RADIATING).values)
    pairs = [(i, j) for i in range(n) for j in range(n)]
    rows = [f"{_e(-1.0)} {i + 1:5d} {j + 1:5d} {_e(a0[i, j] / rho)}" for i, j in pairs]
    rows += [f"{_e(0.0)} {i + 1:5d} {j + 1:5d} {_e(ainf[i, j] / rho)}" for i, j in pairs]
    for k in order:
        per = 2 * np.pi / w[k]
        rows += [f"{_e(per)} {i + 1:5d} {j + 1:5d} {_e(A[k, i, j] / rho)} "
                 f"{_e(B[k, i, j] / (rho * w[k]))}" for i, j in pairs]
    texts = {"1": rows}
    if "excitation_force" in hydro:
        X = hydro["excitation_force"].transpose(DIM_OMEGA, "wave_direction", DIM_INFLUENCED)
        Xb = np.zeros(X.shape[:2] + (n,), dtype=complex)
        Xb[:, :, slots] = np.conj(X.values) / (rho * g)  # WAMIT: e^{+iωt}, normalised by ρg
        beta = np.degrees(np.asarray(hydro["wave_direction"].values, dtype=float))
        rows = []
        for k in order:
            per = 2 * np.pi / w[k]
            for h, b in enumerate(beta):
                for i in range(n):
                    x = Xb[k, h, i]
                    rows.append(f"{_e(per)} {_e(b)} {i + 1:5d} {_e(abs(x))} "
                                f"{_e(np.degrees(np.angle(x)))} {_e(x.real)} {_e(x.imag)}")
        texts["3"] = rows
    if "hydrostatic_stiffness" in hydro:
        C = full(np.asarray(hydro["hydrostatic_stiffness"].values, dtype=float) / (rho * g))
        texts["hst"] = [f"{i + 1:5d} {j + 1:5d} {_e(C[i, j])}" for i, j in pairs]
    out: dict[str, Path] = {}
    for ext, lines in texts.items():
        target = base.parent / f"{base.name}.{ext}"
        with atomic_output(target, overwrite=overwrite) as tmp:
            with open(tmp, "w", encoding="ascii", newline="\n") as fh:
                fh.write("\n".join(lines) + "\n")
        out[ext] = target
    return out


def hydrodyn_note(hydro: xr.Dataset, model: Any = None) -> str:
    """The HydroDyn settings the files of :func:`write_wamit` need, and where the limits came
    from (for a command line to print)."""
    rho, g = float(hydro.attrs["rho"]), float(hydro.attrs["g"])
    _, _, sources = wamit_limits(hydro, model)
    missing = [ext for var, ext in (("excitation_force", ".3"), ("hydrostatic_stiffness", ".hst"))
               if var not in hydro]
    return (
        f"HydroDyn: WAMITULEN = 1, WtrDens = {rho:g}, Gravity = {g:g}; A∞ from the "
        f"{sources['added_mass_inf']}, A(0) from the {sources['added_mass_zero']}"
        + (f"; not written (the data have none): {', '.join(missing)}" if missing else "")
    )
