"""The exact MIMO passivity test, and the cost of the MIMO passivity step on every shared vessel.

Run: ``python benchmarks/bench_passivity.py [vessel ...] [--no-baseline] [--repeat K]``
(vessels: semisub, barge, fpso, twocyl, iea; default all). ``--repeat K`` only times the
per-coupling fit and the MIMO step, alternated K times, and compares the fastest of each (on a
machine shared with other work a single timing of either can be several times too long).
Otherwise it prints

- on the semisub: check_passivity (exact over 0 < ω < ∞) of the per-coupling model against the
  grid test it replaces, λ_min(K̂ + K̂^H) on 4000 log-spaced points in 1e-4…1e3 rad/s (a
  sample: it can miss narrow bands between points and says nothing beyond the grid);
- per vessel, in one run and in this order: the per-coupling fit (``fit_radiation``, default
  options but ``passivity="diagonal"``: the step before the MIMO one), the baseline MIMO step
  (``enforce_radiation_passivity``: residues, common-pole refits, out-of-band states), the
  fast residue perturbation (``perturb_residues``) and what ``passivity="mimo"`` runs
  (``apply_mimo_passivity``: the fast method, a common-pole refit, the baseline only for
  groups neither serves within 10 % relerrK). For each: wall time and its
  ratio to the fit's, states of the MIMO model, the worst relerrK ratio over the couplings,
  the exact verdict, and the smallest eigenvalue of the DOF-scaled K̂ + K̂^H on a dense grid
  (4000 log points in 1e-4…1e3 rad/s, every data frequency and every pole's resonance),
  which must not be negative beyond roundoff when the exact test says passive.

Times are wall-clock on whatever else the machine runs; compare the ratios, which come from
the same run.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

import cummins
from cummins.identify import fit_radiation
from cummins.identify.enforce_mimo import enforce_radiation_passivity
from cummins.identify.mimo_step import apply_mimo_passivity
from cummins.identify.perturb import perturb_residues
from cummins.realize import radiation_model
from cummins.validate.passivity import check_passivity

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
SHARED = ROOT.parent / "shared" / "data"
VESSELS = {
    "semisub": (DATA / "mss" / "semisub" / "semisub.1", {}),
    "barge": (DATA / "capytaine" / "barge_6dof_deep.nc", {}),
    # fpso.out carries no rho/g/ULEN (MSS README: 1025 kg/m^3, 9.81 m/s^2, ULEN = 1 m)
    "fpso": (DATA / "mss" / "fpso" / "fpso.1", {"rho": 1025.0, "g": 9.81, "ulen": 1.0}),
    "twocyl": (DATA / "capytaine" / "two_cylinders_deep.nc", {}),
    "iea": (SHARED / "iea15_umainesemi" / "IEA-15-240-RWT-UMaineSemi.1", {}),
}


def best_of(f, k=3):
    ts = []
    for _ in range(k):
        t = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t)
    return min(ts), out


def timed(f, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = time.perf_counter()
        out = f(*args, **kw)
        return time.perf_counter() - t, out


def dense_grid_min(model, fit) -> float:
    """Smallest eigenvalue of S (K̂ + K̂^H) S, S = diag(max_ω |K̂_ii|)^(-1/2), on a dense grid."""
    w = [np.geomspace(1e-4, 1e3, 4000)]
    for cf in fit.couplings.values():
        w.append(cf.omega)
        p = cf.poles
        w.append(np.abs(p.imag[p.imag > 0]))
    w = np.unique(np.concatenate(w))
    w = w[w > 0]
    H = model.frequency_response(w)
    p = np.abs(np.diagonal(H, axis1=1, axis2=2)).max(axis=0)
    p[p <= 0] = 1.0
    s = 1.0 / np.sqrt(p)
    Hs = s[None, :, None] * H * s[None, None, :]
    return float(np.linalg.eigvalsh(Hs + np.conj(np.swapaxes(Hs, 1, 2)))[:, 0].min())


def row(label, t, t_fit, fit, new):
    m = radiation_model(new)
    worst_k, worst = None, 0.0
    for k, cf in new.couplings.items():
        r = cf.metrics["relerrK"] / fit[k].metrics["relerrK"]
        if r > worst:
            worst_k, worst = k, r
    rep = check_passivity(m)
    print(f"  {label:22s} {t:7.2f} s  x{t / t_fit:5.2f} of the fit  states {m.n_states:4d}  "
          f"worst relerrK x{worst:.3f} ({worst_k[0]},{worst_k[1]})  passive={rep.passive}  "
          f"dense-grid min {dense_grid_min(m, new):+.2e}")


def semisub_exact_vs_grid() -> None:
    path, kw = VESSELS["semisub"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(path, **kw)
        fit = fit_radiation(hydro, passivity="diagonal")
    model = radiation_model(fit)
    t_exact, rep = best_of(lambda: check_passivity(model))
    w = np.geomspace(1e-4, 1e3, 4000)

    def grid():
        H = model.frequency_response(w)
        return np.linalg.eigvalsh(H + np.conj(np.swapaxes(H, 1, 2)))[:, 0].min()

    t_grid, lam = best_of(grid)
    print(f"semisub per-coupling model: {model.n_states} states")
    print(f"  exact check_passivity   {t_exact * 1e3:8.1f} ms  passive={rep.passive}, "
          f"{len(rep.bands)} bands, worst {rep.margin:.2e}")
    print(f"  4000-point grid scan    {t_grid * 1e3:8.1f} ms  min eig {lam:.3e} (ratio exact/grid "
          f"{t_exact / t_grid:.2f})")


def repeated(names: list[str], k: int) -> None:
    """--repeat K: per vessel, K alternations of the per-coupling fit and the MIMO step; the
    fastest of each (the one least disturbed by whatever else the machine runs) and their
    ratio."""
    for name in names:
        path, kw = VESSELS[name]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            hydro = cummins.read_hydro(path, **kw)
        tf, tm = [], []
        for _ in range(k):
            t, fit = timed(fit_radiation, hydro, passivity="diagonal")
            tf.append(t)
            t, new = timed(apply_mimo_passivity, fit, hydro)
            tm.append(t)
        print(f"{name}: fit best {min(tf):.2f} s of {k} ({', '.join(f'{x:.2f}' for x in tf)}), "
              f"MIMO step best {min(tm):.2f} s ({', '.join(f'{x:.2f}' for x in tm)}): "
              f"x{min(tm) / min(tf):.2f} of the fit")
        row("passivity='mimo' step", min(tm), min(tf), fit, new)
        sys.stdout.flush()


def main(argv: list[str]) -> None:
    baseline = "--no-baseline" not in argv
    names = [a for a in argv if not a.startswith("-")] or list(VESSELS)
    if "--repeat" in argv:
        k = int(argv[argv.index("--repeat") + 1])
        names = [a for a in names if a in VESSELS] or list(VESSELS)
        repeated(names, k)
        return
    semisub_exact_vs_grid()
    for name in names:
        path, kw = VESSELS[name]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            hydro = cummins.read_hydro(path, **kw)
        t_fit, fit = timed(fit_radiation, hydro, passivity="diagonal")
        m0 = radiation_model(fit)
        print(f"{name}: per-coupling fit {t_fit:.2f} s, {m0.n_states} states, "
              f"passive={check_passivity(m0).passive}")
        if baseline:
            t, new = timed(enforce_radiation_passivity, fit, hydro)
            row("baseline (main)", t, t_fit, fit, new)
        t, res = timed(perturb_residues, fit, hydro, on_failure="warn")
        row("residue perturbation", t, t_fit, fit, res.fit)
        t, new = timed(apply_mimo_passivity, fit, hydro)
        row("passivity='mimo' step", t, t_fit, fit, new)
        print(f"    method per group: {new.options.get('mimo_method')}")
        sys.stdout.flush()


if __name__ == "__main__":
    main(sys.argv[1:])
