"""OpenFAST HydroDyn state-space radiation file (``<WAMITFile>.ss``, ``RdtnMod = 2``).

Layout, as HydroDyn's ``SS_Rad_Init`` (``modules/hydrodyn/src/SS_Radiation.f90``) reads it:

====== ============================================================================
line   content
====== ============================================================================
1      header (any text; ``ReadCom``)
2      6·NBody integers 0/1: the DOFs the file models (``ReadAry``)
3      N, the total number of states (``ReadVar``)
4      6·NBody integers: states per DOF, summing to N
5…     N rows of A (N values each), N rows of B (6·NBody values each), 6·NBody rows of
       C (N values each); B and C always span all 6·NBody DOFs
====== ============================================================================

Every row is one Fortran list-directed ``READ`` of a known number of values: values are
separated by blanks or commas, a row may wrap onto the following lines, whatever follows the
last value on its line is ignored, ``r*v`` repeats v r times, ``1.0+05`` and ``1.0D+05`` are
10⁵, and ``/`` (or an empty field between commas) ends the row early, leaving the remaining
values at the zero of the freshly allocated matrix.

Before reading the values HydroDyn also counts the lines after line 4 and checks
``(1 + lines − 6·NBody) / 2 = N`` (integer division) and ``N = Σ states per DOF``. Both
failures are reported as ``Severe`` errors and the run goes on: a wrapped row or a trailing
blank line only adds a spurious message (the values read are the same), but a states-per-DOF
line that does not add up leaves the matrices misread.

The model is ``ẋ = A x + B q̇`` and the radiation force is added to the body loads as
``F_rad = C x`` (``WAMIT_CalcOutput``: ``m%F_Rdtn = m%SS_Rdtn_y%y``), so C carries the minus
sign relative to cummins' fluid-memory force μ = C_cummins x (F_rad = −μ). Values are SI (N,
N m, m/s, rad/s); q̇ is the body velocity in the WAMIT axes.

States come in contiguous blocks per DOF, in DOF order; the block of DOF j holds the states
driven by the velocity of DOF j (the couplings K̂_ij for all i), which is what HydroDyn uses
the states-per-DOF line for when it removes disabled DOFs.

Notes
-----
- OpenFAST's WAMIT module enables all 6·NBody DOFs (``SS_Rdtn_InitInp%enabledDOFs = 1``). A
  file flagging a DOF 0 gets a Severe error and then sizes its matrices by the sum of the
  flags while reading 6·NBody columns: the driver writes past an array and aborts. This
  writer therefore flags every DOF 1 and writes a DOF left out (``dofs=``, or one the model
  does not have) as a zero B column, a zero C row and no states; the reader refuses a flag 0.
- HydroDyn integrates the states with its explicit fourth-order Adams–Bashforth–Moulton
  predictor–corrector at the step ``RdtnDT`` (:func:`abm4_max_step`). A pole outside that
  method's stability region makes the states grow without bound: the output turns to NaN
  within seconds and the driver still exits 0. The writer checks every pole at the step it
  is given (0.05 s unless told otherwise) and refuses a model HydroDyn cannot integrate.
- The matrices are stored in ``ReKi``: double precision in OpenFAST's default build
  (``DOUBLE_PRECISION=ON``), single precision in a build configured without it, where a
  badly scaled realisation loses digits; cummins' modal realisations are well scaled.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..conventions import BODY_SEPARATOR, RIGID_DOFS, dof_names, rigid_dof_index
from ..errors import CumminsWarning, FileFormatError, ModelError
from ..models import RadiationModel
from ..records import ModelInfo
from ._files import atomic_output

__all__ = ["write_hydrodyn_ss", "read_hydrodyn_ss", "abm4_max_step", "abm4_frequency_response",
           "abm4_error", "DEFAULT_RDTN_DT"]

#: HydroDyn's radiation time step ``RdtnDT`` assumed when none is given [s] (the value of
#: OpenFAST's example decks and the upper end of the range its input file recommends).
DEFAULT_RDTN_DT = 0.05

# HydroDyn's SS_Rad_ABM4 (PECE): predictor AB4, x* = x_n + h/24 (55 f_n − 59 f_n−1 + 37 f_n−2
# − 9 f_n−3); corrector x_n+1 = x_n + h/24 (9 f(x*) + 19 f_n − 5 f_n−1 + f_n−2); f_n is
# re-evaluated at the corrected x_n at the start of the next step.
_AB4 = np.array([55.0, -59.0, 37.0, -9.0]) / 24.0
_AM4 = np.array([9.0, 19.0, -5.0, 1.0]) / 24.0
# |z| = |λ| h beyond which no ray of the stability region reaches (the real-axis bound 1.285
# is its farthest point); the scan for the first exit stops there.
_ABM4_REACH = 1.5
_ABM4_GRID = np.linspace(_ABM4_REACH / 1500, _ABM4_REACH, 1500)
# Damping ratio above which the stable part of every ray from 0 is a single segment.
_STAR_DAMPING = 0.02


# --------------------------------------------------------------------------------------------
# HydroDyn's integrator


def _abm4_coefficients(z: np.ndarray) -> np.ndarray:
    """Characteristic polynomial of HydroDyn's ABM4 (PECE) step on ẋ = λx, z = λh.

    With f = λx the step is x_n+1 = x_n + z (a₀ x* + a₁ x_n + a₂ x_n−1 + a₃ x_n−2),
    x* = x_n + z Σ b_k x_n−k, so x_n ∝ ζⁿ solves
    ζ⁴ − (1 + z(a₀+a₁) + z²a₀b₀) ζ³ − (z a₂ + z²a₀b₁) ζ² − (z a₃ + z²a₀b₂) ζ − z²a₀b₃ = 0.
    Returned as coefficients of ζ⁰ … ζ⁴ along the last axis.
    """
    z = np.asarray(z, dtype=complex)
    a, b = _AM4, _AB4
    z2 = z * z * a[0]
    return np.stack(
        [
            -z2 * b[3],
            -(z * a[3] + z2 * b[2]),
            -(z * a[2] + z2 * b[1]),
            -(1.0 + z * (a[0] + a[1]) + z2 * b[0]),
            np.ones_like(z),
        ],
        axis=-1,
    )


def _abm4_stable(z: np.ndarray) -> np.ndarray:
    """Whether every root of the ABM4 polynomial at z lies strictly inside the unit circle.

    Schur–Cohn test, vectorised: p of degree n has all its roots in |ζ| < 1 iff
    |a_0| < |a_n| and the degree n−1 polynomial (ā_n p(ζ) − a_0 p*(ζ))/ζ has too, with
    p*(ζ) = ζⁿ conj(p(1/ζ̄)).
    """
    c = _abm4_coefficients(z)
    ok = np.ones(c.shape[:-1], dtype=bool)
    while c.shape[-1] > 1:
        a0, an = c[..., :1], c[..., -1:]
        ok &= np.abs(a0[..., 0]) < np.abs(an[..., 0])
        rev = np.conj(c[..., ::-1])
        c = (np.conj(an) * c - a0 * rev)[..., 1:]
    return ok


def abm4_max_step(poles: Any) -> np.ndarray:
    """Largest step HydroDyn's ABM4 integrator takes on each pole without growing [s].

    Parameters
    ----------
    poles
        Continuous-time poles λ [rad/s] (any shape).

    Returns
    -------
    numpy.ndarray
        For each pole the step h* such that every step 0 < h < h* keeps λh inside the
        stability region of HydroDyn's fourth-order Adams–Bashforth–Moulton
        predictor–corrector (``SS_Rad_ABM4``: AB4 predictor, 4th-order Adams–Moulton
        corrector, derivative re-evaluated at the corrected state); 0 for a pole with
        Re λ ≥ 0, which no step integrates.

    Notes
    -----
    On ẋ = λx the step is a linear four-term recurrence whose characteristic polynomial
    (:func:`_abm4_coefficients`) has coefficients quadratic in z = λh; the step is stable while its
    roots lie inside the unit circle. Along the negative real axis this holds for
    −1.285 < z < 0; along a ray at angle θ from the negative real axis the bound is
    |z| ≈ 0.93 at θ = 45° (damping ratio 0.71), 0.90 at 60° (0.5), 0.91 at 84° (0.1) and falls
    to 0 as the pole nears the imaginary axis. h* = |z*|/|λ| with |z*| the first exit of the
    ray. For damping ratios ≥ 0.02 the stable part of each ray is one segment from 0 (checked
    on a grid of 16 000 points for every direction), found by bisection; closer to the axis
    (below a damping ratio of about 0.01 the ray leaves, re-enters and leaves again) the ray
    is scanned on a grid of 1500 points of |z| up to 1.5, beyond any point of the region,
    then bisected. The first steps, which HydroDyn takes with RK4, have a larger region and
    do not limit h.
    """
    lam = np.asarray(poles, dtype=complex)
    out = np.zeros(lam.shape)
    flat = lam.ravel()
    res = out.reshape(-1)
    ok = (flat.real < 0.0) & np.isfinite(flat)
    if not ok.any():
        return out
    mag = np.abs(flat[ok])
    unit = flat[ok] / mag
    lo = np.zeros(unit.size)
    hi = np.full(unit.size, _ABM4_REACH)
    near_axis = -unit.real < _STAR_DAMPING
    if near_axis.any():
        grid = _ABM4_GRID
        grow = ~_abm4_stable(grid[:, None] * unit[near_axis][None, :])
        first = np.where(grow.any(axis=0), grow.argmax(axis=0), grid.size)
        lo[near_axis] = np.where(first > 0, grid[np.maximum(first - 1, 0)], 0.0)
        hi[near_axis] = np.where(first < grid.size, grid[np.minimum(first, grid.size - 1)],
                                 _ABM4_REACH)
    for _ in range(45):
        mid = 0.5 * (lo + hi)
        bad = ~_abm4_stable(mid * unit)
        hi = np.where(bad, mid, hi)
        lo = np.where(bad, lo, mid)
    res[ok] = lo / mag
    return out


def abm4_frequency_response(A: Any, B: Any, C: Any, omega: Any, dt: float, *,
                            input: str = "held") -> np.ndarray:
    """K̂ as HydroDyn's ABM4 integrator realises it at the step ``dt``: (n_ω, n_out, n_in).

    The integrated states answer a sampled sinusoid q̇_n = U e^{jωn·dt} with x_n = X e^{jωn·dt}
    (steady state). With z = e^{jω·dt}, F = A X + B U, the predictor
    X* = X + dt P(z) F, P = Σ b_k z^−k, and the corrector
    z X = X + dt (a₀ (A X* + B u* ) + Q(z) F), Q = a₁ + a₂ z^−1 + a₃ z^−2, give

        [(z − 1) I − dt a₀ A − dt² a₀ P A² − dt Q A] X = [dt² a₀ P A B + dt a₀ ζ B + dt Q B] U,

    and the force is C X. The input at the predicted state is u* = ζ U: ``input="held"``
    (ζ = 1) keeps the velocity of the start of the step, as HydroDyn's driver runs a prescribed
    motion (measured: its memory force follows this response to a fraction of a percent);
    ``input="exact"`` (ζ = z) uses the velocity at the end of the step, for a caller that
    supplies it. Either tends to C (jωI − A)⁻¹ B as dt → 0; the difference is the error the
    integration adds to the model in HydroDyn, whatever the fit's own error. With the input
    held the error is first order in dt (a lag of about a₀·dt = 3/8 dt), with the exact input
    fourth order.
    """
    if input not in ("held", "exact"):
        raise ModelError(f"input: 'held' or 'exact', got {input!r}")
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.atleast_2d(np.asarray(B, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    n = A.shape[0]
    z = np.exp(1j * w * dt)[:, None, None]
    zi = 1.0 / z
    P = _AB4[0] + _AB4[1] * zi + _AB4[2] * zi**2 + _AB4[3] * zi**3
    Q = _AM4[1] + _AM4[2] * zi + _AM4[3] * zi**2
    a0 = _AM4[0]
    eye = np.eye(n)[None]
    A2 = A @ A
    M = (z - 1.0) * eye - dt * a0 * A[None] - dt**2 * a0 * P * A2[None] - dt * Q * A[None]
    zeta = 1.0 if input == "held" else z
    N = dt**2 * a0 * P * (A @ B)[None] + dt * a0 * zeta * B[None] + dt * Q * B[None]
    return C[None] @ np.linalg.solve(M, N)


#: Integration error [fraction of max |K̂| on the band] above which the export warns and names
#: a smaller RdtnDT: HydroDyn's memory force then differs from the model's by more than this at
#: some in-band frequency (the fit's own error comes on top). 5 % is the RMS tolerance the
#: HydroDyn client tests hold exported models to.
ABM4_ERROR_ADVICE = 0.05


def abm4_error(rad: RadiationModel, omega: Any, dt: float) -> float:
    """Largest |K̂_ABM4(jω) − K̂(jω)| over ``omega`` and the couplings, per coupling relative to
    that coupling's max |K̂| there (couplings below 1e-6 of the largest are left out)."""
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    exact = rad.frequency_response(w)
    disc = abm4_frequency_response(rad.A, rad.B, rad.C, w, dt) + rad.D[None]
    peak = np.abs(exact).max(axis=0)
    live = peak > 1e-6 * peak.max() if peak.max() > 0 else np.zeros(peak.shape, dtype=bool)
    if not live.any():
        return 0.0
    err = np.abs(disc - exact).max(axis=0)
    return float((err[live] / peak[live]).max())


