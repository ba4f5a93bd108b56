"""Figures: every function returns the axes it drew, with the data and the model it was given.

Known truth (tests/cli/synth_fits.py): the "fit" is the exact rational K̂ the data were sampled
from, so what each panel shows can be checked against closed-form values.
"""

from __future__ import annotations

import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from cli import synth_fits as S
from matplotlib.axes import Axes

from cummins import plot
from cummins.kernels import impulse_response, retardation_function
from cummins.models import CouplingFit
from cummins.realize import realize


@pytest.fixture(scope="module")
def hydro():
    return S.hydro()


@pytest.fixture(scope="module")
def fit():
    return S.radiation_fit()


def test_import_cummins_does_not_import_matplotlib():
    code = (
        "import sys, cummins, cummins.cli, cummins.hydro, cummins.kernels, cummins.realize, "
        "cummins.timedomain, cummins.config, cummins.io, cummins.models\n"
        "cummins.read_hydro; cummins.check_hydro\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib')\n"
        "assert not bad, bad\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_kernel_panels_show_data_fit_and_dropped_point(hydro, fit):
    c = fit[("Heave", "Heave")]
    ax_m, ax_p = plot.plot_kernel(hydro, c)
    assert isinstance(ax_m, Axes) and isinstance(ax_p, Axes)
    lines = {ln.get_label(): ln for ln in ax_m.get_lines()}
    data, model, dropped = lines["data"], lines[f"fit, n = {c.order}"], lines["dropped"]
    sel = {"influenced_dof": "Heave", "radiating_dof": "Heave"}
    A = hydro["added_mass"].sel(sel).values
    K = hydro["radiation_damping"].sel(sel).values + 1j * S.OMEGA * (A - S.AINF[0, 0])
    np.testing.assert_allclose(data.get_ydata(), np.abs(K), rtol=1e-12)
    w = np.asarray(model.get_xdata())
    # the line is the model: |K̂(jω)| of the true rational function
    np.testing.assert_allclose(model.get_ydata(), np.abs(S.kernel(("Heave", "Heave"), w)),
                               rtol=1e-9)
    assert w.min() < S.OMEGA.min() and w.max() > S.OMEGA.max()  # drawn beyond the data
    np.testing.assert_allclose(dropped.get_xdata(), [S.OMEGA[S.WILD]])
    assert ax_p.get_ylabel() == "phase [deg]"


def test_damping_added_mass_with_ainf_line(hydro, fit):
    c = fit[("Pitch", "Pitch")]
    ax_b, ax_a = plot.plot_damping_added_mass(hydro, c)
    lines = {ln.get_label(): ln for ln in ax_a.get_lines()}
    np.testing.assert_allclose(lines["A∞"].get_ydata(), [S.AINF[1, 1]] * 2)
    fitline = {ln.get_label(): ln for ln in ax_b.get_lines()}["fit"]
    w = np.asarray(fitline.get_xdata())
    np.testing.assert_allclose(fitline.get_ydata(), S.kernel(("Pitch", "Pitch"), w).real, rtol=1e-9)
    assert "kg m²" in ax_a.get_ylabel()  # rotation-rotation units


def test_estimated_ainf_draws_both_values(hydro, fit):
    import dataclasses

    c = dataclasses.replace(fit[("Heave", "Heave")], ainf_estimated=True, added_mass_inf=5.1e6)
    _, ax_a = plot.plot_damping_added_mass(hydro, c)
    labels = {ln.get_label(): ln for ln in ax_a.get_lines()}
    np.testing.assert_allclose(labels["Â∞ (estimated)"].get_ydata(), [5.1e6] * 2)
    np.testing.assert_allclose(labels["A∞ (data)"].get_ydata(), [S.AINF[0, 0]] * 2)


def test_retardation_data_and_model(hydro, fit):
    c = fit[("Heave", "Pitch")]
    t = np.linspace(0, 60, 301)
    ax = plot.plot_retardation(hydro, c, t=t)
    data, model = ax.get_lines()[:2]
    B = hydro["radiation_damping"].sel(influenced_dof="Heave", radiating_dof="Pitch").values
    np.testing.assert_allclose(data.get_ydata(), retardation_function((S.OMEGA, B), t))
    np.testing.assert_allclose(model.get_ydata(), impulse_response(c, t))
    # K̂(0+) = lim s K̂(s) = b of the one section (relative degree one, Table 2)
    assert model.get_ydata()[0] == pytest.approx(S.SECTIONS[("Heave", "Pitch")][0][0], rel=1e-9)


def test_default_time_grid_is_sane(hydro, fit):
    ax = plot.plot_retardation(hydro, fit[("Heave", "Heave")])
    t = np.asarray(ax.get_lines()[0].get_xdata())
    # slowest pole decays at 0.4 1/s: 6/0.4 = 15 s, but at least 4 periods at 3 rad/s
    assert 8.0 < t.max() < 20.0 and t.size >= 200


def _siso(b):
    num, den = np.array([b, 0.0]), np.array([1.0, 0.8, 0.5])
    A, B, C, D = realize(num, den)
    w = np.linspace(0.1, 2, 20)
    return CouplingFit("Heave", "Heave", 2, num, den, A, B, C, D, True, b > 0, {}, (0.1, 2.0), w)


def test_passivity_margin_passive_and_not():
    ax = plot.plot_passivity_margin(_siso(1.0))
    assert "(passive)" in ax.get_title()
    assert not ax.collections  # nothing shaded
    w = np.asarray(ax.get_lines()[0].get_xdata())
    assert w.min() == pytest.approx(1e-4) and w.max() == pytest.approx(1e3) and w.size >= 4000
    ax = plot.plot_passivity_margin(_siso(-1.0))
    assert "NOT passive" in ax.get_title()
    assert ax.collections  # violation shaded
    assert np.min(ax.get_lines()[0].get_ydata()) < 0


def test_order_selection_curve_and_given_order(fit):
    c = fit[("Heave", "Heave")]
    ax = plot.plot_order_selection(c)
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert {"relerrK", "1 − R2A", "1 − R2B", f"chosen n = {c.order}"} <= set(labels)
    rel = {ln.get_label(): ln for ln in ax.get_lines()}["relerrK"]
    np.testing.assert_allclose(rel.get_xdata(), c.order_selection["order"])
    ax = plot.plot_order_selection(_siso(1.0))
    assert "was given" in ax.texts[0].get_text()


def test_force_to_motion_model_equals_data_for_exact_fit(hydro, fit):
    # (19) from the data and (21) from the exact K̂ are the same function at the data points,
    # except at the spoiled wild point (heave B x 1.5)
    w, Hd, Hm, dofs = plot.force_to_displacement(hydro, fit)
    keep = np.arange(w.size) != S.WILD
    np.testing.assert_allclose(Hm[keep], Hd[keep], rtol=1e-8)
    assert abs(Hm[S.WILD, 0, 0] - Hd[S.WILD, 0, 0]) > 1e-3 * abs(Hd[S.WILD, 0, 0])
    axes = plot.plot_force_to_motion(hydro, fit)
    assert len(axes) == 2 and all(isinstance(a, Axes) for a in axes)
    assert axes[1].get_ylabel() == "|H| [rad/(N m)]"


def test_force_to_motion_needs_mass(hydro, fit):
    with pytest.raises(ValueError, match="inertia_matrix"):
        plot.force_to_displacement(hydro.drop_vars("inertia_matrix"), fit)


def test_plot_coupling_uses_given_figure_and_returns_all_axes(hydro, fit):
    from matplotlib.figure import Figure

    fig = Figure()
    axes = plot.plot_coupling(hydro, fit[("Heave", "Pitch")], fig=fig)
    assert axes["passivity"] is None  # off-diagonal: no passivity requirement
    assert all(a.figure is fig for k, a in axes.items() if a is not None)
    axes = plot.plot_coupling(hydro, fit[("Heave", "Heave")])
    assert isinstance(axes["passivity"], Axes)
    assert set(axes) == {"magnitude", "phase", "damping", "added_mass", "retardation",
                         "passivity", "order"}


def test_axes_argument_is_drawn_into(hydro, fit):
    from matplotlib.figure import Figure

    fig = Figure()
    a1, a2 = fig.subplots(2, 1)
    out = plot.plot_kernel(hydro, fit[("Heave", "Heave")], axes=(a1, a2))
    assert out == (a1, a2)
    with pytest.raises(ValueError, match="expected 2 axes"):
        plot.plot_kernel(hydro, fit[("Heave", "Heave")], axes=(a1,))


def test_rounding_size_margins_are_zero_and_title_agrees():
    # Re K̂ of a passive coupling carrying a dip of 5e-12 of its peak: rounding-size (below
    # ZERO_MARGIN), so the panel must show it as zero, shade nothing and say "passive"
    c = _siso(1.0)
    w = plot.passivity_grid(c)
    Kh = c.frequency_response(w)
    scale = np.abs(Kh).max()

    class Dipped:
        passive = True
        band = c.band
        omega = c.omega
        dropped = c.dropped

        @staticmethod
        def frequency_response(x):
            out = c.frequency_response(x).copy()
            out[np.argmin(np.abs(x - 1e-3))] = -5e-12 * scale  # numerically zero
            return out

    r = plot.passivity_margin(Dipped, w)
    assert r.min() == 0.0 and plot.ZERO_MARGIN == 1e-9
    ax = plot.plot_passivity_margin(Dipped)
    assert ax.get_title() == "passivity margin (passive)"
    assert not ax.collections
    assert "min 0 at" in ax.get_legend().get_texts()[-1].get_text()
    # a dip beyond the rounding bound stays negative and shaded
    def deeper(x):
        out = c.frequency_response(x).copy()
        out[np.argmin(np.abs(x - 1e-3))] = -1e-6 * scale
        return out

    Dipped.frequency_response = staticmethod(deeper)
    assert plot.passivity_margin(Dipped, w).min() == pytest.approx(-1e-6, rel=1e-9)


def _inside_limits(ax):
    """(label, x, y) of every point of every data-coordinate line outside the axes' limits."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(ax.figure).draw()  # limits as drawn, after autoscaling
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    out = []
    for ln in ax.get_lines():
        x = np.asarray(ln.get_xdata(), float)
        y = np.asarray(ln.get_ydata(), float)
        if ln.get_transform() != ax.transData:  # axvline: x in data, y in axes coordinates
            y = np.full_like(x, 0.5 * (y0 + y1))
        ok = np.isfinite(x) & np.isfinite(y)
        bad = ok & ((x < x0) | (x > x1) | (y < y0) | (y > y1))
        out += [(ln.get_label(), a, b) for a, b in zip(x[bad], y[bad], strict=True)]
    return out


def test_cost_versus_order_points_all_lie_inside_the_axes(fit):
    import dataclasses

    # the synthetic fits' own curves, and one with every awkward value a search records: a
    # perfect fit (1 − R² = 0, not drawable on a log axis), a failed order (inf), errors far
    # above 1 and near 1e-15, and a chosen order beyond the searched ones (extra states of
    # the MIMO passivity step)
    for c in fit.couplings.values():
        assert _inside_limits(plot.plot_order_selection(c)) == []
    base = fit[("Heave", "Heave")]
    sel = {"order": [base.order - k for k in (5, 4, 3, 2, 1)],
           "relerrK": [40.0, np.inf, 0.3, 1e-3, 2e-15],
           "R2A": [-3e3, 0.5, 0.99, 1.0, 1.0 - 1e-15], "R2B": [0.1, 0.9, 0.999, 1.0, 1.0],
           "accepted": [False, False, False, True, True]}
    odd = dataclasses.replace(base, order_selection=sel)
    ax = plot.plot_order_selection(odd)
    assert _inside_limits(ax) == []
    drawn = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in ax.get_lines()
                            if ln.get_transform() == ax.transData])
    # every finite positive value is on the figure, including the extremes
    assert np.nanmax(drawn) == 3001.0 and np.nanmin(drawn) == pytest.approx(1e-15, rel=0.2)
