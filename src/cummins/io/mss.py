"""Reader of Marine Systems Simulator (MSS) ``vessel`` structs (MATLAB v5 ``.mat``).

MSS (Fossen, cybergalactic/MSS) stores hydrodynamic data made by ``wamit2vessel`` (WAMIT) or
``veres2vessel`` (ShipX/VERES strip theory) as one struct ``vessel`` in dimensional SI units
and in MSS axes. The exporter of MSS ``vesselABC`` files lives in :mod:`cummins.io.mss_abc`.
"""

from __future__ import annotations

import logging
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..conventions import MSS_AXIS_SIGNS, RIGID_DOFS
from ..errors import FileFormatError, HydroDataWarning
from ..hydro import build_hydro
from ._files import refuse_unphysical

__all__ = ["read_mss", "MSS_INF_PLACEHOLDER"]

logger = logging.getLogger(__name__)

#: ``wamit2vessel`` puts A∞ last, at this frequency [rad/s] (a placeholder, not a frequency).
MSS_INF_PLACEHOLDER = 10.0


def _load_vessel(p: Path) -> dict[str, Any]:
    """The ``vessel`` struct of a MAT file as nested dicts, with clear errors."""
    import scipy.io

    if not p.is_file():
        raise FileFormatError("no such file; check the path", path=p)
    with p.open("rb") as fh:
        head = fh.read(128)
    if not head.strip():
        raise FileFormatError(
            "is empty; expected an MSS vessel .mat file (MATLAB v5, one struct 'vessel')", path=p
        )
    if head.startswith(b"\x89HDF") or b"MATLAB 7.3" in head:
        raise FileFormatError(
            "is a MATLAB v7.3 (HDF5) file, which this reader does not open; in MATLAB/Octave "
            "re-save it with  save(file, 'vessel', '-v7')",
            path=p,
        )
    try:
        mat = scipy.io.loadmat(str(p), simplify_cells=True)
    except Exception as exc:  # scipy raises ValueError, MatReadError, TypeError, ... for junk
        raise FileFormatError(
            f"is not a readable MATLAB v5 .mat file ({type(exc).__name__}: {exc}); expected an "
            "MSS vessel struct saved by MATLAB/Octave with -v7 or older",
            path=p,
        ) from exc
    if "vessel" not in mat or not isinstance(mat["vessel"], dict):
        present = sorted(k for k in mat if not k.startswith("__"))
        raise FileFormatError(
            f"has no struct variable 'vessel' (variables: {present or 'none'}); an MSS "
            "hydrodynamic file holds one struct named vessel (MSS wamit2vessel/veres2vessel)",
            path=p,
        )
    return mat["vessel"]


def _field(vessel: dict[str, Any], name: str, p: Path, what: str) -> np.ndarray:
    if name not in vessel:
        raise FileFormatError(
            f"vessel.{name} ({what}) is missing; fields present: {sorted(vessel)}; the struct "
            "is not an MSS hydrodynamic vessel",
            path=p,
        )
    try:
        arr = np.asarray(vessel[name], dtype=float)
    except (TypeError, ValueError) as exc:
        raise FileFormatError(f"vessel.{name} ({what}) is not numeric ({exc})", path=p) from exc
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) + 1 for i in np.argwhere(bad)[0])
        raise FileFormatError(
            f"vessel.{name} has {int(bad.sum())} NaN/inf values, first at MATLAB index {idx}; "
            "fix the vessel struct (re-run wamit2vessel/veres2vessel)",
            path=p,
        )
    return arr


def _scalar(main: dict[str, Any], name: str) -> float | None:
    try:
        v = float(np.asarray(main[name], dtype=float).ravel()[0])
    except (KeyError, IndexError, TypeError, ValueError):
        return None
    return v if np.isfinite(v) and v > 0 else None


