"""The HTML report of a fit: one self-contained page per dataset.

:func:`write_report` writes a single HTML file with everything inline (CSS in a ``<style>``
element, figures as base64 SVG ``data:`` URIs, the machine-readable summary as a JSON data
block), so it opens from disk or an e-mail attachment without network access and without
JavaScript. Sections:

1. the data: source file, format, SHA-256, DOFs, frequency band, what the file holds, and the
   data-quality findings of :func:`cummins.check_hydro`;
2. the couplings table: order, R²A, R²B, relerrK, stable, passive, A∞ and whether it was
   estimated, points dropped (the table carries every number at full precision in
   ``data-value`` attributes, so scripts can read it back exactly);
3. the whole-body model: total states, MIMO passivity (when checked), force-to-displacement
   responses against the data (19) vs (21);
4. every figure of every coupling (:func:`cummins.plot.plot_coupling`), as SVG;
5. the options used (as a TOML run configuration that repeats the run), package version and
   the input file's hash.

matplotlib is needed (the ``plot`` extra); it is imported only when a report is written.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .hydro import fitted_hydro
from .io.json_write import jsonable as _jsonable
from .models import CouplingFit, CumminsModel, RadiationFit
from .validate.check import mimo_passivity

__all__ = ["write_report", "report_html", "coupling_rows", "mimo_passivity",
           "passivity_summary", "TABLE_COLUMNS"]

#: Columns of the couplings table: (key, header). The key names the ``data-key`` attribute.
TABLE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("coupling", "coupling"),
    ("order", "order"),
    ("R2A", "R²A"),
    ("R2B", "R²B"),
    ("relerrK", "relerrK"),
    ("stable", "stable"),
    ("passive", "passive"),
    ("added_mass_inf", "A∞ [SI]"),
    ("ainf_estimated", "A∞ from"),
    ("ainf_relative_spread", "A∞ spread"),
    ("ainf_tail_sensitivity", "A∞ tail"),
    ("dropped", "points dropped"),
)

_CSS = """
:root { --fg:#1b1f24; --muted:#59636e; --line:#d0d7de; --bg:#ffffff; --soft:#f6f8fa;
        --ok:#1a7f37; --bad:#cf222e; --warn:#9a6700; }
* { box-sizing: border-box; }
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif;
       color: var(--fg); background: var(--bg); margin: 0 auto; padding: 1rem 1.5rem 3rem;
       max-width: 1400px; line-height: 1.45; font-size: 15px; }
h1 { font-size: 1.6rem; margin: .3rem 0 .2rem; }
h2 { font-size: 1.25rem; margin-top: 2rem; border-bottom: 1px solid var(--line);
     padding-bottom: .2rem; }
h3 { font-size: 1.05rem; margin: 1.2rem 0 .4rem; }
.muted { color: var(--muted); }
header p, pre { overflow-wrap: anywhere; }
table { border-collapse: collapse; margin: .5rem 0; font-variant-numeric: tabular-nums; }
th, td { border: 1px solid var(--line); padding: .25rem .55rem; text-align: right; }
th { background: var(--soft); }
td:first-child, th:first-child { text-align: left; }
table.kv td { text-align: left; overflow-wrap: anywhere; }
table.kv { max-width: 100%; }
#couplings td { white-space: nowrap; }
table.kv td:first-child { font-weight: 600; background: var(--soft); }
.scroll { overflow-x: auto; }
.ok { color: var(--ok); font-weight: 600; }
.bad { color: var(--bad); font-weight: 600; }
.na { color: var(--muted); }
ul.findings li.warning::marker { color: var(--warn); }
ul.findings li { margin: .2rem 0; }
.grid { display: grid; grid-template-columns: repeat(auto-fit, minmax(560px, 1fr)); gap: 1rem; }
figure { margin: 0; border: 1px solid var(--line); border-radius: 6px; padding: .5rem;
         background: var(--bg); }
