"""Per-coupling CPU time of cummins against scikit-rf's ``VectorFitting`` on the same data.

Run: ``.venv/bin/python benchmarks/bench_vf.py --skrf-python /tmp/venv-skrf/bin/python
[--repeat 5]`` where the given interpreter has scikit-rf installed (a separate venv: cummins
does not depend on it). For every non-zero coupling of the semisub (tests/data/mss, A∞ known)
cummins fits the coupling with the default settings (``fit_coupling``: automatic order, every
constraint: zero at s = 0, relative degree one, stability, passivity of the diagonals, peak
guard); scikit-rf then fits K(jω) with the same number of poles (``vector_fit`` with
n // 2 complex pairs and n mod 2 real poles, no constant or proportional term: none of the
cummins constraints). Printed: the CPU time of each (median of ``--repeat``, each in its own
process after a warm-up fit), their ratio and the relerrK of each on the fitted points.
With ``--iea --orders 20,30,40``: the IEA 15 MW semi, and instead of times the relerrK of
scikit-rf at each of those orders for every coupling the cummins default missed its
tolerance on (how many poles those data take without any constraint).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

import cummins
from cummins.identify import fit_coupling
from cummins.kernels import kernel_response

ROOT = Path(__file__).resolve().parents[1]
IEA = ROOT.parent / "shared" / "data" / "iea15_umainesemi" / "IEA-15-240-RWT-UMaineSemi.1"

_SKRF = r"""
import json, sys, time, warnings
import numpy as np
from skrf import Frequency, Network
from skrf.vectorFitting import VectorFitting
d = np.load(sys.argv[1])
w, K, n, repeat = d["w"], d["K"], int(d["n"]), int(sys.argv[2])
scale = float(np.abs(K).max())
net = Network(frequency=Frequency.from_f(w / (2 * np.pi), unit="hz"),
                   s=(K / scale).reshape(-1, 1, 1))
def fit():
    vf = VectorFitting(net)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        vf.vector_fit(n_poles_real=n % 2, n_poles_cmplx=n // 2, fit_constant=False,
                      fit_proportional=False, enforce_dc=False)
    return vf
fit()  # warm-up
cpu = []
for _ in range(repeat):
    c0 = time.process_time(); vf = fit(); cpu.append(time.process_time() - c0)
Kh = vf.get_model_response(0, 0, freqs=w / (2 * np.pi)) * scale
print(json.dumps({"cpu": cpu, "relerrK": float(np.linalg.norm(K - Kh) / np.linalg.norm(K))}))
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skrf-python", required=True, help="a Python with scikit-rf installed")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--iea", action="store_true",
                    help="the IEA 15 MW semi (../shared/data/iea15_umainesemi) instead")
    ap.add_argument("--orders", default="",
                    help="comma-separated orders: relerrK of scikit-rf at each, on the data "
                         "cummins kept, for every coupling that missed its tolerance (no timing)")
    args = ap.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        ds = (cummins.read_hydro(IEA, rho=1025.0, g=9.80665, ulen=1.0) if args.iea
              else cummins.read_hydro(ROOT / "tests/data/mss/semisub/semisub.1"))
    if args.orders:
        return _capacity(ds, args.skrf_python, [int(x) for x in args.orders.split(",")])
    names = [str(d) for d in ds["influenced_dof"].values]
    fit = cummins.fit_radiation(ds, workers=1)  # warm-up, and the couplings fitted
    print(f"{'coupling':<14} {'n':>3} {'cummins CPU':>12} {'relerrK':>8} {'skrf VF CPU':>12} "
          f"{'relerrK':>8} {'ratio':>6}")
    tot_c = tot_v = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for (i, j) in fit.couplings:
            cpu = []
            for _ in range(args.repeat):
                c0 = time.process_time()
                cf = fit_coupling(ds, i, j)
                cpu.append(time.process_time() - c0)
            a, b = names.index(i), names.index(j)
            w = cf.omega
            sel = np.isin(ds["omega"].values, w)
            K = kernel_response(w, ds["added_mass"].values[sel, a, b],
                                ds["radiation_damping"].values[sel, a, b], cf.added_mass_inf)
            f = Path(tmp) / "k.npz"
            np.savez(f, w=w, K=K, n=cf.order)
            out = subprocess.run([args.skrf_python, "-c", _SKRF, str(f), str(args.repeat)],
                                 capture_output=True, text=True, check=True)
            v = json.loads(out.stdout.strip().splitlines()[-1])
            tc, tv = statistics.median(cpu), statistics.median(v["cpu"])
            tot_c += tc
            tot_v += tv
            print(f"{i + '–' + j:<14} {cf.order:>3d} {tc * 1e3:>9.1f} ms "
                  f"{cf.metrics['relerrK']:>8.3%} {tv * 1e3:>9.1f} ms {v['relerrK']:>8.3%} "
                  f"{tc / tv:>5.2f}x")
    print(f"{'sum':<14} {'':>3} {tot_c * 1e3:>9.1f} ms {'':>8} {tot_v * 1e3:>9.1f} ms {'':>8} "
          f"{tot_c / tot_v:>5.2f}x  (cummins CPU / scikit-rf CPU)")
    return 0


def _capacity(ds: Any, skrf_python: str, orders: list[int]) -> int:
    """relerrK of scikit-rf's vector fitting at each order on the frequencies cummins kept,
    for the couplings whose default cummins fit missed its tolerance: how many poles the data
    take without any of the cummins constraints."""
    names = [str(d) for d in ds["influenced_dof"].values]
    fit = cummins.fit_radiation(ds)
    print(f"scikit-rf relerrK at fixed order {orders} (cummins default order and relerrK)")
    with tempfile.TemporaryDirectory() as tmp:
        for (i, j), cf in fit.couplings.items():
            if cf.info.get("requirements_met"):
                continue
            a, b = names.index(i), names.index(j)
            w = cf.omega
            sel = np.isin(ds["omega"].values, w)
            K = kernel_response(w, ds["added_mass"].values[sel, a, b],
                                ds["radiation_damping"].values[sel, a, b], cf.added_mass_inf)
            errs = []
            for n in orders:
                f = Path(tmp) / "k.npz"
                np.savez(f, w=w, K=K, n=n)
                out = subprocess.run([skrf_python, "-c", _SKRF, str(f), "1"],
                                     capture_output=True, text=True, check=True)
                err = json.loads(out.stdout.strip().splitlines()[-1])["relerrK"]
                errs.append(f"{n}: {err:.2%}")
            head = f"{i + '–' + j:<14} ({cf.order}: {cf.metrics['relerrK']:.2%})"
            print(head + "  " + ", ".join(errs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