def _band_of(model: Any, rad: RadiationModel) -> np.ndarray:
    """Frequencies to judge the integration on: the fitted band when the model records it,
    else a decade around the model's poles."""
    couplings = getattr(model, "couplings", None) or {}
    bands = [c.band for c in couplings.values()
             if getattr(c, "band", None) is not None and np.all(np.isfinite(c.band))]
    if bands:
        lo = min(float(b[0]) for b in bands)
        hi = max(float(b[1]) for b in bands)
    else:
        mag = np.abs(np.linalg.eigvals(rad.A)) if rad.n_states else np.array([1.0])
        lo, hi = float(mag.min()) / 10, float(mag.max())
    return np.geomspace(max(lo, 1e-6), max(hi, 2e-6), 400)


def abm4_advice(model: Any, rad: RadiationModel, dt: float) -> tuple[float, float | None]:
    """(integration error at dt, the largest dt/2^k that brings it under ABM4_ERROR_ADVICE or
    None when dt already does)."""
    w = _band_of(model, rad)
    err = abm4_error(rad, w, dt)
    if err <= ABM4_ERROR_ADVICE:
        return err, None
    # With the input held the error is first order in the step: start from the halving that
    # the linear estimate says is enough (one fewer, as the error is not exactly linear) and
    # halve until the step passes, instead of evaluating every halving from dt down.
    k = max(int(np.ceil(np.log2(err / ABM4_ERROR_ADVICE))) - 1, 1)
    h = dt / 2**k
    for _ in range(12):
        if abm4_error(rad, w, h) <= ABM4_ERROR_ADVICE:
            return err, h
        h /= 2
    return err, h


