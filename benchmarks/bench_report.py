"""Time the HTML report of the bundled semisub (8 couplings + force-to-displacement).

The model is fitted once outside the timing; then ``report_html`` is timed with the figures
drawn serially (``workers=1``) and on every core (``workers="auto"``), wall time and the CPU
time of this process and of its finished workers (wall is what a user waits).

Target (issue 17): ``cummins report`` for the semisub within 10 s. On a machine shared with
other work the wall times grow with the load; the CPU time is the stable figure. To compare two
versions of the package, run this with each one's ``src`` on ``PYTHONPATH`` in turn, a few
times interleaved.

Run: ``.venv/bin/python benchmarks/bench_report.py [rounds]``.
"""

from __future__ import annotations

import os
import resource
import sys
import time
import warnings

import matplotlib

matplotlib.use("Agg")

import cummins  # noqa: E402
from cummins.report import report_html  # noqa: E402


def main() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(cummins.examples.path("semisub"))
        fit = cummins.fit_radiation(hydro)
        model = cummins.cummins_model(fit, hydro)
    print(f"{cummins.__file__}\ncores: {len(os.sched_getaffinity(0))}, "
          f"load average: {os.getloadavg()[0]:.2f}")
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    for _ in range(rounds):
        for workers in (1, "auto"):
            t0, c0, k0 = time.perf_counter(), time.process_time(), _children_cpu()
            page = report_html(hydro, fit, model=model, workers=workers)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            kids = _children_cpu() - k0
            print(f"workers={workers!s:<5} wall {wall:6.2f} s   CPU {cpu + kids:6.2f} s "
                  f"(workers {kids:5.2f} s)   page {len(page) / 1e6:5.2f} MB")


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


if __name__ == "__main__":
    main()
