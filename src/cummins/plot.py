"""Figures of a fit, as in Perez & Fossen (2009), Figures 4–12, and of the whole-body model.

This is the only module of cummins that imports matplotlib; no computing module imports it, so
``import cummins`` stays free of matplotlib (the ``plot`` extra). Figures are created with
:class:`matplotlib.figure.Figure` directly (no pyplot, no global state), so they work under any
backend, in threads and in headless runs; pass ``ax``/``axes``/``fig`` to draw into your own.

Every function takes the data (the hydrodynamic dataset of :mod:`cummins.hydro`) and the fit
(a :class:`~cummins.models.CouplingFit`, or a :class:`~cummins.models.RadiationFit` /
:class:`~cummins.models.CumminsModel` for whole-body figures) and returns the axes it drew.

Conventions of the figures (the paper's): K(jω) = B(ω) + jω[A(ω) − A∞] (10) with the A∞ the
fit used (the data's or the joint estimate); phases in degrees in the e^{+jωt} convention of
the paper; frequencies on a log axis; data as markers, the model as a line; points removed
before fitting (wild points, irregular frequencies) as red crosses; the fitted band as dotted
vertical lines.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .conventions import DIM_INFLUENCED, DIM_OMEGA, DIM_RADIATING, is_rotation
from .kernels import impulse_response, kernel_response, retardation_function
from .models import CouplingFit, CumminsModel, RadiationFit

__all__ = [
    "plot_kernel",
    "plot_damping_added_mass",
    "plot_retardation",
    "plot_passivity_margin",
    "passivity_margin",
    "plot_order_selection",
    "plot_force_to_motion",
    "plot_coupling",
    "passivity_grid",
    "force_to_displacement",
]

#: Dense grid of the passivity check: 4000 log-spaced points in 1e-4…1e3 rad/s.
PASSIVITY_GRID = (1e-4, 1e3, 4000)
#: Relative passivity margins (Re K̂ / max|K̂|) of at most this size are drawn and reported as
#: zero. Evaluating K̂(jω) of order ≤ 20 in float64 loses up to about 7 digits to cancellation
#: between its terms (eps 2.2e-16 × 10⁷ ≈ 2e-9; −6e-12 is seen on the semisub's roll at
#: ω → 0, where Re K̂ → 0 like ω²), so below this the sign is rounding, not the model. Whether
#: a coupling is passive is decided by the exact test, not by this grid.
ZERO_MARGIN = 1e-9

_DATA = {"marker": "o", "ms": 3.5, "ls": "none", "color": "0.15", "label": "data"}
_FIT = {"lw": 1.6, "color": "tab:blue", "label": "fit"}
_DROP = {"marker": "x", "ms": 6, "mew": 1.6, "ls": "none", "color": "tab:red"}


# ----------------------------------------------------------------------------- data access


def _units(i: str, j: str) -> tuple[str, str]:
    """Units of A_ij and of B_ij, K_ij: translation/rotation mix decides the length power."""
    k = int(is_rotation(i)) + int(is_rotation(j))
    return ("kg", "kg m", "kg m²")[k], ("kg/s", "kg m/s", "kg m²/s")[k]


def _label(fit: CouplingFit) -> str:
    return f"({fit.influenced_dof}, {fit.radiating_dof})"


def _coupling_data(hydro: Any, fit: CouplingFit) -> tuple[np.ndarray, ...]:
    """ω [rad/s], A(ω), B(ω), K(jω) of the fit's coupling, K with the A∞ the fit used (10)."""
    sel = {DIM_INFLUENCED: fit.influenced_dof, DIM_RADIATING: fit.radiating_dof}
    w = np.asarray(hydro[DIM_OMEGA].values, dtype=float)
    A = np.asarray(hydro["added_mass"].sel(sel).values, dtype=float)
    B = np.asarray(hydro["radiation_damping"].sel(sel).values, dtype=float)
    K = kernel_response(w, A, B, fit.added_mass_inf)
    return w, A, B, K


def _data_ainf(hydro: Any, fit: CouplingFit) -> float | None:
    if "added_mass_inf" not in hydro:
        return None
    sel = {DIM_INFLUENCED: fit.influenced_dof, DIM_RADIATING: fit.radiating_dof}
    return float(hydro["added_mass_inf"].sel(sel).values)


