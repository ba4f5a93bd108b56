"""Wave excitation τ_exc(t) from the excitation force of the data and a wave spectrum
(JONSWAP, Pierson–Moskowitz; :func:`wave_spectrum`) or a regular wave
(:func:`wave_excitation`).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import scipy.fft
import xarray as xr

from ..conventions import DIM_DIRECTION, DIM_INFLUENCED, DIM_OMEGA
from ..errors import HydroDataError, HydroDataWarning, ModelError
from ._common import DIM_DOF, time_grid

__all__ = ["wave_spectrum", "wave_excitation"]


def wave_spectrum(
    omega: Any, *, hs: float, tp: float, spectrum: str = "jonswap", gamma: float = 3.3
) -> np.ndarray:
    """One-sided wave spectrum S(ω) [m² s/rad] with ∫_0^∞ S dω = Hs²/16.

    Parameters
    ----------
    omega
        Frequencies [rad/s], > 0.
    hs, tp
        Significant wave height [m] and peak period [s].
    spectrum
        ``"jonswap"`` or ``"pm"`` (Pierson–Moskowitz, i.e. γ = 1).
    gamma
        JONSWAP peak enhancement (σ = 0.07 below the peak, 0.09 above).

    Notes
    -----
    Shape S ∝ ω⁻⁵ exp(−5/4 (ω_p/ω)⁴) γ^r (Hasselmann et al. 1973; DNV-RP-C205 3.5.5). The
    scale is set by a numerical integral so that m0 = Hs²/16 exactly, instead of DNV's
    approximate factor 1 − 0.287 ln γ.
    """
    if spectrum not in ("jonswap", "pm"):
        raise ModelError(f"spectrum must be 'jonswap' or 'pm', got {spectrum!r}")
    if not (np.isfinite(hs) and hs > 0 and np.isfinite(tp) and tp > 0):
        raise ModelError(f"hs and tp must be positive numbers [m, s], got hs={hs!r}, tp={tp!r}")
    g_ = 1.0 if spectrum == "pm" else float(gamma)
    if not g_ >= 1.0:
        raise ModelError(f"gamma must be >= 1, got {gamma!r}")
    wp = 2 * np.pi / tp

    def shape(w: np.ndarray) -> np.ndarray:
        w = np.asarray(w, dtype=float)
        out = np.zeros_like(w)
        pos = w > 0
        ww = w[pos]
        sig = np.where(ww <= wp, 0.07, 0.09)
        r = np.exp(-((ww - wp) ** 2) / (2 * sig**2 * wp**2))
        out[pos] = ww**-5.0 * np.exp(-1.25 * (wp / ww) ** 4) * g_**r
        return out

    # integrate the shape in x = ω/ω_p over (0, 20], the remainder ∝ ∫ x^-5 is added in closed form
    x = np.linspace(1e-3, 20.0, 40001)
    val = shape(x * wp)
    m0 = np.trapezoid(val, x * wp)
    m0 += (20.0 * wp) ** -4 / 4.0
    return (hs**2 / 16.0) / m0 * shape(np.asarray(omega, dtype=float))


def _excitation_at(
    hydro: xr.Dataset, heading: float, dofs: list[str]
) -> tuple[np.ndarray, np.ndarray]:
    src = hydro.attrs.get("source_file") or "the dataset"
    if "excitation_force" not in hydro:
        raise HydroDataError(f"{src} has no excitation_force; wave excitation needs it")
    beta = np.asarray(hydro[DIM_DIRECTION].values, dtype=float)
    hit = np.nonzero(np.abs(np.angle(np.exp(1j * (beta - heading)))) < 1e-6)[0]
    if hit.size == 0:
        have = ", ".join(f"{b:.6g} rad ({np.degrees(b):.4g} deg)" for b in beta)
        raise HydroDataError(
            f"{src}: no excitation for heading {heading!r} rad; the data have {have}"
        )
    X = hydro["excitation_force"].isel({DIM_DIRECTION: int(hit[0])})
    X = X.sel({DIM_INFLUENCED: dofs}).transpose(DIM_OMEGA, DIM_INFLUENCED)
    return np.asarray(hydro[DIM_OMEGA].values, dtype=float), np.asarray(X.values, dtype=complex)


def _ramp(t: np.ndarray, ramp: float) -> np.ndarray:
    """½ (1 − cos(π (t − t₀)/ramp)) up to t₀ + ramp, then 1: zero value and slope at the start."""
    x = np.clip((t - t[0]) / ramp, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * x))


def _interp_complex(w: np.ndarray, X: np.ndarray, wq: np.ndarray) -> np.ndarray:
    """Interpolate X(ω) linearly in modulus and unwrapped phase (phases rotate with ω)."""
    mag = np.abs(X)
    ph = np.unwrap(np.angle(X), axis=0)
    out = np.empty((wq.size, X.shape[1]), dtype=complex)
    for i in range(X.shape[1]):
        out[:, i] = np.interp(wq, w, mag[:, i]) * np.exp(1j * np.interp(wq, w, ph[:, i]))
    return out


def wave_excitation(
    hydro: xr.Dataset,
    t: Any,
    *,
    hs: float | None = None,
    tp: float | None = None,
    spectrum: str = "jonswap",
    gamma: float = 3.3,
    heading: float = 0.0,
    seed: int | None = None,
    regular: tuple[float, float] | None = None,
    dofs: Any = None,
    ramp: float = 0.0,
) -> xr.DataArray:
    """Wave excitation force τ_exc(t) from the data's excitation force and a wave.

    Parameters
    ----------
    hydro
        Hydrodynamic data with ``excitation_force`` (e^{−iωt}, per metre of wave amplitude).
    t
        Uniform, increasing times [s].
    hs, tp
        Significant wave height [m] and peak period [s] of an irregular sea.
    spectrum, gamma
        ``"jonswap"`` (peak enhancement ``gamma``) or ``"pm"``; see :func:`wave_spectrum`.
    heading
        Wave direction [rad], one of the data's ``wave_direction`` values.
    seed
        Seed of the random phases (numpy default_rng); the same seed gives the same sea.
    regular
        ``(amplitude [m], omega [rad/s])`` for a regular wave instead of a spectrum.
    dofs
        DOFs to return (default all of the data).
    ramp
        Duration [s] over which the wave (elevation and force) is faded in from zero by a
        half-cosine, ½ (1 − cos(π (t − t₀)/ramp)); 0 (default) starts the wave at full strength
        at t₀ = t[0]. A sudden start gives a DOF without restoring (surge, sway, yaw of a
        floating body) a velocity it keeps: a steady drift. A few peak periods (the command
        line's default is 3 Tp, or 3 periods of a regular wave) remove it.

    Returns
    -------
    xarray.DataArray
        (time, dof) [N | N m], with the wave elevation at the origin as coordinate
        ``wave_elevation`` [m] and attrs describing the sea (``ramp_s``: the ramp [s]).

    Notes
    -----
    Complex amplitudes follow Capytaine, x(t) = Re(X e^{−iωt}). A component of elevation
    η_k(t) = a_k cos(ω_k t − φ_k) = Re(a_k e^{iφ_k} e^{−iω_k t}) then exerts
    F_k(t) = Re(X(ω_k) a_k e^{iφ_k} e^{−iω_k t}), with a_k = √(2 S(ω_k) Δω) and φ_k uniform
    random on [0, 2π). The components are spaced Δω = 2π/(N dt) with N ≥ len(t), so the sea
    does not repeat within the record, and summed exactly by one FFT. X is interpolated
    between data frequencies in modulus and unwrapped phase; components outside the data
    band are left out (a :class:`HydroDataWarning` says so when they would carry more than
    5 % of the spectrum's variance).
    """
    tt, dt = time_grid(t)
    try:
        ramp = float(ramp)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"ramp: expected a duration [s] >= 0, got {ramp!r}") from exc
    if not (np.isfinite(ramp) and ramp >= 0):
        raise ModelError(f"ramp: expected a duration [s] >= 0, got {ramp!r}")
    names = hydro[DIM_INFLUENCED].values if dofs is None else dofs
    dof_list = [str(d) for d in names]
    w, X = _excitation_at(hydro, float(heading), dof_list)
    attrs: dict[str, Any] = {
        "heading_rad": float(heading),
        "units": "N | N m",
        "time_convention": "exp(-i omega t)",
    }
    if regular is not None:
        F, eta = _regular_force(regular, w, X, tt, attrs)
    else:
        if hs is None or tp is None:
            raise ModelError(
                "wave_excitation: give hs= and tp= for an irregular sea, "
                "or regular=(amplitude, omega)"
            )
        F, eta = _irregular_force(w, X, tt, dt, len(dof_list), hs=hs, tp=tp, spectrum=spectrum,
                                  gamma=gamma, seed=seed, attrs=attrs)
    if ramp > 0:
        fade = _ramp(tt, ramp)
        F = F * fade[:, None]
        eta = eta * fade
    attrs["ramp_s"] = ramp
    return xr.DataArray(
        F,
        dims=("time", DIM_DOF),
        coords={
            "time": ("time", tt, {"units": "s"}),
            DIM_DOF: (DIM_DOF, dof_list),
            "wave_elevation": ("time", eta, {"units": "m"}),
        },
        name="force",
        attrs=attrs,
    )


def _regular_force(regular: Any, w: np.ndarray, X: np.ndarray, tt: np.ndarray,
                   attrs: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """(F, η) of a regular wave (amplitude [m], ω [rad/s]); records it in ``attrs``."""
    try:
        amp, wr = (float(x) for x in regular)
    except (TypeError, ValueError) as exc:
        raise ModelError("regular: expected (amplitude [m], omega [rad/s])") from exc
    if not (w[0] <= wr <= w[-1]):
        raise HydroDataError(
            f"regular wave omega = {wr} rad/s is outside the data band "
            f"[{w[0]}, {w[-1]}] rad/s"
        )
    Xr = _interp_complex(w, X, np.array([wr]))[0]
    ph = np.exp(-1j * wr * tt)
    F = np.real(np.outer(ph, amp * Xr))
    eta = amp * np.cos(wr * tt)
    attrs.update(wave="regular", amplitude=amp, omega=wr)
    return F, eta


def _irregular_force(w: np.ndarray, X: np.ndarray, tt: np.ndarray, dt: float, n_dof: int, *,
                     hs: float, tp: float, spectrum: str, gamma: float, seed: int | None,
                     attrs: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """(F, η) of a random-phase sea of the spectrum, summed by one FFT; records it in ``attrs``."""
    # N ≥ len(t), a fast FFT size: the record is (nearly) one period of the sea, so it
    # does not repeat and its variance is (nearly) the spectrum's
    N = int(scipy.fft.next_fast_len(tt.size))
    dw = 2 * np.pi / (N * dt)
    k = np.arange(N // 2)
    wk = k * dw
    inband = (wk >= w[0]) & (wk <= w[-1])
    S = wave_spectrum(wk, hs=hs, tp=tp, spectrum=spectrum, gamma=gamma)
    m0 = hs**2 / 16.0
    frac = float(np.sum(S[inband]) * dw / m0)
    if frac < 0.95:
        warnings.warn(
            f"only {frac:.1%} of the wave variance lies in the data band "
            f"[{w[0]:.4g}, {w[-1]:.4g}] rad/s (and below the Nyquist frequency "
            f"{np.pi / dt:.4g} rad/s); the excitation misses the rest",
            HydroDataWarning,
            stacklevel=3,  # the caller of wave_excitation
        )
    rng = np.random.default_rng(seed)
    phi = rng.uniform(0.0, 2 * np.pi, size=k.size)  # drawn for every bin: same seed, same sea
    a = np.sqrt(2.0 * S * dw)
    ki = k[inband]
    c_eta = np.zeros(N, dtype=complex)
    c_eta[ki] = a[ki] * np.exp(1j * phi[ki]) * np.exp(-1j * wk[ki] * tt[0])
    Xk = _interp_complex(w, X, wk[ki])
    cF = np.zeros((N, n_dof), dtype=complex)
    cF[ki] = c_eta[ki, None] * Xk
    F = np.real(np.fft.fft(cF, axis=0))[: tt.size]
    eta = np.real(np.fft.fft(c_eta))[: tt.size]
    attrs.update(
        wave="irregular",
        spectrum=spectrum,
        hs=float(hs),
        tp=float(tp),
        gamma=float(gamma if spectrum == "jonswap" else 1.0),
        seed=-1 if seed is None else int(seed),
        n_components=int(ki.size),
        domega=float(dw),
        variance_fraction_in_band=frac,
    )
    return F, eta