def read_mss(
    path: str | Path,
    *,
    rho: float | None = None,
    g: float | None = None,
    ulen: float | None = None,
    speed: float | None = None,
) -> xr.Dataset:
    """Read an MSS ``vessel`` struct (.mat) into the cummins data model, in WAMIT axes.

    Parameters
    ----------
    path
        MATLAB v5 file with one struct ``vessel`` (fields ``freqs``, ``A``, ``B``, ``C``,
        ``MRB``, ``main`` ...).
    rho, g
        Water density [kg/m^3] and gravity [m/s^2] for the dataset's attributes. Default
        ``vessel.main.rho`` and ``vessel.main.g``; an explicit value wins but rescales nothing
        (the data are already dimensional).
    ulen
        Not used: MSS data are dimensional SI. Accepted (as None or 1) so that
        :func:`cummins.read_hydro` can pass its options through.
    speed
        Forward speed U [m/s] to read from a file with forward-speed data (ShipX/VERES via
        ``veres2vessel``: ``vessel.A`` and ``vessel.B`` of shape 6×6×Nω×Nspeed, speeds in
        ``vessel.velocities``). It must be one of the file's speeds. Without it such a file is
        refused with the list of its speeds, unless its only speed is 0. The speed read is
        the attribute ``forward_speed`` [m/s] of the dataset.

    Returns
    -------
    xarray.Dataset
        ``added_mass``, ``radiation_damping`` [SI] on the finite frequencies; ``added_mass_zero``
        when ``freqs(1) = 0``; ``added_mass_inf`` for WAMIT-derived files (see Notes);
        ``hydrostatic_stiffness`` (``vessel.C``) and ``inertia_matrix`` (``vessel.MRB``);
        ``source_format = "mss"``. No ``excitation_force`` (see Notes).

    Raises
    ------
    FileFormatError
        For an empty, non-MAT or v7.3 file, a missing ``vessel`` struct or field, wrong
        shapes, NaN/inf, repeated frequencies, or missing ρ/g.

    Notes
    -----
    **Axes.** MSS uses x forward, y starboard, z down; the dataset uses the WAMIT/Capytaine
    axes x forward, y port, z up (:mod:`cummins.conventions`). With
    T = diag(1, −1, −1, 1, −1, −1) (``conventions.MSS_AXIS_SIGNS``), every 6×6 matrix is
    converted as M_cummins = T M_mss T: added mass, damping, stiffness ``C`` and rigid-body
    mass ``MRB``. The couplings 12, 13, 15, 16, 24, 34, 45, 46 (and transposes) change sign;
    for the symmetric hulls here that is 15, 24 and 46. The tests check that the MSS and
    WAMIT files of the same vessel then agree.

    **A∞ and A(0).** ``wamit2vessel`` stores A(0) at ``freqs(1) = 0`` and A∞ at
    ``freqs(end) = 10``, a placeholder, not a frequency. ShipX/VERES files (strip theory) hold
    finite frequencies only and have no A∞. The last entry is taken as A∞ only when its
    frequency is exactly 10 rad/s **and** its damping ``B(:,:,end)`` is identically zero (BEM
    damping at ω = ∞ is zero; at a computed frequency it is not). Otherwise the last entry is
    an ordinary frequency and no ``added_mass_inf`` is returned (identify A∞ jointly,
    Perez & Fossen section 9).

    **Excitation is left out.** ``vessel.forceRAO`` does not follow one convention across MSS
    files. In ``semisub.mat`` it equals the WAMIT ``.3`` data with MSS heading = −β_WAMIT,
    force = T X and WAMIT's e^{+iωt} phase; in ``fpso.mat`` (the file of the MSS FDI demos)
    the headings 180-350° repeat 0-170° instead of mirroring them and the sway, roll and yaw
    phases are conjugated. A file does not say which it follows, so the reader cannot convert
    it reliably. Read the WAMIT ``.3`` for excitation.

    **Forward speed.** At a speed U > 0 the strip-theory A(ω) and B(ω) include the speed
    terms (they are not symmetric: A_ij ≠ A_ji is expected, and the reciprocity warnings say
    so). Cummins' equation with a radiation model fitted to them describes the vessel moving
    at that one constant speed, in the frame that moves with it; it does not cover manoeuvring
    (changing speed or heading), the speed dependence of the restoring or viscous terms, or
    the encounter-frequency shift of the waves, which the user applies.

    **Other fields.** ``vessel.Bv`` (viscous damping), ``motionRAO`` and ``driftfrc`` are not
    part of the data model and are ignored. The struct does
    not record the water depth; ``water_depth`` is set to inf (deep water, as in all MSS
    examples).
    """
    p = Path(path)
    vessel = _load_vessel(p)
    if ulen is not None and float(ulen) != 1.0:
        raise FileFormatError(
            f"ulen={ulen!r} was given, but MSS vessel files are dimensional SI and have no "
            "length scale; leave ulen out",
            path=p,
        )
    freqs, A, B, k_speed, forward_speed, n_speeds = _radiation_arrays(vessel, p, speed)
    nf = freqs.size
    A = np.moveaxis(A, 2, 0)  # (N, 6, 6), [ω, influenced, radiating]
    B = np.moveaxis(B, 2, 0)

    T = MSS_AXIS_SIGNS
    TT = np.outer(T, T)
    # "+ 0.0" turns the -0.0 that sign flips make of zero entries back into 0.0.
    A = A * TT + 0.0
    B = B * TT + 0.0

    has_zero = freqs[0] == 0.0
    has_inf = bool(freqs[-1] == MSS_INF_PLACEHOLDER and not B[-1].any() and A[-1].any())
    a_zero = A[0] if has_zero else None
    a_inf = A[-1] if has_inf else None
    keep = np.ones(nf, dtype=bool)
    keep[0] = not has_zero
    if has_inf:
        keep[-1] = False
    logger.debug("%s: A(0) %s, A∞ %s (last freq %g)", p, has_zero, has_inf, freqs[-1])

    rho_v, g_v = _constants(vessel, rho, g, p)

    C = _restoring(vessel, p, k_speed, n_speeds, nf)
    M = None
    if "MRB" in vessel:
        Mm = _field(vessel, "MRB", p, "rigid-body mass matrix")
        if Mm.shape != (6, 6):
            raise FileFormatError(f"vessel.MRB has shape {Mm.shape}; expected (6, 6)", path=p)
        M = Mm * TT + 0.0

    ds = build_hydro(
        freqs[keep],
        A[keep],
        B[keep],
        list(RIGID_DOFS),
        added_mass_inf=a_inf,
        added_mass_zero=a_zero,
        hydrostatic_stiffness=C,
        inertia_matrix=M,
        rho=rho_v,
        g=g_v,
        water_depth=np.inf,
        source_format="mss",
        source_file=str(p),
        attrs={"mss_axes_converted": "T M T, T = diag(1,-1,-1,1,-1,-1)",
               "forward_speed": forward_speed},
    )
    return refuse_unphysical(ds, p)