def _dense(w: np.ndarray, n: int = 400) -> np.ndarray:
    lo, hi = float(w.min()), float(w.max())
    return np.logspace(np.log10(lo / 2.0), np.log10(hi * 2.0), n)


def _dropped_index(w: np.ndarray, fit: CouplingFit) -> np.ndarray:
    """Indices of the data frequencies the fit dropped (nearest data point to each ω)."""
    if not fit.dropped:
        return np.zeros(0, dtype=int)
    wd = np.array([float(d[0]) for d in fit.dropped])
    idx = np.abs(w[None, :] - wd[:, None]).argmin(axis=1)
    return np.unique(idx)


def _band_lines(ax: Axes, fit: CouplingFit) -> None:
    for x in fit.band:
        ax.axvline(x, color="0.6", ls=":", lw=1.0)


def _new_axes(ax: Axes | None, figsize: tuple[float, float] = (6.0, 4.0)) -> Axes:
    if ax is not None:
        return ax
    return Figure(figsize=figsize).add_subplot()


def _new_axes_column(
    axes: Sequence[Axes] | None, n: int, figsize: tuple[float, float]
) -> list[Axes]:
    if axes is not None:
        axes = list(axes)
        if len(axes) != n:
            raise ValueError(f"axes: expected {n} axes, got {len(axes)}")
        return axes
    fig = Figure(figsize=figsize)
    return list(fig.subplots(n, 1, sharex=True))


# ----------------------------------------------------------------------------- computations


def passivity_grid(fit: CouplingFit) -> np.ndarray:
    """The frequencies of the passivity check [rad/s]: 4000 log points in 1e-4…1e3 plus the data."""
    lo, hi, n = PASSIVITY_GRID
    return np.union1d(np.logspace(np.log10(lo), np.log10(hi), n), np.asarray(fit.omega, float))


def _time_grid(hydro: Any, fit: CouplingFit) -> np.ndarray:
    w = np.asarray(hydro[DIM_OMEGA].values, dtype=float)
    decay = np.abs(np.real(fit.poles))
    slow = float(decay.min()) if decay.size and decay.min() > 0 else 0.05
    # Long enough to see K̂ decay to ~e^{-6} of its start and to show four periods of the
    # truncation ripple of (24), no longer than two of the longest data periods (a nearly
    # undamped pole would otherwise stretch the axis until nothing is visible).
    t_max = float(np.clip(6.0 / slow, 4 * 2 * np.pi / w.max(), 2 * 2 * np.pi / w.min()))
    n = int(np.clip(t_max / (np.pi / (4 * w.max())), 200, 2000))
    return np.linspace(0.0, t_max, n)


def force_to_displacement(
    hydro: Any, model: CumminsModel | RadiationFit, omega: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, ...]]:
    """Force-to-displacement responses from the data (19) and from the model (21), s = jω.

    Returns
    -------
    omega, H_data, H_model, dofs
        H_data(ω) = [−ω²(M + A(ω)) + jω B(ω) + G]^{-1} at the data frequencies and
        Ĥ(ω) = [−ω²(M + A∞) + jω K̂(jω) + G]^{-1} (equal to (21)) on ``omega`` (default: the
        data frequencies), both (n_ω, n_dof, n_dof) [m/N, rad/(N m) ...]. Extra damping and
        stiffness of a CumminsModel are added to both.
    """
    dofs = tuple(str(d) for d in hydro[DIM_INFLUENCED].values)
    wd = np.asarray(hydro[DIM_OMEGA].values, dtype=float)
    w = wd if omega is None else np.asarray(omega, dtype=float)
    n = len(dofs)
    if isinstance(model, CumminsModel):
        idx = [dofs.index(d) for d in model.dofs]
        M, Ainf, G = model.mass, model.added_mass_inf, model.stiffness + model.extra_stiffness
        Bx = model.extra_damping
        Khat = model.radiation.frequency_response(w)
        sub = np.ix_(idx, idx)
        Ad = hydro["added_mass"].values[:, sub[0], sub[1]]
        Bd = hydro["radiation_damping"].values[:, sub[0], sub[1]]
        dofs = model.dofs
    else:
        for name in ("inertia_matrix", "hydrostatic_stiffness"):
            if name not in hydro:
                raise ValueError(
                    f"force-to-displacement needs {name!r} in the data (or a CumminsModel)"
                )
        M = hydro["inertia_matrix"].values
        G = hydro["hydrostatic_stiffness"].values
        Ainf = model.added_mass_inf
        Bx = np.zeros((n, n))
        Khat = np.zeros((w.size, n, n), dtype=complex)
        for a, di in enumerate(dofs):
            for b, dj in enumerate(dofs):
                f = model.get(di, dj)
                if f is not None:
                    Khat[:, a, b] = f.frequency_response(w)
        Ad = hydro["added_mass"].values
        Bd = hydro["radiation_damping"].values
    Zd = (
        -(wd**2)[:, None, None] * (M + Ad)
        + 1j * wd[:, None, None] * (Bd + Bx)
        + G
    )
    Zm = -(w**2)[:, None, None] * (M + Ainf) + 1j * w[:, None, None] * (Khat + Bx) + G
    return w, np.linalg.inv(Zd), np.linalg.inv(Zm), dofs