def _abm4_stable_at(poles: np.ndarray, dt: float) -> np.ndarray:
    """Whether HydroDyn's ABM4 integrates each pole at the step dt (and at every smaller one)."""
    lam = np.asarray(poles, dtype=complex).ravel()
    good = (lam.real < 0.0) & np.isfinite(lam)
    star = good & (-lam.real >= _STAR_DAMPING * np.abs(lam))
    out = np.zeros(lam.size, dtype=bool)
    if star.any():  # stable part of the ray is one segment from 0: the end point decides
        out[star] = _abm4_stable(dt * lam[star])
    rest = good & ~star
    if rest.any():
        out[rest] = abm4_max_step(lam[rest]) >= dt
    return out


def _coupling_units(rad: RadiationModel) -> list[tuple[str, np.ndarray]]:
    """(label, poles) of each coupling realised in ``rad`` (or each block of states)."""
    units: list[tuple[str, np.ndarray]] = []
    seen: dict[tuple[int, int], int] = {}
    for (i, j), (s0, s1) in dict(rad.blocks).items():
        if s1 <= s0:
            continue
        if (s0, s1) in seen:  # one range realising K̂_ij and K̂_ji (reciprocity)
            label, poles = units[seen[(s0, s1)]]
            units[seen[(s0, s1)]] = (f"{label} = K_{i},{j}", poles)
            continue
        seen[(s0, s1)] = len(units)
        units.append((f"K_{i},{j}", np.linalg.eigvals(rad.A[s0:s1, s0:s1])))
    covered = np.zeros(rad.n_states, dtype=bool)
    for s0, s1 in seen:
        covered[s0:s1] = True
    rest = np.flatnonzero(~covered)
    if rest.size:
        import scipy.sparse.csgraph as csgraph

        sub = rad.A[np.ix_(rest, rest)] != 0.0
        _, labels = csgraph.connected_components(sub, directed=True, connection="weak")
        for lab in np.unique(labels):
            idx = rest[labels == lab]
            drivers = sorted({rad.dofs[d] for d in rad.state_dof[idx]})
            outs = [rad.dofs[k] for k in np.flatnonzero(np.any(rad.C[:, idx] != 0.0, axis=1))]
            label = (f"states {idx[0]}..{idx[-1]} (driven by {', '.join(drivers)}; output to "
                     f"{', '.join(outs) or 'no DOF'})")
            units.append((label, np.linalg.eigvals(rad.A[np.ix_(idx, idx)])))
    return units