def _radiation_arrays(vessel: dict[str, Any], p: Path,
                      speed: float | None) -> tuple[Any, ...]:
    """(freqs, A, B, speed index, speed [m/s], number of speeds): A, B as 6x6xN at one speed."""
    freqs = _field(vessel, "freqs", p, "frequencies [rad/s]").ravel()
    A = _field(vessel, "A", p, "added mass, 6x6xN")
    B = _field(vessel, "B", p, "potential damping, 6x6xN")
    nf = freqs.size
    k_speed, forward_speed = _pick_speed(vessel, A, B, nf, speed, p)
    n_speeds = _n_speeds(A)
    for name, X in (("A", A), ("B", B)):
        if X.ndim == 2 and nf == 1:
            X = X[:, :, None]
        if X.ndim == 4:
            X = X[:, :, :, k_speed]
        if X.shape != (6, 6, nf):
            raise FileFormatError(
                f"vessel.{name} has shape {X.shape}; expected (6, 6, {nf}) for the {nf} entries "
                "of vessel.freqs",
                path=p,
            )
        if name == "A":
            A = X
        else:
            B = X
    if nf < 2 or (freqs < 0).any() or (np.diff(freqs) <= 0).any():
        bad = np.nonzero(np.diff(freqs) <= 0)[0]
        where = f" (at MATLAB index {int(bad[0]) + 2})" if bad.size else ""
        raise FileFormatError(
            f"vessel.freqs must be >= 0, strictly ascending and unique{where}, got "
            f"{freqs[:6]}{' ...' if nf > 6 else ''}; fix the vessel struct",
            path=p,
        )
    return freqs, A, B, k_speed, forward_speed, n_speeds


