"""Time to fit every coupling of a whole vessel, against the MATLAB MSS toolbox.

Run: ``.venv/bin/python benchmarks/bench_fit.py [--repeat 5]``. Prints the median wall time of
``cummins.fit_radiation`` in-process (after a warm-up run that pays the imports), serial
(``workers=1``, with its CPU time, since a shared machine inflates wall time) and with the
default settings (``workers="auto"``: one process per core), the two alternated in one run so
their ratio is measured on the same machine state; then the ``cummins fit`` command
(subprocess), all next to the toolbox's 7.3 s (semisub) and 12.6 s (FPSO) for ``vessel2ss``
under GNU Octave.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import cummins

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "semisub": (ROOT / "tests/data/mss/semisub/semisub.1", 7.3, []),
    # the FPSO's WAMIT files carry no rho/g/ULEN: the values of the MSS README
    "fpso": (
        ROOT / "tests/data/mss/fpso/fpso.1",
        12.6,
        ["--rho", "1025", "--g", "9.81", "--ulen", "1"],
    ),
}


def _read(path: Path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        try:
            return cummins.read_hydro(path)
        except cummins.FileFormatError:
            return cummins.read_hydro(path, rho=1025.0, g=9.81, ulen=1.0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    have_cli = (ROOT / "src/cummins/cli").is_dir() or (ROOT / "src/cummins/cli.py").exists()
    from cummins._parallel import resolve_workers

    print(f"{'vessel':8s} {'couplings':>9s} {'serial':>9s} {'(CPU)':>9s} {'default':>9s} "
          f"{'procs':>5s} {'gain':>5s} {'MSS/Octave':>10s} {'ratio':>7s} {'cummins fit':>12s} "
          f"{'ratio':>7s}")
    for name, (path, mss, cli_args) in CASES.items():
        ds = _read(path)
        fit = cummins.fit_radiation(ds)  # warm-up (imports, caches)
        cummins.fit_radiation(ds, workers=1)
        times: dict[str, list[float]] = {"serial": [], "auto": []}
        cpu = []
        for _ in range(args.repeat):
            for mode in ("serial", "auto"):
                t0, c0 = time.perf_counter(), time.process_time()
                cummins.fit_radiation(ds, workers=1 if mode == "serial" else "auto")
                times[mode].append(time.perf_counter() - t0)
                if mode == "serial":
                    cpu.append(time.process_time() - c0)
        ts, t = statistics.median(times["serial"]), statistics.median(times["auto"])
        tc = statistics.median(cpu)
        procs = resolve_workers("auto", len(fit.couplings))
        cli = ""
        if have_cli:
            exe = shutil.which("cummins") or ""
            cmd = [exe] if exe else [sys.executable, "-m", "cummins.cli"]
            with tempfile.TemporaryDirectory() as tmp:
                ct = []
                for k in range(max(1, args.repeat // 2)):
                    out = Path(tmp) / f"m{k}.nc"
                    t0 = time.perf_counter()
                    r = subprocess.run([*cmd, "fit", str(path), "-o", str(out), "-q", *cli_args],
                                       capture_output=True, text=True)
                    ct.append(time.perf_counter() - t0)
                    # exit 1: written, with couplings that miss their requirements (the
                    # FPSO's non-causal data); the model is there and the time counts
                    if r.returncode not in (0, 1) or not out.is_file():
                        ct = []
                        cli = f"failed: {r.stderr.strip().splitlines()[-1:]}"
                        break
                if ct:
                    c = statistics.median(ct)
                    cli = f"{c:10.3f} s {mss / c:6.1f}x"
        print(f"{name:8s} {len(fit.couplings):9d} {ts:7.3f} s {tc:7.3f} s {t:7.3f} s {procs:5d} "
              f"{ts / t:4.2f}x {mss:8.1f} s {mss / t:6.1f}x {cli}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