# ----------------------------------------------------------------------------- figures


def plot_kernel(
    hydro: Any, fit: CouplingFit, *, axes: Sequence[Axes] | None = None
) -> tuple[Axes, Axes]:
    """|K(jω)| and phase of the data and of K̂(jω) (left column of the paper's Figures 4–7).

    Returns
    -------
    (ax_magnitude, ax_phase)
    """
    ax_m, ax_p = _new_axes_column(axes, 2, (6.0, 5.0))
    w, _, _, K = _coupling_data(hydro, fit)
    wp = _dense(w)
    Kh = fit.frequency_response(wp)
    _, kunit = _units(fit.influenced_dof, fit.radiating_dof)
    ax_m.loglog(w, np.abs(K), **_DATA)
    ax_m.loglog(wp, np.abs(Kh), **{**_FIT, "label": f"fit, n = {fit.order}"})
    ax_p.semilogx(w, np.degrees(np.angle(K)), **_DATA)
    ax_p.semilogx(wp, np.degrees(np.angle(Kh)), **_FIT)
    d = _dropped_index(w, fit)
    if d.size:
        ax_m.loglog(w[d], np.abs(K[d]), **_DROP, label="dropped")
        ax_p.semilogx(w[d], np.degrees(np.angle(K[d])), **_DROP)
    for ax in (ax_m, ax_p):
        _band_lines(ax, fit)
        ax.grid(True, which="both", alpha=0.3)
    ax_m.set_ylabel(f"|K| [{kunit}]")
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("ω [rad/s]")
    ax_p.set_ylim(-200, 200)
    ax_p.set_yticks([-180, -90, 0, 90, 180])
    ax_m.legend(fontsize="small")
    ax_m.set_title(f"K{_label(fit)}(jω)")
    return ax_m, ax_p


def plot_damping_added_mass(
    hydro: Any, fit: CouplingFit, *, axes: Sequence[Axes] | None = None
) -> tuple[Axes, Axes]:
    """B(ω) with B̂(ω) (18) and A(ω) with Â(ω) (17) and A∞ (right column of Figures 4–12).

    When A∞ was estimated jointly (section 9), both the estimate and the data's A∞ (if the data
    have one) are drawn, as in Figures 10–12.

    Returns
    -------
    (ax_damping, ax_added_mass)
    """
    ax_b, ax_a = _new_axes_column(axes, 2, (6.0, 5.0))
    w, A, B, _ = _coupling_data(hydro, fit)
    wp = _dense(w)
    aunit, bunit = _units(fit.influenced_dof, fit.radiating_dof)
    ax_b.semilogx(w, B, **_DATA)
    ax_b.semilogx(wp, fit.damping(wp), **_FIT)
    ax_a.semilogx(w, A, **_DATA)
    ax_a.semilogx(wp, fit.added_mass(wp), **_FIT)
    est = "Â∞ (estimated)" if fit.ainf_estimated else "A∞"
    ax_a.axhline(fit.added_mass_inf, color="tab:green", ls="--", lw=1.2, label=est)
    a_data = _data_ainf(hydro, fit)
    if fit.ainf_estimated and a_data is not None:
        ax_a.axhline(a_data, color="0.4", ls="-.", lw=1.0, label="A∞ (data)")
    d = _dropped_index(w, fit)
    if d.size:
        ax_b.semilogx(w[d], B[d], **_DROP, label="dropped")
        ax_a.semilogx(w[d], A[d], **_DROP)
    for ax in (ax_b, ax_a):
        _band_lines(ax, fit)
        ax.grid(True, which="both", alpha=0.3)
    ax_b.set_ylabel(f"B [{bunit}]")
    ax_a.set_ylabel(f"A [{aunit}]")
    ax_a.set_xlabel("ω [rad/s]")
    ax_b.legend(fontsize="small")
    ax_a.legend(fontsize="small")
    ax_b.set_title("damping and added mass")
    return ax_b, ax_a


