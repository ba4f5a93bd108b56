"""fit, check, export, simulate, report on real data through cummins.cli.main, with error paths.

The reference numbers are those of the library itself (fit_radiation on the same file with the
same options): the CLI must report and store them exactly, not re-derive them.
"""

from __future__ import annotations

import json
import os
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
from clirun import run
from htmltable import parse_report

import cummins
from cummins.models import CouplingFit, RadiationFit
from cummins.realize import realize


@pytest.fixture(scope="module")
def library_fit(semisub):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # data-quality warnings: listed by inspect/report
        hydro = cummins.read_hydro(semisub)
    return hydro, cummins.fit_radiation(hydro)


# ----------------------------------------------------------------------------- fit


def test_fit_json_and_model_file_hold_the_library_numbers(fitted, library_fit):
    _, ref = library_fit
    summary = fitted["json"]
    assert summary["cummins_version"] == cummins.__version__
    assert summary["source"]["sha256"] == cummins.io._files.file_sha256(summary["source"]["file"])
    assert summary["options"] == ref.options
    rows = {r["coupling"]: r for r in summary["couplings"]}
    assert len(rows) == len(ref.couplings) == 8  # semisub: 11 15 22 24 33 44 55 66
    model = cummins.read_model(fitted["model"])
    for key, c in ref.couplings.items():
        r = rows[",".join(key)]
        assert r["order"] == c.order
        for m in ("R2A", "R2B", "relerrK"):
            assert r[m] == c.metrics[m]
        np.testing.assert_array_equal(model[key].num, c.num)
        np.testing.assert_array_equal(model[key].den, c.den)
    assert "fitting semisub.1" in fitted["stderr"] and "wrote" in fitted["stderr"]


def test_saved_config_repeats_the_run_exactly(fitted, tmp_path):
    cfg = tomllib.loads(fitted["config"].read_text())
    assert cfg["input"]["sha256"] == fitted["json"]["source"]["sha256"]
    assert cfg["fit"]["ainf"] == "data"  # "auto" resolved to what was used
    assert cfg["fit"]["order"]["Heave,Heave"] == next(
        r["order"] for r in fitted["json"]["couplings"] if r["coupling"] == "Heave,Heave")
    # FILE comes from the config's [input] table
    code, _, err = run(["fit", "--config", fitted["config"], "-o", tmp_path / "again.nc", "-q"])
    assert code == 0, err
    a, b = cummins.read_model(fitted["model"]), cummins.read_model(tmp_path / "again.nc")
    assert a.couplings.keys() == b.couplings.keys()
    for key in a.couplings:
        np.testing.assert_array_equal(a[key].num, b[key].num)
        np.testing.assert_array_equal(a[key].den, b[key].den)


def test_fit_options_on_the_command_line(semisub, tmp_path):
    code, out, err = run(["fit", semisub, "-o", tmp_path / "m.nc", "--couplings", "33", "55",
                          "--order", "33=4", "--json", "-q"])
    assert code == 0, err
    rows = {r["coupling"]: r for r in json.loads(out)["couplings"]}
    assert set(rows) == {"Heave,Heave", "Pitch,Pitch"}
    assert rows["Heave,Heave"]["order"] == 4
    opts = json.loads(out)["options"]
    assert opts["couplings"] == [["Heave", "Heave"], ["Pitch", "Pitch"]]
    assert err == ""  # --quiet


def test_fit_on_two_workers_writes_the_serial_model(semisub, tmp_path):
    args = ["fit", semisub, "--couplings", "33", "55", "15", "-q"]
    assert run([*args, "-o", tmp_path / "a.nc", "--workers", "1"])[0] == 0
    code, _, err = run([*args, "-o", tmp_path / "b.nc", "--workers", "2"])
    assert code == 0, err
    a, b = cummins.read_model(tmp_path / "a.nc"), cummins.read_model(tmp_path / "b.nc")
    for key in a.couplings:
        np.testing.assert_array_equal(a[key].num, b[key].num)
        np.testing.assert_array_equal(a[key].den, b[key].den)


def test_fit_existing_output_needs_force(fitted, semisub, tmp_path):
    out = tmp_path / "m.nc"
    out.write_bytes(b"old")
    code, _, err = run(["fit", semisub, "-o", out, "--couplings", "33", "--order", "4"])
    assert code == 6 and "exists; pass --force" in err and out.read_bytes() == b"old"
    code, _, err = run(["fit", semisub, "-o", out, "--couplings", "33", "--order", "4",
                        "--force", "-q"])
    assert code == 0, err
    assert cummins.read_model(out)[("Heave", "Heave")].order == 4


@pytest.mark.parametrize("where", ["missing_folder", "parent_is_file", "is_folder"])
def test_fit_unwritable_output(where, semisub, tmp_path):
    (tmp_path / "afile").write_text("x")
    out = {"missing_folder": tmp_path / "no" / "m.nc",
           "parent_is_file": tmp_path / "afile" / "m.nc", "is_folder": tmp_path}[where]
    code, _, err = run(["fit", semisub, "-o", out])
    assert code == 6, err
    assert "cummins: reading" not in err  # refused before any work
    assert "Traceback" not in err


@pytest.mark.parametrize("argv, message", [
    (["--order", "33:4"], "give 'auto', one order for all, or COUPLING=N"),
    (["--order", "77=4"], "DOF indices must be 1..6"),
    (["--couplings", "Heave,Hive"], "unknown DOF 'Hive'"),
    (["--band", "1.0", "0.5"], "need 0 <= LOW < HIGH"),
    (["--set", "colour=blue"], "unknown fit option(s) ['colour']"),
    (["--set", "tolerance"], "write KEY=VALUE"),
    (["--workers", "0"], "--workers '0': give 'auto' or a number of processes >= 1"),
    (["--workers", "lots"], "--workers 'lots': give 'auto' or a number"),
])
def test_fit_bad_option_values_are_usage_errors(argv, message, semisub, tmp_path):
    code, _, err = run(["fit", semisub, "-o", tmp_path / "m.nc", *argv])
    assert code == 2 and message in err and "Traceback" not in err


