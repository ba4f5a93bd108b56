"""The hydrodynamic data model: build, validate, select couplings.

Hydrodynamic data are an :class:`xarray.Dataset` with Capytaine's names:

dims
    ``omega`` [rad/s] (finite, > 0, ascending, unique), ``influenced_dof``, ``radiating_dof``,
    ``wave_direction`` [rad] (only when excitation is present).
variables
    ``added_mass``, ``radiation_damping`` (omega, influenced_dof, radiating_dof), SI;
    ``added_mass_inf``, ``added_mass_zero`` (influenced_dof, radiating_dof) when the source has
    them; ``excitation_force`` (omega, wave_direction, influenced_dof), complex, e^{-iωt}, per
    metre of wave amplitude; ``hydrostatic_stiffness``, ``inertia_matrix``
    (influenced_dof, radiating_dof); ``coupling_nonzero`` (influenced_dof, radiating_dof) bool,
    set by validation.
attributes
    ``rho`` [kg/m^3], ``g`` [m/s^2], ``water_depth`` [m] (inf = deep), ``source_format``,
    ``source_file``.

Every reader ends in :func:`validate_hydro`, so later steps never re-check their input.
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import FrameType
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from .conventions import (
    DIM_DIRECTION,
    DIM_INFLUENCED,
    DIM_OMEGA,
    DIM_RADIATING,
    UNITS,
    is_rotation,
)
from .errors import HydroDataError, HydroDataWarning

if TYPE_CHECKING:
    from .models import RadiationFit

__all__ = [
    "build_hydro",
    "validate_hydro",
    "check_hydro",
    "Finding",
    "nonzero_couplings",
    "select_dofs",
    "symmetrised",
    "fitted_hydro",
]

#: Relative asymmetry of A or B above which validation warns (reciprocity A_ij = A_ji holds at
#: zero speed; real BEM data show up to 0.7 % of max|A| on coarse meshes, shared/data/capytaine).
SYMMETRY_TOLERANCE = 1e-2
#: Negative diagonal damping below -tol * max B_ii is reported (Capytaine README: noise of
#: ~1e-3 max B is normal at high frequency where B ~ 0).
NEGATIVE_DAMPING_TOLERANCE = 1e-3
#: A coupling whose A_ij and B_ij are below tol * sqrt(scale_i scale_j) is identically zero.
ZERO_COUPLING_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Finding:
    """One data-quality observation.

    Attributes
    ----------
    kind
        ``"asymmetry"``, ``"negative_damping"``, ``"zero_coupling"``, ...
    message
        Human-readable sentence naming DOFs, frequencies and sizes.
    severity
        ``"warning"`` or ``"info"``.
    details
        Machine-readable extras (DOF names, frequencies, sizes) for ``--json``.
    """

    kind: str
    message: str
    severity: str = "warning"
    details: dict[str, Any] = field(default_factory=dict)


def _as_matrix_stack(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise HydroDataError(f"{name}: expected real numbers of shape {shape}, got {exc}") from exc
    if arr.shape != shape:
        raise HydroDataError(f"{name}: expected shape {shape}, got {arr.shape}")
    return arr


def build_hydro(
    omega: Sequence[float] | np.ndarray,
    added_mass: np.ndarray,
    radiation_damping: np.ndarray,
    dofs: Sequence[str],
    *,
    added_mass_inf: np.ndarray | None = None,
    added_mass_zero: np.ndarray | None = None,
    excitation_force: np.ndarray | None = None,
    wave_direction: Sequence[float] | np.ndarray | None = None,
    hydrostatic_stiffness: np.ndarray | None = None,
    inertia_matrix: np.ndarray | None = None,
    rho: float = 1025.0,
    g: float = 9.81,
    water_depth: float = np.inf,
    source_format: str = "arrays",
    source_file: str = "",
    attrs: dict[str, Any] | None = None,
    validate: bool = True,
) -> xr.Dataset:
    """Assemble and validate a hydrodynamic dataset from arrays.

    Parameters
    ----------
    omega
        Frequencies [rad/s], any order. Entries equal to 0 or ``inf`` are taken as A(0) and A∞
        (when ``added_mass_zero`` / ``added_mass_inf`` are not given) and removed from the grid.
    added_mass, radiation_damping
        Shape (n_omega, n_dof, n_dof), ``[ω, influenced, radiating]``, SI.
    dofs
        DOF names (Capytaine's: ``Surge ... Yaw``, ``<body>__<Dof>``).
    excitation_force
        Complex, shape (n_omega, n_direction, n_dof), e^{-iωt}, per metre of wave amplitude.
    wave_direction
        Headings [rad]; required with ``excitation_force``.

    Returns
    -------
    xarray.Dataset
        Sorted by ω and validated (:func:`validate_hydro`).
    """
    dofs = [str(d) for d in dofs]
    n = len(dofs)
    if len(set(dofs)) != n:
        raise HydroDataError(f"DOF names must be unique, got {dofs}")
    w = np.asarray(omega, dtype=float).ravel()
    nw = w.size
    A = _as_matrix_stack("added_mass", added_mass, (nw, n, n))
    B = _as_matrix_stack("radiation_damping", radiation_damping, (nw, n, n))
    X, beta = _excitation(excitation_force, wave_direction, (nw, n))
    keep, added_mass_inf, added_mass_zero = _end_points(w, A, added_mass_inf, added_mass_zero)
    w, A, B = w[keep], A[keep], B[keep]
    if X is not None:
        X = X[keep]
    order = np.argsort(w, kind="stable")
    w, A, B = w[order], A[order], B[order]
    if X is not None:
        X = X[order]

    coords: dict[str, Any] = {
        DIM_OMEGA: (DIM_OMEGA, w, {"units": UNITS["omega"], "long_name": "angular frequency"}),
        DIM_INFLUENCED: (DIM_INFLUENCED, dofs),
        DIM_RADIATING: (DIM_RADIATING, dofs),
    }
    mat = (DIM_INFLUENCED, DIM_RADIATING)
    stack = (DIM_OMEGA, *mat)
    data_vars: dict[str, Any] = {
        "added_mass": (stack, A, {"units": UNITS["added_mass"]}),
        "radiation_damping": (stack, B, {"units": UNITS["radiation_damping"]}),
    }
    for name, value in (
        ("added_mass_inf", added_mass_inf),
        ("added_mass_zero", added_mass_zero),
        ("hydrostatic_stiffness", hydrostatic_stiffness),
        ("inertia_matrix", inertia_matrix),
    ):
        if value is not None:
            data_vars[name] = (mat, _as_matrix_stack(name, value, (n, n)), {"units": UNITS[name]})
    if X is not None:
        coords[DIM_DIRECTION] = (DIM_DIRECTION, beta, {"units": UNITS["wave_direction"]})
        data_vars["excitation_force"] = (
            (DIM_OMEGA, DIM_DIRECTION, DIM_INFLUENCED),
            X,
            {"units": UNITS["excitation_force"]},
        )
    all_attrs: dict[str, Any] = dict(attrs or {})
    all_attrs.update(
        rho=float(rho),
        g=float(g),
        water_depth=float(water_depth),
        source_format=str(source_format),
        source_file=str(source_file),
    )
    ds = xr.Dataset(data_vars, coords=coords, attrs=all_attrs)
    return validate_hydro(ds) if validate else ds


def _excitation(excitation_force: Any, wave_direction: Any, shape: tuple[int, int],
                ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(X, β) of :func:`build_hydro` as arrays, X of shape (n_omega, n_direction, n_dof)
    checked; (None, None) without excitation."""
    if excitation_force is None:
        return None, None
    nw, n = shape
    if wave_direction is None:
        raise HydroDataError("excitation_force given without wave_direction")
    beta = np.asarray(wave_direction, dtype=float).ravel()
    X = np.asarray(excitation_force, dtype=complex)
    if X.shape != (nw, beta.size, n):
        raise HydroDataError(
            f"excitation_force: expected shape {(nw, beta.size, n)} "
            f"(omega, wave_direction, dof), got {X.shape}"
        )
    return X, beta


def _end_points(w: np.ndarray, A: np.ndarray, added_mass_inf: Any, added_mass_zero: Any,
                ) -> tuple[np.ndarray, Any, Any]:
    """(the finite, positive frequencies of ``w``, A∞, A(0)) of :func:`build_hydro`: an entry
    ω = inf (ω = 0) gives A∞ (A(0)) unless it is given; at most one of each."""
    if np.isnan(w).any():
        raise HydroDataError("omega contains NaN")
    is_inf = np.isposinf(w)
    is_zero = w == 0.0
    if (w < 0).any():
        raise HydroDataError(f"omega must be >= 0, got {w[w < 0][:3]}")
    if is_inf.any():
        if is_inf.sum() > 1:
            raise HydroDataError("omega holds more than one infinite-frequency entry")
        if added_mass_inf is None:
            added_mass_inf = A[is_inf][0]
    if is_zero.any():
        if is_zero.sum() > 1:
            raise HydroDataError("omega holds more than one zero-frequency entry")
        if added_mass_zero is None:
            added_mass_zero = A[is_zero][0]
    return ~(is_inf | is_zero), added_mass_inf, added_mass_zero


def _stacklevel_outside_package() -> int:
    """``stacklevel`` that makes a warning point at the first caller outside cummins."""
    pkg = os.path.dirname(os.path.abspath(__file__))
    frame: FrameType | None = sys._getframe(1)
    level = 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(pkg):
        frame = frame.f_back
        level += 1
    return level


def _diag_scale(M: np.ndarray) -> np.ndarray:
    """Per-DOF scale max_ω |M_kk(ω)| of a (nw, n, n) stack."""
    return np.abs(np.diagonal(M, axis1=-2, axis2=-1)).max(axis=0)


def _zero_mask(ds: xr.Dataset, tol: float) -> np.ndarray:
    """True where coupling (i, j) is identically zero in A, B (and A∞)."""
    A = ds["added_mass"].values
    B = ds["radiation_damping"].values
    if "added_mass_inf" in ds:
        A = np.concatenate([A, ds["added_mass_inf"].values[None]], axis=0)
    dofs = [str(d) for d in ds[DIM_INFLUENCED].values]
    a, b = _diag_scale(A), _diag_scale(B)
    # Diagonal scale compared with the largest diagonal of the same kind (translation or
    # rotation), so that e.g. the yaw of a body of revolution (~1e-31 of the others) counts as
    # zero, while off-diagonal terms are compared with their two diagonals.
    rot = np.array([is_rotation(d) for d in dofs])
    zero = np.zeros((len(dofs), len(dofs)), dtype=bool)
    for k in range(len(dofs)):
        same = rot == rot[k]
        ref_a, ref_b = a[same].max(), b[same].max()
        zero[k, k] = a[k] <= tol * ref_a and b[k] <= tol * max(ref_b, np.finfo(float).tiny)
    amax = np.abs(A).max(axis=0)
    bmax = np.abs(B).max(axis=0)
    for i in range(len(dofs)):
        for j in range(len(dofs)):
            if i == j:
                continue
            if zero[i, i] or zero[j, j]:
                zero[i, j] = True
                continue
            za = amax[i, j] <= tol * np.sqrt(a[i]) * np.sqrt(a[j])
            zb = bmax[i, j] <= tol * np.sqrt(b[i]) * np.sqrt(b[j])
            zero[i, j] = bool(za and zb)
    return zero


def check_hydro(
    ds: xr.Dataset,
    *,
    symmetry_tolerance: float = SYMMETRY_TOLERANCE,
    negative_damping_tolerance: float = NEGATIVE_DAMPING_TOLERANCE,
    zero_tolerance: float = ZERO_COUPLING_TOLERANCE,
) -> list[Finding]:
    """Data-quality findings of a structurally valid dataset (nothing is raised or warned).

    Reports asymmetry of A and B (worst pair and size), negative diagonal damping (the
    frequencies, likely irregular frequencies or noise), a damping matrix that is not positive
    semidefinite (not passive as a whole), and identically zero couplings.
    """
    return _findings(
        ds, symmetry_tolerance, negative_damping_tolerance, _zero_mask(ds, zero_tolerance)
    )


def _findings(
    ds: xr.Dataset, symmetry_tolerance: float, negative_damping_tolerance: float, zero: np.ndarray
) -> list[Finding]:
    """The findings of :func:`check_hydro`, given the zero-coupling mask (:func:`_zero_mask`)."""
    findings: list[Finding] = []
    dofs = [str(d) for d in ds[DIM_INFLUENCED].values]
    w = ds[DIM_OMEGA].values
    for var in ("added_mass", "radiation_damping"):
        M = ds[var].values
        d = np.sqrt(_diag_scale(M))  # sqrt first: no overflow for huge values
        scale = np.outer(d, d)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            rel = np.abs(M - np.swapaxes(M, 1, 2)).max(axis=0) / scale
        rel = np.where(np.isfinite(rel), rel, 0.0)
        i, j = np.unravel_index(np.argmax(rel), rel.shape)
        if rel[i, j] > symmetry_tolerance:
            findings.append(
                Finding(
                    "asymmetry",
                    f"{var} is not symmetric: worst pair ({dofs[i]}, {dofs[j]}) differs from "
                    f"its transpose by {rel[i, j]:.2%} of sqrt(max|{var}_ii| max|{var}_jj|); "
                    "reciprocity (A_ij = A_ji at zero speed) suggests a mesh or reader problem",
                    details={"variable": var, "pair": [dofs[i], dofs[j]], "size": float(rel[i, j])},
                )
            )
    B = ds["radiation_damping"].values
    for k, d in enumerate(dofs):
        bkk = B[:, k, k]
        peak = np.abs(bkk).max()
        if peak == 0:
            continue
        bad = bkk < -negative_damping_tolerance * peak
        if bad.any():
            ws = w[bad]
            worst = int(np.argmin(bkk))
            shown = ", ".join(f"{x:.4g}" for x in ws[:8]) + (" ..." if ws.size > 8 else "")
            findings.append(
                Finding(
                    "negative_damping",
                    f"radiation_damping[{d}, {d}] is negative at {ws.size} frequencies "
                    f"(omega = {shown} rad/s; worst {bkk[worst] / peak:.1%} of its peak at "
                    f"{w[worst]:.4g} rad/s): likely irregular frequencies or numerical noise",
                    details={
                        "dof": d,
                        "omega": [float(x) for x in ws],
                        "worst_relative": float(bkk[worst] / peak),
                    },
                )
            )
    findings.extend(_damping_not_psd(w, B, dofs, negative_damping_tolerance))
    zero_pairs = [
        (dofs[i], dofs[j]) for i in range(len(dofs)) for j in range(len(dofs)) if zero[i, j]
    ]
    if zero_pairs:
        findings.append(
            Finding(
                "zero_coupling",
                f"{len(zero_pairs)} of {len(dofs) ** 2} couplings are identically zero "
                "(symmetry of the hull) and will be skipped",
                severity="info",
                details={"pairs": [list(p) for p in zero_pairs]},
            )
        )
    return findings


def scaled_damping_eig(
    B: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Eigen-decomposition of the damping matrices, each DOF scaled by its peak damping.

    ``B`` is (nω, n, n). The symmetric part of B(ω) is scaled as D B D with
    D = diag(max_ω B_ii)^{-1/2} over the DOFs whose diagonal damping is not zero, so that
    "negative" is relative to each DOF's own scale. Returns ``(lam, V, idx, finite, diag)``:
    ascending eigenvalues (nω, m) and eigenvectors (nω, m, m) of the m DOFs ``idx``, whether
    the scaled matrix was finite at each frequency (non-finite ones get lam = 0), and the
    scaled matrix's diagonal (nω, m), B_kk / max_ω B_kk.
    """
    Bs = 0.5 * (B + np.swapaxes(B, 1, 2))
    peak = np.abs(np.diagonal(Bs, axis1=1, axis2=2)).max(axis=0)
    idx = np.flatnonzero(peak > 0)
    sq = np.sqrt(peak[idx])  # divided one side at a time: no overflow for subnormal peaks
    with np.errstate(over="ignore", invalid="ignore"):
        Bsc = Bs[:, idx][:, :, idx] / sq[None, :, None] / sq[None, None, :]
    finite = np.all(np.isfinite(Bsc), axis=(1, 2))
    Bsc = np.where(finite[:, None, None], Bsc, 0.0)
    lam, V = np.linalg.eigh(Bsc)
    return lam, V, idx, finite, np.diagonal(Bsc, axis1=1, axis2=2)


def _damping_not_psd(
    w: np.ndarray, B: np.ndarray, dofs: list[str], tolerance: float
) -> list[Finding]:
    """A finding when B(ω) (symmetric part, each DOF scaled by its peak damping) has an
    eigenvalue below −``tolerance`` at a frequency where no diagonal does: the data are not
    passive there as a whole (appendix A.5) though each diagonal is, so no passive model can
    match them."""
    if len(dofs) < 2:
        return []
    lam, V, idx, finite, diag = scaled_damping_eig(B)
    if idx.size < 2:
        return []
    # frequencies with a negative diagonal are reported as such (negative_damping): this
    # finding is about the couplings, where every diagonal is fine and the matrix is not
    diag_ok = np.all(diag >= -tolerance, axis=1)
    bad = (lam[:, 0] < -tolerance) & diag_ok & finite
    if not bad.any():
        return []
    lam = np.where(bad[:, None], lam, np.inf)
    k = int(np.argmin(lam[:, 0]))
    comp = np.abs(V[k, :, 0])
    top = [dofs[idx[m]] for m in np.argsort(comp)[::-1][:2]]
    ws = w[bad]
    shown = ", ".join(f"{x:.4g}" for x in ws[:8]) + (" ..." if ws.size > 8 else "")
    return [Finding(
        "damping_not_psd",
        f"radiation_damping is not positive semidefinite at {ws.size} frequencies where every "
        f"diagonal is (omega = "
        f"{shown} rad/s; worst eigenvalue {lam[k, 0]:.2g} of the damping scaled by each DOF's "
        f"peak, at {w[k]:.4g} rad/s, mostly {' and '.join(top)}): the data are not passive "
        "there as a whole, so no passive model can match them (MIMO passivity enforcement fits "
        "the nearest passive data); likely irregular frequencies or mesh noise",
        details={"omega": [float(x) for x in ws], "worst_eigenvalue": float(lam[k, 0]),
                 "worst_omega": float(w[k]), "dofs": top},
    )]


def validate_hydro(
    ds: xr.Dataset,
    *,
    zero_tolerance: float = ZERO_COUPLING_TOLERANCE,
    warn: bool = True,
) -> xr.Dataset:
    """Check a hydrodynamic dataset and mark its non-zero couplings.

    Raises :class:`HydroDataError` for structural problems (missing variables, wrong shapes,
    a bad ω grid, NaN/inf values) and emits :class:`HydroDataWarning` for data-quality
    findings (see :func:`check_hydro`). Returns the dataset with ``coupling_nonzero`` set.
    """
    src = ds.attrs.get("source_file") or "dataset"
    for name in ("added_mass", "radiation_damping"):
        if name not in ds:
            raise HydroDataError(f"{src}: variable {name!r} is missing")
    for dim in (DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING):
        if dim not in ds.dims:
            raise HydroDataError(f"{src}: dimension {dim!r} is missing")
    w = np.asarray(ds[DIM_OMEGA].values, dtype=float)
    if w.size == 0:
        raise HydroDataError(f"{src}: no finite frequencies")
    if not np.all(np.isfinite(w)) or not np.all(w > 0):
        raise HydroDataError(
            f"{src}: omega must be finite and > 0 (got {w[~(np.isfinite(w) & (w > 0))][:3]})"
        )
    if w.size > 1 and not np.all(np.diff(w) > 0):
        dup = w[1:][np.diff(w) <= 0]
        raise HydroDataError(
            f"{src}: omega must be strictly ascending and unique; repeated or unsorted at "
            f"{dup[:3]} rad/s"
        )
    infl = [str(d) for d in ds[DIM_INFLUENCED].values]
    rad = [str(d) for d in ds[DIM_RADIATING].values]
    if infl != rad:
        raise HydroDataError(f"{src}: influenced_dof {infl} and radiating_dof {rad} differ")
    n = len(infl)
    for name in ("added_mass", "radiation_damping"):
        da = ds[name]
        if da.dims != (DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING):
            ds[name] = da = da.transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING)
        bad = ~np.isfinite(da.values)
        if bad.any():
            k, i, j = np.argwhere(bad)[0]
            raise HydroDataError(
                f"{src}: {name} has {int(bad.sum())} non-finite values, first at omega = "
                f"{w[k]:.6g} rad/s, ({infl[i]}, {infl[j]}); remove that frequency or fix the file"
            )
    for name in ("added_mass_inf", "added_mass_zero", "hydrostatic_stiffness", "inertia_matrix"):
        if name in ds:
            v = ds[name]
            if v.shape != (n, n):
                raise HydroDataError(f"{src}: {name} must be ({n}, {n}), got {v.shape}")
            if not np.all(np.isfinite(v.values)):
                raise HydroDataError(f"{src}: {name} has non-finite values")
    if "excitation_force" in ds:
        X = ds["excitation_force"]
        if set(X.dims) != {DIM_OMEGA, DIM_DIRECTION, DIM_INFLUENCED}:
            raise HydroDataError(f"{src}: excitation_force has dims {X.dims}")
        if not np.all(np.isfinite(X.values)):
            raise HydroDataError(f"{src}: excitation_force has non-finite values")
    for key in ("rho", "g"):
        val = ds.attrs.get(key)
        if val is None or not np.isfinite(val) or val <= 0:
            raise HydroDataError(f"{src}: attribute {key!r} must be a positive number, got {val!r}")
    zero = _zero_mask(ds, zero_tolerance)
    if warn:
        for f in _findings(ds, SYMMETRY_TOLERANCE, NEGATIVE_DAMPING_TOLERANCE, zero):
            if f.severity == "warning":
                warnings.warn(
                    f"{src}: {f.message}",
                    HydroDataWarning,
                    stacklevel=_stacklevel_outside_package(),
                )
    ds["coupling_nonzero"] = ((DIM_INFLUENCED, DIM_RADIATING), ~zero)
    return ds


def nonzero_couplings(ds: xr.Dataset, *, diagonal_first: bool = False) -> list[tuple[str, str]]:
    """(influenced, radiating) pairs that are not identically zero, in matrix order."""
    dofs = [str(d) for d in ds[DIM_INFLUENCED].values]
    if "coupling_nonzero" in ds:
        nz = np.asarray(ds["coupling_nonzero"].values, dtype=bool)
    else:
        nz = ~_zero_mask(ds, ZERO_COUPLING_TOLERANCE)
    pairs = [(dofs[i], dofs[j]) for i in range(len(dofs)) for j in range(len(dofs)) if nz[i, j]]
    if diagonal_first:
        pairs.sort(key=lambda p: p[0] != p[1])
    return pairs


def select_dofs(ds: xr.Dataset, dofs: Sequence[str]) -> xr.Dataset:
    """Sub-dataset restricted to ``dofs`` (both DOF dimensions), revalidated quietly."""
    known = [str(d) for d in ds[DIM_INFLUENCED].values]
    missing = [d for d in dofs if d not in known]
    if missing:
        raise HydroDataError(f"unknown DOF names {missing}; the dataset has {known}")
    sub = ds.sel({DIM_INFLUENCED: list(dofs), DIM_RADIATING: list(dofs)})
    return validate_hydro(sub.drop_vars("coupling_nonzero", errors="ignore"), warn=False)


def symmetrised(hydro: xr.Dataset) -> xr.Dataset:
    """A copy whose A, B (and A∞) are replaced by their symmetric parts (X + Xᵀ)/2.

    The best estimate of a reciprocal kernel from data that break reciprocity numerically;
    the fit of K̂_ij then stands for K̂_ji as well
    (:attr:`~cummins.models.RadiationFit.symmetric`). Data that are exactly symmetric already
    (such as this function's own output: (X + Xᵀ)/2 is symmetric bit for bit) come back as
    they are, so the steps of the MIMO passivity pipeline that each ask for the fitted data do
    not copy them again.
    """
    names = [v for v in ("added_mass", "radiation_damping", "added_mass_inf") if v in hydro]
    if all(np.array_equal(a := np.asarray(hydro[v].values), np.swapaxes(a, -1, -2))
           for v in names):
        return hydro
    out = hydro.copy(deep=False)
    for var in ("added_mass", "radiation_damping", "added_mass_inf"):
        if var in out:
            da = out[var]
            vals = np.asarray(da.values, dtype=float)
            out[var] = da.copy(data=0.5 * (vals + np.swapaxes(vals, -1, -2)))
    return out


def fitted_hydro(hydro: xr.Dataset, fit: RadiationFit) -> xr.Dataset:
    """The data as ``fit`` saw them: :func:`symmetrised` when only the upper triangle was
    fitted (reciprocity, ``fit.symmetric``), else ``hydro`` itself. Measuring a symmetric fit
    against the raw K_ij of data that break reciprocity (FPSO B: 6.8 %, barge B24: 2 %) charges
    it for an asymmetry no symmetric model can have (MIMO enforcement: FPSO heave–pitch x3.0
    against x1.8, barge surge–pitch x3.6 against x1.0)."""
    return symmetrised(hydro) if getattr(fit, "symmetric", False) else hydro