def _check_integrable(rad: RadiationModel, dt: float, path: Path) -> None:
    """Refuse a model with a pole that HydroDyn's ABM4 cannot integrate at RdtnDT = dt."""
    units = [(label, poles) for label, poles in _coupling_units(rad) if poles.size]
    if not units:
        return
    if _abm4_stable_at(np.concatenate([p for _, p in units]), dt).all():
        return
    worst: list[tuple[float, str, complex]] = []
    for label, poles in units:
        h = abm4_max_step(poles)
        k = int(np.argmin(h))
        worst.append((float(h[k]), label, complex(poles[k])))
    h_all = min(w[0] for w in worst)
    failing = sorted(w for w in worst if w[0] < dt) or [min(worst)]
    h_safe = _round_down(h_all)
    lines = []
    for h_max, label, lam in failing[:3]:
        lam_s = f"{lam.real:.4g}" + (f"{lam.imag:+.4g}j" if lam.imag else "")
        why = ("is not in the left half-plane, so no step integrates it" if h_max == 0.0 else
               f"needs RdtnDT <= {_round_down(h_max):.3g} s")
        lines.append(f"{label}: pole {lam_s} rad/s {why}")
    extra = len(failing) - 3
    more = f" (and {extra} more coupling{'s' if extra > 1 else ''})" if extra > 0 else ""
    fix = (f"write it for RdtnDT <= {h_safe:.3g} s (dt=, CLI --dt) and set the same RdtnDT in "
           "HydroDyn, or refit without the fast pole (a lower order or a band ending lower)"
           if h_all > 0 else "refit: the model is not stable")
    raise ModelError(
        f"{path}: HydroDyn's explicit ABM4 integrator cannot integrate this model at RdtnDT = "
        f"{dt:g} s (its states would grow to NaN while the driver exits 0): "
        + "; ".join(lines) + more + f". The largest safe step is {h_safe:.3g} s; " + fix
    )


def _round_down(h: float) -> float:
    """h rounded down to 3 significant digits (so the step printed is itself safe)."""
    if h <= 0.0 or not np.isfinite(h):
        return 0.0
    e = np.floor(np.log10(h)) - 2
    return float(np.floor(h / 10**e) * 10**e)


def body_layout(dofs: Sequence[str]) -> tuple[list[str], np.ndarray]:
    """Body names in order of appearance and, for each model DOF, its index in 6·NBody."""
    bodies: list[str] = []
    slots = np.empty(len(dofs), dtype=int)
    for k, name in enumerate(dofs):
        r = rigid_dof_index(name)
        if r is None:
            raise ModelError(
                f"DOF {name!r} is not a rigid-body DOF ({', '.join(RIGID_DOFS)}); HydroDyn's "
                ".ss file has exactly 6 rigid-body DOFs per body"
            )
        body = name.rsplit(BODY_SEPARATOR, 1)[0] if BODY_SEPARATOR in name else ""
        if body not in bodies:
            bodies.append(body)
        slots[k] = 6 * bodies.index(body) + r
    if len(set(slots.tolist())) != len(slots):
        raise ModelError(f"DOF names {list(dofs)} map twice onto the same body DOF")
    if "" in bodies and len(bodies) > 1:
        raise ModelError(
            f"DOF names {list(dofs)} mix single-body names (Heave) with multibody names "
            "(body__Heave); use one style"
        )
    return bodies, slots