figure img { width: 100%; height: auto; display: block; }
.stack { display: grid; grid-template-columns: 1fr; gap: 1rem; max-width: 1200px; }
.wide { max-width: 1100px; }
figcaption { font-size: .9rem; color: var(--muted); margin-top: .3rem; }
pre { background: var(--soft); border: 1px solid var(--line); padding: .6rem; overflow-x: auto;
      font-size: .85rem; }
details { margin: .3rem 0; }
footer { margin-top: 2.5rem; font-size: .85rem; color: var(--muted); }
@media (max-width: 700px) { .grid { grid-template-columns: 1fr; } body { padding: .5rem; } }
"""


# ----------------------------------------------------------------------------- helpers


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _fmt(x: Any, digits: int = 4) -> str:
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(v):
        return "nan"
    return f"{v:.{digits}g}"


#: Pixels per inch of the page's figures as laid out (CSS px: a 13 in figure is 1040 px wide).
LAYOUT_DPI = 80


def _svg(fig: Any) -> str:
    """The figure as SVG, base64: vector, so sharp at any screen's pixel density, and cheaper
    to write than a 2x PNG of it (benchmarks/bench_report.py); text is drawn as paths, so the
    page looks the same without matplotlib's fonts. No date in it: the same fit gives the
    same bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="svg", metadata={"Date": None})
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _img(fig: Any, alt: str) -> str:
    """An <img> of the figure: SVG, shown at its layout size (LAYOUT_DPI px per inch).

    Minor ticks of logarithmic axes are left out: matplotlib builds an object per tick, and
    they took about a quarter of the drawing time of a coupling's page for eight unlabelled
    ticks per decade.
    """
    from matplotlib.ticker import NullLocator

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() in ("log", "symlog"):
                axis.set_minor_locator(NullLocator())
    w, h = fig.get_size_inches()
    return (f'<img alt="{_e(alt)}" width="{round(w * LAYOUT_DPI)}" '
            f'height="{round(h * LAYOUT_DPI)}" src="data:image/svg+xml;base64,{_svg(fig)}">')


def _bool_cell(v: bool | None, *, none: str = "n/a") -> str:
    if v is None:
        return f'<td class="na" data-value="null">{none}</td>'
    cls = "ok" if v else "bad"
    return f'<td class="{cls}" data-value="{str(bool(v)).lower()}">{"yes" if v else "no"}</td>'


def _num_cell(v: Any, kind: str = "g") -> str:
    """A number: shown rounded (R² to 5 decimals, relative errors in %), exact in data-value."""
    if v is None:
        return '<td class="na" data-value="null">–</td>'
    val = float(v)
    if kind == "r2" and math.isfinite(val):
        shown = f"{val:.5f}"
    elif kind == "pct" and math.isfinite(val):
        shown = f"{100 * val:.3f} %"
    else:
        shown = _fmt(val)
    return f'<td data-value="{val!r}">{_e(shown)}</td>'


def _spread_cell(r: Mapping[str, Any], key: str = "ainf_relative_spread") -> str:
    """A∞ spread or tail sensitivity; red (and "poorly determined") if not well determined."""
    v = r.get(key)
    if v is None:
        return '<td class="na" data-value="null">–</td>'
    good = r.get("ainf_well_determined")
    cls = "" if good else ' class="bad"'
    note = "" if good or key != "ainf_relative_spread" else " (poorly determined)"
    return f'<td{cls} data-value="{float(v)!r}">{100 * float(v):.2f} %{note}</td>'


def _missed_tolerance(fit: RadiationFit, c: CouplingFit) -> bool:
    """Whether the coupling's relerrK is above the fit's tolerance (unknown tolerance: True)."""
    tol = dict(fit.options).get("tolerance")
    err = c.metrics.get("relerrK")
    if not isinstance(tol, (int, float)) or err is None:
        return True
    return float(err) > float(tol)


