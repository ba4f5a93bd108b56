"""One BLAS thread in the MIMO routines (cummins._threads) against BLAS's default thread pool.

Run: ``.venv/bin/python benchmarks/bench_threads.py [--repeat 5]``. Alternates the two settings
in the same process, swapping which goes first each round (so machine load and any order
effect hit both alike), and prints the median wall and CPU time of the MIMO passivity
enforcement of the barge (``enforce_radiation_passivity``) and of the common-pole fit of the
semisub (``fit_compact``), with the ratios default/one-thread. (The per-coupling fits are not
limited: there the two settings were equal within the ±10-20 % scatter of this machine.)
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from pathlib import Path

import cummins
from cummins import _threads
from cummins.identify.compact import fit_compact
from cummins.identify.enforce_mimo import enforce_radiation_passivity

ROOT = Path(__file__).resolve().parents[1]


def _read(path: Path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        return cummins.read_hydro(path, **kw)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    semisub = _read(ROOT / "tests/data/mss/semisub/semisub.1")
    semisub_fit = cummins.fit_radiation(semisub)
    barge = _read(ROOT / "tests/data/capytaine/barge_6dof_deep.nc")
    barge_fit = cummins.fit_radiation(barge)

    def mimo():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            enforce_radiation_passivity(barge_fit, barge)

    cases = {
        "MIMO barge": mimo,
        "compact semisub": lambda: fit_compact(semisub, reference=semisub_fit),
    }
    print(f"{'case':16s} {'default wall':>12s} {'(CPU)':>8s} {'1 thread wall':>13s} {'(CPU)':>8s}"
          f" {'wall ratio':>10s} {'CPU ratio':>9s}")
    for name, run in cases.items():
        run()  # warm-up
        res: dict[bool, tuple[list[float], list[float]]] = {True: ([], []), False: ([], [])}
        for k in range(args.repeat):
            for enabled in ((False, True) if k % 2 == 0 else (True, False)):
                _threads.ENABLED = enabled
                t0, c0 = time.perf_counter(), time.process_time()
                run()
                res[enabled][0].append(time.perf_counter() - t0)
                res[enabled][1].append(time.process_time() - c0)
        _threads.ENABLED = True
        dw, dc = (statistics.median(v) for v in res[False])
        ow, oc = (statistics.median(v) for v in res[True])
        print(f"{name:16s} {dw:11.3f}s {dc:7.3f}s {ow:12.3f}s {oc:7.3f}s {dw / ow:9.2f}x "
              f"{dc / oc:8.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