def _enabled_mask(
    dofs: Any, model_dofs: Sequence[str], slots: np.ndarray, n_full: int
) -> np.ndarray:
    """Boolean mask over the 6·NBody DOFs of the DOFs to write, from names or flags."""
    present = np.zeros(n_full, dtype=bool)
    present[slots] = True
    if dofs is None:
        return present
    items = list(dofs)
    if items and all(isinstance(d, str) for d in items):
        unknown = [d for d in items if d not in model_dofs]
        if unknown:
            raise ModelError(f"dofs: unknown DOF names {unknown}; the model has {list(model_dofs)}")
        mask = np.zeros(n_full, dtype=bool)
        mask[[slots[list(model_dofs).index(d)] for d in items]] = True
        return mask
    try:
        flags = np.array([int(f) for f in items])
    except (TypeError, ValueError) as exc:
        raise ModelError(f"dofs: expected DOF names or 0/1 flags, got {items!r}") from exc
    if flags.shape != (n_full,) or not np.isin(flags, (0, 1)).all():
        raise ModelError(f"dofs: expected {n_full} flags of 0 or 1 (6 per body), got {items!r}")
    mask = flags.astype(bool)
    missing = np.flatnonzero(mask & ~present)
    if missing.size:
        names = dof_names(n_full // 6)
        raise ModelError(
            f"dofs: DOFs {[names[k] for k in missing]} are flagged 1 but the model does not "
            "have them"
        )
    return mask


def _grouped(model: RadiationModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A, B, C and state_dof with the states in contiguous blocks per radiating DOF."""
    sd = model.state_dof
    nd = len(model.dofs)
    if sd.size and (sd.min() < 0 or sd.max() >= nd):
        raise ModelError(f"state_dof has entries outside 0..{nd - 1}")
    order = np.argsort(sd, kind="stable")
    A = model.A[np.ix_(order, order)]
    B = model.B[order]
    C = model.C[:, order]
    sd = sd[order]
    # The states-per-DOF line claims that block j is driven by velocity j alone and is not
    # driven by other blocks; check it rather than write a file that says something false.
    wrong_b = (B != 0.0) & (np.arange(nd)[None, :] != sd[:, None])
    if wrong_b.any():
        k, j = np.argwhere(wrong_b)[0]
        raise ModelError(
            f"state {int(order[k])} is listed under DOF {model.dofs[sd[k]]!r} but is also driven "
            f"by the velocity of {model.dofs[j]!r}; HydroDyn's states-per-DOF blocks need every "
            "state driven by one DOF (build the model with cummins.realize.radiation_model)"
        )
    cross = (A != 0.0) & (sd[:, None] != sd[None, :])
    if cross.any():
        k, m = np.argwhere(cross)[0]
        raise ModelError(
            f"A couples state {int(order[k])} (block {model.dofs[sd[k]]!r}) with state "
            f"{int(order[m])} (block {model.dofs[sd[m]]!r}); HydroDyn's per-DOF blocks must be "
            "independent"
        )
    return A, B, C, sd


def _fmt_row(values: np.ndarray) -> str:
    # 17 significant digits: the doubles come back bit for bit.
    return " ".join(f"{v:.16e}" for v in values)


def write_hydrodyn_ss(
    model: Any,
    path: str | Path,
    *,
    dofs: Sequence[str] | Sequence[int] | None = None,
    dt: float = DEFAULT_RDTN_DT,
    overwrite: bool = False,
) -> Path:
    """Write a radiation model as OpenFAST HydroDyn's state-space file ``<WAMITFile>.ss``.

    Parameters
    ----------
    model
        A :class:`~cummins.models.RadiationFit` (assembled with
        :func:`cummins.realize.radiation_model`), a :class:`~cummins.models.RadiationModel`
        or a :class:`~cummins.models.CumminsModel`; SI units, DOFs Surge…Yaw (or
        ``<body>__Surge`` …) so that they map onto HydroDyn's 6·NBody DOFs.
    path
        Output file. HydroDyn opens ``<WAMITFile>.ss``, so name it after the WAMIT root.
    dofs
        DOFs to model: names (a subset of the model's DOFs) or 6·NBody flags 0/1. Default:
        every DOF of the model. A DOF left out loses its whole block of states (every
        coupling driven by its velocity), and its B column and C row are zero. Every DOF is
        flagged 1 in the file all the same (OpenFAST enables all 6·NBody DOFs and aborts on
        a flag 0), as is every DOF the model does not have (zero column and row, no states).
    dt
        HydroDyn's ``RdtnDT`` [s] the file will be run at (default 0.05 s). Every pole of
        the written states must be integrable by HydroDyn's explicit ABM4 scheme at this
        step (:func:`abm4_max_step`); otherwise nothing is written and the error names the
        coupling and the largest safe step. The error the integration adds at this step
        (:func:`abm4_error`, on the fitted band) is written in the header, and a warning names
        a smaller step when it exceeds 5 % of the peak.
    overwrite
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ModelError
        DOFs that do not map onto HydroDyn's, states that do not form per-DOF blocks, or a
        pole HydroDyn cannot integrate at ``dt``.

    Notes
    -----
    Written as HydroDyn's ``SS_Rad_Init`` reads it (module docstring): C = −C_cummins so that
    HydroDyn's F_rad = C x is the radiation force −μ of eq. (4), the states of each radiating
    DOF form one contiguous block, one row per line, so the file has exactly 4 + 2N + 6·NBody
    lines and HydroDyn's line count agrees. Values carry 17 significant digits, so
    :func:`read_hydrodyn_ss` returns the same matrices.

    References
    ----------
    T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of
    radiation-force models of ships and offshore structures", Modeling, Identification and
    Control 30(1):1-15.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> import cummins
    >>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))
    >>> fit = cummins.fit_radiation(hydro, couplings=[("Heave", "Heave"), ("Pitch", "Pitch")],
    ...                             order=6, workers=1)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = cummins.write_hydrodyn_ss(fit, pathlib.Path(tmp.name) / "platform.ss")
    >>> ss = cummins.read_hydrodyn_ss(path)
    >>> ss.n_states
    12
    >>> w = np.array([0.2, 0.5, 1.0])
    >>> K = cummins.radiation_model(fit).frequency_response(w)
    >>> bool(np.allclose(ss.frequency_response(w), K, rtol=1e-6, atol=1e-6 * abs(K).max()))
    True
    >>> tmp.cleanup()
    """
    from ..realize import as_radiation_model

    try:
        dt = float(dt)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"dt: expected HydroDyn's RdtnDT in seconds, got {dt!r}") from exc
    if not (np.isfinite(dt) and dt > 0.0):
        raise ModelError(f"dt: HydroDyn's RdtnDT must be a positive number of seconds, got {dt}")
    rad = as_radiation_model(model)
    bodies, slots = body_layout(rad.dofs)
    n_full = 6 * len(bodies)
    enabled = _enabled_mask(dofs, rad.dofs, slots, n_full)
    if dofs is not None and not enabled.any():
        raise ModelError("dofs: no DOF selected; HydroDyn needs at least one radiating DOF")
    A, B, C, sd = _grouped(rad)
    keep_dof = enabled[slots]  # per model DOF
    keep = keep_dof[sd]
    A, B, C, sd = A[np.ix_(keep, keep)], B[keep], C[:, keep], sd[keep]
    n_states = int(keep.sum())
    if n_states == 0:
        raise ModelError("the selected DOFs have no radiation states; nothing to write")
    # The stability check looks at the states written (those of the selected DOFs).
    kept = RadiationModel(
        A=A, B=B, C=C, D=np.zeros((len(rad.dofs), len(rad.dofs))), dofs=rad.dofs,
        state_dof=sd, blocks=_kept_blocks(rad, keep),
    )
    _check_integrable(kept, dt, Path(path))
    err, smaller = abm4_advice(model, kept, dt)
    if smaller is not None:
        warnings.warn(
            f"{path}: HydroDyn integrating this model at RdtnDT = {dt:g} s changes its memory "
            f"force by up to {100 * err:.1f} % of the peak at some in-band frequency (ABM4 with "
            f"the velocity held over each step, as HydroDyn's driver runs it); RdtnDT <= "
            f"{smaller:.3g} s keeps that under {100 * ABM4_ERROR_ADVICE:g} % (write the file "
            "with dt=, CLI --dt, and set the same RdtnDT)",
            CumminsWarning,
            stacklevel=2,
        )
    B_full = np.zeros((n_states, n_full))
    C_full = np.zeros((n_full, n_states))
    for k, slot in enumerate(slots):
        if keep_dof[k]:
            B_full[:, slot] = B[:, k]
            C_full[slot, :] = -C[k, :]  # HydroDyn adds C x to the loads: F_rad = −μ
    per_dof = np.zeros(n_full, dtype=int)
    np.add.at(per_dof, slots[sd], 1)
    from .. import __version__

    names = ", ".join(b for b in bodies if b) or "one body"
    left_out = [dof_names(len(bodies))[k] for k in np.flatnonzero(~enabled)]
    header = (
        f"cummins {__version__}: radiation state space (frequency-domain identification, "
        f"Perez & Fossen 2009), {names}; SI; dx/dt = A x + B qdot, F_rad = C x; "
        f"ABM4-stable for RdtnDT <= {dt:g} s, integration error there {100 * err:.2g} % of "
        "the peak in the band"
        + (f"; zero (no states): {' '.join(left_out)}" if left_out else "")
    )
    lines = [
        header,
        " ".join("1" for _ in range(n_full)) + "    %Enabled DoFs",
        f"{n_states}    %Radiation states",
        " ".join(str(int(n)) for n in per_dof) + "    %Radiation states per DoF",
    ]
    lines += [_fmt_row(r) for r in A]
    lines += [_fmt_row(r) for r in B_full]
    lines += [_fmt_row(r) for r in C_full]
    target = Path(path)
    with atomic_output(target, overwrite=overwrite) as tmp:
        # newline="\n": one line per record on every platform, and no blank line at the end
        # (HydroDyn would count it and print a Severe message).
        with open(tmp, "w", encoding="ascii", newline="\n") as fh:
            fh.write("\n".join(lines) + "\n")
    return target


def _kept_blocks(rad: RadiationModel, keep: np.ndarray) -> dict[tuple[str, str], tuple[int, int]]:
    """``rad.blocks`` renumbered onto the grouped states that ``keep`` retains."""
    order = np.argsort(rad.state_dof, kind="stable")
    new_index = np.full(rad.n_states, -1)
    new_index[order[keep]] = np.arange(int(keep.sum()))
    out = {}
    for key, (s0, s1) in dict(rad.blocks).items():
        idx = new_index[s0:s1]
        if s1 > s0 and (idx >= 0).all() and np.array_equal(np.diff(idx), np.ones(idx.size - 1)):
            out[key] = (int(idx[0]), int(idx[-1]) + 1)
    return out


# --------------------------------------------------------------------------------------------
# reader: Fortran list-directed input, as HydroDyn's ReadAry/ReadVar do it

# A real as list-directed input takes it: the exponent letter may be left out when the
# exponent carries its sign (1.0+05), and D/Q exponents are legal.
_REAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eEdDqQ][+-]?\d+|[+-]\d+)?")
_INT = re.compile(r"[+-]?\d+")
_REPEAT = re.compile(r"(\d+)\*(.*)")
_FIELD = re.compile(r"\s*,\s*|\s+")


class _ListInput:
    """Sequential list-directed reads of a text, one READ per call, like a Fortran unit."""

    def __init__(self, lines: list[str], path: Path, start: int):
        self.lines = lines
        self.path = path
        self.next = start  # 0-based index of the next record

    def read(self, count: int, kind: str, what: str) -> tuple[list[Any], int, int]:
        """``count`` values (None for a null) from the next records; (values, first, records)."""
        values: list[Any] = []
        first = self.next
        first_record = True
        while len(values) < count:
            if self.next >= len(self.lines):
                got = len(values)
                raise FileFormatError(
                    f"the file ends while reading {what}: {got} of {count} values found since "
                    f"line {first + 1}. HydroDyn reads each row list-directed, so a short row "
                    "takes its missing values from the following lines; check the rows above "
                    "for missing values",
                    path=self.path,
                    line=len(self.lines),
                )
            text = self.lines[self.next]
            lineno = self.next + 1
            self.next += 1
            slash = text.find("/")
            body = text if slash < 0 else text[:slash]
            stripped = body.strip()
            fields = _FIELD.split(stripped) if stripped else []
            # An empty field between commas is a null; so is a leading comma in the first
            # record of a READ. A comma at the end of a record joins the record break.
            if fields and fields[-1] == "" and stripped.endswith(","):
                fields = fields[:-1]
            if fields and fields[0] == "" and not first_record:
                fields = fields[1:]
            first_record = False
            for f in fields:
                if len(values) >= count:
                    break  # the rest of the record is skipped
                m = _REPEAT.fullmatch(f)
                reps, item = (int(m.group(1)), m.group(2)) if m else (1, f)
                if m and reps < 1:
                    raise FileFormatError(f"{what}: repeat count in {f!r} must be >= 1",
                                          path=self.path, line=lineno)
                val = None if item == "" else self._value(item, kind, what, lineno)
                values.extend([val] * min(reps, count - len(values)))
            if slash >= 0:
                values.extend([None] * (count - len(values)))  # '/' ends the READ
        return values, first, self.next - first

    def _value(self, item: str, kind: str, what: str, lineno: int) -> Any:
        if kind == "int":
            if not _INT.fullmatch(item):
                raise FileFormatError(f"{what}: {item!r} is not an integer",
                                      path=self.path, line=lineno)
            return int(item)
        if not _REAL.fullmatch(item):
            raise FileFormatError(f"{what}: {item!r} is not a number", path=self.path,
                                  line=lineno)
        s = re.sub(r"[dDqQ]", "e", item)
        s = re.sub(r"(?<=[\d.])([+-]\d+)$", r"e\1", s) if "e" not in s.lower() else s
        v = float(s)
        if not np.isfinite(v):
            raise FileFormatError(f"{what}: {item!r} overflows a double", path=self.path,
                                  line=lineno)
        return v


def read_hydrodyn_ss(path: str | Path, *, n_bodies: int | None = None) -> RadiationModel:
    """Read an OpenFAST HydroDyn ``.ss`` file as ``SS_Rad_Init`` reads it.

    Parameters
    ----------
    path
        The ``.ss`` file.
    n_bodies
        NBody, if known. Default: from the number of integers on line 2 (a multiple of 6).

    Returns
    -------
    RadiationModel
        μ = C x with C = −C_file (cummins' sign: the radiation force is −μ), all 6·NBody DOFs
        (``Surge`` … or ``body1__Surge`` …), ``state_dof`` from the states-per-DOF line;
        ``info`` holds ``header``, ``enabled`` (the flags), ``states_per_dof`` and ``file``.

    Raises
    ------
    FileFormatError
        With the line number, for what HydroDyn fails on or misreads: a flag other than 1
        (OpenFAST enables every DOF; a 0 makes it abort), a negative count, states per DOF
        that do not add up to the number of states, a non-number, or a file that ends
        before all values are read.

    Warns
    -----
    CumminsWarning
        Where HydroDyn's line count disagrees with the number of states (a wrapped row, a
        blank line): HydroDyn prints a Severe message but reads the same values.

    Notes
    -----
    Each row is one list-directed read (module docstring): rows may wrap, values after the
    last one a row needs are ignored, ``r*v`` repeats, ``1.0+05`` is 10⁵, and ``/`` or an
    empty field ends a row early with the rest of it 0.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="ascii", errors="strict")
    except UnicodeDecodeError as exc:
        raise FileFormatError("is not an ASCII text file", path=p) from exc
    except OSError as exc:
        raise FileFormatError(f"cannot be read ({exc.strerror})", path=p) from exc
    lines = text.splitlines()
    if len(lines) < 4:
        raise FileFormatError(
            f"has {len(lines)} lines; a .ss file starts with 4 lines (header, enabled DOFs, "
            "number of states, states per DOF)",
            path=p,
        )
    if n_bodies is None:
        n_bodies = _bodies_from_flags(lines, p)
    n_full = 6 * int(n_bodies)
    rd = _ListInput(lines, p, start=1)
    flags, n_states, per_dof = _read_header(rd, n_full, p)
    # HydroDyn's first pass counts the lines after line 4, plus one (SS_Rad_Init's Nlines).
    n_lines = 1 + len(lines) - 4
    line_count_ok = (n_lines - n_full) // 2 == n_states
    rd.next = 4  # HydroDyn rewinds and skips 4 whole lines before the matrices

    def matrix(rows: int, cols: int, name: str) -> np.ndarray:
        out = np.zeros((rows, cols))
        for k in range(rows):
            vals, _, _ = rd.read(cols, "real", f"row {k + 1} of {name}")
            out[k] = [0.0 if v is None else v for v in vals]
        return out

    A = matrix(n_states, n_states, "A")
    B = matrix(n_states, n_full, "B")
    C = matrix(n_full, n_states, "C")
    if not line_count_ok:
        warnings.warn(
            f"{p}: {len(lines)} lines where one row per line gives {4 + 2 * n_states + n_full} "
            "(wrapped rows or blank lines): HydroDyn reads the same values but reports a "
            "Severe error, 'Error in the input file .ss: The size of the matrices does not "
            "correspond to the number of states!'",
            CumminsWarning,
            stacklevel=2,
        )
    state_dof = np.repeat(np.arange(n_full), per_dof)
    return RadiationModel(
        A=A,
        B=B,
        C=-C,  # back to cummins' sign: μ = −F_rad
        D=np.zeros((n_full, n_full)),
        dofs=tuple(dof_names(int(n_bodies))),
        state_dof=state_dof,
        info=ModelInfo(header=lines[0], enabled=[bool(f) for f in flags],
                       states_per_dof=[int(k) for k in per_dof], file=str(p),
                       format="hydrodyn_ss"),
    )