def coupling_rows(fit: RadiationFit) -> list[dict[str, Any]]:
    """One row per fitted coupling (DOF order), with the numbers of the couplings table."""
    index = {d: k for k, d in enumerate(fit.dofs)}
    rows = []
    for key in sorted(fit.couplings, key=lambda k: (index[k[0]], index[k[1]])):
        c = fit.couplings[key]
        m = c.metrics
        caus = (c.info.causality or {}) if _missed_tolerance(fit, c) else {}
        rows.append(
            {
                "coupling": f"{key[0]},{key[1]}",
                "label": f"{index[key[0]] + 1}{index[key[1]] + 1}",
                "order": int(c.order),
                "R2A": m.get("R2A"),
                "R2B": m.get("R2B"),
                "relerrK": m.get("relerrK"),
                "stable": bool(c.stable),
                "passive": None if c.passive is None else bool(c.passive),
                "added_mass_inf": float(c.added_mass_inf),
                "ainf_estimated": bool(c.ainf_estimated),
                # joint identification (section 9): how far the estimate moves with the order
                # and the upper band limit, and whether that is within its tolerance
                "ainf_relative_spread": c.info.ainf_relative_spread,
                # ... and how far the damping beyond the band could move it (Kramers–Kronig)
                "ainf_tail_sensitivity": c.info.ainf_tail_sensitivity,
                "ainf_well_determined": c.info.ainf_well_determined,
                # when no order met the tolerance: could a causal model have? (causality_check)
                # (only for a coupling whose relerrK missed the tolerance: the causality
                # check asks whether the data could have met it)
                "data_causal": caus.get("consistent"),
                "cost_free_poles": caus.get("cost_free_poles"),
                "dropped": len(c.dropped),
            }
        )
    return rows


def _couplings_table(fit: RadiationFit) -> str:
    head = "".join(f'<th data-key="{k}">{_e(h)}</th>' for k, h in TABLE_COLUMNS)
    body = []
    for r in coupling_rows(fit):
        cells = [
            f'<td data-value="{_e(r["coupling"])}"><a href="#c-{_e(r["label"])}">'
            f'{_e(r["coupling"].replace(",", " – "))}</a> '
            f'<span class="muted">({r["label"]})</span></td>',
            f'<td data-value="{r["order"]}">{r["order"]}</td>',
            _num_cell(r["R2A"], "r2"),
            _num_cell(r["R2B"], "r2"),
            _num_cell(r["relerrK"], "pct"),
            _bool_cell(r["stable"]),
            _bool_cell(r["passive"], none="n/a (off-diagonal)"),
            _num_cell(r["added_mass_inf"]),
            f'<td data-value="{str(r["ainf_estimated"]).lower()}">'
            f'{"estimated" if r["ainf_estimated"] else "data"}</td>',
            _spread_cell(r),
            _spread_cell(r, "ainf_tail_sensitivity"),
            f'<td data-value="{r["dropped"]}">{r["dropped"]}</td>',
        ]
        body.append(f'<tr data-coupling="{_e(r["coupling"])}">' + "".join(cells) + "</tr>")
    return (
        '<div class="scroll"><table id="couplings"><thead><tr>' + head + "</tr></thead><tbody>"
        + "".join(body) + "</tbody></table></div>"
    )


def _kv(rows: list[tuple[str, str]]) -> str:
    return '<div class="scroll"><table class="kv">' + "".join(
        f"<tr><td>{_e(k)}</td><td>{v}</td></tr>" for k, v in rows
    ) + "</table></div>"


