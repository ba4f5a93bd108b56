"""Data preparation for one coupling (8.3.1, step 1 of 8.4): K(jω), band, wild points.

Nothing here needs a mouse: wild points and irregular-frequency spikes are found by rules that
are stated with each dropped point, and can be overridden (``wild_points="none"`` or an
explicit list of frequencies).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from ..conventions import DIM_INFLUENCED, DIM_OMEGA
from ..errors import FitError

__all__ = [
    "kernel_response",
    "PreparedCoupling",
    "irregular_frequencies",
    "prepare_coupling",
    "residual_outliers",
    "NEGATIVE_DAMPING_TOLERANCE",
    "OUTLIER_SIGMAS",
    "OUTLIER_FLOOR",
]

#: Diagonal damping below −tol × max_ω B_kk is unphysical (a passive body radiates energy):
#: BEM noise is ~1e-3 of the peak where B ~ 0 (Capytaine README), irregular-frequency spikes are
#: 5–30 % of it (FPSO, MSS README), so 1 % separates the two.
NEGATIVE_DAMPING_TOLERANCE = 1e-2
#: A point is an outlier of the fitted model when its residual exceeds this many robust
#: standard deviations (1.4826 × median |residual|) of the other points ...
OUTLIER_SIGMAS = 8.0
#: ... and this fraction of max|K| (so that near-exact fits do not flag rounding).
OUTLIER_FLOOR = 0.02


def kernel_response(omega: Any, added_mass: Any, damping: Any, added_mass_inf: float) -> np.ndarray:
    """K(jω) = B(ω) + jω (A(ω) − A∞), eq. (10)/(48) [SI]."""
    w = np.asarray(omega, dtype=float)
    return np.asarray(damping, float) + 1j * w * (np.asarray(added_mass, float) - float(added_mass_inf))


@dataclass(frozen=True)
class PreparedCoupling:
    """The data of one coupling ready to fit.

    Attributes
    ----------
    omega, added_mass, damping, K
        Retained frequencies [rad/s] and A, B, K there [SI].
    band
        (ω_min, ω_max) [rad/s] of the band asked for (clipped to the data).
    dropped
        ((ω, reason), ...) of the points of the band that were removed.
    """

    omega: np.ndarray
    added_mass: np.ndarray
    damping: np.ndarray
    K: np.ndarray
    band: tuple[float, float]
    dropped: tuple[tuple[float, str], ...]


def _dofs(hydro: xr.Dataset) -> list[str]:
    return [str(d) for d in hydro[DIM_INFLUENCED].values]


def irregular_frequencies(
    hydro: xr.Dataset,
    *,
    dofs: Sequence[str] | None = None,
    tolerance: float = NEGATIVE_DAMPING_TOLERANCE,
    omega_mask: np.ndarray | None = None,
) -> tuple[float | None, list[tuple[float, str]]]:
    """Frequencies where a diagonal damping is negative beyond ``tolerance`` × its peak.

    Parameters
    ----------
    hydro
        The data model.
    dofs
        DOFs whose diagonal damping is examined (default all).
    tolerance
        Relative tolerance (see :data:`NEGATIVE_DAMPING_TOLERANCE`).
    omega_mask
        Only frequencies where this is True are considered (the band).

    Returns
    -------
    cut, flagged
        ``cut`` is the lowest flagged frequency when two or more are flagged — irregular
        frequencies come in a sequence that grows denser with ω, so the data above the first
        one are not trusted — otherwise None; ``flagged`` lists (ω, reason).
    """
    names = _dofs(hydro)
    w = hydro[DIM_OMEGA].values
    B = hydro["radiation_damping"].values
    mask = np.ones(w.size, bool) if omega_mask is None else np.asarray(omega_mask, bool)
    found: dict[int, list[str]] = {}
    for d in dofs if dofs is not None else names:
        k = names.index(d)
        bkk = B[:, k, k]
        peak = np.abs(bkk).max()
        if peak == 0:
            continue
        bad = np.where(mask & (bkk < -tolerance * peak))[0]
        for m in bad:
            found.setdefault(int(m), []).append(f"B[{d},{d}] = {bkk[m] / peak:.1%} of its peak")
    idx = sorted(found)
    flagged = [
        (float(w[m]), "negative diagonal damping (" + "; ".join(found[m]) + "): irregular frequency")
        for m in idx
    ]
    cut = float(w[idx[0]]) if len(idx) >= 2 else None
    return cut, flagged


def _band_of(band: Any, key: tuple[str, str]) -> tuple[float, float] | None:
    if band is None:
        return None
    if isinstance(band, Mapping):
        b = band.get(key, band.get((key[1], key[0])))
        return None if b is None else _band_of(b, key)
    try:
        lo, hi = (float(x) for x in band)
    except (TypeError, ValueError) as exc:
        raise FitError(f"band must be (omega_min, omega_max) in rad/s or a dict of them, got {band!r}") from exc
    if not lo < hi:
        raise FitError(f"band {band!r}: omega_min must be below omega_max")
    return lo, hi


def _explicit_points(w: np.ndarray, points: Any, key: tuple[str, str]) -> list[int]:
    if isinstance(points, Mapping):
        points = points.get(key, points.get((key[1], key[0]), []))
    out = []
    for p in points:
        p = float(p)
        m = int(np.argmin(np.abs(w - p)))
        if abs(w[m] - p) > 1e-6 * max(abs(p), 1e-12):
            raise FitError(
                f"wild point omega = {p} rad/s for coupling {key} is not a frequency of the data "
                f"(nearest {w[m]:.6g} rad/s)"
            )
        out.append(m)
    return out


def per_coupling(value: Any, key: tuple[str, str], default: Any) -> Any:
    """The entry of a per-coupling option dict for ``key`` (or its transpose), else ``value``."""
    if isinstance(value, Mapping):
        return value.get(key, value.get((key[1], key[0]), default))
    return value


def coupling_weights(weights: Any, key: tuple[str, str], omega: np.ndarray) -> np.ndarray | None:
    """The weights w_l on |K − K̂|² of one coupling at ``omega`` [rad/s] (None: uniform)."""
    w = per_coupling(weights, key, None)
    if w is None:
        return None
    if callable(w):
        return np.asarray(w(omega), dtype=float)
    if isinstance(w, str):
        if w == "paper":  # the weighting of (46): |K/(jω) − P'/Q|², i.e. 1/ω² on K
            return 1.0 / omega**2
        if w == "uniform":
            return None
        raise FitError(f"weights must be None, 'uniform', 'paper', a callable or a dict, got {w!r}")
    raise FitError(
        "weights must be None, 'uniform', 'paper', a callable of omega [rad/s] or a dict of "
        f"them per coupling, got {type(w).__name__}"
    )


def _is_point_dict(wild_points: Any) -> bool:
    """A dict of explicit frequency lists per coupling (as opposed to per-coupling modes)."""
    return isinstance(wild_points, Mapping) and all(
        not isinstance(v, str) for v in wild_points.values()
    )


def wild_point_option(wild_points: Any, key: tuple[str, str]) -> tuple[Any, bool]:
    """``wild_points`` of a fit for one coupling: what :func:`prepare_coupling` takes, and
    whether the model-based wild-point search runs after the fit: only where this coupling's
    mode is ``"auto"`` (a dict of per-coupling modes defaults to ``"auto"`` for couplings it
    does not name)."""
    modes = isinstance(wild_points, Mapping) and not _is_point_dict(wild_points)
    wp = per_coupling(wild_points, key, "auto") if modes else wild_points
    return wp, isinstance(wp, str) and wp == "auto"


def prepare_coupling(
    hydro: xr.Dataset,
    influenced: str,
    radiating: str,
    *,
    added_mass_inf: float,
    band: Any = None,
    wild_points: Any = "auto",
    negative_damping_tolerance: float = NEGATIVE_DAMPING_TOLERANCE,
) -> PreparedCoupling:
    """Band, wild points and K(jω) of one coupling.

    Parameters
    ----------
    hydro
        The data model (:mod:`cummins.hydro`).
    influenced, radiating
        DOF names.
    added_mass_inf
        A∞ of this coupling [SI].
    band
        (ω_min, ω_max) [rad/s], a dict of them per coupling, or None (all data).
    wild_points
        ``"auto"``: drop the irregular frequencies found in the diagonal damping of every DOF
        (:func:`irregular_frequencies`; from the first one up when there are several);
        ``"none"``: keep every point of the band; a sequence of frequencies [rad/s] (or a
        dict of them per coupling): drop exactly those.

    Returns
    -------
    PreparedCoupling
    """
    names = _dofs(hydro)
    for d in (influenced, radiating):
        if d not in names:
            raise FitError(f"unknown DOF {d!r}; the data have {names}")
    i, j = names.index(influenced), names.index(radiating)
    w = hydro[DIM_OMEGA].values
    A = hydro["added_mass"].values[:, i, j]
    B = hydro["radiation_damping"].values[:, i, j]
    key = (influenced, radiating)
    b = _band_of(band, key)
    in_band = np.ones(w.size, bool) if b is None else (w >= b[0]) & (w <= b[1])
    if not in_band.any():
        raise FitError(
            f"coupling {key}: no data frequency lies in the band {b} rad/s (the data cover "
            f"{w.min():.4g}..{w.max():.4g} rad/s)"
        )
    keep = in_band.copy()
    dropped: list[tuple[float, str]] = []
    if isinstance(wild_points, str):
        if wild_points == "auto":
            # Irregular frequencies belong to the body (the interior eigen-frequencies of its
            # waterplane), not to one DOF: every diagonal damping is examined.
            cut, flagged = irregular_frequencies(
                hydro, tolerance=negative_damping_tolerance, omega_mask=in_band
            )
            reasons = dict(flagged)
            for m in np.where(in_band)[0]:
                wm = float(w[m])
                if cut is not None and wm >= cut:
                    why = reasons.get(wm, f"above the first irregular frequency {cut:.4g} rad/s "
                                      "(several found; data above it are not trusted)")
                elif wm in reasons:
                    why = reasons[wm]
                else:
                    continue
                keep[m] = False
                dropped.append((wm, why))
        elif wild_points != "none":
            raise FitError(f"wild_points must be 'auto', 'none' or a list of frequencies, got {wild_points!r}")
    else:
        for m in _explicit_points(w, wild_points, key):
            if keep[m]:
                keep[m] = False
                dropped.append((float(w[m]), "given by the user"))
    if keep.sum() < 2:
        raise FitError(f"coupling {key}: fewer than 2 frequencies left after band and wild points")
    bw = w[in_band]
    return PreparedCoupling(
        omega=w[keep],
        added_mass=A[keep],
        damping=B[keep],
        K=kernel_response(w[keep], A[keep], B[keep], added_mass_inf),
        band=(float(bw.min()), float(bw.max())),
        dropped=tuple(sorted(dropped)),
    )


def residual_outliers(
    K: np.ndarray,
    K_hat: np.ndarray,
    *,
    sigmas: float = OUTLIER_SIGMAS,
    floor: float = OUTLIER_FLOOR,
    max_fraction: float = 0.05,
) -> np.ndarray:
    """Indices of points that the fitted model misses far more than all the others.

    A point is an outlier when |K − K̂| exceeds ``sigmas`` robust standard deviations
    (1.4826 × median |K − K̂|, which a few wild points do not inflate) and ``floor`` × max|K|.
    A wild point or a narrow spike (an irregular frequency that did not make the damping
    negative) is not representable by a stable low-order model, while a genuine resonance is.
    """
    r = np.abs(np.asarray(K) - np.asarray(K_hat))
    scale = 1.4826 * float(np.median(r))
    thr = max(sigmas * scale, floor * float(np.abs(K).max()))
    bad = r > thr
    # A wild point is isolated: a run of flagged neighbours means the model, not the data,
    # is at fault there, and those points are kept. At most max_fraction of the points go.
    isolated = bad.copy()
    isolated[1:] &= ~bad[:-1]
    isolated[:-1] &= ~bad[1:]
    idx = np.where(isolated)[0]
    cap = max(1, int(max_fraction * r.size))
    return np.sort(idx[np.argsort(r[idx])[::-1][:cap]])