def plot_retardation(
    hydro: Any, fit: CouplingFit, *, t: np.ndarray | None = None, ax: Axes | None = None
) -> Axes:
    """K(t) from the data by (24) and the impulse response K̂(t) of the model.

    The difference shows both the fit error and the truncation of (24) at the last data
    frequency (section 7): K(t) oscillates at that frequency, K̂(t) does not.
    """
    ax = _new_axes(ax)
    w, _, B, _ = _coupling_data(hydro, fit)
    t = _time_grid(hydro, fit) if t is None else np.asarray(t, dtype=float)
    _, kunit = _units(fit.influenced_dof, fit.radiating_dof)
    K = retardation_function((w, B), t)
    ax.plot(t, K, color="0.15", lw=1.2, label="K(t) from data (24)")
    ax.plot(t, impulse_response(fit, t), color="tab:blue", lw=1.4, ls="--", label="K̂(t) model")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"K(t) [{kunit.replace('/s', '/s²')}]")
    ax.set_title("retardation function")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def passivity_margin(fit: CouplingFit, omega: np.ndarray) -> np.ndarray:
    """Re K̂_ii(jω) / max|K̂_ii(jω)| on ``omega`` [-], values within :data:`ZERO_MARGIN` of zero
    set to zero (see there)."""
    Kh = fit.frequency_response(np.asarray(omega, dtype=float))
    scale = float(np.abs(Kh).max()) or 1.0
    r = Kh.real / scale
    return np.where(np.abs(r) <= ZERO_MARGIN, 0.0, r)