def _data_summary(hydro: Any, fit: RadiationFit) -> str:
    from .hydro import nonzero_couplings

    w = np.asarray(hydro["omega"].values, dtype=float)
    dofs = [str(d) for d in hydro["influenced_dof"].values]
    has = [name for name in ("added_mass_inf", "added_mass_zero", "excitation_force",
                             "hydrostatic_stiffness", "inertia_matrix") if name in hydro]
    missing = [name for name in ("added_mass_inf", "added_mass_zero", "excitation_force",
                                 "hydrostatic_stiffness", "inertia_matrix") if name not in hydro]
    nz = nonzero_couplings(hydro)
    src = dict(fit.source)
    rows = [
        ("source file", _e(src.get("file") or hydro.attrs.get("source_file", ""))),
        ("format", _e(src.get("format") or hydro.attrs.get("source_format", ""))),
        ("SHA-256", f'<code>{_e(src.get("sha256", "not recorded"))}</code>'),
        ("DOFs", _e(", ".join(dofs))),
        ("frequencies", f"{w.size} in {w.min():.4g} … {w.max():.4g} rad/s "
                        f"(periods {2 * np.pi / w.max():.3g} … {2 * np.pi / w.min():.3g} s)"),
        ("present", _e(", ".join(has) or "–")),
        ("absent", _e(", ".join(missing) or "–")),
        ("ρ, g, depth", _e(f"{hydro.attrs.get('rho')} kg/m³, {hydro.attrs.get('g')} m/s², "
                           f"{hydro.attrs.get('water_depth')} m")),
        ("non-zero couplings", _e(f"{len(nz)}: " + ", ".join(f"{i}–{j}" for i, j in nz))),
    ]
    return _kv(rows)


def _findings(hydro: Any) -> str:
    from .hydro import check_hydro

    items = check_hydro(hydro)
    if not items:
        return '<p class="ok">No data-quality findings.</p>'
    lis = "".join(
        f'<li class="{_e(f.severity)}"><strong>{_e(f.severity)}</strong> ({_e(f.kind)}): '
        f"{_e(f.message)}</li>"
        for f in items
    )
    return f'<ul class="findings">{lis}</ul>'


def _mimo_passivity(fit: RadiationFit, model: CumminsModel | None) -> tuple[Any, str]:
    """(passive, text) of the exact MIMO passivity test; (None, why) if it could not run."""
    res = mimo_passivity(fit, model)
    return res["passive"], res["text"]


def _ainf_summary(fit: RadiationFit) -> str:
    if fit.ainf_mode == "data":
        return "from the data"
    text = "estimated jointly with K̂ (section 9)"
    from .identify.joint import check_added_mass_inf

    # only the DOFs whose diagonal was fitted: the others have no estimate at all
    idx = [k for k, d in enumerate(fit.dofs) if (d, d) in fit.couplings]
    chk = check_added_mass_inf(fit.added_mass_inf[np.ix_(idx, idx)], [fit.dofs[k] for k in idx])
    pd = chk["positive_definite"]
    return (_e(text) + f'; matrix <span class="{"ok" if pd else "bad"}">'
            + ("positive definite" if pd else "NOT positive definite")
            + f"</span> over {len(idx)} DOFs (smallest normalised eigenvalue "
            f"{chk['min_normalised_eigenvalue']:.3g})")


def _coupling_figure(hydro: Any, c: CouplingFit, label: str, *, symmetric: bool = False,
                     missed: bool = True) -> str:
    from .plot import plot_coupling

    axes = plot_coupling(hydro, c)
    magnitude = axes["magnitude"]
    assert magnitude is not None  # only "passivity" can be None (off-diagonal couplings)
    fig = magnitude.figure
    img = _img(fig, f"coupling {label}")
    extra = []
    if c.dropped:
        extra.append("dropped points: "
                     + "; ".join(f"ω = {w:.4g} rad/s ({r})" for w, r in c.dropped))
    for r in c.info.spurious_resonances or []:
        extra.append(
            f"A spurious resonance at {r['omega']:.4g} rad/s (ζ = {r['zeta']:.2g}, an irregular "
            f"frequency of the BEM solution) was taken out of the data: one pole pair fitted "
            f"to it was subtracted from K(jω), which moved {r['points_corrected']} retained "
            f"points by up to {r['max_correction']:.1%} of the coupling's scale.")
    caus = (c.info.causality or {}) if missed else {}
    if caus.get("consistent") is False:
        poles = ", ".join(f"{re:.3g} + {im:.3g}j" for re, im in caus["unstable_poles"])
        extra.append(
            f"The data are not consistent with a causal model here: with the poles left free, "
            f"order {caus['order']} fits them to {100 * caus['cost_free_poles']:.2f} % with "
            f"right-half-plane poles at {poles} rad/s, against {100 * caus['cost_stable']:.2f} % "
            "for the stable model; no stable order can close that gap (check the BEM mesh, "
            "irregular frequencies and A∞ near those frequencies)."
        )
    info = _jsonable(dict(c.info)) if c.info else {}
    cap = (
        f"Coupling {c.influenced_dof} – {c.radiating_dof} ({label}), order {c.order}. "
        "Top: |K|, phase, B and A of the data (dots) and of the fit (line), A∞ dashed; "
        "bottom: K(t) and K̂(t), passivity margin, cost versus order."
        + (" Data: the symmetric part (X + Xᵀ)/2 that was fitted (reciprocity)."
           if symmetric and not c.is_diagonal else "")
    )
    details = ""
    if info:
        details = (
            "<details><summary>fit details</summary><pre>"
            + _e(json.dumps(info, indent=1, default=str)) + "</pre></details>"
        )
    return (
        f'<figure id="c-{_e(label)}" data-figure="coupling" data-coupling="{_e(c.influenced_dof)},'
        f'{_e(c.radiating_dof)}">{img}<figcaption>{_e(cap)} {_e(" ".join(extra))}'
        f"</figcaption>{details}</figure>"
    )


