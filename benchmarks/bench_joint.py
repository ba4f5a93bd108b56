"""Benchmark: whole-vessel joint A∞ identification (section 9) next to the A∞-known fit.

For the FPSO and the semi-submersible (WAMIT, tests/data/mss), every non-zero coupling is fitted
twice in-process with the default settings: once with the data's A∞ (``ainf="data"``) and once
with A∞ hidden and estimated jointly (``ainf="estimate"``). Printed: wall and CPU time of each,
their ratio, and the accuracy of the estimated diagonal A∞ against WAMIT's.

Run: ``.venv/bin/python benchmarks/bench_joint.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

import cummins
from cummins.identify import fit_radiation
from cummins.identify.joint import added_mass_inf_matrix, check_added_mass_inf

DATA = Path(__file__).resolve().parent.parent / "tests" / "data" / "mss"
VESSELS = {
    "semisub": DATA / "semisub" / "semisub.1",
    "fpso": DATA / "fpso" / "fpso.1",
}


def _timed(fn, repeat):
    best_wall, best_cpu, out = np.inf, np.inf, None
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best_wall = min(best_wall, time.perf_counter() - w0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return out, best_wall, best_cpu


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="best of N runs (default 1)")
    args = ap.parse_args(argv)
    # warm up imports (scipy.optimize for the passivity enforcement) outside the timing
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(VESSELS["semisub"], rho=1025.0, g=9.81, ulen=1.0)
        fit_radiation(hydro, couplings=[("Heave", "Heave")])
    print(f"{'vessel':8s} {'couplings':>9s} {'A∞ known [s]':>13s} {'joint [s]':>10s} "
          f"{'ratio':>6s} {'CPU ratio':>9s}  diagonal |Â∞/A∞ − 1| [%]")
    for name, path in VESSELS.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            hydro = cummins.read_hydro(path, rho=1025.0, g=9.81, ulen=1.0)
            hidden = hydro.drop_vars("added_mass_inf")
            known, tk, ck = _timed(
                lambda hydro=hydro: fit_radiation(hydro, ainf="data"), args.repeat
            )
            joint, tj, cj = _timed(
                lambda hidden=hidden: fit_radiation(hidden, ainf="estimate"), args.repeat
            )
        truth = hydro["added_mass_inf"].values
        dofs = list(joint.dofs)
        errs = []
        for d in dofs:
            f = joint.get(d, d)
            if f is not None:
                k = dofs.index(d)
                errs.append(f"{d[:2]} {100 * abs(f.added_mass_inf / truth[k, k] - 1):.2f}")
        chk = check_added_mass_inf(added_mass_inf_matrix(joint, warn=False), dofs)
        print(f"{name:8s} {len(joint.couplings):9d} {tk:13.2f} {tj:10.2f} {tj / tk:6.1f} "
              f"{cj / ck:9.1f}  {', '.join(errs)}; A∞ PD: {chk['positive_definite']}")
        wd = sum(bool(f.info.get("ainf_well_determined")) for f in joint.couplings.values())
        print(f"{'':8s} well-determined A∞: {wd} of {len(joint.couplings)} couplings; "
              f"known-A∞ fit {len(known.couplings)} couplings")
    print("MATLAB toolbox (MSS FDI under Octave, A∞ known): semisub 7.3 s, FPSO 12.6 s for the "
          "whole vessel; its joint mode fails on 7 of 8 semisub couplings")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