def test_fit_bad_config(semisub, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[fit]\norder = auto\n')
    code, _, err = run(["fit", semisub, "-o", tmp_path / "m.nc", "--config", bad])
    assert code == 3 and "is not valid TOML" in err and "line 2" in err
    bad.write_text('[fitt]\norder = "auto"\n')
    code, _, err = run(["fit", semisub, "-o", tmp_path / "m.nc", "--config", bad])
    assert code == 3 and "unknown table(s) ['fitt']" in err
    code, _, err = run(["fit", semisub, "-o", tmp_path / "m.nc", "--config", tmp_path / "no.toml"])
    assert code == 3 and "no such config file" in err


@pytest.mark.parametrize("setting, message", [
    ("tolerance=-1", "tolerance must be a number >= 0"),
    ('passivity="always"', "passivity must be one of ('diagonal', 'check', 'mimo')"),
    ("refine=1", "refine must be True or False, got 1"),
])
def test_fit_bad_option_value_is_refused_before_the_fit(setting, message, semisub, tmp_path):
    # the command line builds a FitOptions: its check names the option, before any fitting
    code, _, err = run(["fit", semisub, "-o", tmp_path / "m.nc", "--set", setting])
    assert code == 4 and message in err and "Traceback" not in err
    assert "fitting" not in err and not (tmp_path / "m.nc").exists()


def test_fit_error_exit_code(semisub, tmp_path):
    # an order above what 29 data points support: the fit refuses (FitError, exit 4)
    code, _, err = run(["fit", semisub, "-o", tmp_path / "m.nc", "--couplings", "33",
                        "--order", "40"])
    assert code == 4 and "cummins: error:" in err and "Traceback" not in err


# ----------------------------------------------------------------------------- check


def test_check_passes_and_reports(fitted):
    code, out, _ = run(["check", fitted["model"], "--json"])
    res = json.loads(out)
    assert code == 0 and res["ok"] is True and res["failures"] == []
    assert all(c["stable"] for c in res["couplings"])
    assert all(c["passive"] for c in res["couplings"] if c["coupling"].split(",")[0]
               == c["coupling"].split(",")[1])
    assert res["mimo"]["checked"] is True and isinstance(res["mimo"]["passive"], bool)


def test_check_thresholds_fail_with_exit_1(fitted):
    code, out, _ = run(["check", fitted["model"], "--max-relerr", "1e-9"])
    assert code == 1 and "FAILED:" in out and "relerrK > 1e-09" in out
    code, out, _ = run(["check", fitted["model"], "--min-r2", "0.99"])
    assert code == 0  # every coupling of the semisub has R² >= 0.99 (issue 3)


def test_check_mimo_requirement(fitted):
    code, out, _ = run(["check", fitted["model"], "--require-mimo", "--json"])
    res = json.loads(out)
    assert code == (0 if res["mimo"]["passive"] else 1)
    assert res["requirements"]["mimo_passive"] is True


def _bad_model(path, b, a1, k0=0.0):
    """A one-coupling model file with K̂ = (b s + k0) / (s² + a1 s + 0.5): a1 < 0 unstable,
    b < 0 not passive (Re K̂(jω) = b a1 ω² / |Q|² for k0 = 0), k0 != 0 no zero at s = 0."""
    num, den = np.array([b, k0]), np.array([1.0, a1, 0.5])
    A, B, C, D = realize(num, den)
    w = np.linspace(0.1, 2.0, 20)
    c = CouplingFit("Heave", "Heave", 2, num, den, A, B, C, D, stable=a1 > 0, passive=b * a1 > 0,
                    metrics={"R2A": 0.999, "R2B": 0.999, "relerrK": 0.001}, band=(0.1, 2.0),
                    omega=w, added_mass_inf=1e6)
    fit = RadiationFit({("Heave", "Heave"): c}, ("Heave",), np.array([[1e6]]),
                       source={"file": "synthetic"}, version=cummins.__version__)
    cummins.write_model(fit, path)
    return path


def test_check_unstable_and_not_passive_models_fail(tmp_path):
    code, out, _ = run(["check", _bad_model(tmp_path / "u.nc", 1.0, -0.2)])
    assert code == 1 and "Heave–Heave: unstable" in out
    code, out, _ = run(["check", _bad_model(tmp_path / "np.nc", -1.0, 0.8), "--json"])
    res = json.loads(out)
    assert code == 1 and res["failures"] == ["Heave–Heave: not passive"]
    assert res["couplings"][0]["passivity_test"] == "exact test"
    code, out, _ = run(["check", tmp_path / "np.nc", "--no-passive", "--no-mimo"])
    assert code == 0
    code, out, _ = run(["check", _bad_model(tmp_path / "k0.nc", 1.0, 0.8, k0=0.3), "--json"])
    assert code == 1 and json.loads(out)["failures"][0].startswith("Heave–Heave: K̂(0) != 0")


def test_check_fails_what_fit_failed(data_dir, tmp_path):
    # a fit held to an order cap it cannot meet the tolerance at exits 1; check of that model
    # must not then say "all requirements met"
    data = data_dir / "capytaine" / "cylinder_finite_depth.nc"
    code, _, err = run(["fit", data, "-o", tmp_path / "m.nc", "--max-order", "2"])
    assert code == 1, err
    model = cummins.read_model(tmp_path / "m.nc")
    short = [k for k, c in model.couplings.items() if c.info.get("requirements_met") is False]
    assert short
    code, out, _ = run(["check", tmp_path / "m.nc", "--json"])
    failures = json.loads(out)["failures"]
    assert code == 1
    for i, j in short:
        reasons = model.couplings[(i, j)].info["requirements_not_met"]
        assert any(f.startswith(f"{i}–{j}:") and f"as fitted: {reasons[0]}" in f
                   for f in failures), failures


def test_check_input_errors(tmp_path, semisub):
    code, _, err = run(["check", tmp_path / "none.nc"])
    assert code == 3 and "no such file" in err
    code, _, err = run(["check", semisub])  # data, not a model
    assert code in (3, 5) and "cummins: error:" in err and "Traceback" not in err


# ----------------------------------------------------------------------------- export


def test_export_hydrodyn_with_its_wamit_files(fitted, tmp_path):
    # the semisub's own WAMIT files have both limits: no hint; --wamit writes .1/.3/.hst
    # beside the .ss, which cummins' WAMIT reader reads back as the data
    code, _, err = run(["export", fitted["model"], "--to", "hydrodyn", "-o", tmp_path / "a.ss"])
    assert code == 0, err
    assert "--wamit" not in err
    code, _, err = run(["export", fitted["model"], "--to", "hydrodyn", "-o", tmp_path / "p.ss",
                        "--wamit"])
    assert code == 0, err
    assert "WAMITULEN = 1" in err and "PotFile = p" in err
    assert {f.name for f in tmp_path.iterdir()} >= {"p.ss", "p.1", "p.3", "p.hst"}
    model = cummins.read_model(fitted["model"])
    data = cummins.read_hydro(model.source["file"])
    back = cummins.read_wamit(tmp_path / "p.1", rho=data.attrs["rho"], g=data.attrs["g"],
                              ulen=1)
    # 13 significant digits written (tests/io/test_wamit_write.py)
    np.testing.assert_allclose(back.added_mass.values, data.added_mass.values, rtol=1e-11,
                               atol=1e-12 * abs(data.added_mass.values).max())
    code, _, err = run(["export", fitted["model"], "--to", "hydrodyn", "-o", "-", "--wamit"])
    assert code == 2 and "--wamit writes files beside the .ss" in err


def test_export_hydrodyn_hints_when_the_data_lack_the_limits(data_dir, tmp_path):
    # Capytaine data in finite depth: no A(0) (HydroDyn refuses a .1 without it), the export
    # says so; --wamit fills it from the model
    data = data_dir / "capytaine" / "cylinder_finite_depth.nc"
    code, _, err = run(["fit", data, "-o", tmp_path / "m.nc", "-q"])
    assert code in (0, 1), err
    code, _, err = run(["export", tmp_path / "m.nc", "--to", "hydrodyn", "-o", tmp_path / "c.ss"])
    assert code == 0, err
    assert "the data lack A(0), which HydroDyn requires" in err and "add --wamit" in err
    code, _, err = run(["export", tmp_path / "m.nc", "--to", "hydrodyn", "-o", tmp_path / "c.ss",
                        "--wamit", "--force"])
    assert code == 0, err
    assert "A(0) from the model" in err
    back = cummins.read_wamit(tmp_path / "c.1", rho=1025.0, g=9.81, ulen=1)  # the data's ρ, g
    assert "added_mass_zero" in back and "added_mass_inf" in back


def test_export_every_target(fitted, tmp_path):
    code, _, err = run(["export", fitted["model"], "--to", "hydrodyn", "-o", tmp_path / "s.ss"])
    assert code == 0, err
    ss = cummins.read_hydrodyn_ss(tmp_path / "s.ss")
    model = cummins.read_model(fitted["model"])
    w = np.array([0.1, 0.5, 1.0])
    Kf = cummins.radiation_model(model).frequency_response(w)
    np.testing.assert_allclose(ss.frequency_response(w), Kf, rtol=1e-6, atol=1e-6 * abs(Kf).max())
    code, _, err = run(["export", fitted["model"], "--to", "json", "-o", tmp_path / "m.json"])
    assert code == 0, err
    data = json.loads((tmp_path / "m.json").read_text())
    got = {(c["influenced_dof"], c["radiating_dof"]): c for c in data["couplings"]}
    for key, c in model.couplings.items():
        assert got[key]["num"] == c.num.tolist() and got[key]["den"] == c.den.tolist()
    assert data["source"]["sha256"] == model.source["sha256"]
    code, _, err = run(["export", fitted["model"], "--to", "bemio", "-o", tmp_path / "s.h5"])
    assert code == 0, err
    import h5py

    with h5py.File(tmp_path / "s.h5") as h:
        assert "body1/hydro_coeffs/radiation_damping/state_space/A/all" in h


def _semisub_without_frc(fitted, tmp_path):
    """A copy of the bundled semisub WAMIT files without semisub.frc (so: no inertia matrix)."""
    import shutil

    src = Path(cummins.read_model(fitted["model"]).source["file"])
    d = tmp_path / "nofrc"
    d.mkdir(exist_ok=True)
    for q in src.parent.glob("semisub.*"):
        if q.suffix != ".frc":
            shutil.copy(q, d / q.name)
    return d / "semisub.1"


def _model_without_mass(fitted, tmp_path):
    """The fitted semisub model with the recorded mass matrix taken out of its source."""
    import dataclasses

    fit = cummins.read_model(fitted["model"])
    src = {k: v for k, v in fit.source.items() if k not in ("inertia_matrix", "inertia_dofs")}
    out = tmp_path / "nomass.nc"
    cummins.write_model(dataclasses.replace(fit, source=src), out, overwrite=True)
    return out


def test_export_refuses_and_explains(fitted, tmp_path):
    out = tmp_path / "s.ss"
    out.write_text("old")
    code, _, err = run(["export", fitted["model"], "--to", "hydrodyn", "-o", out])
    assert code == 6 and "pass --force" in err and out.read_text() == "old"
    # MSS needs the rigid-body mass: data without the .frc beside the .1 do not hold it, nor
    # does a model that records none
    nofrc = _semisub_without_frc(fitted, tmp_path)
    code, _, err = run(["export", _model_without_mass(fitted, tmp_path), "--to", "mss", "-o",
                        tmp_path / "s.mat", "--data", nofrc])
    assert code == 3 and "inertia_matrix" in err
    assert not (tmp_path / "s.mat").exists()
    # the fitted model records it, and --mass-from gives it: both export
    code, _, err = run(["export", fitted["model"], "--to", "mss", "-o", tmp_path / "s.mat",
                        "--data", nofrc, "-q"])
    assert code == 0, err
    code, _, err = run(["export", _model_without_mass(fitted, tmp_path), "--to", "mss", "-o",
                        tmp_path / "t.mat", "--data", nofrc, "--mass-from",
                        cummins.read_model(fitted["model"]).source["file"], "-q"])
    assert code == 0, err
    code, _, err = run(["export", fitted["model"], "--to", "hydrodyn", "-o", tmp_path / "d.ss",
                        "--dofs", "9"])
    assert code == 2 and "index 1..6" in err


def test_export_data_moved(fitted, tmp_path):
    # the data file recorded in the model is gone: bemio needs it, the error says --data
    fit = cummins.read_model(fitted["model"])
    import dataclasses

    moved = dataclasses.replace(fit, source={**fit.source, "file": str(tmp_path / "gone.1")})
    cummins.write_model(moved, tmp_path / "m.nc")
    code, _, err = run(["export", tmp_path / "m.nc", "--to", "bemio", "-o", tmp_path / "s.h5"])
    assert code == 3 and "pass --data FILE" in err


# ----------------------------------------------------------------------------- simulate


def test_simulate_netcdf_and_csv(cylinder_model, tmp_path):
    import xarray as xr

    out = tmp_path / "motions.nc"
    code, o, err = run(["simulate", cylinder_model, "--hs", "2", "--tp", "8", "--duration", "120",
                        "--dt", "0.1", "-o", out, "--json"])
    assert code == 0, err
    summary = json.loads(o)
    with xr.open_dataset(out) as ds:
        assert ds["displacement"].shape == (1201, 1)
        assert ds.attrs["cummins_version"] == cummins.__version__
        assert ds.attrs["source_sha256"] == summary["source_sha256"] != ""
        assert json.loads(ds.attrs["options"])["wave"]["hs"] == 2.0
        x = ds["displacement"].values[:, 0]
    assert summary["statistics"]["Heave"]["std"] == pytest.approx(x.std(), rel=1e-12)
    assert 0 < x.std() < 5.0  # a wave of Hs = 2 m moves a floating cylinder, not by 5 m
    csv = tmp_path / "motions.csv"
    code, _, err = run(["simulate", cylinder_model, "--amplitude", "1", "--period", "10",
                        "--duration", "60", "-o", csv, "-q"])
    assert code == 0, err
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("# cummins_version:")
    header = [ln for ln in lines if not ln.startswith("#")][0]
    assert header.startswith("time [s],Heave displacement [m]")
    body = [ln for ln in lines if not ln.startswith("#")]
    data = np.loadtxt(body[1:], delimiter=",")
    assert data.shape == (601, 4)  # time, displacement, velocity, force of the one DOF
    np.testing.assert_allclose(data[:, 0], np.arange(601) * 0.1, atol=1e-9)


def test_simulate_usage_and_data_errors(cylinder_model, fitted, tmp_path):
    code, _, err = run(["simulate", cylinder_model, "--hs", "2", "-o", tmp_path / "m.nc"])
    assert code == 2 and "--hs and --tp" in err
    code, _, err = run(["simulate", cylinder_model, "--hs", "2", "--tp", "8", "--amplitude", "1",
                        "--period", "9", "-o", tmp_path / "m.nc"])
    assert code == 2 and "either" in err
    code, _, err = run(["simulate", cylinder_model, "--hs", "-1", "--tp", "8",
                        "-o", tmp_path / "m.nc"])
    assert code == 2 and "--hs must be > 0" in err
    code, _, err = run(["simulate", cylinder_model, "--hs", "2", "--tp", "8",
                        "-o", tmp_path / "m.txt"])
    assert code == 2 and ".nc (NetCDF) or .csv" in err
    # semisub data without the .frc have no inertia matrix, and a model that does not record
    # one: a data error naming what is missing
    code, _, err = run(["simulate", _model_without_mass(fitted, tmp_path), "--hs", "2", "--tp",
                        "8", "--duration", "10", "-o", tmp_path / "m.nc", "--data",
                        _semisub_without_frc(fitted, tmp_path)])
    assert code == 3 and "needs inertia_matrix" in err


# ----------------------------------------------------------------------------- report


def test_report_of_a_saved_model(cylinder_model, tmp_path):
    out = tmp_path / "r.html"
    code, _, err = run(["report", "--model", cylinder_model, "-o", out])
    assert code == 0, err
    page = parse_report(out.read_text(encoding="utf-8"))
    fit = cummins.read_model(cylinder_model)
    assert [r["coupling"] for r in page.rows] == ["Heave,Heave"]
    assert float(page.rows[0]["relerrK"]) == fit[("Heave", "Heave")].metrics["relerrK"]
    # the cylinder has M and G: the force-to-motion figure is there too
    assert len(page.imgs) == 2
    assert page.metadata["source"]["sha256"] == fit.source["sha256"]
    code, _, err = run(["report", "--model", cylinder_model, "-o", out])
    assert code == 6 and "pass --force" in err


def test_report_fits_when_given_data(data_dir, tmp_path):
    out = tmp_path / "r.html"
    data = data_dir / "capytaine" / "cylinder_heave_deep.nc"
    code, o, err = run(["report", data, "-o", out, "--save-config", tmp_path / "run.toml",
                        "--json"])
    assert code == 0, err
    page = parse_report(out.read_text(encoding="utf-8"))
    assert page.rows[0]["order"] == str(json.loads(o)["couplings"][0]["order"])
    assert tomllib.loads((tmp_path / "run.toml").read_text())["fit"]["order"]["Heave,Heave"] == int(
        page.rows[0]["order"])


# ----------------------------------------------------------------------------- demo


def test_demo_writes_model_report_summary(demo, library_fit):
    d = demo["dir"]
    for name in ("semisub-model.nc", "report.html", "summary.json", "run.toml"):
        assert (d / name).is_file()
    summary = json.loads((d / "summary.json").read_text())
    assert summary == demo["json"]
    assert summary["all_stable"] is True and summary["diagonal_passive"] is True
    # all_passive states the whole model as tested (issue 17: the demo model is not MIMO
    # passive, worst margin -4.3e-3, and the summary said all_passive: true)
    mimo = summary["mimo_passivity"]
    assert mimo["checked"] is True
    assert summary["all_passive"] is (summary["diagonal_passive"] and mimo["passive"])
    if not mimo["passive"]:
        assert mimo["groups"] and all(g["dofs"] and g["bands"] for g in mimo["groups"])


def test_demo_report_table_matches_fit_radiation(demo, library_fit):
    hydro, ref = library_fit
    page = parse_report((demo["dir"] / "report.html").read_text(encoding="utf-8"))
    assert len(page.rows) == len(ref.couplings)
    index = {d: k for k, d in enumerate(ref.dofs)}
    for row, key in zip(page.rows, sorted(ref.couplings, key=lambda k: (index[k[0]], index[k[1]])),
                        strict=True):
        c = ref[key]
        assert row["coupling"] == ",".join(key)
        assert int(row["order"]) == c.order
        for m in ("R2A", "R2B", "relerrK"):
            assert float(row[m]) == c.metrics[m]  # the same numbers, to the last bit
        assert row["stable"] == "true"
        assert row["passive"] == ("true" if c.is_diagonal else "null")
        assert float(row["added_mass_inf"]) == c.added_mass_inf
    # one figure per coupling, plus the force-to-motion figure (the bundled .frc holds M)
    assert len(page.imgs) == len(ref.couplings) + 1
    assert page.external == []


def test_demo_refuses_to_overwrite(demo, tmp_path):
    code, _, err = run(["demo", "-o", demo["dir"]])
    assert code == 6 and "already holds" in err and "--force" in err
    code, _, err = run(["demo", "-o", tmp_path / "a" / "b"])
    assert code == 6 and "does not exist" in err


def test_fit_ainf_estimate(data_dir, tmp_path):
    data = data_dir / "capytaine" / "cylinder_heave_deep.nc"
    code, out, err = run(["fit", data, "-o", tmp_path / "m.nc", "--ainf", "estimate", "--json",
                          "-q"])
    assert code == 0, err
    res = json.loads(out)
    assert res["ainf_mode"] == "estimate" and res["options"]["ainf"] == "estimate"
    row = res["couplings"][0]
    assert row["ainf_estimated"] is True and row["ainf_relative_spread"] is not None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        truth = float(cummins.read_hydro(data)["added_mass_inf"].values[0, 0])
    # issue 4: a diagonal A∞ within 1 % of Capytaine's ω = ∞ solution
    assert row["added_mass_inf"] == pytest.approx(truth, rel=0.01)


def test_demo_outputs_listed(demo):
    files = demo["json"]["outputs"]["files"]
    names = sorted(p.rsplit("/", 1)[-1] for p in files)
    bundled_has_mass = "skipped" not in str(demo["json"]["outputs"]["simulation"])
    want = {"semisub-model.nc", "run.toml", "semisub.ss", "report.html"}
    assert set(names) == want | ({"motions.nc"} if bundled_has_mass else set())
    ss = cummins.read_hydrodyn_ss(demo["dir"] / "semisub.ss")
    assert ss.n_states == cummins.radiation_model(
        cummins.read_model(demo["dir"] / "semisub-model.nc")).n_states


def test_demo_simulation_step(cylinder_model, data_dir, tmp_path):
    # the step the demo runs when its data hold the rigid-body inertia (the cylinder does)
    import xarray as xr

    from cummins.cli._common import Console
    from cummins.cli.demo import _demo_simulation

    fit = cummins.read_model(cylinder_model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(data_dir / "capytaine" / "cylinder_heave_deep.nc")
    model = cummins.cummins_model(fit, hydro)
    res = _demo_simulation(fit, hydro, model, tmp_path / "motions.nc", Console(quiet=True))
    with xr.open_dataset(tmp_path / "motions.nc") as ds:
        x = ds["displacement"].values[:, 0]
        assert ds.attrs["source_sha256"] == fit.source["sha256"]
    assert res["statistics"]["Heave"]["std"] == pytest.approx(x.std(), rel=1e-12)
    assert res["sea"]["hs"] == 3.0 and x.size == 6001


def test_report_several_datasets_one_page_each(data_dir, tmp_path):
    a = data_dir / "capytaine" / "cylinder_heave_deep.nc"
    b = data_dir / "capytaine" / "cylinder_heave_deep_nolid.nc"
    code, out, err = run(["report", a, b, "-o", tmp_path / "pages", "--json"])
    assert code == 0, err
    reports = json.loads(out)["reports"]
    assert [r["report"] for r in reports] == [str(tmp_path / "pages" / f"{p.stem}.html")
                                              for p in (a, b)]
    for r in reports:
        page = parse_report((tmp_path / "pages" / r["report"].rsplit("/", 1)[-1]).read_text())
        assert float(page.rows[0]["relerrK"]) == r["couplings"][0]["relerrK"]
    assert "[2/2]" in err
    code, _, err = run(["report", a, b, "-o", tmp_path / "pages"])
    assert code == 6 and "pass --force" in err
    code, _, err = run(["report", a, b, "-o", tmp_path / "x", "--model", "m.nc"])
    assert code == 2 and "one data file" in err


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0,
                    reason="root may write into a read-only folder; needs an ordinary user")
def test_fit_read_only_folder(semisub, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        code, _, err = run(["fit", semisub, "-o", ro / "m.nc"])
        assert code == 6 and "not writable" in err
    finally:
        ro.chmod(0o700)


def test_fit_set_passes_any_option_and_records_it(semisub, tmp_path):
    code, out, err = run(["fit", semisub, "-o", tmp_path / "m.nc", "--couplings", "33",
                          "--order", "6", "--set", "max_iter=12", "--set", "r2_min=0.95",
                          "--json", "-q"])
    assert code == 0, err
    opts = json.loads(out)["options"]
    assert opts["max_iter"] == 12 and opts["r2_min"] == 0.95 and opts["order"] == 6
    assert cummins.read_model(tmp_path / "m.nc").options["max_iter"] == 12


def test_check_against_the_data(cylinder_model, data_dir):
    code, out, err = run(["check", cylinder_model, "--json"])
    res = json.loads(out)
    assert code == 0 and "SHA-256 matches" in res["data"]
    row = res["couplings"][0]
    fit = cummins.read_model(cylinder_model)
    # the stored relerrK is reproduced from the data (same definition, DESIGN.md)
    assert row["data"]["relerrK"] == pytest.approx(fit[("Heave", "Heave")].metrics["relerrK"],
                                                   rel=1e-9)
    assert 0.99 <= row["data"]["peak_ratio"] <= 1.1  # the guard of DESIGN.md holds
    code, out, _ = run(["check", cylinder_model, "--max-peak-ratio", "0.5"])
    assert code == 1 and "> 0.5" in out
    # other data (same cylinder without the irregular-frequency lid): hash and relerrK differ
    other = data_dir / "capytaine" / "cylinder_heave_deep_nolid.nc"
    code, out, err = run(["check", cylinder_model, "--data", other, "--json"])
    res = json.loads(out)
    assert code == 1 and "SHA-256 differs" in err
    assert "fitted on other data?" in res["failures"][0]


def test_saved_config_repeats_wild_points(data_dir, tmp_path):
    # FPSO: irregular frequencies above ~3.2 rad/s and a model-based wild point in sway at
    # 2.71 rad/s that the order search finds (DESIGN.md); pinned orders alone would not repeat
    # the latter, so the config pins the dropped points too
    fpso = data_dir / "mss" / "fpso" / "fpso.1"
    code, out, err = run(["fit", fpso, "--rho", "1025", "--couplings", "22", "33",
                          "-o", tmp_path / "a.nc", "--save-config", tmp_path / "run.toml", "-q"])
    assert code == 0, err
    cfg = tomllib.loads((tmp_path / "run.toml").read_text())
    a = cummins.read_model(tmp_path / "a.nc")
    for key, c in a.couplings.items():
        assert cfg["fit"]["wild_points"][",".join(key)] == [w for w, _ in c.dropped]
    assert cfg["input"]["rho"] == 1025.0  # reader options are choices of the run too
    code, _, err = run(["fit", "--config", tmp_path / "run.toml",
                        "-o", tmp_path / "b.nc", "-q"])
    assert code == 0, err
    b = cummins.read_model(tmp_path / "b.nc")
    for key in a.couplings:
        np.testing.assert_array_equal(a[key].num, b[key].num)
        np.testing.assert_array_equal(a[key].den, b[key].den)
        assert [w for w, _ in a[key].dropped] == [w for w, _ in b[key].dropped]


def test_fit_passivity_mimo_then_check_requires_it(data_dir, tmp_path):
    # cylinder in finite depth: surge, heave, pitch coupled (3 DOF, 4 couplings)
    data = data_dir / "capytaine" / "cylinder_finite_depth.nc"
    code, out, err = run(["fit", data, "-o", tmp_path / "m.nc", "--passivity", "mimo", "--json"])
    # issue 19: heave of this cylinder misses the 1 % tolerance (3.5 % at the order cap): the
    # model is written, what fell short is said, and the exit status is 1
    assert code == 1, err
    assert "Heave–Heave: relerrK" in err and "> tolerance 1.000%" in err, err
    assert (tmp_path / "m.nc").exists()
    assert json.loads(out)["options"]["passivity"] == "mimo"
    code, out, _ = run(["check", tmp_path / "m.nc", "--require-mimo", "--json"])
    res = json.loads(out)
    assert res["mimo"]["checked"] and res["mimo"]["passive"] is True
    # the MIMO requirement holds; what fails is what fit already reported (heave's tolerance)
    assert code == 1
    assert [f for f in res["failures"] if "as fitted" not in f] == [], res["failures"]


def test_simulate_ramps_the_wave_and_flags_a_drifting_free_dof(fitted, semisub, tmp_path):
    import xarray as xr

    out = tmp_path / "m.nc"
    code, o, err = run(["simulate", fitted["model"], "--hs", "3", "--tp", "9", "--duration",
                        "600", "-o", out, "--json"])
    assert code == 0, err
    summary = json.loads(o)
    assert summary["ramp_s"] == 27.0  # default: 3 peak periods
    with xr.open_dataset(out) as ds:
        assert float(ds.attrs["ramp_s"]) == 27.0
        assert json.loads(ds.attrs["options"])["ramp_s"] == 27.0
        assert float(ds["force"].values[0, 2]) == 0.0  # the wave starts from nothing
    # the unmoored semisub has no surge restoring: flagged, with what to do
    assert summary["statistics"]["Surge"]["drifts"] is True
    assert "no restoring" in err and "--stiffness Surge=VALUE" in err
    assert "drifts" not in summary["statistics"]["Heave"]  # heave is restored
    # a mooring spring (period ~ 2π √(M11 + A∞11)/k ≈ 400 s) holds it
    code, o, err = run(["simulate", fitted["model"], "--hs", "3", "--tp", "9", "--duration",
                        "600", "-o", tmp_path / "k.nc", "--json", "--stiffness", "Surge=1e6"])
    assert code == 0, err
    st = json.loads(o)
    assert "drifts" not in st["statistics"]["Surge"] and "no restoring" not in err
    assert st["options"]["extra_stiffness"] == {"Surge": 1e6}
    for bad, msg in ((["--stiffness", "Surge"], "write DOF=VALUE"),
                     (["--stiffness", "Surge=-1"], ">= 0"),
                     (["--damping", "Foo=1"], "DOF 'Foo'"),
                     (["--ramp", "-3"], "--ramp must be"),
                     (["--ramp", "900"], "not shorter than --duration")):
        code, _, err = run(["simulate", fitted["model"], "--hs", "3", "--tp", "9", "--duration",
                            "600", "-o", tmp_path / "x.nc", *bad])
        assert code == 2 and msg in err, (bad, err)


def test_simulate_takes_the_mass_from_the_command_line(fitted, semisub, tmp_path):
    import xarray as xr

    nofrc = _semisub_without_frc(fitted, tmp_path)
    common = ["--hs", "3", "--tp", "9", "--duration", "100", "--stiffness", "Surge=1e6",
              "Sway=1e6", "Yaw=1e9", "-q"]
    code, _, err = run(["simulate", fitted["model"], "-o", tmp_path / "ref.nc", *common])
    assert code == 0, err
    # the mass matrix of another file: the same model as with the full data
    code, _, err = run(["simulate", fitted["model"], "-o", tmp_path / "from.nc", "--data", nofrc,
                        "--mass-from", semisub, *common])
    assert code == 0, err
    with xr.open_dataset(tmp_path / "ref.nc") as a, xr.open_dataset(tmp_path / "from.nc") as b:
        np.testing.assert_array_equal(a["displacement"].values, b["displacement"].values)
    # a diagonal mass matrix from --mass/--inertia: what the library gives with that matrix
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(semisub)
    M = np.diag(np.diag(hydro["inertia_matrix"].values))
    code, _, err = run(["simulate", fitted["model"], "-o", tmp_path / "diag.nc", "--data", nofrc,
                        "--mass", repr(float(M[0, 0])), "--inertia", f"Roll={float(M[3, 3])!r}",
                        f"Pitch={float(M[4, 4])!r}", f"Yaw={float(M[5, 5])!r}", *common])
    assert code == 0, err
    fit = cummins.read_model(fitted["model"])
    model = cummins.cummins_model(fit, hydro, mass=M,
                                  extra_stiffness=np.diag([1e6, 1e6, 0, 0, 0, 1e9]))
    t = np.arange(0.0, 100.05, 0.1)
    F = cummins.wave_excitation(hydro, t, hs=3.0, tp=9.0, seed=0, ramp=27.0)
    with warnings.catch_warnings():
        # without the centre-of-gravity terms of M the (not MIMO-passive) semisub model has a
        # slowly growing pole; both sides must agree on it, which is what is tested
        warnings.simplefilter("ignore")
        ref = cummins.simulate(model, t, force=F)
    with xr.open_dataset(tmp_path / "diag.nc") as ds:
        np.testing.assert_allclose(ds["displacement"].values, ref["displacement"].values,
                                   rtol=1e-12, atol=1e-14)
    nomass = _model_without_mass(fitted, tmp_path)
    code, _, err = run(["simulate", nomass, "-o", tmp_path / "x.nc", "--data", nofrc,
                        "--inertia", "Roll=1e9", *common])
    assert code == 2 and "give --mass KG" in err
    code, _, err = run(["simulate", nomass, "-o", tmp_path / "x.nc", "--data", nofrc, *common])
    assert code == 3 and "--mass KG and --inertia" in err


def test_the_model_file_records_what_later_commands_need(fitted, semisub, tmp_path):
    import shutil

    import xarray as xr

    # a WAMIT .1 without .out, .frc, .gdf: rho, g and ULEN have to be given once, to fit
    d = tmp_path / "bare"
    d.mkdir()
    for ext in (".1", ".3", ".hst"):
        shutil.copy(semisub.with_suffix(ext), d / f"semisub{ext}")
    code, _, err = run(["fit", d / "semisub.1", "-o", tmp_path / "m.nc", "-q"])
    assert code == 3 and "--g VALUE" in err  # without them the data cannot be read
    code, _, err = run(["fit", d / "semisub.1", "-o", tmp_path / "m.nc", "-q", "--rho", "1025",
                        "--g", "9.81", "--ulen", "1", "--couplings", "33", "55", "35"])
    assert code == 0, err
    src = cummins.read_model(tmp_path / "m.nc").source
    assert src["file"] == str((d / "semisub.1").resolve())
    assert src["sha256"] == cummins.io._files.file_sha256(d / "semisub.1")
    assert (src["rho"], src["g"], src["ulen"]) == (1025.0, 9.81, 1.0)
    assert src["reader_options"] == {"rho": 1025.0, "g": 9.81, "ulen": 1.0}
    assert "inertia_matrix" not in src  # these data hold no mass matrix
    # later commands are not asked again
    code, _, err = run(["check", tmp_path / "m.nc", "-q"])
    assert code in (0, 1) and "--g VALUE" not in err, err
    code, _, err = run(["export", tmp_path / "m.nc", "--to", "bemio", "-o", tmp_path / "m.h5",
                        "-q"])
    assert code == 0, err
    # the full semisub model records M, so data without the .frc still simulate, with the
    # same result as the full data
    full = cummins.read_model(fitted["model"]).source
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(semisub)
    np.testing.assert_array_equal(np.asarray(full["inertia_matrix"]),
                                  hydro["inertia_matrix"].values)
    common = ["--hs", "3", "--tp", "9", "--duration", "100", "-q"]
    code, _, err = run(["simulate", fitted["model"], "-o", tmp_path / "a.nc", *common])
    assert code == 0, err
    code, _, err = run(["simulate", fitted["model"], "-o", tmp_path / "b.nc", "--data",
                        _semisub_without_frc(fitted, tmp_path), *common])
    assert code == 0, err
    with xr.open_dataset(tmp_path / "a.nc") as a, xr.open_dataset(tmp_path / "b.nc") as b:
        np.testing.assert_array_equal(a["displacement"].values, b["displacement"].values)


# ----------------------------------------------------------------------------- the boundary


def test_arguments_checked_at_the_boundary(fitted, semisub, tmp_path):
    for opt, msg in ((["--min-r2", "1.5"], "R² is at most 1"),
                     (["--min-r2", "-0.1"], "in [0, 1]"),
                     (["--max-relerr", "0"], "relative error > 0"),
                     (["--max-peak-ratio", "-1"], "ratio > 0")):
        code, _, err = run(["check", fitted["model"], *opt])
        assert code == 2 and msg in err, (opt, err)
    # data where a model file is expected: say what it is and what to run
    code, _, err = run(["check", semisub])
    assert code == 3 and "is hydrodynamic data, not a model file" in err
    assert f"cummins fit {semisub} -o model.nc" in err
    # a heading the data do not have: said in degrees, as given
    code, _, err = run(["simulate", fitted["model"], "--hs", "3", "--tp", "9", "--heading",
                        "45", "-o", tmp_path / "h.nc"])
    assert code == 2 and "--heading 45 deg" in err and "30, 40" in err
    code, o, err = run(["simulate", fitted["model"], "--hs", "3", "--tp", "9", "--heading",
                        "30", "--duration", "50", "-o", tmp_path / "h.nc", "--json"])
    assert code == 0, err
    wave = json.loads(o)["options"]["wave"]
    assert wave["heading_deg"] == 30.0 and "heading" not in wave  # no radians echoed
    assert "heading 30 deg" in err


def test_output_to_stdout_where_the_format_is_text(fitted, cylinder_model, tmp_path):
    code, o, err = run(["report", "--model", cylinder_model, "-o", "-"])
    assert code == 0, err
    assert o.startswith("<!DOCTYPE html>") and o.rstrip().endswith("</html>")
    assert "wrote the report to stdout" in err
    code, o, err = run(["export", fitted["model"], "--to", "json", "-o", "-"])
    assert code == 0, err
    assert json.loads(o)["dofs"] == list(cummins.read_model(fitted["model"]).dofs)
    assert not Path("-").exists()
    code, o, err = run(["simulate", fitted["model"], "--hs", "3", "--tp", "9", "--duration", "20",
                        "-o", "-", "-q"])
    assert code == 0, err
    body = [ln for ln in o.splitlines() if not ln.startswith("#")]
    assert body[0].startswith("time [s],Surge displacement [m]")
    assert np.loadtxt(body[1:], delimiter=",").shape[0] == 201
    for argv, msg in ((["fit", cummins.read_model(fitted["model"]).source["file"]],
                       "NetCDF (binary)"),
                      (["export", fitted["model"], "--to", "mss"], "MATLAB .mat (binary)"),
                      (["demo"], "writes a folder")):
        code, o, err = run([*argv, "-o", "-"])
        assert code == 6 and msg in err and o == "", (argv, err)
    assert not Path("-").exists()


def test_inspect_counts_the_couplings_the_fit_fits(data_dir, tmp_path):
    # two cylinders: 48 of the 100 non-zero couplings are BEM noise the fit leaves out
    data = data_dir / "capytaine" / "two_cylinders_deep.nc"
    code, o, err = run(["inspect", data, "--json"])
    assert code == 0, err
    info = json.loads(o)
    from cummins.hydro import nonzero_couplings
    from cummins.identify.radiation import negligible_couplings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(data)
    drop = set(negligible_couplings(hydro))
    assert drop  # the case this test is about
    assert [tuple(p) for p in info["nonzero_couplings"]] == [
        p for p in nonzero_couplings(hydro) if p not in drop]
    assert {tuple(p) for p in info["negligible_couplings"]} == drop & set(
        nonzero_couplings(hydro))
