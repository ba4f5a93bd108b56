"""Time to fit every coupling of a whole vessel, against the MATLAB MSS toolbox (DESIGN.md).

Run: ``.venv/bin/python benchmarks/bench_fit.py [--repeat 5]``. Prints the median wall time of
``cummins.fit_radiation`` with default settings (in-process, after a warm-up run that pays the
imports; CPU time beside it, since a shared machine inflates wall time), and of the
``cummins fit`` command (subprocess) when the CLI exists, next to the
toolbox's 7.3 s (semisub) and 12.6 s (FPSO) for ``vessel2ss`` under GNU Octave.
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
    "fpso": (ROOT / "tests/data/mss/fpso/fpso.1", 12.6, ["--rho", "1025", "--g", "9.81", "--ulen", "1"]),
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
    have_cli = (ROOT / "src/cummins/cli.py").exists()
    print(f"{'vessel':8s} {'couplings':>9s} {'in-process':>11s} {'(CPU)':>9s} {'MSS/Octave':>10s}"
          f" {'ratio':>7s} {'cummins fit':>12s} {'ratio':>7s}")
    for name, (path, mss, cli_args) in CASES.items():
        ds = _read(path)
        fit = cummins.fit_radiation(ds)  # warm-up (imports, caches)
        times, cpu = [], []
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            cummins.fit_radiation(ds)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        t = statistics.median(times)
        tc = statistics.median(cpu)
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
                    if r.returncode != 0:
                        ct = []
                        cli = f"failed: {r.stderr.strip().splitlines()[-1:]}"
                        break
                if ct:
                    c = statistics.median(ct)
                    cli = f"{c:10.3f} s {mss / c:6.1f}x"
        print(f"{name:8s} {len(fit.couplings):9d} {t:9.3f} s {tc:7.3f} s {mss:8.1f} s "
              f"{mss / t:6.1f}x {cli}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
