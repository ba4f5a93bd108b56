"""The public namespace: every exported name resolves, and importing is light."""

from __future__ import annotations

import subprocess
import sys

import pytest

import cummins


def test_every_public_name_resolves():
    missing = [n for n in cummins.__all__ if getattr(cummins, n, None) is None]
    assert missing == []


def test_import_does_not_load_optional_dependencies():
    code = (
        "import sys, cummins; "
        "print(','.join(m for m in ('matplotlib', 'control') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert out.stdout.strip() == ""


def test_examples_path_names_the_bundled_files():
    p = cummins.examples.path("semisub")
    assert p.is_file() and p.name == "semisub.1"
    for ext in (".3", ".hst", ".frc", ".out"):
        assert p.with_suffix(ext).is_file()
    assert cummins.examples.names() == ["semisub"]
    with pytest.raises(ValueError, match="the examples are"):
        cummins.examples.path("nosuch")


def _readme_python():
    """The first ```python block of the README, as written."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    start = text.index("```python\n") + len("```python\n")
    return text[start:text.index("```", start)]


@pytest.mark.slow
def test_the_readme_python_snippet_runs_as_written(tmp_path):
    # in a fresh interpreter, in an empty folder, warnings as errors (a drift or an unstable
    # model would show up here)
    code = _readme_python()
    assert "cummins.examples.path(" in code
    out = subprocess.run([sys.executable, "-W", "error", "-c", code], cwd=tmp_path,
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "semisub.ss").is_file()
    assert "Heave Heave" in out.stdout


def test_import_and_help_load_no_heavy_library():
    # issue 17: `cummins --help` took ~5 s of eager imports; start-up times themselves are
    # measured by benchmarks/bench_startup.py (a timing limit here would hinge on the machine)
    heavy = ("numpy", "scipy", "xarray", "matplotlib", "netCDF4", "control")
    code = (
        "import sys, io, contextlib, cummins\n"
        f"first = [m for m in {heavy!r} if m in sys.modules]\n"
        "from cummins.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['--help']) == 0\n"
        "    assert main(['simulate', '--help']) == 0\n"
        f"print(','.join(first) + '|' + ','.join(m for m in {heavy!r} if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert out.stdout.strip() == "|"
    # the functions that share their module's name stay the functions
    from cummins.timedomain import wave_excitation  # noqa: F401  (loads the module)

    assert callable(cummins.simulate) and cummins.simulate.__name__ == "simulate"
    assert cummins.timedomain.__name__ == "cummins.timedomain"
    assert callable(cummins.realize) and cummins.realize.__name__ == "realize"


def test_parallel_workers_leave_ctrl_c_to_the_parent():
    # issue 17: Ctrl-C during a parallel fit printed a stray "Process ForkPoolWorker-2:"
    # traceback; the workers ignore SIGINT, the parent stops the pool and reports once
    import signal

    from cummins._parallel import run_items

    done = []
    # the parent handles Ctrl-C as an interactive Python does (a test runner started in the
    # background inherits SIGINT ignored, which would make the workers' check trivial)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        got = run_items(lambda k: signal.getsignal(signal.SIGINT) == signal.SIG_IGN, range(4),
                        workers=2, progress=lambda d, n, k: done.append((d, n)))
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # parent untouched
    finally:
        signal.signal(signal.SIGINT, before)
    assert got == [True] * 4
    assert sorted(done) == [(1, 4), (2, 4), (3, 4), (4, 4)]


@pytest.mark.parametrize("first", ["h5py", "netCDF4"])
def test_model_file_round_trips_whichever_hdf5_binding_is_imported_first(tmp_path, first):
    """h5py and netCDF4 each bundle an HDF5 library in their wheels; a pair whose bundled
    libraries clash (h5py 3.11 with netCDF4 1.7.1-1.7.2: "NetCDF: Problem with HDF5
    dimscales") writes no model file once h5py is loaded (any BEMIO read does that). A
    fresh process pins the import order; the lower-bounds CI job runs this at the minimums."""
    from pathlib import Path

    tests = Path(__file__).resolve().parent
    code = (
        f"import sys; sys.path.insert(0, {str(tests)!r}); import {first}\n"
        "import numpy as np, cummins\n"
        "from known_fits import known_fit\n"
        "dofs = ['Surge', 'Heave']\n"
        "fit = known_fit(dofs, [('Surge', 'Surge'), ('Heave', 'Heave')], np.array([1e6, 1e6]))\n"
        f"p = cummins.write_model(fit, {str(tmp_path / 'm.nc')!r})\n"
        "back = cummins.read_model(p)\n"
        "assert back.dofs == fit.dofs and back.couplings.keys() == fit.couplings.keys()\n"
        "for k, c in fit.couplings.items():\n"
        "    np.testing.assert_array_equal(back.couplings[k].num, c.num)\n"
        "print('ok', sys.modules['h5py'].__version__ if 'h5py' in sys.modules else '-')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.startswith("ok")
