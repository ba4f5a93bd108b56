"""Time the HTML report of the bundled semisub (8 couplings + force-to-displacement).

The model is fitted once outside the timing; then ``report_html`` is timed with the figures
drawn serially (``workers=1``) and on every core (``workers="auto"``), wall time and the CPU
time of this process (its workers' CPU is not included there; wall is what a user waits).

Target (issue 17): ``cummins report`` for the semisub within 10 s. On a machine shared with
other work the wall times grow with the load; the serial CPU time is the stable figure.

Run: ``.venv/bin/python benchmarks/bench_report.py``.
"""

from __future__ import annotations

import os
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
    print(f"cores: {len(os.sched_getaffinity(0))}, load average: {os.getloadavg()[0]:.2f}")
    for workers in (1, "auto"):
        t0, c0 = time.perf_counter(), time.process_time()
        report_html(hydro, fit, model=model, workers=workers)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(f"workers={workers!s:<5} wall {wall:6.2f} s   CPU of this process {cpu:6.2f} s")


if __name__ == "__main__":
    main()
