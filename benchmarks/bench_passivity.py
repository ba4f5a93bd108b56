"""Exact MIMO passivity test against the dense-grid scan it replaces, and the cost of enforcing it.

Run: ``python benchmarks/bench_passivity.py``. Prints wall times on the semisub (MSS data) of

- check_passivity (exact over 0 < ω < ∞) of the per-coupling MIMO model;
- the grid test it replaces: λ_min(K̂ + K̂^H) on 4000 log-spaced points in 1e-4…1e3 rad/s
  (a sample: it can miss narrow bands between points and says nothing beyond the grid);
- enforce_radiation_passivity (residues, then common poles where residues cost > 10 %, then
  out-of-band states with a shared cost for groups still above it).
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

import cummins
from cummins.identify import fit_radiation
from cummins.realize import radiation_model
from cummins.validate.passivity import check_passivity, enforce_radiation_passivity

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "mss" / "semisub" / "semisub.1"


def best_of(f, k=3):
    ts = []
    for _ in range(k):
        t = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t)
    return min(ts), out


def main() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(DATA)
        fit = fit_radiation(hydro)
    model = radiation_model(fit)
    t_exact, rep = best_of(lambda: check_passivity(model))
    w = np.geomspace(1e-4, 1e3, 4000)

    def grid():
        H = model.frequency_response(w)
        return np.linalg.eigvalsh(H + np.conj(np.swapaxes(H, 1, 2)))[:, 0].min()

    t_grid, lam = best_of(grid)
    t_enf, new = best_of(lambda: enforce_radiation_passivity(fit, hydro), k=1)
    print(f"semisub per-coupling model: {model.n_states} states")
    print(f"  exact check_passivity   {t_exact * 1e3:8.1f} ms  passive={rep.passive}, "
          f"{len(rep.bands)} bands, worst {rep.margin:.2e}")
    print(f"  4000-point grid scan    {t_grid * 1e3:8.1f} ms  min eig {lam:.3e} (ratio exact/grid "
          f"{t_exact / t_grid:.2f})")
    print(f"  enforce (MIMO)          {t_enf:8.2f} s   passive={check_passivity(new).passive}, "
          f"states {radiation_model(new).n_states}")


if __name__ == "__main__":
    main()
