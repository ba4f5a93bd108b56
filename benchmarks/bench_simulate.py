"""Benchmark: state-space simulation against direct convolution, barge in 6 DOF, 1 h at dt = 0.05 s.

Measured in the same run on the same machine, with the same excitation (JONSWAP Hs = 3 m,
Tp = 9 s, head seas) and the same M, A∞, G and a soft mooring:

- state space: :func:`cummins.timedomain.simulate` (exact FOH discretisation, batched
  propagation), radiation model from :func:`cummins.fit_radiation` (package defaults);
- direct convolution: :func:`cummins.timedomain.simulate_convolution` with K(t) from the data
  (9) and the tail (29), vectorised over the 6 DOFs (one (6 × 6m) product per step), the
  couplings that are zero by symmetry dropped, and the kernel truncated where every K_ij(t)
  has decayed below 1e-3 of sqrt(peak_ii peak_jj) (the duration is printed).

Prints the speed ratio (issue 5 aims at ≥ 100×; the paper cites 40-80×), the real-time factor of
the state-space run (aim ≥ 10 000×) and the RMS difference of the two responses per DOF.

Run: ``.venv/bin/python benchmarks/bench_simulate.py [--repeat 3]``
"""

from __future__ import annotations

import os

# Both methods on one core each (set before numpy loads its BLAS): the comparison is core for
# core, and on a shared 2-core machine a threaded BLAS only adds contention.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import cummins  # noqa: E402
from cummins.errors import HydroDataWarning  # noqa: E402
from cummins.timedomain import (  # noqa: E402
    cummins_model,
    simulate,
    simulate_convolution,
    wave_excitation,
)

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "capytaine" / "barge_6dof_deep.nc"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3600.0, help="simulated time [s]")
    ap.add_argument("--dt", type=float, default=0.05, help="time step [s]")
    ap.add_argument("--repeat", type=int, default=5, help="state-space repetitions (best is kept)")
    args = ap.parse_args(argv)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)  # the barge's known 1-2 % B asymmetry
        hydro = cummins.read_hydro(DATA)
    t0 = time.perf_counter()
    fit = cummins.fit_radiation(hydro)
    t_fit = time.perf_counter() - t0
    # a soft mooring (natural periods 100 s in surge, sway and yaw), so that the horizontal
    # motions stay bounded and the comparison is not about a free drift
    base = cummins_model(fit, hydro)
    mt = np.diag(base.mass + base.added_mass_inf)
    k_moor = np.zeros(6)
    for k in (0, 1, 5):
        k_moor[k] = mt[k] * (2 * np.pi / 100.0) ** 2
    model = cummins_model(fit, hydro, extra_stiffness=np.diag(k_moor))
    t = np.arange(0.0, args.duration + args.dt / 2, args.dt)
    force = wave_excitation(hydro, t, hs=3.0, tp=9.0, heading=0.0, seed=2009)

    ss_times = []
    for _ in range(max(1, args.repeat)):
        t0 = time.perf_counter()
        ss = simulate(model, t, force=force, hold="foh")
        ss_times.append(time.perf_counter() - t0)
    t_ss = min(ss_times)

    t0 = time.perf_counter()
    cv = simulate_convolution(hydro, t, model=model, force=force)
    t_cv = time.perf_counter() - t0

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"barge 6 DOF, {args.duration:.0f} s at dt = {args.dt} s ({t.size} steps); "
          f"{os.cpu_count()} cores, load average {load:.1f}, BLAS threads "
          f"{os.environ.get('OPENBLAS_NUM_THREADS')}")
    nr = model.radiation.n_states
    print(f"  radiation model: {nr} states from {len(fit.couplings)} couplings "
          f"(fit_radiation {t_fit:.1f} s); Cummins state space {model.n_states} states")
    print(f"  convolution kernel: {cv.attrs['kernel_duration']:.2f} s "
          f"({int(round(cv.attrs['kernel_duration'] / args.dt)) + 1} samples, "
          f"tolerance {cv.attrs['kernel_tolerance']})")
    every = ", ".join(f"{x * 1e3:.1f}" for x in ss_times)
    print(f"  state space  : {t_ss * 1e3:9.1f} ms (best of {len(ss_times)}; all {every} ms)")
    print(f"  convolution  : {t_cv * 1e3:9.1f} ms")
    print(f"  speed ratio  : {t_cv / t_ss:9.1f} x   (aim >= 100)")
    print(f"  real time    : {args.duration / t_ss:9.0f} x   (aim >= 10000)")
    print("  RMS difference state space vs convolution, per DOF (relative to the response RMS):")
    for d in model.dofs:
        a = ss.displacement.sel(dof=d).values
        b = cv.displacement.sel(dof=d).values
        r = np.sqrt(np.mean(b**2))
        if r < 1e-9 * max(1.0, float(np.abs(ss.displacement.values).max())):
            print(f"    {d:6s} no response (head seas, symmetric hull)")
            continue
        rel = np.sqrt(np.mean((a - b) ** 2)) / r
        unit = "rad" if d in ("Roll", "Pitch", "Yaw") else "m  "
        print(f"    {d:6s} rms {r:10.4g} {unit}  diff {rel:8.3%}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
