"""CPU of the identification, old code against new, fit by fit in one run, with a check that
both give the same results bit for bit.

Run: ``.venv/bin/python benchmarks/bench_identify_cpu.py --baseline OLD/src [--repeat 5]``
where OLD is a frozen copy of the code to compare with (``git worktree add --detach OLD
COMMIT``). Two long-lived worker processes, one importing cummins from OLD/src and one from
this tree's src (PYTHONPATH), each read the data once and fit once to warm up; then every
case is fitted ``--repeat`` times by each worker in turn (old, new, new, old, ...), so both
see the same machine state. A fit's figure is its CPU time in the worker
(``time.process_time``, with one BLAS thread in both: wall time on a shared machine measures
the neighbours). The table gives the median per case and the ratio of the medians.

Cases (A∞ known, ``workers=1``): the whole body of the MSS semisub, the MSS FPSO and the IEA
15 MW semi (shared data; skipped if absent); and two couplings of the FPSO with A∞ estimated
jointly (``fit_coupling(..., ainf="estimate")``, section 9): Heave-Heave (33) and Roll-Roll
(44). The FPSO's WAMIT files carry no rho: 1025 kg/m³ (the MSS README).

Every fit also returns a SHA-256 digest of everything it produced (num, den, A, B, C, D,
A∞, the metrics, the order-selection curve and ``info``; floats by their exact bytes or
``repr``), and the run fails if the old and new digests of a case differ.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IEA = ROOT.parent / "shared" / "data" / "iea15_umainesemi" / "IEA-15-240-RWT-UMaineSemi.1"
DATA = {
    "semisub": (ROOT / "tests/data/mss/semisub/semisub.1", {}),
    "fpso": (ROOT / "tests/data/mss/fpso/fpso.1", {"rho": 1025.0, "g": 9.81, "ulen": 1.0}),
    "iea": (IEA, {"rho": 1025.0, "g": 9.80665, "ulen": 1.0}),
}
#: case -> (data set, coupling or None for the whole body with A∞ known)
CASES = {
    "semisub": ("semisub", None),
    "fpso": ("fpso", None),
    "iea": ("iea", None),
    "fpso-joint-33": ("fpso", ("Heave", "Heave")),
    "fpso-joint-44": ("fpso", ("Roll", "Roll")),
}

_WORKER = r"""
import hashlib, json, sys, time, warnings
import numpy as np
import cummins

def feed(h, obj):
    if isinstance(obj, np.ndarray):
        h.update(str((obj.dtype.str, obj.shape)).encode())
        h.update(np.ascontiguousarray(obj).tobytes())
    elif isinstance(obj, dict):
        for k in sorted(obj, key=str):
            h.update(repr(k).encode()); feed(h, obj[k])
    elif isinstance(obj, (list, tuple)):
        h.update(b"[%d" % len(obj))
        for v in obj:
            feed(h, v)
    elif isinstance(obj, (float, np.floating)):
        h.update(repr(float(obj)).encode())
    else:
        h.update(repr(obj).encode())

def digest(couplings):
    h = hashlib.sha256()
    for key in sorted(couplings):
        c = couplings[key]
        feed(h, key)
        for f in ("order", "num", "den", "A", "B", "C", "D", "added_mass_inf", "stable",
                  "passive", "metrics", "band", "order_selection", "info"):
            feed(h, getattr(c, f))
    return h.hexdigest()

spec = json.loads(sys.argv[1])
data = {}
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    for name, (path, kw) in spec["data"].items():
        try:
            data[name] = cummins.read_hydro(path)
        except cummins.FileFormatError:
            data[name] = cummins.read_hydro(path, **kw)

def run(case):
    name, pair = spec["cases"][case]
    ds = data[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c0 = time.process_time()
        if pair is None:
            out = cummins.fit_radiation(ds, workers=1).couplings
        else:
            out = {tuple(pair): cummins.fit_coupling(ds, pair[0], pair[1], ainf="estimate")}
        cpu = time.process_time() - c0
    return cpu, digest(out)

print(json.dumps({"file": cummins.__file__}), flush=True)
for line in sys.stdin:
    case = line.strip()
    if not case:
        break
    cpu, dg = run(case)
    print(json.dumps({"cpu": cpu, "digest": dg}), flush=True)
"""


class _Worker:
    def __init__(self, src: str, cases: dict) -> None:
        env = dict(os.environ, PYTHONPATH=src, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
                   MKL_NUM_THREADS="1")
        spec = {"data": {k: (str(p), kw) for k, (p, kw) in DATA.items()
                         if k in {d for d, _ in cases.values()}},
                "cases": cases}
        self.proc = subprocess.Popen([sys.executable, "-c", _WORKER, json.dumps(spec)],
                                     env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True)
        self.file = self._read()["file"]

    def _read(self) -> dict:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("a benchmark worker died (see its stderr above)")
        return json.loads(line)

    def fit(self, case: str) -> dict:
        self.proc.stdin.write(case + "\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        self.proc.stdin.write("\n")
        self.proc.stdin.close()
        self.proc.wait()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", required=True, help="src folder of the old code")
    ap.add_argument("--current", default=str(ROOT / "src"), help="src folder of the new code")
    ap.add_argument("--repeat", type=int, default=5, help="timed fits per case and code")
    ap.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    ap.add_argument("--json", help="write every measurement here")
    args = ap.parse_args(argv)
    cases = {c: CASES[c] for c in args.cases if DATA[CASES[c][0]][0].exists()}
    for c in set(args.cases) - set(cases):
        print(f"{c}: no data, skipped")
    workers = {"old": _Worker(args.baseline, cases), "new": _Worker(args.current, cases)}
    for who, w in workers.items():
        print(f"{who}: {w.file}")
    record: dict = {"load_before": os.getloadavg(), "cases": {}}
    for case in cases:  # warm-up, not timed
        for w in workers.values():
            w.fit(case)
    same = True
    print(f"\n{'case':<15} {'old CPU [s]':>11} {'new CPU [s]':>11} {'old/new':>8} {'fits':>5}  "
          "results")
    for case in cases:
        cpu: dict[str, list[float]] = {"old": [], "new": []}
        digests: dict[str, set[str]] = {"old": set(), "new": set()}
        for r in range(args.repeat):
            order = ("old", "new") if r % 2 == 0 else ("new", "old")
            for who in order:
                out = workers[who].fit(case)
                cpu[who].append(out["cpu"])
                digests[who].add(out["digest"])
        mo, mn = statistics.median(cpu["old"]), statistics.median(cpu["new"])
        ok = len(digests["old"] | digests["new"]) == 1
        same &= ok
        print(f"{case:<15} {mo:>11.3f} {mn:>11.3f} {mo / mn:>7.2f}x {args.repeat:>5}  "
              f"{'bit for bit the same' if ok else 'DIFFER'}")
        record["cases"][case] = {"cpu": cpu, "digests": {k: sorted(v) for k, v in
                                                         digests.items()}}
    for w in workers.values():
        w.close()
    record["load_after"] = os.getloadavg()
    print(f"\nload average before/after: {record['load_before'][0]:.2f} / "
          f"{record['load_after'][0]:.2f} on {os.cpu_count()} CPUs")
    if args.json:
        Path(args.json).write_text(json.dumps(record, indent=1))
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
