"""WEC-Sim BEMIO HDF5 writer: the hydrodynamic data plus cummins' state-space radiation models.

The file follows WEC-Sim's MATLAB ``writeBEMIOH5.m`` as h5py sees it (MATLAB reverses the
dimensions, so C-order arrays here are ``[influenced i, radiating j, frequency]`` with frequency
last, and vectors and scalars are 2-D, e.g. ``w`` is (N_ω, 1) and ``rho`` is (1, 1)), and holds
everything WEC-Sim's ``readBEMIOH5.m`` and ``bodyClass`` read:

::

    /bem_data/code
    /simulation_parameters/scaled (= 0), g, rho, w, T, wave_dir [deg], water_depth ('infinite')
    /bodyN/properties/name, body_number, cg, cb, disp_vol, dof, dof_start, dof_end
    /bodyN/hydro_coeffs/linear_restoring_stiffness          C/(ρg)         (6, 6)
    /bodyN/hydro_coeffs/added_mass/all, inf_freq           A/ρ            (6, n, N_ω), (6, n)
    /bodyN/hydro_coeffs/radiation_damping/all              B/(ρω)         (6, n, N_ω)
    /bodyN/hydro_coeffs/radiation_damping/impulse_response_fun/K, t, w   K(t)/ρ (6, n, N_t)
    /bodyN/hydro_coeffs/radiation_damping/state_space/A/all (6, n, O, O), B/all (6, n, O, 1),
                                                    C/all (6, n, 1, O), D/all (6, n),
                                                    it, r2t, conv (6, n)
    /bodyN/hydro_coeffs/excitation/re, im, mag, phase      X/(ρg), e^{+iωt} (6, N_β, N_ω)

n = 6·N_bodies (body-to-body columns), O = the largest order. Every dataset carries
``description`` and ``units`` attributes that describe the stored (normalised) numbers.

WEC-Sim builds its radiation state space from these groups
(``bodyClass.irfInfAddedMassAndDamping``):
it stacks ``A/all(i, j, 1:it, 1:it)`` block-diagonally over i then j, puts ``B/all(i, j, 1:it)``
in column j and ``C/all(i, j, 1, 1:it)`` in row i, and multiplies C by ρ. So each (A, B, C) here
realises K̂_ij(s)/ρ, and WEC-Sim's product is K̂_ij(s) in SI. It also reads
``impulse_response_fun/K`` and ``t`` in every radiation mode, so they are written too: the
impulse response of the same K̂ (so WEC-Sim's convolution and state-space options agree).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import scipy.linalg
import xarray as xr

from ..conventions import DIM_INFLUENCED, DIM_OMEGA, DIM_RADIATING
from ..errors import HydroDataError, HydroDataWarning, ModelError
from ..interop import added_mass_inf_of
from ..kernels import kernel_response
from ..models import ss_frequency_response
from ._files import atomic_output
from .hydrodyn import body_layout

__all__ = ["write_bemio_h5"]

_U_AM = "m^3 | m^4 | m^5 (A/rho; translation-translation | mixed | rotation-rotation)"
_U_K = "m^3/s | m^4/s | m^5/s (K/rho; translation-translation | mixed | rotation-rotation)"
_U_IRF = "m^3/s^2 | m^4/s^2 | m^5/s^2 (K(t)/rho; translation | mixed | rotation)"
_U_X = "m^2 | m^3 (X/(rho g) per metre of wave amplitude; force | moment)"
_U_C = "m^2 | m^3 | m^4 (C/(rho g); translation-translation | mixed | rotation-rotation)"


def _put(group: h5py.Group, name: str, value: Any, description: str, units: str) -> None:
    arr = np.asarray(value)
    # HDF5's fletcher32 checksum on every numeric array (a reader sees a flipped bit); HDF5
    # cannot filter scalars, and strings are not data.
    checksum = arr.ndim > 0 and arr.dtype.kind in "fiu"
    ds = group.create_dataset(name, data=value, fletcher32=checksum)
    # Fixed-length byte strings, as MATLAB's h5writeatt writes them.
    ds.attrs["description"] = np.bytes_(description)
    ds.attrs["units"] = np.bytes_(units)


def _col(v: Any) -> np.ndarray:
    return np.asarray(v, dtype=float).reshape(-1, 1)


def _impulse_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, t: np.ndarray) -> np.ndarray:
    """K(t) = C e^{At} B on the uniform grid t (t[0] = 0), by stepping e^{A dt}."""
    dt = t[1] - t[0]
    E = scipy.linalg.expm(A * dt)
    x = B[:, 0].astype(float).copy()
    out = np.empty(t.size)
    for k in range(t.size):
        out[k] = C[0] @ x
        x = E @ x
    return out


def _default_irf_time(couplings: dict[Any, Any], omega: np.ndarray) -> np.ndarray:
    """Uniform grid for K(t): at least 1001 points (as BEMIO), 20 per shortest data period.

    It ends where the slowest mode has decayed to 1e-4, but not after the longest period of
    the data, 2π/ω_min: memory longer than that is not determined by the data (and a slow,
    nearly unobservable mode would otherwise stretch the grid far beyond where K(t) matters).
    """
    sigma = np.inf
    for A, *_ in couplings.values():
        re = -np.linalg.eigvals(A).real
        re = re[re > 0]
        if re.size:
            sigma = min(sigma, float(re.min()))
    t_end = 2 * np.pi / float(omega.min())
    if np.isfinite(sigma):
        t_end = min(t_end, np.log(1e4) / sigma)
    dt = 2 * np.pi / (20 * float(omega.max()))
    return np.linspace(0.0, t_end, max(1001, int(np.ceil(t_end / dt)) + 1))


def _coord(hydro: xr.Dataset, name: str, body: int, n_bodies: int) -> np.ndarray | None:
    if name not in hydro.variables:
        return None
    v = np.asarray(hydro[name].values, dtype=float)
    if v.ndim == 2 and v.shape[0] == n_bodies:
        v = v[body]
    v = v.ravel()
    return v if v.size == 3 else None


def write_bemio_h5(
    hydro: xr.Dataset,
    model: Any,
    path: str | Path,
    *,
    overwrite: bool = False,
    irf_time: np.ndarray | None = None,
    code: str | None = None,
) -> Path:
    """Write a WEC-Sim BEMIO ``.h5`` file with cummins' radiation models in ``state_space``.

    Parameters
    ----------
    hydro
        The validated hydrodynamic dataset (:mod:`cummins.hydro`); its DOFs must be the six
        rigid-body DOFs of each body in order (WEC-Sim has 6 per body), SI, e^{-iωt}.
    model
        The :class:`~cummins.models.RadiationFit`, :class:`~cummins.models.RadiationModel` or
        :class:`~cummins.models.CumminsModel` fitted on ``hydro``; its couplings go to
        ``state_space`` and its A∞ (where it has one) to ``added_mass/inf_freq``.
    path
        Output file.
    overwrite
        Replace an existing file.
    irf_time
        Uniform time grid [s] starting at 0 for ``impulse_response_fun``; default at least
        1001 points, 20 per shortest period of the data, up to the longest period 2π/ω_min
        (or earlier, once the slowest pole has decayed to 1e-4).
    code
        ``bem_data/code``; default ``"CUMMINS"``. Readers key conventions on this name (BEMIO
        files from Nemoh hold [motion, force]; only WAMIT's ``inf_freq`` is a BEM solution),
        and this file is always [force, motion] with the model's A∞, so the source code's name
        would mislead them; the source format is in the dataset's ``description``.

    Returns
    -------
    pathlib.Path
        The file written.

    Notes
    -----
    Normalisation as BEMIO's ``normalizeBEM``: A/ρ, B/(ρω), X/(ρg), C/(ρg) with
    ``simulation_parameters/scaled`` = 0; excitation in BEMIO's e^{+iωt} convention, i.e. the
    complex conjugate of cummins' value. ``r2t`` is the R² of K̂_ij(jω) against the data's
    K_ij(jω) = B + jω(A − A∞) on the data frequencies (BEMIO's own is on the IRF), ``conv``
    is 1 for a realised coupling and 0 for a zero one. If a body's last row or last column would
    have no states at all, WEC-Sim's block assembly would produce too few rows or columns, so a
    one-state zero model (A = −1, B = 0, C = 0, K̂ = 0) fills that cell (``conv`` = 0).
    """
    from ..interop import siso_couplings

    dofs = [str(d) for d in hydro[DIM_INFLUENCED].values]
    bodies, slots = body_layout(dofs)
    n = len(dofs)
    if n != 6 * len(bodies) or not np.array_equal(slots, np.arange(n)):
        raise HydroDataError(
            f"WEC-Sim BEMIO files hold 6 rigid-body DOFs per body, in order Surge…Yaw; the data "
            f"have {dofs}"
        )
    mdofs, couplings = siso_couplings(model)
    extra = [d for d in mdofs if d not in dofs]
    if extra:
        raise ModelError(f"the model has DOFs {extra} that the hydrodynamic data do not have")
    rho = float(hydro.attrs["rho"])
    g = float(hydro.attrs["g"])
    d = _source(model, hydro, dofs, rho, g)
    w = d.w

    # Per-coupling realisations, scaled to K/ρ, and their quality against the data.
    if irf_time is None:
        t = _default_irf_time(couplings, w)
    else:
        t = np.asarray(irf_time, dtype=float)
    if t.ndim != 1 or t.size < 2 or t[0] != 0.0 or not np.allclose(np.diff(t), t[1] - t[0]):
        raise ModelError("irf_time must be a uniform 1-D grid starting at 0 s")
    m = _blocks(couplings, dofs, len(bodies), d, rho, t)

    if code is None:
        code = "CUMMINS"
    source = str(hydro.attrs.get("source_format", "unknown"))
    depth = float(hydro.attrs.get("water_depth", np.inf))
    target = Path(path)
    with atomic_output(target, overwrite=overwrite, suffix=".h5") as tmp:
        with h5py.File(tmp, "w") as f:
            _put(f.require_group("bem_data"), "code", np.bytes_(code),
                 f"Written by cummins from {source} data; [i, j] = force i due to motion j", "-")
            sp = f.require_group("simulation_parameters")
            _put(sp, "scaled", np.zeros((1, 1)),
                 "0: values are normalised by rho, rho*w, rho*g", "-")
            _put(sp, "g", np.full((1, 1), g), "Gravitational acceleration", "m/s^2")
            _put(sp, "rho", np.full((1, 1), rho), "Water density", "kg/m^3")
            _put(sp, "w", _col(w), "Wave frequencies", "rad/s")
            _put(sp, "T", _col(2 * np.pi / w), "Wave periods", "s")
            _put(sp, "wave_dir", _col(d.beta_deg), "Wave direction", "deg")
            if np.isfinite(depth):
                _put(sp, "water_depth", np.full((1, 1), depth), "Water depth", "m")
            else:
                # BEMIO writes the string 'infinite' for deep water (a relic kept by readers).
                _put(sp, "water_depth", np.bytes_("infinite"), "Water depth", "m")
            for b in range(len(bodies)):
                _write_body(f, b, bodies, hydro, d, m, t, rho, g)
    return target


@dataclass(frozen=True)
class _Source:
    """The data written beside the models: ω, A, B, A∞, X (BEMIO's e^{+iωt}, /ρg), C."""

    w: np.ndarray
    Am: np.ndarray
    Bm: np.ndarray
    ainf: np.ndarray
    Xb: np.ndarray
    beta_deg: np.ndarray
    x_note: str
    Khs: np.ndarray
    k_note: str


def _source(model: Any, hydro: xr.Dataset, dofs: list[str], rho: float, g: float) -> _Source:
    n = len(dofs)
    w = np.asarray(hydro[DIM_OMEGA].values, dtype=float)
    nw = w.size
    Am = np.asarray(hydro["added_mass"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values)
    Bm = np.asarray(
        hydro["radiation_damping"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values
    )
    ainf = added_mass_inf_of(model, hydro, dofs, needed_by="BEMIO (added_mass/inf_freq)")
    if "excitation_force" in hydro:
        X = np.asarray(
            hydro["excitation_force"].transpose(DIM_OMEGA, "wave_direction", DIM_INFLUENCED).values
        )
        beta_deg = np.degrees(np.asarray(hydro["wave_direction"].values, dtype=float))
        x_note = ""
    else:
        warnings.warn(
            "the hydrodynamic data have no excitation force; BEMIO's excitation datasets "
            "(which WEC-Sim requires) are written as zeros for one heading of 0 deg",
            HydroDataWarning,
            stacklevel=3,  # the caller of write_bemio_h5
        )
        X = np.zeros((nw, 1, n), dtype=complex)
        beta_deg = np.zeros(1)
        x_note = " (zero: the source data have no excitation force)"
    if "hydrostatic_stiffness" in hydro:
        Khs = np.asarray(hydro["hydrostatic_stiffness"].values, dtype=float)
        k_note = ""
    else:
        warnings.warn(
            "the hydrodynamic data have no hydrostatic stiffness; linear_restoring_stiffness is "
            "written as zeros",
            HydroDataWarning,
            stacklevel=3,  # the caller of write_bemio_h5
        )
        Khs = np.zeros((n, n))
        k_note = " (zero: the source data have no hydrostatic stiffness)"
    Xb = np.conj(X) / (rho * g)  # BEMIO: e^{+iωt}, normalised by ρg

    return _Source(w=w, Am=Am, Bm=Bm, ainf=ainf, Xb=Xb, beta_deg=beta_deg, x_note=x_note,
                   Khs=Khs, k_note=k_note)


@dataclass(frozen=True)
class _Blocks:
    """Per-coupling realisations (K/ρ) zero-padded into BEMIO's [i, j, :it, :it] arrays."""

    order: np.ndarray
    r2: np.ndarray
    conv: np.ndarray
    irf: np.ndarray
    ssA: np.ndarray
    ssB: np.ndarray
    ssC: np.ndarray


def _blocks(couplings: dict[Any, Any], dofs: list[str], n_bodies: int, d: _Source, rho: float,
            t: np.ndarray) -> _Blocks:
    """Each coupling's realisation and its R² against the data, with WEC-Sim's placeholders."""
    n = len(dofs)
    w, Am, Bm, ainf = d.w, d.Am, d.Bm, d.ainf
    order = np.zeros((n, n), dtype=int)
    r2 = np.zeros((n, n))
    conv = np.zeros((n, n))
    irf = np.zeros((n, n, t.size))
    sys: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for (i_name, j_name), (A, B, C, _D) in couplings.items():
        i, j = dofs.index(i_name), dofs.index(j_name)
        sys[(i, j)] = (np.asarray(A, float), np.asarray(B, float), np.asarray(C, float) / rho)
        order[i, j] = A.shape[0]
        conv[i, j] = 1.0
        Kd = kernel_response(w, Am[:, i, j], Bm[:, i, j], ainf[i, j])
        Kh = _siso_response(A, B, C, w)
        ss_tot = np.sum(np.abs(Kd - Kd.mean()) ** 2)
        r2[i, j] = 1.0 - np.sum(np.abs(Kd - Kh) ** 2) / ss_tot if ss_tot > 0 else 0.0
        irf[i, j] = _impulse_response(*sys[(i, j)], t)
    placeholder = (-np.ones((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)))
    for b in range(n_bodies):
        rows_b, last = slice(6 * b, 6 * b + 6), 6 * b + 5
        # WEC-Sim grows its C by rows and its B by columns as it meets states, so the last row
        # and the last column (own body, and all bodies for body-to-body runs) need a state.
        if not order[last, rows_b].any() or not order[rows_b, last].any():
            if order[last, last] == 0:
                sys[(last, last)], order[last, last] = placeholder, 1
        if not order[rows_b, n - 1].any():
            sys[(last, n - 1)], order[last, n - 1] = placeholder, 1
    omax = max(1, int(order.max()))
    ssA = np.zeros((n, n, omax, omax))
    ssB = np.zeros((n, n, omax, 1))
    ssC = np.zeros((n, n, 1, omax))
    for (i, j), (A, B, C) in sys.items():
        k = A.shape[0]
        ssA[i, j, :k, :k] = A
        ssB[i, j, :k, :] = B
        ssC[i, j, :, :k] = C

    return _Blocks(order=order, r2=r2, conv=conv, irf=irf, ssA=ssA, ssB=ssB, ssC=ssC)


def _write_body(f: h5py.File, b: int, bodies: list[Any], hydro: xr.Dataset, d: _Source,
                m: _Blocks, t: np.ndarray, rho: float, g: float) -> None:
    """Group /body{b+1}: its properties, hydro_coeffs and state-space models."""
    n = d.Am.shape[1]
    w, Am, Bm, ainf, Khs, Xb = d.w, d.Am, d.Bm, d.ainf, d.Khs, d.Xb
    k_note, x_note = d.k_note, d.x_note
    body = bodies[b]
    rows = slice(6 * b, 6 * b + 6)
    hc = f.require_group(f"body{b + 1}/hydro_coeffs")
    pr = f.require_group(f"body{b + 1}/properties")
    _write_properties(pr, hydro, body, b, len(bodies), rho)
    _put(hc, "linear_restoring_stiffness", Khs[rows, rows] / (rho * g),
         "Hydrostatic stiffness matrix (normalized by rho*g)" + k_note, _U_C)
    am = hc.require_group("added_mass")
    _put(am, "all", Am[:, rows, :].transpose(1, 2, 0) / rho,
         "Added mass (normalized by rho); [i, j, w]", _U_AM)
    _put(am, "inf_freq", ainf[rows, :] / rho,
         "Infinite frequency added mass (normalized by rho), the A-infinity used by "
         "the state-space models", _U_AM)
    rd = hc.require_group("radiation_damping")
    _put(rd, "all", Bm[:, rows, :].transpose(1, 2, 0) / (rho * w[None, None, :]),
         "Radiation damping (normalized by rho*w); [i, j, w]", _U_AM)
    ir = rd.require_group("impulse_response_fun")
    _put(ir, "K", m.irf[rows], "Impulse response function of the state-space models "
         "(normalized by rho); [i, j, t]", _U_IRF)
    _put(ir, "t", _col(t), "Time vector for the impulse response function", "s")
    _put(ir, "w", _col(w), "Frequencies of the data the models were fitted to", "rad/s")
    ss = rd.require_group("state_space")
    _put(ss.require_group("A"), "all", m.ssA[rows],
         "State Space A Coefficient; [i, j, :it, :it] used, zero-padded", "1/s")
    _put(ss.require_group("B"), "all", m.ssB[rows],
         "State Space B Coefficient; [i, j, :it, 0] used, input velocity of DOF j",
         "scaled with C")
    _put(ss.require_group("C"), "all", m.ssC[rows],
         "State Space C Coefficient (normalized by rho): C (sI - A)^-1 B = K_ij(s)/rho",
         _U_K + " for C (sI - A)^-1 B")
    _put(ss.require_group("D"), "all", np.zeros((6, n)),
         "State Space D Coefficient (zero: relative degree one)", _U_K)
    _put(ss, "it", m.order[rows].astype(float), "Order of state space realization", "-")
    _put(ss, "r2t", m.r2[rows],
         "R**2 of K-hat(jw) against the data K(jw) = B + jw(A - Ainf) at w", "-")
    _put(ss, "conv", m.conv[rows],
         "1: coupling realised by cummins; 0: zero coupling", "-")
    ex = hc.require_group("excitation")
    Xr = Xb[:, :, rows].transpose(2, 1, 0)
    _put(ex, "re", Xr.real, "Real component of excitation force (normalized by "
         "rho*g), exp(+i w t)" + x_note, _U_X)
    _put(ex, "im", Xr.imag, "Imaginary component of excitation force (normalized "
         "by rho*g), exp(+i w t)" + x_note, _U_X)
    _put(ex, "mag", np.abs(Xr), "Magnitude of excitation force (normalized by "
         "rho*g)" + x_note, _U_X)
    _put(ex, "phase", np.angle(Xr), "Phase angle of excitation force, exp(+i w t)"
         + x_note, "rad")


def _siso_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, w: np.ndarray) -> np.ndarray:
    return ss_frequency_response(np.asarray(A), np.asarray(B), np.asarray(C), np.zeros((1, 1)), w)[
        :, 0, 0
    ]


def _write_properties(
    pr: h5py.Group, hydro: xr.Dataset, body: str, b: int, n_bodies: int, rho: float
) -> None:
    name = body
    if not name:
        name = str(hydro["body"].values) if "body" in hydro.variables else "body1"
    _put(pr, "name", np.bytes_(name), "Name of rigid body", "-")
    _put(pr, "body_number", np.full((1, 1), float(b + 1)), "Number of rigid body", "-")
    cg = _coord(hydro, "center_of_mass", b, n_bodies)
    _put(pr, "cg", _col(cg if cg is not None else np.zeros(3)),
         "Center of gravity" + ("" if cg is not None else " (not in the source data; zeros)"), "m")
    cb = _coord(hydro, "center_of_buoyancy", b, n_bodies)
    _put(pr, "cb", _col(cb if cb is not None else np.zeros(3)),
         "Center of buoyancy" + ("" if cb is not None else " (not in the source data; zeros)"), "m")
    vol, note = 0.0, " (not in the source data; zero)"
    disp = None
    if "disp_mass" in hydro.variables:
        disp = np.asarray(hydro["disp_mass"].values, float).ravel()
    if disp is not None and disp.size in (1, n_bodies):
        vol, note = float(disp[b if disp.size > 1 else 0]) / rho, ""
    elif "inertia_matrix" in hydro:
        M = np.asarray(hydro["inertia_matrix"].values, float)
        vol = float(M[6 * b, 6 * b]) / rho
        note = " (mass/rho: the body floats in equilibrium)"
    _put(pr, "disp_vol", np.full((1, 1), vol), "Displaced volume" + note, "m^3")
    _put(pr, "dof", np.full((1, 1), 6.0), "Degrees of freedom", "-")
    _put(pr, "dof_start", np.full((1, 1), 6.0 * b + 1), "First DOF of the body (1-based)", "-")
    _put(pr, "dof_end", np.full((1, 1), 6.0 * b + 6), "Last DOF of the body (1-based)", "-")

