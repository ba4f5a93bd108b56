"""The HTML report: self-contained, complete, exact numbers, atomic, renders in Chromium."""

from __future__ import annotations

import base64
import html
import shutil
import subprocess

import matplotlib

matplotlib.use("Agg")

import pytest
from cli import synth_fits as S
from cli.htmltable import parse_report, png_size

from cummins.errors import ModelError
from cummins.report import coupling_rows, expected_figures, write_report


def parse(path):
    return parse_report(path.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    hydro, fit = S.hydro(), S.radiation_fit()
    path = tmp_path_factory.mktemp("report") / "report.html"
    write_report(hydro, fit, path, options={"command": "test", "seed": 3})
    return hydro, fit, path


def test_table_holds_the_fit_numbers_exactly(report):
    hydro, fit, path = report
    page = parse(path)
    rows = coupling_rows(fit)
    assert len(page.rows) == len(rows) == len(fit.couplings)
    for got, want in zip(page.rows, rows, strict=True):
        c = fit.couplings[tuple(want["coupling"].split(","))]
        assert got["coupling"] == want["coupling"]
        assert int(got["order"]) == c.order
        for k in ("R2A", "R2B", "relerrK"):
            assert float(got[k]) == c.metrics[k]  # full precision, not the rounded text
        assert float(got["added_mass_inf"]) == c.added_mass_inf
        assert got["stable"] == "true"
        assert got["passive"] == ("true" if c.is_diagonal else "null")
        assert int(got["dropped"]) == len(c.dropped)


def test_self_contained_every_figure_decodes(report):
    hydro, fit, path = report
    page = parse(path)
    assert page.external == []  # no network: nothing but data: URIs and in-page anchors
    assert all(not s.get("src") for s in page.scripts)
    assert len(page.imgs) == expected_figures(hydro, fit) == len(fit.couplings) + 1
    for src in page.imgs:
        assert src.startswith("data:image/svg+xml;base64,")
        w, h = _svg_size(base64.b64decode(src.split(",", 1)[1]))
        assert w >= 300 and h >= 200


def test_provenance_recorded(report):
    hydro, fit, path = report
    text = path.read_text(encoding="utf-8")
    meta = parse(path).metadata
    assert meta["cummins_version"] == fit.version
    assert meta["source"]["sha256"] == fit.source["sha256"]
    assert meta["fit_options"] == {"order": "auto", "band": None, "max_order": 12}
    assert meta["run_options"] == {"command": "test", "seed": 3}
    assert fit.source["sha256"] in text
    # the options block is a TOML run config that reads back with the chosen orders
    import tomllib

    start = text.index("<pre>", text.index('id="options"')) + 5
    toml_text = html.unescape(text[start:text.index("</pre>", start)])
    cfg = tomllib.loads(toml_text)
    assert cfg["fit"]["order"] == {"Heave,Heave": 4, "Pitch,Pitch": 4, "Heave,Pitch": 2}
    assert cfg["input"]["sha256"] == fit.source["sha256"]


def small_fit():
    """One coupling only: the same page structure, a third of the drawing time."""
    import dataclasses

    fit = S.radiation_fit()
    return dataclasses.replace(fit, couplings={("Pitch", "Pitch"): fit[("Pitch", "Pitch")]})


def test_findings_are_listed(tmp_path):
    hydro, fit = S.hydro(), small_fit()
    B = hydro["radiation_damping"].values.copy()
    B[-3:, 1, 1] = -0.05 * B[:, 1, 1].max()  # negative damping: a quality warning
    bad = hydro.copy()
    bad["radiation_damping"] = (bad["radiation_damping"].dims, B)
    path = tmp_path / "r.html"
    write_report(bad, fit, path)
    text = path.read_text(encoding="utf-8")
    assert "negative_damping" in text and "radiation_damping[Pitch, Pitch] is negative" in text


def test_no_force_to_motion_without_mass(tmp_path):
    hydro, fit = S.hydro().drop_vars("inertia_matrix"), small_fit()
    path = tmp_path / "r.html"
    write_report(hydro, fit, path)
    assert len(parse(path).imgs) == len(fit.couplings) == expected_figures(hydro, fit)
    assert "need the inertia matrix" in path.read_text(encoding="utf-8")


def test_existing_file_kept_and_wrong_data_refused(tmp_path):
    hydro, fit = S.hydro(), S.radiation_fit()
    path = tmp_path / "r.html"
    path.write_text("keep me")
    with pytest.raises(FileExistsError, match="exists"):
        write_report(hydro, fit, path)
    assert path.read_text() == "keep me"
    with pytest.raises(ModelError, match=r"DOFs \['Pitch'\] are not in the data"):
        write_report(hydro.sel(influenced_dof=["Heave"], radiating_dof=["Heave"]), fit,
                     tmp_path / "other.html")


def test_failure_while_drawing_leaves_no_file(tmp_path, monkeypatch):
    import cummins.plot

    def boom(*args, **kwargs):
        raise RuntimeError("drawing failed")

    monkeypatch.setattr(cummins.plot, "plot_coupling", boom)
    with pytest.raises(RuntimeError, match="drawing failed"):
        write_report(S.hydro(), small_fit(), tmp_path / "r.html")
    assert list(tmp_path.iterdir()) == []  # no partial page, no temporary file


# ----------------------------------------------------------------------------- Chromium


CHROMIUM = shutil.which("chromium")


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed "
                    "(apt-get install -y chromium); the report rendering test needs it")
