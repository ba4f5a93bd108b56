"""The zero search of the exact passivity test: one real shift-and-invert eigenproblem against
the QZ algorithm on the whole pencil, on the models the MIMO step tests.

Run: ``python benchmarks/bench_zero_search.py [vessel ...] [--repeat K]`` (vessels of
``bench_passivity.py``; default twocyl). Per vessel, every (A, B, C) that
``find_bands`` sees during ``apply_mimo_passivity`` (one process, one BLAS thread) is recorded;
then, per model and alternately K times (default 5), ``find_bands`` with the shift-and-invert
and with QZ (the shift disabled), the fastest of each. Prints per model size the two times and
their ratio, and the models whose verdict, band count or band edges (to 1e-4 relative) differ.
"""

from __future__ import annotations

import collections
import sys
import time
import warnings

import numpy as np
from bench_passivity import VESSELS
from threadpoolctl import threadpool_limits

import cummins
import cummins.identify.perturb as perturb
import cummins.validate.passivity as vp
from cummins.identify import fit_radiation
from cummins.identify.mimo_step import apply_mimo_passivity


def recorded(name: str) -> list[tuple[np.ndarray, ...]]:
    path, kw = VESSELS[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(path, **kw)
        fit = fit_radiation(hydro, passivity="diagonal", workers=1)
    out = []
    orig = vp.find_bands

    def spy(A, B, C, **kw):
        out.append((A.copy(), B.copy(), C.copy()))
        return orig(A, B, C, **kw)

    vp.find_bands = perturb.find_bands = spy
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            apply_mimo_passivity(fit, hydro, workers=1)
    finally:
        vp.find_bands = perturb.find_bands = orig
    return out


def timed(A, B, C, k: int, qz: bool) -> tuple[float, list]:
    shift = vp._shift_invert_eigvals
    if qz:
        vp._shift_invert_eigvals = lambda M, n: None
    try:
        best, bands = np.inf, []
        for _ in range(k):
            t = time.perf_counter()
            bands = vp.find_bands(A, B, C, rtol=vp.RTOL, refine=False)[0]
            best = min(best, time.perf_counter() - t)
        return best, bands
    finally:
        vp._shift_invert_eigvals = shift


def same(a: list, b: list) -> bool:
    return len(a) == len(b) and all(
        np.isclose(x.lo, y.lo, rtol=1e-4, atol=1e-9)
        and (x.hi == y.hi or np.isclose(x.hi, y.hi, rtol=1e-4)) for x, y in zip(a, b, strict=True))


def main(argv: list[str]) -> None:
    k = int(argv[argv.index("--repeat") + 1]) if "--repeat" in argv else 5
    names = [a for a in argv if a in VESSELS] or ["twocyl"]
    with threadpool_limits(limits=1):
        for name in names:
            agg: dict = collections.defaultdict(lambda: [0, 0.0, 0.0])
            differ = 0
            models = recorded(name)
            for A, B, C in models:
                t_si, b_si = timed(A, B, C, k, qz=False)
                t_qz, b_qz = timed(A, B, C, k, qz=True)
                differ += not same(b_si, b_qz)
                row = agg[A.shape[0]]
                row[0] += 1
                row[1] += t_si
                row[2] += t_qz
            print(f"{name}: {len(models)} models, {differ} with other bands")
            for n, (c, a, b) in sorted(agg.items()):
                print(f"  {n:4d} states x{c:3d}: shift-invert {a / c * 1e3:6.1f} ms, "
                      f"QZ {b / c * 1e3:6.1f} ms (x{a / b:.2f})")
            sys.stdout.flush()


if __name__ == "__main__":
    main(sys.argv[1:])
