"""Identification speed against a frozen copy of the previous code, measured in one run.

Run: ``.venv/bin/python benchmarks/bench_speed.py --baseline DIR [--repeat 3] [--cases ...]``
where DIR is the ``src`` folder of the code to compare with (e.g. a ``git archive`` of the
previous commit: ``git archive COMMIT src | tar -x -C /tmp/base``, then ``/tmp/base/src``).

Each measurement is one subprocess that imports cummins from the given source tree, fits one
coupling of the case to warm up (imports, caches), then times ``fit_radiation(..., workers=1)``
in-process
(CPU time, ``time.process_time``: wall time on a shared machine measures the neighbours) and
reports the per-coupling orders and relerrK (and, for the joint A∞ case, Â∞ against the data's
A∞ and the well-determined flags). Baseline and current runs alternate, so both see the same
machine state; the ratio of the medians is the figure to quote. ``--cli`` also times the whole
``cummins fit semisub.1 -o m.nc`` process (wall and CPU of the child).

Cases: ``semisub`` and ``fpso`` (tests/data/mss, A∞ known), ``iea`` (the IEA 15 MW semi of the
shared data, A∞ known), ``fpso-joint`` (FPSO with A∞ hidden, ``ainf="estimate"``). The FPSO's
WAMIT files carry no rho/g/ULEN: 1025 kg/m³, 9.81 m/s², 1 m (the MSS README).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IEA = ROOT.parent / "shared" / "data" / "iea15_umainesemi" / "IEA-15-240-RWT-UMaineSemi.1"
CASES = {
    "semisub": (ROOT / "tests/data/mss/semisub/semisub.1", (1025.0, 9.81, 1.0), "data"),
    "fpso": (ROOT / "tests/data/mss/fpso/fpso.1", (1025.0, 9.81, 1.0), "data"),
    "iea": (IEA, (1025.0, 9.80665, 1.0), "data"),
    "fpso-joint": (ROOT / "tests/data/mss/fpso/fpso.1", (1025.0, 9.81, 1.0), "estimate"),
}

_CHILD = r"""
import json, sys, time, warnings
import numpy as np
import cummins
path, mode, repeat = sys.argv[1], sys.argv[5], int(sys.argv[6])
rho, g, ulen = map(float, sys.argv[2:5])
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    ds = cummins.read_hydro(path, rho=rho, g=g, ulen=ulen)
    truth = ds["added_mass_inf"].values.copy()
    names = [str(d) for d in ds["influenced_dof"].values]
    data = ds.drop_vars("added_mass_inf") if mode == "estimate" else ds
    # warm-up (imports, caches) on one coupling: a whole joint fit would double the run
    first = names[0]
    cummins.fit_radiation(data, ainf=mode, workers=1, couplings=[(first, first)])
    cpu = []
    for _ in range(repeat):
        c0 = time.process_time()
        fit = cummins.fit_radiation(data, ainf=mode, workers=1)
        cpu.append(time.process_time() - c0)
rows = {}
for (i, j), c in fit.couplings.items():
    r = {"order": int(c.order), "relerrK": float(c.metrics["relerrK"]),
         "passive": c.passive, "met": bool(c.info.get("requirements_met"))}
    if mode == "estimate":
        t = float(truth[names.index(i), names.index(j)])
        r["ainf_err"] = float(c.added_mass_inf / t - 1) if t else None
        r["well_determined"] = bool(c.info.get("ainf_well_determined"))
    rows[f"{i}-{j}"] = r
print(json.dumps({"cpu": cpu, "couplings": rows, "file": cummins.__file__}))
"""


def _run(src: str, case: str, repeat: int) -> dict:
    path, (rho, g, ulen), mode = CASES[case]
    env = dict(os.environ, PYTHONPATH=src)
    out = subprocess.run([sys.executable, "-c", _CHILD, str(path), str(rho), str(g), str(ulen),
                          mode, str(repeat)], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _cli(src: str) -> tuple[float, float]:
    env = dict(os.environ, PYTHONPATH=src)
    with tempfile.TemporaryDirectory() as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "cummins.cli", "fit",
                        str(ROOT / "tests/data/mss/semisub/semisub.1"), "-o",
                        str(Path(tmp) / "m.nc"), "-q"], env=env, capture_output=True, check=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", required=True, help="src folder of the code to compare with")
    ap.add_argument("--current", default=str(ROOT / "src"), help="src folder measured")
    ap.add_argument("--repeat", type=int, default=3, help="timed fits per subprocess")
    ap.add_argument("--rounds", type=int, default=2, help="alternating subprocess pairs")
    ap.add_argument("--cases", nargs="*", default=list(CASES))
    ap.add_argument("--cli", action="store_true", help="also time the cummins fit process")
    ap.add_argument("--json", help="write every measurement here")
    args = ap.parse_args(argv)
    record: dict = {"machine": {"cpus": os.cpu_count(), "load": os.getloadavg()}}
    for case in args.cases:
        if case == "iea" and not IEA.exists():
            print(f"{case}: no data at {IEA}, skipped")
            continue
        cpu = {"baseline": [], "current": []}
        last = {}
        for _ in range(args.rounds):
            for who, src in (("baseline", args.baseline), ("current", args.current)):
                r = _run(src, case, args.repeat)
                cpu[who] += r["cpu"]
                last[who] = r
        b, c = statistics.median(cpu["baseline"]), statistics.median(cpu["current"])
        print(f"\n{case}: CPU per whole-body fit, median of {len(cpu['current'])}: "
              f"baseline {b:.3f} s, current {c:.3f} s, speed-up {b / c:.2f}x")
        head = (f"  {'coupling':<14} {'n base':>6} {'n now':>6} {'relerrK base':>12} "
                f"{'relerrK now':>12}")
        joint = case.endswith("joint")
        if joint:
            head += f" {'Â∞ err base':>12} {'Â∞ err now':>12} {'wd base':>7} {'wd now':>7}"
        print(head)
        for k, rb in last["baseline"]["couplings"].items():
            rc = last["current"]["couplings"].get(k)
            if rc is None:
                print(f"  {k:<14} (missing in the current fit)")
                continue
            line = (f"  {k:<14} {rb['order']:>6d} {rc['order']:>6d} {rb['relerrK']:>12.4%} "
                    f"{rc['relerrK']:>12.4%}")
            if joint:
                fe = lambda v: "—" if v is None else f"{v:+.3%}"  # noqa: E731
                line += (f" {fe(rb['ainf_err']):>12} {fe(rc['ainf_err']):>12} "
                         f"{str(rb['well_determined']):>7} {str(rc['well_determined']):>7}")
            print(line)
        record[case] = {"cpu": cpu, "last": last}
    if args.cli:
        walls = {"baseline": [], "current": []}
        cpus = {"baseline": [], "current": []}
        for _ in range(max(3, args.rounds)):
            for who, src in (("baseline", args.baseline), ("current", args.current)):
                w, c = _cli(src)
                walls[who].append(w)
                cpus[who].append(c)
        for who in walls:
            print(f"cummins fit semisub.1 -o m.nc ({who}): wall "
                  f"{statistics.median(walls[who]):.2f} s, "
                  f"CPU {statistics.median(cpus[who]):.2f} s (median of {len(walls[who])})")
        record["cli"] = {"wall": walls, "cpu": cpus}
    if args.json:
        Path(args.json).write_text(json.dumps(record, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