def _constants(vessel: dict[str, Any], rho: float | None, g: float | None,
               p: Path) -> tuple[float, float]:
    """ρ and g: the arguments, else vessel.main."""
    main_v = vessel.get("main")
    main: dict[str, Any] = main_v if isinstance(main_v, dict) else {}
    rho_v = rho if rho is not None else _scalar(main, "rho")
    g_v = g if g is not None else _scalar(main, "g")
    missing = []
    if rho_v is None:
        missing.append("rho=... (water density, kg/m^3)")
    if g_v is None:
        missing.append("g=... (gravity, m/s^2)")
    if missing:
        raise FileFormatError(
            "vessel.main does not give " + " and ".join(m.split("=")[0] for m in missing)
            + "; pass " + " and ".join(missing),
            path=p,
        )

    return float(rho_v), float(g_v)  # type: ignore[arg-type]


def _restoring(vessel: dict[str, Any], p: Path, k_speed: int, n_speeds: int,
               nf: int) -> np.ndarray | None:
    """vessel.C in cummins axes at the chosen speed, when it is one matrix for all ω."""
    if "C" not in vessel:
        return None
    TT = np.outer(MSS_AXIS_SIGNS, MSS_AXIS_SIGNS)
    C = None
    Cm = _field(vessel, "C", p, "hydrostatic stiffness")
    if Cm.ndim == 4 and Cm.shape[3] == n_speeds:
        Cm = Cm[:, :, :, k_speed]
    if Cm.ndim == 3 and Cm.shape[:2] == (6, 6):
        ref = Cm[:, :, -1]
        if np.abs(Cm - ref[:, :, None]).max() <= 1e-9 * max(np.abs(ref).max(), 1.0):
            C = ref * TT + 0.0
        else:
            warnings.warn(
                f"{p}: vessel.C varies with frequency; hydrostatic_stiffness is left out "
                "(the data model holds one restoring matrix)",
                HydroDataWarning,
                stacklevel=3,  # the caller of read_mss
            )
    elif Cm.shape == (6, 6):
        C = Cm * TT + 0.0
    else:
        raise FileFormatError(
            f"vessel.C has shape {Cm.shape}; expected (6, 6), (6, 6, {nf})"
            + (f" or (6, 6, {nf}, {n_speeds}) (one per speed)" if n_speeds > 1 else ""),
            path=p,
        )
    return C


def _n_speeds(M: np.ndarray) -> int:
    return int(M.shape[3]) if M.ndim == 4 else 1


def _pick_speed(vessel: dict[str, Any], A: np.ndarray, B: np.ndarray, nf: int,
                speed: float | None, p: Path) -> tuple[int, float]:
    """Index along the speed axis of ``vessel.A``/``B`` and the speed [m/s] it holds."""
    n = _n_speeds(A)
    if _n_speeds(B) != n:
        raise FileFormatError(
            f"vessel.A has shape {A.shape} and vessel.B {B.shape}: they must hold the same "
            "forward speeds (6, 6, N, Nspeed)",
            path=p,
        )
    if "velocities" in vessel:
        vel = _field(vessel, "velocities", p, "forward speeds [m/s]").ravel()
    elif A.ndim == 4:
        raise FileFormatError(
            f"vessel.A has a forward-speed dimension {A.shape} but the struct has no "
            "vessel.velocities to say which speeds; add it (veres2vessel writes it)",
            path=p,
        )
    else:
        vel = np.zeros(1)
    if vel.size != n:
        raise FileFormatError(
            f"vessel.velocities has {vel.size} speeds but vessel.A holds {n} (shape "
            f"{A.shape}); the struct is inconsistent: re-run veres2vessel",
            path=p,
        )
    listed = ", ".join(f"{v:g}" for v in vel)
    if speed is None:
        if n == 1 and vel[0] == 0.0:
            return 0, 0.0
        raise FileFormatError(
            f"holds data at {n} forward speed{'s' if n > 1 else ''} U = {listed} m/s "
            "(vessel.velocities); pick one with speed=U (command line: --speed U)",
            path=p,
        )
    u = float(speed)
    match = np.nonzero(np.abs(vel - u) <= 1e-9 * max(1.0, abs(u)))[0]
    if match.size == 0:
        raise FileFormatError(
            f"has no data at forward speed {u:g} m/s; its speeds are U = {listed} m/s "
            "(vessel.velocities)",
            path=p,
        )
    return int(match[0]), float(vel[match[0]])
