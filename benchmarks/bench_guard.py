"""Cost of the peak guard's local maximisation (validate.guard.peak_response).

Run: ``.venv/bin/python benchmarks/bench_guard.py [REPEATS] [--baseline-src DIR]``. The guard
samples GUARD_GRID and the model's resonances, then refines the largest local maxima
(REFINE_ROUNDS rounds); with REFINE_ROUNDS = 0 it is the grid-and-resonances guard it
replaced. Interleaved, on the same models (every default coupling model of the bundled
semisub): the time per peak_ratio call with and without refinement, and a serial default fit
of the semisub with and without it, as ratios.
The peaks found are printed too (refined >= unrefined, by construction). With
``--baseline-src DIR`` (another checkout's ``src``), a serial default fit of the semisub and of
the IEA semi (when its data are beside the repository) is also timed in a fresh interpreter on
each source tree, interleaved: the whole cost of this tree's judge (guard, rise past the band,
K̂(t) check) against the baseline's.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import cummins
from cummins.identify.core import peak_ratio
from cummins.validate import guard

SEMISUB = Path(__file__).resolve().parents[1] / "tests" / "data" / "mss" / "semisub" / "semisub.1"


def _calls(models, k):
    t0 = time.perf_counter()
    for _ in range(k):
        out = [peak_ratio(c.num, c.den, np.ones(1)) for c in models]
    return (time.perf_counter() - t0) / (k * len(models)), out


IEA = Path(__file__).resolve().parents[2] / "shared" / "data" / "iea15_umainesemi" / \
    "IEA-15-240-RWT-UMaineSemi.1"
_FIT = """
import sys, time, warnings
import cummins
warnings.simplefilter("ignore")
kw = dict(rho=1025.0, g=9.80665, ulen=1.0) if "IEA" in sys.argv[1] else {}
h = cummins.read_hydro(sys.argv[1], **kw)
t0 = time.perf_counter()
fit = cummins.fit_radiation(h, workers=1)
print(time.perf_counter() - t0, fit.total_order)
"""


def _fit_in(src: str, data: Path) -> tuple[float, int]:
    env = dict(os.environ, PYTHONPATH=src)
    out = subprocess.run([sys.executable, "-c", _FIT, str(data)], env=env, check=True,
                         capture_output=True, text=True).stdout.split()
    return float(out[0]), int(out[1])


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    base = None
    if "--baseline-src" in argv:
        k = argv.index("--baseline-src")
        base = argv[k + 1]
        del argv[k:k + 2]
    reps = int(argv[0]) if argv else 3
    if base is not None:
        here = str(Path(__file__).resolve().parents[1] / "src")
        for data in [SEMISUB] + ([IEA] if IEA.exists() else []):
            t = {"this tree": [], "baseline": []}
            n = {}
            for _ in range(reps):
                for name, src in (("this tree", here), ("baseline", base)):
                    dt, n[name] = _fit_in(src, data)
                    t[name].append(dt)
            a, b = np.median(t["this tree"]), np.median(t["baseline"])
            print(f"{data.name} serial fit_radiation: this tree {a:.2f} s ({n['this tree']} "
                  f"states), baseline {b:.2f} s ({n['baseline']} states), ratio {a / b:.3f} "
                  f"(median of {reps}, interleaved)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(SEMISUB)
        models = list(cummins.fit_radiation(hydro, workers=1).couplings.values())
    rounds = guard.REFINE_ROUNDS
    per = {"refined": [], "grid+resonances": []}
    fit = {"refined": [], "grid+resonances": []}
    peaks = {}
    for _ in range(reps):
        for name, r in (("refined", rounds), ("grid+resonances", 0)):
            guard.REFINE_ROUNDS = r
            dt, pk = _calls(models, 20)
            per[name].append(dt)
            peaks[name] = pk
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                cummins.fit_radiation(hydro, workers=1)
            fit[name].append(time.perf_counter() - t0)
    guard.REFINE_ROUNDS = rounds
    a, b = np.median(per["refined"]), np.median(per["grid+resonances"])
    print(f"peak_ratio per call: refined {1e3 * a:.2f} ms, grid+resonances {1e3 * b:.2f} ms, "
          f"ratio {a / b:.2f}")
    fa, fb = np.median(fit["refined"]), np.median(fit["grid+resonances"])
    print(f"semisub fit_radiation (serial): refined {fa:.2f} s, grid+resonances {fb:.2f} s, "
          f"ratio {fa / fb:.3f} (median of {reps}, interleaved)")
    gain = np.array(peaks["refined"]) / np.array(peaks["grid+resonances"])
    print(f"peak found, refined / grid+resonances: min {gain.min():.6f} max {gain.max():.6f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
