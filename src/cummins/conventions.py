"""The one table of names, units and conventions used across cummins.

Names follow Capytaine (``capytaine/io/xarray.py``) so that a Capytaine NetCDF file loads
nearly unchanged.

Axes: the dataset always uses the WAMIT/Capytaine axes, x forward, y to port, z up. Readers of
MSS ``vessel`` files (x forward, y starboard, z down) convert with
T = diag(1, -1, -1, 1, -1, -1), A_cummins = T A_mss T. Writers of MSS files convert back.

Time convention of complex amplitudes: x(t) = Re(X e^{-iωt}) (Capytaine). Readers of WAMIT and
BEMIO (e^{+iωt}) take the complex conjugate.

Matrix index: ``[influenced_dof, radiating_dof]`` = force on DOF i due to motion of DOF j.
"""

from __future__ import annotations

import numpy as np

#: Rigid-body DOF names of one body, in WAMIT/Capytaine order 1..6.
RIGID_DOFS: tuple[str, ...] = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")

#: Dimension names of the hydrodynamic dataset.
DIM_OMEGA = "omega"
DIM_INFLUENCED = "influenced_dof"
DIM_RADIATING = "radiating_dof"
DIM_DIRECTION = "wave_direction"

#: Separator between body name and DOF name for several bodies (Capytaine's).
BODY_SEPARATOR = "__"

#: MSS axes (z down, y starboard) to WAMIT axes (z up, y port): sign per rigid DOF.
MSS_AXIS_SIGNS = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])

#: Units attached to variables of the dataset (``units`` attribute).
UNITS = {
    "omega": "rad/s",
    "added_mass": "kg | kg m | kg m^2 (translation-translation | mixed | rotation-rotation)",
    "added_mass_inf": "kg | kg m | kg m^2",
    "added_mass_zero": "kg | kg m | kg m^2",
    "radiation_damping": "kg/s | kg m/s | kg m^2/s",
    "excitation_force": "N/m | N m/m (per metre of wave amplitude), exp(-i omega t)",
    "hydrostatic_stiffness": "N/m | N | N m (per rad)",
    "inertia_matrix": "kg | kg m | kg m^2",
    "wave_direction": "rad",
}


def dof_names(n_bodies: int = 1, body_names: list[str] | None = None) -> list[str]:
    """DOF names for ``n_bodies`` rigid bodies, Capytaine style.

    One body gives ``Surge ... Yaw``; several give ``<body>__<Dof>``.
    """
    if n_bodies == 1 and not body_names:
        return list(RIGID_DOFS)
    if body_names is None:
        body_names = [f"body{k + 1}" for k in range(n_bodies)]
    if len(body_names) != n_bodies:
        raise ValueError(f"got {len(body_names)} body names for {n_bodies} bodies")
    return [f"{b}{BODY_SEPARATOR}{d}" for b in body_names for d in RIGID_DOFS]


def rigid_dof_index(name: str) -> int | None:
    """0-based rigid-body index (0 = Surge .. 5 = Yaw) of a DOF name, or None if not rigid."""
    base = name.split(BODY_SEPARATOR)[-1]
    try:
        return RIGID_DOFS.index(base)
    except ValueError:
        return None


def is_rotation(name: str) -> bool:
    """True for Roll, Pitch, Yaw (of any body)."""
    k = rigid_dof_index(name)
    return k is not None and k >= 3
