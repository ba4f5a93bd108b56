"""The default model of the IEA 15 MW UMaine semi against the SS_Fitting file shipped with it.

Run: ``.venv/bin/python benchmarks/bench_iea_semi.py [DATA_DIR] [--max-order N]
[--orders 20,30,40]`` (default: the
shared copy, ``../shared/data/iea15_umainesemi`` beside the repository; the default order cap
20). The data folder holds WAMIT 7.3's
``.1`` (100 frequencies, 0.05-5 rad/s, irregular frequencies not removed) and the HydroDyn
``.ss`` made by OpenFAST's SS_Fitting from the same data (60 states). For every coupling the
table gives relerrK (eq. 53-style, ‖K − K̂‖/‖K‖ over the frequencies given) of both models on
every frequency of the data, and of the cummins model on the frequencies it kept, beside the
states each uses, and K̂(t) against K(t) of the data with its tail (eq. 29) for both models:
max_t |K − K̂| / max_t |K| over 0 … 2π/ω_min on the frequencies cummins kept, beside the
tolerance of :func:`cummins.validate.metrics.kernel_agreement` for the cummins model; then the
fit's wall time; with ``--orders``, the relerrK of every coupling that missed its tolerance when
fitted at each of those orders (what its data would take). rho/g/ULEN are those of the
data's ``.out.wamit`` (README there): 1025 kg/m³, 9.80665 m/s², 1 m.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

import cummins
from cummins.io.hydrodyn import read_hydrodyn_ss
from cummins.kernels import impulse_response, kernel_response, retardation_function

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT.parent / "shared" / "data" / "iea15_umainesemi"


def _relerr(K: np.ndarray, Kh: np.ndarray) -> float:
    return float(np.linalg.norm(K - Kh) / np.linalg.norm(K))


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    max_order = 20
    if "--max-order" in argv:
        k = argv.index("--max-order")
        max_order = int(argv[k + 1])
        del argv[k:k + 2]
    orders: list[int] = []
    if "--orders" in argv:
        k = argv.index("--orders")
        orders = [int(x) for x in argv[k + 1].split(",")]
        del argv[k:k + 2]
    folder = Path(argv[0]) if argv else DEFAULT
    if not folder.is_dir():
        print(f"no data folder {folder}", file=sys.stderr)
        return 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        ds = cummins.read_hydro(folder / "IEA-15-240-RWT-UMaineSemi.1", rho=1025.0,
                                g=9.80665, ulen=1.0)
    t0 = time.perf_counter()
    fit = cummins.fit_radiation(ds, max_order=max_order)
    dt = time.perf_counter() - t0
    peer = read_hydrodyn_ss(folder / "IEA-15-240-RWT-UMaineSemi.ss")
    w = ds["omega"].values
    names = [str(d) for d in ds["influenced_dof"].values]
    # the peer's transfer matrix C (jω − A)⁻¹ B on the data's frequencies (μ = C x, B on ξ̇)
    A, B, C = peer.A, peer.B, peer.C
    eye = np.eye(A.shape[0])
    H = np.stack([C @ np.linalg.solve(1j * x * eye - A, B) for x in w])
    per_dof = peer.info.get("states_per_dof")
    print(f"IEA 15 MW UMaine semi, {w.size} frequencies {w.min():.3g}-{w.max():.3g} rad/s")
    head = (f"{'coupling':<14} {'cummins n':>9} {'relerrK kept':>12} {'relerrK all':>11} "
            f"{'peer relerrK all':>16} {'peer states':>11} {'K(t) err (tol)':>15} "
            f"{'peer K(t) err':>13}  requirements")
    print(head)
    print("-" * len(head))
    for (i, j), c in fit.couplings.items():
        a, b = names.index(i), names.index(j)
        K = kernel_response(w, ds["added_mass"].values[:, a, b],
                            ds["radiation_damping"].values[:, a, b],
                            float(ds["added_mass_inf"].values[a, b]))
        kp = H[:, peer.dofs.index(i), peer.dofs.index(j)]
        peer_err = _relerr(K, kp) if np.any(kp != 0) else float("nan")
        pst = per_dof[a] if (a == b and per_dof is not None) else 0
        ok = "met" if c.info.get("requirements_met") else "NOT met: " + "; ".join(
            c.info.get("requirements_not_met") or [])
        kt = c.info["kernel_time"]
        # the peer's K̂(t) = C e^{At} B on the same times and against the same K(t)
        t = np.linspace(0.0, 2.0 * np.pi / c.omega.min(), 1001)
        Bk = ds["radiation_damping"].sel(influenced_dof=i, radiating_dof=j)
        Kt = retardation_function((c.omega, Bk.sel(omega=c.omega).values), t, tail=True)
        Kp = impulse_response((A, B, C), t)[:, peer.dofs.index(i), peer.dofs.index(j)]
        peer_kt = float(np.abs(Kt - Kp).max() / np.abs(Kt).max())
        print(f"{i + '–' + j:<14} {c.order:>9d} {c.metrics['relerrK']:>12.2%} "
              f"{c.info['metrics_all_band']['relerrK']:>11.2%} "
              f"{'(not modelled)' if np.isnan(peer_err) else format(peer_err, '.2%'):>16} "
              f"{pst:>11d} {kt['max_error']:>7.1%} ({kt['tolerance']:.1%})"
              f"{'' if np.isnan(peer_err) else format(peer_kt, '.1%'):>13}  {ok}")
    sk = fit.options.get("negligible_couplings") or []
    print(f"states: cummins {fit.total_order} ({len(fit.couplings)} couplings; "
          f"{len(sk)} skipped as symmetry-zero noise: {', '.join('–'.join(p) for p in sk)}), "
          f"peer {A.shape[0]}")
    print(f"fit time {dt:.1f} s (workers='auto', max_order={max_order})")
    if orders:
        _capacity(ds, fit, orders)
    return 0


def _capacity(ds: object, fit: object, orders: list[int]) -> None:
    """relerrK of each coupling that missed its tolerance, fitted at the given orders (the
    per-coupling passivity still enforced): how many states its data would need."""
    print(f"\nrelerrK at fixed order (couplings that missed the tolerance): {orders}")
    for key, c in fit.couplings.items():  # type: ignore[attr-defined]
        if c.info.get("requirements_met"):
            continue
        errs = []
        for n in orders:
            f = cummins.fit_coupling(ds, *key, order=n)  # type: ignore[arg-type]
            errs.append(f"{n}: {f.metrics['relerrK']:.2%}")
        print(f"{key[0] + '–' + key[1]:<14} " + ", ".join(errs))


if __name__ == "__main__":
    raise SystemExit(main())