def _bodies_from_flags(lines: list[str], p: Path) -> int:
    """NBody from the count of integers that start line 2 (the enabled-DOF flags)."""
    head = lines[1].split("/")[0]
    ints = 0
    for t in [t for t in _FIELD.split(head.strip()) if t]:
        m = _REPEAT.fullmatch(t)
        if not _INT.fullmatch(m.group(2) if m else t):
            break
        ints += int(m.group(1)) if m else 1
    if not ints or ints % 6:
        raise FileFormatError(
            f"line 2 must start with 6·NBody flags of the enabled DOFs; found {ints} "
            "integers (pass n_bodies= if the flags wrap onto the next line)",
            path=p,
            line=2,
        )
    return ints // 6


def _read_header(rd: _ListInput, n_full: int, p: Path) -> tuple[list[Any], int, list[int]]:
    """(flags, number of states, states per DOF) of lines 2-4, checked as HydroDyn needs them."""
    flags, at, _ = rd.read(n_full, "int", f"the {n_full} enabled-DOF flags")
    if any(f != 1 for f in flags):
        raise FileFormatError(
            f"enabled-DOF flags must all be 1, got {[0 if f is None else f for f in flags]}: "
            "OpenFAST's HydroDyn enables every DOF and aborts (writing past an array) on a "
            "DOF flagged 0; model a DOF without radiation as a zero B column and C row with "
            "no states",
            path=p,
            line=at + 1,
        )
    (n_states,), at, _ = rd.read(1, "int", "the number of states")
    if n_states is None or n_states < 1:
        raise FileFormatError("the number of states must be a positive integer", path=p,
                              line=at + 1)
    per_dof, at, _ = rd.read(n_full, "int", f"the {n_full} states per DOF")
    per_dof = [0 if k is None else k for k in per_dof]
    if any(k < 0 for k in per_dof):
        raise FileFormatError(f"states per DOF must be non-negative, got {per_dof}", path=p,
                              line=at + 1)
    if sum(per_dof) != n_states:
        raise FileFormatError(
            f"states per DOF sum to {sum(per_dof)} but the file gives {n_states} states "
            "(HydroDyn: 'the size of the matrices does not correspond to the number of "
            "states', and it reads the matrices wrongly)",
            path=p,
            line=at + 1,
        )
    return flags, n_states, per_dof