def plot_passivity_margin(
    fit: CouplingFit, *, omega: np.ndarray | None = None, ax: Axes | None = None
) -> Axes:
    """Re K̂_ii(jω) / max|K̂_ii| over 1e-4…1e3 rad/s (4000 log points and the data frequencies).

    A passive diagonal model (Table 2, property 5) stays ≥ 0 everywhere; the symmetric-log axis
    makes dips of 1e-4 of the peak visible, and any violation is shaded red. Margins within
    :data:`ZERO_MARGIN` (1e-9) of zero are rounding and drawn as zero.
    """
    ax = _new_axes(ax)
    w = passivity_grid(fit) if omega is None else np.asarray(omega, dtype=float)
    r = passivity_margin(fit, w)
    ax.semilogx(w, r, color="tab:blue", lw=1.4, label="Re K̂(jω) / max|K̂|")
    ax.axhline(0.0, color="k", lw=0.8)
    neg = r < 0
    if neg.any():
        ax.fill_between(w, r, 0.0, where=neg, color="tab:red", alpha=0.4, label="Re K̂ < 0")
    ax.set_yscale("symlog", linthresh=1e-6)
    k = int(np.argmin(r))
    shown = "0" if r[k] == 0 else f"{r[k]:.2e}"
    ax.plot(w[k], r[k], marker="v", color="tab:red" if r[k] < 0 else "tab:green", ls="none",
            label=f"min {shown} at {w[k]:.3g} rad/s")
    _band_lines(ax, fit)
    ax.set_xlabel("ω [rad/s]")
    ax.set_ylabel("Re K̂ / max|K̂| [-]")
    state = {True: "passive", False: "NOT passive", None: "passivity not decided"}[fit.passive]
    if fit.passive and neg.any():
        state = "passive by the exact test; the grid dips below zero"
    elif fit.passive is False and not neg.any():
        state = "NOT passive: the violation lies between the grid points"
    ax.set_title(f"passivity margin ({state})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    return ax


def plot_order_selection(fit: CouplingFit, *, ax: Axes | None = None) -> Axes:
    """The cost-versus-order curve of the automatic order selection (section 8.3.3).

    Draws relerrK and 1 − R² of A and B (all "smaller is better", log axis) against the order,
    marks the orders the selection accepted and the order chosen. When the order was given
    (no search), says so.
    """
    ax = _new_axes(ax)
    sel: Mapping[str, Any] = fit.order_selection or {}
    orders = np.asarray(sel.get("order", []), dtype=float)
    if orders.size == 0:
        ax.text(0.5, 0.5, f"order {fit.order} was given\n(no order search)", ha="center",
                va="center", transform=ax.transAxes)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title("cost versus order")
        return ax
    curves = []
    if "relerrK" in sel:
        curves.append(("relerrK", np.asarray(sel["relerrK"], dtype=float)))
    for name in ("R2A", "R2B"):
        if name in sel:
            curves.append((f"1 − {name}", 1.0 - np.asarray(sel[name], dtype=float)))
    for name, val in sel.items():
        # other error curves the selection recorded (e.g. before passivity enforcement)
        if not name.startswith("relerr") or name == "relerrK":
            continue
        arr = np.asarray(val)
        if arr.shape == orders.shape and np.issubdtype(arr.dtype, np.number):
            curves.append((name, arr.astype(float)))
    shown = []  # every value drawn, for the limits
    for name, y in curves:
        y = np.where(np.isfinite(y) & (y > 0), y, np.nan)
        ax.semilogy(orders, y, marker="o", ms=4, label=name)
        shown.append(y)
    if "accepted" in sel:
        acc = np.asarray(sel["accepted"], dtype=bool)
        if acc.shape == orders.shape and acc.any() and curves:
            ax.semilogy(orders[acc], shown[0][acc], ls="none", marker="s", mfc="none", ms=9,
                        color="tab:green", label="meets the requirement")
    ax.axvline(fit.order, color="tab:red", ls="--", lw=1.2, label=f"chosen n = {fit.order}")
    # limits from the values drawn, half a decade and half an order beyond them: autoscaling
    # leaves the end markers on the frame, and a non-positive or infinite value (a perfect or a
    # failed fit) is not drawn at all rather than sent off the axis
    ys = np.concatenate(shown) if shown else np.zeros(0)
    ys = ys[np.isfinite(ys)]
    if ys.size:
        ax.set_ylim(ys.min() / 10**0.5, ys.max() * 10**0.5)
    xs = np.append(orders[np.isfinite(orders)], float(fit.order))
    ax.set_xlim(xs.min() - 0.5, xs.max() + 0.5)
    ax.set_xlabel("order n")
    ax.set_ylabel("error [-]")
    ax.set_title("cost versus order")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def plot_force_to_motion(
    hydro: Any,
    model: CumminsModel | RadiationFit,
    *,
    dofs: Sequence[str] | None = None,
    fig: Figure | None = None,
) -> list[Axes]:
    """|H_f2d,ii(jω)| of the data (19) against the Cummins model (21), one panel per DOF.

    Parameters
    ----------
    model
        A CumminsModel, or a RadiationFit (then M and G come from the data's
        ``inertia_matrix`` and ``hydrostatic_stiffness``).
    dofs
        Diagonal terms to draw (default: every DOF with a fitted diagonal coupling, or all DOFs
        of a CumminsModel).
    """
    wd = np.asarray(hydro[DIM_OMEGA].values, dtype=float)
    wp = _dense(wd, 600)
    w, Hd, _, all_dofs = force_to_displacement(hydro, model, omega=None)
    _, _, Hm, _ = force_to_displacement(hydro, model, omega=wp)
    if dofs is None:
        if isinstance(model, RadiationFit):
            dofs = [d for d in all_dofs if model.get(d, d) is not None]
        else:
            dofs = list(all_dofs)
    unknown = [d for d in dofs if d not in all_dofs]
    if unknown:
        raise ValueError(f"dofs: unknown DOF names {unknown}; the model has {list(all_dofs)}")
    n = len(dofs)
    ncol = min(3, max(n, 1))
    nrow = int(np.ceil(n / ncol))
    fig = Figure(figsize=(4.2 * ncol, 3.2 * nrow)) if fig is None else fig
    # fixed margins in inches, not tight_layout: that draws the whole figure once more to
    # measure it (half the drawing time of this six-panel page)
    wi, hi = fig.get_size_inches()
    fig.subplots_adjust(left=0.95 / wi, right=1 - 0.15 / wi, bottom=0.55 / hi, top=1 - 0.35 / hi,
                        wspace=1.05 / (wi / ncol), hspace=1.1 / (hi / nrow))
    axs = np.atleast_1d(fig.subplots(nrow, ncol, squeeze=False)).ravel()
    out: list[Axes] = []
    for ax, d in zip(axs, dofs, strict=False):
        k = all_dofs.index(d)
        unit = "rad/(N m)" if is_rotation(d) else "m/N"
        ax.loglog(w, np.abs(Hd[:, k, k]), **_DATA)
        ax.loglog(wp, np.abs(Hm[:, k, k]), **{**_FIT, "label": "Cummins model (21)"})
        ax.set_title(f"{d}: force to displacement")
        ax.set_xlabel("ω [rad/s]")
        ax.set_ylabel(f"|H| [{unit}]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small")
        out.append(ax)
    for ax in axs[n:]:
        ax.set_visible(False)
    return out


def plot_coupling(
    hydro: Any, fit: CouplingFit, *, fig: Figure | None = None
) -> dict[str, Axes | None]:
    """Every figure of one coupling on one page: the paper's Figure 4 layout and more.

    Top two rows: |K| and phase (left), B and A with A∞ (right), as in Figures 4–12.
    Bottom row: K(t) and K̂(t), the passivity margin (diagonal couplings; off-diagonal couplings
    need no passivity), and the cost-versus-order curve.

    Returns
    -------
    dict
        Axes under ``magnitude``, ``phase``, ``damping``, ``added_mass``, ``retardation``,
        ``passivity`` (None off the diagonal) and ``order``.
    """
    fig = Figure(figsize=(13.0, 10.0)) if fig is None else fig
    gs = fig.add_gridspec(3, 6, height_ratios=[1.0, 1.0, 1.1], hspace=0.45, wspace=0.9)
    ax_m = fig.add_subplot(gs[0, :3])
    ax_p = fig.add_subplot(gs[1, :3], sharex=ax_m)
    ax_b = fig.add_subplot(gs[0, 3:])
    ax_a = fig.add_subplot(gs[1, 3:], sharex=ax_b)
    ax_t = fig.add_subplot(gs[2, :2])
    ax_r = fig.add_subplot(gs[2, 2:4])
    ax_o = fig.add_subplot(gs[2, 4:])
    plot_kernel(hydro, fit, axes=(ax_m, ax_p))
    plot_damping_added_mass(hydro, fit, axes=(ax_b, ax_a))
    plot_retardation(hydro, fit, ax=ax_t)
    passivity: Axes | None = None
    if fit.is_diagonal:
        passivity = plot_passivity_margin(fit, ax=ax_r)
    else:
        ax_r.text(0.5, 0.5, "off-diagonal coupling:\npassivity not required\n(Table 2)",
                  ha="center", va="center", transform=ax_r.transAxes)
        ax_r.set_axis_off()
    plot_order_selection(fit, ax=ax_o)
    est = ", A∞ estimated" if fit.ainf_estimated else ""
    fig.suptitle(f"Coupling {_label(fit)}: order {fit.order}{est}", fontsize="large")
    return {
        "magnitude": ax_m,
        "phase": ax_p,
        "damping": ax_b,
        "added_mass": ax_a,
        "retardation": ax_t,
        "passivity": passivity,
        "order": ax_o,
    }
