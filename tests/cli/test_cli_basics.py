"""CLI surface: help, usage errors, exit codes, one-line errors, --debug, --quiet, inspect."""

from __future__ import annotations

import json

import pytest
from clirun import run

from cummins.cli import EXIT_CODES, main

COMMANDS = ["inspect", "fit", "check", "simulate", "export", "report", "demo"]


def test_main_help_documents_commands_and_exit_codes(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for cmd in COMMANDS:
        assert cmd in out
    assert "exit codes:" in out
    for code, meaning in EXIT_CODES.items():
        assert f"{code:<4} {meaning}" in out
    assert "cummins demo -o demo-out" in out


@pytest.mark.parametrize("cmd", COMMANDS)
def test_every_command_has_help_with_examples(cmd, capsys):
    assert main([cmd, "--help"]) == 0
    out = capsys.readouterr().out
    assert "example" in out and f"cummins {cmd}" in out
    assert "--quiet" in out and "--debug" in out  # the same general options everywhere


def test_version(capsys):
    import cummins

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"cummins {cummins.__version__}"


def test_usage_errors_exit_2():
    code, _, err = run([])
    assert code == 2 and "usage: cummins" in err
    code, _, err = run(["inspect", "x.1", "--bogus"])
    assert code == 2 and "unrecognized arguments: --bogus" in err
    code, _, err = run(["frobnicate"])
    assert code == 2 and "invalid choice" in err
    code, _, err = run(["fit", "x.1"])  # -o missing
    assert code == 2 and "-o/--output" in err
    code, _, err = run(["export", "m.nc", "--to", "ansys", "-o", "x"])
    assert code == 2 and "invalid choice: 'ansys'" in err


def test_missing_wamit_constants_name_the_command_line_options(data_dir):
    # fpso.out prints no density (tests/data/mss/README.md): the reader asks for rho=, the
    # command line says which of its options gives it
    code, out, err = run(["inspect", data_dir / "mss" / "fpso" / "fpso.1"])
    assert code == 3 and "Traceback" not in err and out == ""
    last = err.strip().splitlines()[-1]
    assert "pass rho=" in last and last.endswith("(command line: --rho VALUE)"), last
    code, out, _ = run(["inspect", data_dir / "mss" / "fpso" / "fpso.1", "--rho", "1025"])
    assert code == 0 and "fpso.1" in out


def test_missing_file_is_an_input_error_without_traceback(tmp_path):
    code, out, err = run(["inspect", tmp_path / "nope.1"])
    assert code == 3
    want = f"cummins: error: {tmp_path / 'nope.1'}: no such file or folder; check the path"
    assert err.strip().splitlines()[-1] == want
    assert "Traceback" not in err and out == ""


def test_debug_shows_the_traceback(tmp_path):
    code, _, err = run(["inspect", tmp_path / "nope.1", "--debug"])
    assert code == 3 and "Traceback (most recent call last)" in err
    assert err.strip().splitlines()[-1].startswith("cummins: error:")


def test_unknown_format_is_an_input_error(tmp_path):
    p = tmp_path / "notes.txt"
    p.write_text("these are not hydrodynamic data\n")
    code, _, err = run(["inspect", p])
    assert code == 3 and "unknown format" in err and "Traceback" not in err


def test_internal_error_says_so(tmp_path, monkeypatch, semisub):
    import cummins.cli.inspect

    def boom(*a, **k):
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(cummins.cli.inspect, "_inspect_data", boom)
    code, _, err = run(["inspect", semisub])
    assert code == 70
    assert "internal error (ZeroDivisionError: boom); rerun with --debug" in err
    assert "Traceback" not in err


def test_inspect_text(semisub):
    code, out, err = run(["inspect", semisub])
    assert code == 0
    assert "Surge, Sway, Heave, Roll, Pitch, Yaw" in out
    assert "29 in 0.06283 … 1.396 rad/s" in out  # README of tests/data/mss: 29 periods 4.5-100 s
    assert "non-zero couplings:  10 of 36: 11, 15, 22, 24, 33, 42, 44, 51, 55, 66" in out
    assert "cummins: reading" in err  # progress goes to stderr, not into the results


def test_inspect_json(semisub):
    code, out, _ = run(["inspect", semisub, "--json", "-q"])
    assert code == 0
    info = json.loads(out)
    assert info["added_mass_inf"] is True and info["inertia_matrix"] is True  # from semisub.frc
    assert info["n_omega"] == 29
    pairs = {tuple(p) for p in info["nonzero_couplings"]}
    assert ("Surge", "Pitch") in pairs and ("Pitch", "Surge") in pairs and len(pairs) == 10
    assert len(info["sha256"]) == 64
    assert any(f["kind"] == "zero_coupling" for f in info["findings"])


def test_inspect_without_ainf_says_how_to_fit(tmp_path, data_dir):
    import warnings

    import cummins

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = cummins.read_hydro(data_dir / "capytaine" / "cylinder_heave_deep.nc")
    cummins.write_hydro(ds.drop_vars("added_mass_inf"), tmp_path / "noainf.nc")
    code, out, _ = run(["inspect", tmp_path / "noainf.nc"])
    assert code == 0 and "A∞ (ω = ∞):          no   -> fit with --ainf estimate" in out


def test_quiet_silences_progress(semisub):
    code, out, err = run(["inspect", semisub, "-q"])
    assert code == 0 and err == "" and out


def test_inspect_several_files_reports_each(data_dir, semisub, tmp_path):
    cyl = data_dir / "capytaine" / "cylinder_heave_deep.nc"
    code, out, err = run(["inspect", cyl, tmp_path / "nope.nc", semisub, "--json"])
    assert code == 3  # one file was missing: the others are still shown
    files = json.loads(out)["files"]
    assert [("error" in f) for f in files] == [False, True, False]
    assert files[2]["n_omega"] == 29 and files[0]["dofs"] == ["Heave"]
    assert "[2/3]" in err and "no such file" in err


def test_general_options_before_the_command(tmp_path, semisub):
    code, _, err = run(["--debug", "inspect", tmp_path / "nope.1"])
    assert code == 3 and "Traceback" in err
    code, _, err = run(["-q", "inspect", semisub])
    assert code == 0 and err == ""


def test_iperout_option_reaches_the_wamit_reader(data_dir):
    # --iperout is a reader option: WAMIT only, 1-4 (argparse), refused for other formats
    code, _, err = run(["inspect", data_dir / "capytaine" / "cylinder_heave_deep.nc",
                        "--iperout", "2"])
    assert code == 3 and "iperout=2 says what the first column of a WAMIT .1 holds" in err
    code, _, err = run(["inspect", data_dir / "mss" / "semisub" / "semisub.1", "--iperout", "7"])
    assert code == 2 and "invalid choice" in err
    code, out, err = run(["inspect", data_dir / "mss" / "semisub" / "semisub.1", "--iperout",
                          "1", "--json"])
    assert code == 0, err