def test_report_renders_in_headless_chromium(report, tmp_path):
    import matplotlib.image

    hydro, fit, path = report
    shot = tmp_path / "shot.png"
    base = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
            "--no-first-run", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}"]
    res = subprocess.run(base + [f"--screenshot={shot}", "--window-size=1280,2000",
                                 path.resolve().as_uri()],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    data = shot.read_bytes()
    assert png_size(data) == (1280, 2000)
    px = matplotlib.image.imread(shot)[:, :, :3]  # floats in [0, 1]
    # not blank: a white page has zero variance; text, tables and figures give plenty
    assert px.std() > 0.05
    nonwhite = (px < 0.9).any(axis=2).mean()
    assert 0.02 < nonwhite < 0.9
    # the dumped DOM after Chromium's parse has every figure as a data: image
    dom = subprocess.run(base + ["--dump-dom", path.resolve().as_uri()],
                         capture_output=True, text=True, timeout=120)
    assert dom.returncode == 0, dom.stderr[-2000:]
    page = parse_report(dom.stdout)
    assert len(page.imgs) == expected_figures(hydro, fit)
    assert all(s.startswith("data:image/svg+xml;base64,") for s in page.imgs)
    assert len(page.rows) == len(fit.couplings)


# ----------------------------------------------------------------------------- honest summaries


def _two_group_fit():
    """Surge–Pitch and Sway–Roll, each K = [[a, b], [b, a]] f(s) with f = s/(s² + 0.8 s + 0.5)
    (Re f > 0 for every ω > 0) and b = 2a: K + Kᴴ has the eigenvalue 2 (a − b) Re f < 0 at
    every ω > 0, so each group violates passivity on (0, ∞) while every diagonal is passive."""
    import numpy as np

    from cummins.models import CouplingFit, RadiationFit
    from cummins.realize import realize

    def c(i, j, b):
        num, den = np.array([b, 0.0]), np.array([1.0, 0.8, 0.5])
        A, B, C, D = realize(num, den)
        return CouplingFit(i, j, 2, num, den, A, B, C, D, True, True if i == j else None, {},
                           (0.1, 2.0), np.linspace(0.1, 2.0, 5))

    dofs = ("Surge", "Sway", "Roll", "Pitch")
    cs = {}
    for i, j in (("Surge", "Pitch"), ("Sway", "Roll")):
        cs[(i, i)], cs[(j, j)], cs[(i, j)] = c(i, i, 1.0), c(j, j, 1.0), c(i, j, 2.0)
    return RadiationFit(couplings=cs, dofs=dofs, added_mass_inf=np.eye(4), symmetric=True)


def test_summaries_state_mimo_passivity_labelled_by_group():
    from cummins.report import mimo_passivity, passivity_summary
    from cummins.validate.check import _merge

    fit = _two_group_fit()
    assert fit.all_passive  # every diagonal coupling is passive ...
    m = mimo_passivity(fit)
    assert m["checked"] and m["passive"] is False  # ... the whole model is not
    assert sorted(tuple(g["dofs"]) for g in m["groups"]) == [("Surge", "Pitch"),
                                                             ("Sway", "Roll")]
    for g in m["groups"]:
        assert len(g["bands"]) == 1 and g["bands"][0][0] == 0.0 and g["bands"][0][1] == float("inf")
    assert "Surge–Pitch: 0–∞" in m["text"] and "Sway–Roll: 0–∞" in m["text"]
    assert m["margin"] < 0
    s = passivity_summary(fit, m)
    assert s["all_passive"] is False and s["diagonal_passive"] is True
    assert _merge([(0.5, 0.6), (0.0, 0.2), (0.55, 0.7), (0.2, 0.3)]) == [(0.0, 0.3), (0.5, 0.7)]


def test_report_header_and_metadata_say_not_passive(tmp_path):
    fit = _two_group_fit()
    import numpy as np

    w = np.linspace(0.1, 2.0, 30)
    n = len(fit.dofs)
    Kw = np.zeros((w.size, n, n), complex)
    for (i, j), c in fit.couplings.items():
        a, b = fit.dofs.index(i), fit.dofs.index(j)
        Kw[:, a, b] = Kw[:, b, a] = c.frequency_response(w)
    import cummins
    from cummins.errors import HydroDataWarning

    with pytest.warns(HydroDataWarning, match="not positive semidefinite"):  # true: see above
        hydro = cummins.build_hydro(w, 1.0 * np.eye(n) + Kw.imag / w[:, None, None], Kw.real,
                                    list(fit.dofs), added_mass_inf=np.eye(n))
    path = write_report(hydro, fit, tmp_path / "r.html")
    page = parse(path)
    assert page.metadata["all_passive"] is False
    assert page.metadata["diagonal_passive"] is True
    assert page.metadata["mimo_passivity"]["passive"] is False
    text = path.read_text(encoding="utf-8")
    assert "NOT passive" in text and "Surge–Pitch: 0–∞" in text


def test_data_not_causal_only_where_relerr_missed_the_tolerance():
    import dataclasses

    fit = S.radiation_fit()
    key = ("Heave", "Heave")
    c = fit.couplings[key]
    caus = {"consistent": False, "cost_free_poles": 0.01, "cost_stable": 0.05, "order": 4,
            "unstable_poles": [[0.1, 1.0]]}
    tol = 0.01
    for err, shown in ((0.005, None), (0.02, False)):
        cc = dataclasses.replace(c, metrics={**c.metrics, "relerrK": err},
                                 info={**c.info, "causality": caus})
        f = dataclasses.replace(fit, couplings={**fit.couplings, key: cc},
                                options={**fit.options, "tolerance": tol})
        row = next(r for r in coupling_rows(f) if r["coupling"] == "Heave,Heave")
        assert row["data_causal"] is shown, err


def _svg_size(data: bytes) -> tuple[float, float]:
    """Width and height [pt] of an SVG image; it must be one, with nothing outside it."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(data)
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    refs = [v for el in root.iter() for k, v in el.attrib.items() if k.endswith("href")]
    assert all(r.startswith("#") for r in refs), refs  # no file or URL it would fetch
    return float(root.get("width").removesuffix("pt")), float(root.get("height").removesuffix("pt"))


def test_figures_are_vector_at_their_layout_size_and_progress_is_told(tmp_path):
    import re
    import xml.etree.ElementTree as ET

    hydro, fit = S.hydro(), S.radiation_fit()
    lines = []
    path = write_report(hydro, fit, tmp_path / "r.html", progress=lines.append, workers=1)
    text = path.read_text(encoding="utf-8")
    tags = re.findall(r'<img alt="[^"]*" width="(\d+)" height="(\d+)" '
                      r'src="data:image/svg\+xml;base64,([^"]+)">', text)
    assert len(tags) == expected_figures(hydro, fit)
    for w, h, data in tags:
        svg = base64.b64decode(data)
        pw, ph = _svg_size(svg)
        # shown at the figure's own aspect (72 pt per inch in the SVG, LAYOUT_DPI px in the
        # page; rounding of the px to whole numbers only)
        assert abs(pw / ph - int(w) / int(h)) < 2e-3 * pw / ph
        # vector only: no embedded raster that would blur on a high-DPI screen
        root = ET.fromstring(svg)
        assert not [el for el in root.iter() if el.tag.endswith("}image")]
        assert [el for el in root.iter() if el.tag.endswith("}path")]
    n = expected_figures(hydro, fit)
    # the six-panel force-to-displacement page is drawn first (the slowest item)
    assert lines[0] == f"drawn 1/{n}: force-to-displacement"
    assert [ln.split(":")[0] for ln in lines] == [f"drawn {k}/{n}" for k in range(1, n + 1)]