def _f2d_figure(hydro: Any, fit: RadiationFit, model: CumminsModel | None) -> str | None:
    from .plot import plot_force_to_motion

    target: Any = model if model is not None else fit
    if model is None and not all(n in hydro for n in ("inertia_matrix", "hydrostatic_stiffness")):
        return None
    try:
        axes = plot_force_to_motion(hydro, target)
    except (np.linalg.LinAlgError, ValueError) as exc:
        # e.g. a DOF without mass, stiffness or hydrodynamics: (19) is singular there
        return (f'<p class="muted">Force-to-displacement responses not drawn: {_e(exc)}</p>')
    if not axes:
        return None
    img = _img(axes[0].figure, "force to displacement")
    cap = (
        "Force-to-displacement |H_ii(jω)|: the data, eq. (19), against the Cummins model with "
        "the fitted K̂, eq. (21)."
    )
    return (
        f'<figure data-figure="force_to_motion">{img}<figcaption>{_e(cap)}</figcaption></figure>'
    )


def expected_figures(hydro: Any, fit: RadiationFit, model: CumminsModel | None = None) -> int:
    """Number of figures :func:`report_html` embeds: one per coupling, plus force-to-motion."""
    f2d = model is not None or all(n in hydro for n in ("inertia_matrix", "hydrostatic_stiffness"))
    return len(fit.couplings) + int(f2d)


