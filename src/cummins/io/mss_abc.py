"""MSS (Marine Systems Simulator) ``vesselABC`` file: fluid-memory models for its Simulink blocks.

MSS's ``vessel2ss`` saves one MATLAB struct ``vesselABC`` (``save([name 'ABC'], 'vesselABC')``)
with the fields

``Ar, Br, Cr, Dr``
    6×6 cell arrays; cell {i, j} holds the SISO state-space model of the fluid-memory
    transfer function K_ij(s) (force i due to velocity j), ``Dr{i,j} = 0``; a coupling with no
    data is the scalar 0 in each cell (``Arad = 0; Brad = 0; Crad = 0``).
``MA``
    the infinite-frequency added mass A∞ (``vessel.A(:,:,Nmax)``, the last entry being ω = ∞).
``MRB``
    rigid-body mass matrix.
``G``
    restoring matrix (``vessel.C(:,:,Nmax)``).
``Minv``
    inv(MRB + MA).
``r_g``
    vector from the origin CO to the centre of gravity (written when the data give it).

All in SI and in MSS axes: x forward, y starboard, z down. cummins' axes are x forward, y port,
z up, so every matrix M and every K̂ become T M T with T = diag(1, −1, −1, 1, −1, −1): the
entries (i, j) with exactly one of i, j in {sway, heave, pitch, yaw} change sign (13, 15, 24,
46, 12, 16, 34, 45 and their mirrors).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import scipy.io
import xarray as xr

from ..conventions import DIM_INFLUENCED, MSS_AXIS_SIGNS, RIGID_DOFS
from ..errors import HydroDataError, ModelError
from ..models import CumminsModel, RadiationFit
from ._files import atomic_output

__all__ = ["write_mss_abc"]


def _cell(items: list[list[np.ndarray]]) -> np.ndarray:
    cell = np.empty((6, 6), dtype=object)
    for i in range(6):
        for j in range(6):
            cell[i, j] = items[i][j]
    return cell


def _matrix(hydro: xr.Dataset | None, name: str, dofs: list[str]) -> np.ndarray | None:
    if hydro is None or name not in hydro:
        return None
    return np.asarray(hydro[name].sel({DIM_INFLUENCED: dofs, "radiating_dof": dofs}).values, float)


def write_mss_abc(
    model: Any,
    hydro: xr.Dataset | None,
    path: str | Path,
    *,
    overwrite: bool = False,
) -> Path:
    """Write the MSS ``vesselABC`` struct (``<name>ABC.mat``) for MSS's 6-DOF Simulink models.

    Parameters
    ----------
    model
        A :class:`~cummins.models.CumminsModel` (mass, A∞, restoring and radiation taken from
        it) or a :class:`~cummins.models.RadiationFit` / :class:`~cummins.models.RadiationModel`
        (then ``hydro`` supplies ``inertia_matrix`` and ``hydrostatic_stiffness``; A∞ is the
        fit's, or the data's for a RadiationModel). DOFs must be the six rigid-body DOFs of one
        body, Surge…Yaw, in cummins' axes.
    hydro
        The hydrodynamic dataset the model came from (may be None for a CumminsModel).
    path
        Output ``.mat`` file (MATLAB 5 format, readable by MATLAB and Octave).
    overwrite
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        The file written.

    Notes
    -----
    Field names, cell layout and the use of 0 for absent couplings follow MSS's ``vessel2ss``;
    every cell is filled (vessel2ss leaves some off-diagonal cells empty, which Simulink
    state-space blocks cannot take). The K̂_ij are converted to MSS axes by multiplying C by
    s_i s_j (T = diag(1, −1, −1, 1, −1, −1)), and MA, MRB, G by T M T, so that the MSS block
    computing μ = K̂(s) ν with ν in MSS axes gives MSS's fluid-memory force.
    """
    from ..interop import siso_couplings

    dofs_t, couplings = siso_couplings(model)
    dofs = list(dofs_t)
    if dofs != list(RIGID_DOFS):
        raise ModelError(
            f"MSS vesselABC holds one body with the 6 DOFs {list(RIGID_DOFS)}; the model has "
            f"{dofs}"
        )
    MRB: np.ndarray | None
    MA: np.ndarray | None
    G: np.ndarray | None
    if isinstance(model, CumminsModel):
        MRB, MA, G = model.mass, model.added_mass_inf, model.stiffness
    else:
        MRB = _matrix(hydro, "inertia_matrix", dofs)
        G = _matrix(hydro, "hydrostatic_stiffness", dofs)
        if isinstance(model, RadiationFit):
            MA = model.added_mass_inf
        else:
            MA = _matrix(hydro, "added_mass_inf", dofs)
        missing = [n for n, v in (("inertia_matrix", MRB), ("hydrostatic_stiffness", G),
                                  ("added_mass_inf", MA)) if v is None]
        if missing:
            raise HydroDataError(
                f"MSS vesselABC needs {missing} from the hydrodynamic data; pass the dataset the "
                "model was fitted on, or a CumminsModel"
            )
    s = MSS_AXIS_SIGNS
    T = np.diag(s)
    MRB_m, MA_m, G_m = T @ MRB @ T, T @ MA @ T, T @ G @ T
    try:
        Minv = np.linalg.inv(MRB_m + MA_m)
    except np.linalg.LinAlgError as exc:
        raise ModelError("MRB + MA is singular; check the inertia matrix of the data") from exc
    zero = np.zeros((1, 1))
    Ar = [[zero] * 6 for _ in range(6)]
    Br = [[zero] * 6 for _ in range(6)]
    Cr = [[zero] * 6 for _ in range(6)]
    Dr = [[zero] * 6 for _ in range(6)]
    for (i_name, j_name), (A, B, C, _D) in couplings.items():
        i, j = dofs.index(i_name), dofs.index(j_name)
        Ar[i][j] = np.array(A, dtype=float)
        Br[i][j] = np.array(B, dtype=float)
        Cr[i][j] = s[i] * s[j] * np.array(C, dtype=float)
    struct: dict[str, Any] = {
        "Ar": _cell(Ar),
        "Br": _cell(Br),
        "Cr": _cell(Cr),
        "Dr": _cell(Dr),
        "MRB": MRB_m,
        "MA": MA_m,
        "G": G_m,
        "Minv": Minv,
    }
    if hydro is not None and "center_of_mass" in hydro.variables:
        cog = np.asarray(hydro["center_of_mass"].values, float).ravel()
        ref = np.zeros(3)
        if "rotation_center" in hydro.variables:
            ref = np.asarray(hydro["rotation_center"].values, float).ravel()
        if cog.size == 3 and ref.size == 3:
            # MSS r_g: from CO (cummins' reference point) to CG, in x fwd, y stbd, z down.
            struct["r_g"] = (np.array([1.0, -1.0, -1.0]) * (cog - ref)).reshape(1, 3)
    target = Path(path)
    with atomic_output(target, overwrite=overwrite, suffix=".mat") as tmp:
        with open(tmp, "wb") as fh:
            scipy.io.savemat(fh, {"vesselABC": struct}, do_compression=False, oned_as="row")
    return target
