"""HydroDyn's driver with the cummins .ss (RdtnMod = 2) against its own convolution (RdtnMod = 1).

Run: ``.venv/bin/python benchmarks/bench_hydrodyn.py [--repeat 3] [--cases semisub barge iea]``.
For each vessel: one deck (``../shared/clients/openfast-hydrodyn/example_deck``), one prescribed
in-band multi-sine motion (8 data frequencies in 0.2–1.3 rad/s, 300 s after a 20 s ramp), and
the driver run with RdtnMod = 0, 1, 2 (and, for the IEA semi, the peer's SS_Fitting ``.ss``
shipped with the data). Prints the median wall time of each run (the runs alternate, so they
see the same machine state) and the RMS error of the memory force B1Rdt*(m) − B1Rdt*(0) per DOF
against the steady state computed from the data's own K(jω), over the last 150 s.

The cummins file is written for RdtnDT = 0.05 s; a model the step check refuses there is
written, and run, at the largest step the check allows (printed).
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import cummins

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from clients.hydrodyn_deck import (  # noqa: E402
    Platform,
    driver_problem,
    rdt_channels,
    run_driver,
    write_deck,
    write_motion,
)
from clients.steady import data_kernel, in_band_sine, rms_error  # noqa: E402

IEA = ROOT / ".." / "shared" / "data" / "iea15_umainesemi" / "IEA-15-240-RWT-UMaineSemi"
T_END, WINDOW, RAMP = 300.0, 150.0, 20.0


def _case(name: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        if name == "semisub":
            src = ROOT / "tests/data/mss/semisub"
            ds = cummins.read_hydro(src / "semisub.1")
            files = {e: src / f"semisub.{e}" for e in ("1", "3", "hst")}
            return ds, files, [50713.9], None
        if name == "barge":
            ds = cummins.read_hydro(ROOT / "tests/data/capytaine/barge_6dof_deep.nc")
            src = ROOT / "tests/data/wamit_from_capytaine"
            files = {e: src / f"barge.{e}" for e in ("1", "3", "hst")}
            return ds, files, [8000.0], None
        if name == "iea":
            ds = cummins.read_hydro(IEA.with_suffix(".1"), rho=1025.0, g=9.80665, ulen=1.0)
            files = {e: IEA.with_suffix(f".{e}") for e in ("1", "3", "hst")}
            return ds, files, [20132.0], IEA.with_suffix(".ss")
    raise SystemExit(f"unknown case {name}")


def _fit(ds):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        return cummins.fit_radiation(ds)


def bench(name: str, repeat: int, work: Path) -> None:
    ds, files, vol, peer = _case(name)
    fit = _fit(ds)
    ss = work / f"{name}.ss"
    dt = 0.05
    try:
        cummins.write_hydrodyn_ss(fit, ss, dt=dt)
        note = "written for RdtnDT = 0.05 s"
    except cummins.ModelError as exc:
        poles = np.linalg.eigvals(cummins.radiation_model(fit).A)
        from cummins.io.hydrodyn import abm4_max_step

        h = float(abm4_max_step(poles).min())
        e = 10.0 ** (np.floor(np.log10(h)) - 2)
        dt = float(np.floor(h / e) * e)  # 3 significant digits, rounded down
        cummins.write_hydrodyn_ss(fit, ss, dt=dt)
        note = (f"refused at 0.05 s ({str(exc).split(': ', 2)[-1][:160]}...); written and run "
                f"at RdtnDT = {dt:g} s")
    n = int(round(T_END / dt))
    t = np.arange(n + 1) * dt
    ms = in_band_sine(ds, (0.2, 1.3), 8, 1.0, 0.01, ramp=RAMP)
    q, qd, qdd = ms.motion(t)
    modes = {"RdtnMod=0": (0, ss), "RdtnMod=1 (convolution)": (1, ss),
             "RdtnMod=2 cummins .ss": (2, ss)}
    if peer is not None:
        modes["RdtnMod=2 peer SS_Fitting .ss"] = (2, peer)
    plat_kw = dict(rho=float(ds.attrs["rho"]), g=float(ds.attrs["g"]),
                   depth=float(ds.attrs.get("water_depth", np.inf)), volume=vol)
    decks = {}
    for label, (mod, ssf) in modes.items():
        d = work / name / label.replace(" ", "_").replace("=", "").replace("(", "").replace(")", "")
        plat = Platform(files={**files, "ss": ssf}, **plat_kw)
        decks[label] = write_deck(d, plat, rdtn_mod=mod, rdtn_dt=dt, dt=dt, n_steps=n)
        write_motion(d, t, q, qd, qdd)
    times = {k: [] for k in decks}
    runs = {}
    for _ in range(repeat):
        for label, inp in decks.items():
            t0 = time.perf_counter()
            runs[label] = run_driver(inp)
            times[label].append(time.perf_counter() - t0)
    ch = rdt_channels(1)
    F = {k: np.column_stack([r.column(c) for c in ch]) for k, r in runs.items()
         if not r.problems()}
    base = runs["RdtnMod=0"]
    tt = base.column("Time")
    win = tt >= T_END - WINDOW
    ref = ms.memory_force(data_kernel(ds, ms.omega), tt)[win]
    Kfit = cummins.radiation_model(fit).frequency_response(ms.omega)
    fit_err = rms_error(ms.memory_force(Kfit, tt)[win], ref)
    print(f"\n== {name}: {cummins.read_hydrodyn_ss(ss).n_states} states; {note}")
    print(f"   motion: {ms.omega.size} frequencies {ms.omega.min():.3g}-{ms.omega.max():.3g} "
          f"rad/s, {n} steps of {dt:g} s, error over the last {WINDOW:g} s")
    print("   exact steady state of the cummins fit vs data: "
          + " ".join(f"{100 * e:5.2f}" for e in fit_err) + " %")
    print(f"   {'run':32s} {'median wall [s]':>15s}   RMS error per DOF [%] "
          f"(Surge Sway Heave Roll Pitch Yaw)")
    for label in decks:
        med = statistics.median(times[label])
        if label == "RdtnMod=0":
            print(f"   {label:32s} {med:15.2f}   (no memory force: the baseline)")
            continue
        if label not in F:
            print(f"   {label:32s} {med:15.2f}   unusable: {runs[label].problems()}")
            continue
        e = rms_error((F[label] - F["RdtnMod=0"])[win], ref)
        print(f"   {label:32s} {med:15.2f}   " + " ".join(f"{100 * x:5.2f}" for x in e)
              + f"   (max {100 * e.max():.2f})")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--cases", nargs="+", default=["semisub", "barge", "iea"])
    args = p.parse_args()
    why = driver_problem()
    if why:
        raise SystemExit(why)
    work = Path(tempfile.mkdtemp(prefix="bench_hydrodyn_"))
    try:
        print(f"cummins {cummins.__version__}; driver {driver_problem.__module__} -> "
              f"{Path(sys.modules['clients.hydrodyn_deck'].DRIVER).resolve()}")
        for name in args.cases:
            bench(name, args.repeat, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