def report_metadata(
    hydro: Any, fit: RadiationFit, *, options: Mapping[str, Any] | None = None,
    mimo: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The machine-readable summary embedded in the report (and printed by ``--json``);
    ``mimo``: a :func:`mimo_passivity` result already computed."""
    from . import __version__

    return _jsonable(
        {
            "cummins_version": __version__,
            "fit_version": fit.version,
            "source": dict(fit.source),
            "ainf_mode": fit.ainf_mode,
            "symmetric": fit.symmetric,
            "fit_options": dict(fit.options),
            "run_options": dict(options or {}),
            "all_stable": fit.all_stable,
            **passivity_summary(fit, mimo),
            "total_order": fit.total_order,
            "couplings": coupling_rows(fit),
        }
    )


def passivity_summary(fit: RadiationFit, mimo: Mapping[str, Any] | None = None
                      ) -> dict[str, Any]:
    """The passivity entries of every summary: ``all_passive`` is true only when every diagonal
    coupling is passive *and* the exact test found the assembled MIMO model passive (None when
    that test did not run); ``diagonal_passive`` is the per-coupling verdict (Table 2) alone;
    ``mimo_passivity`` is :func:`mimo_passivity`."""
    mimo = dict(mimo) if mimo is not None else mimo_passivity(fit)
    whole = mimo.get("passive")
    return {
        "all_passive": None if whole is None else bool(fit.all_passive and whole),
        "diagonal_passive": bool(fit.all_passive),
        "mimo_passivity": mimo,
    }


def report_html(
    hydro: Any,
    fit: RadiationFit,
    *,
    model: CumminsModel | None = None,
    options: Mapping[str, Any] | None = None,
    title: str | None = None,
    progress: Any = None,
    workers: Any = "auto",
) -> str:
    """The HTML text of the report (see :func:`write_report`)."""
    from . import __version__
    from .config import KNOWN_TABLES, dumps_toml, fit_config

    mimo = mimo_passivity(fit, model)
    meta = report_metadata(hydro, fit, options=options, mimo=mimo)
    src = dict(fit.source)
    name = Path(str(src.get("file") or hydro.attrs.get("source_file") or "dataset")).name
    title = title or f"cummins report – {name}"
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    summary = _fit_summary(fit, model, mimo)
    f2d, figures = _figures(hydro, fit, model, workers, progress)
    cfg = fit_config(fit, extra={k: v for k, v in (options or {}).items()
                                 if isinstance(v, Mapping) and k in KNOWN_TABLES})
    toml_text = dumps_toml(cfg, header="run configuration that repeats this fit "
                                       "(cummins fit FILE --config run.toml)")
    loose = {k: v for k, v in (options or {}).items() if not isinstance(v, Mapping)}
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f'<meta name="generator" content="cummins {_e(__version__)}">',
        f"<title>{_e(title)}</title><style>{_CSS}</style></head><body>",
        f"<header><h1>{_e(title)}</h1><p class=\"muted\">cummins {_e(__version__)} · "
        f"{_e(now)} · input SHA-256 <code>{_e(src.get('sha256', 'not recorded'))}</code>"
        "</p></header>",
        "<h2 id=\"data\">Data</h2>",
        _data_summary(hydro, fit),
        "<h3>Data-quality findings</h3>",
        _findings(hydro),
        "<h2 id=\"fits\">Fitted couplings</h2>",
        summary,
        _couplings_table(fit),
        '<p class="muted">R²A, R²B = 1 − Σ(x − x̂)²/Σ(x − x̄)² and relerrK = ‖K − K̂‖₂/‖K‖₂ '
        "over the fitted frequencies; passive = Re K̂ii(jω) ≥ 0 for all ω (decided exactly).</p>",
    ]
    if f2d is not None:
        parts += ["<h2 id=\"model\">Whole-body model</h2>", f'<div class="wide">{f2d}</div>']
    else:
        parts += [
            "<h2 id=\"model\">Whole-body model</h2>",
            '<p class="muted">Force-to-displacement responses need the inertia matrix and the '
            "hydrostatic stiffness; the data do not hold both.</p>",
        ]
    parts += [
        "<h2 id=\"figures\">Figures per coupling</h2>",
        '<div class="stack">' + "".join(figures) + "</div>",
        "<h2 id=\"options\">Options used</h2>",
        "<p>Save this as <code>run.toml</code> to repeat the run exactly:</p>",
        f"<pre>{_e(toml_text)}</pre>",
    ]
    if loose:
        parts.append("<h3>Command-line options</h3>" + _kv([(k, _e(v)) for k, v in loose.items()]))
    parts += [
        '<script type="application/json" id="cummins-metadata">'
        + json.dumps(meta, default=str).replace("</", "<\\/") + "</script>",
        f"<footer>Written by cummins {_e(__version__)}. Method: T. Perez and T. I. Fossen (2009), "
        "Identification of dynamic models of marine structures from frequency-domain data "
        "enforcing model structure and parameter constraints.</footer>",
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"


def _fit_summary(fit: RadiationFit, model: CumminsModel | None, mimo: Mapping[str, Any]) -> str:
    """The key-value table that opens the report's fitted couplings."""
    passive_mimo, passive_text = mimo["passive"], mimo["text"]
    mimo_class = {True: "ok", False: "bad", None: "na"}[passive_mimo]
    n_states = model.radiation.n_states if model is not None else fit.total_order
    diag = [c for c in fit.couplings.values() if c.is_diagonal]
    return _kv([
        ("couplings fitted", f"{len(fit.couplings)}" + (
            " (upper triangle; K̂ji = K̂ij by reciprocity)" if fit.symmetric else "")),
        ("all stable", '<span class="ok">yes</span>' if fit.all_stable
         else '<span class="bad">no</span>'),
        ("diagonal passive", f'{sum(bool(c.passive) for c in diag)} of {len(diag)}'),
        ("MIMO passivity", f'<span class="{mimo_class}">{_e(passive_text)}</span>'),
        ("A∞", _ainf_summary(fit)),
        ("states of the radiation model", f"{n_states}"),
    ])


def _figures(hydro: Any, fit: RadiationFit, model: CumminsModel | None, workers: Any,
             progress: Any) -> tuple[str | None, list[str]]:
    """The report's figures as inline SVG: the force-to-displacement page (None without the
    data it needs) and one per coupling, drawn on the cores there are."""
    index = {d: k for k, d in enumerate(fit.dofs)}
    fitted_data = fitted_hydro(hydro, fit)
    keys = sorted(fit.couplings, key=lambda k: (index[k[0]], index[k[1]]))

    def draw(item: Any) -> str | None:
        import matplotlib

        # titles at a fixed height: matplotlib otherwise measures every tick label of every
        # panel to place each title (a fifth of the drawing time)
        with matplotlib.rc_context({"axes.titley": 1.0}):
            if item is None:
                return _f2d_figure(hydro, fit, model)
            label = f"{index[item[0]] + 1}{index[item[1]] + 1}"
            return _coupling_figure(fitted_data, fit.couplings[item], label,
                                    symmetric=fit.symmetric,
                                    missed=_missed_tolerance(fit, fit.couplings[item]))

    # the force-to-displacement page (six panels) first: the slowest item, started first, does
    # not leave one core drawing it alone at the end
    items: list[Any] = [None, *keys]
    tell = None
    if progress is not None:
        def tell(done: int, total: int, k: int) -> None:
            what = ("force-to-displacement" if items[k] is None
                    else "coupling " + "–".join(items[k]))
            progress(f"drawn {done}/{total}: {what}")
    # every figure is independent of the others: drawn on the cores there are (matplotlib's
    # artists, not the numbers, take the time)
    from ._parallel import run_items

    drawn = run_items(draw, items, workers, min_items=2, progress=tell)
    return drawn[0], [d for d in drawn[1:] if d is not None]


def write_report(
    hydro: Any,
    fit: RadiationFit,
    path: str | Path,
    *,
    model: CumminsModel | None = None,
    options: Mapping[str, Any] | None = None,
    overwrite: bool = False,
    progress: Any = None,
    workers: Any = "auto",
) -> Path:
    """Write the self-contained HTML report of ``fit`` on ``hydro`` to ``path``.

    Parameters
    ----------
    hydro
        The hydrodynamic dataset the fit was made on.
    fit
        The fits of its couplings.
    model
        The Cummins model, for the force-to-displacement figure with its own M, G and extra
        damping/stiffness (default: M and G of the data, if present).
    options
        Extra run options to record (command-line choices; mappings become TOML tables).
    overwrite
        Replace an existing file (otherwise :class:`FileExistsError`).
    progress
        Called with a line of text as each figure is drawn (e.g. ``print``).
    workers
        Processes to draw the figures on: ``"auto"`` (one per core) or a number (1: here).

    Returns
    -------
    pathlib.Path
        ``path``. The file appears only when complete (atomic write).
    """
    from .errors import ModelError
    from .io._files import atomic_output

    have = [str(d) for d in hydro["influenced_dof"].values]
    missing = [d for d in fit.dofs if d not in have]
    if missing:
        raise ModelError(
            f"the fit's DOFs {missing} are not in the data ({have}); pass the dataset the "
            "model was fitted on"
        )
    with atomic_output(path, overwrite=overwrite) as tmp:
        # rendered inside the block: an existing file or a missing folder is reported before
        # the (slower) figures are drawn, and a failure leaves no partial page behind
        tmp.write_text(report_html(hydro, fit, model=model, options=options, progress=progress,
                                   workers=workers), encoding="utf-8")
    return Path(path)
