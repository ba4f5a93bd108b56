"""Time reading the FPSO WAMIT ``.1`` with cummins.read_wamit against numpy.loadtxt (the floor).

``numpy.loadtxt`` cannot read the ``.1`` as it is: the PER <= 0 lines have 4 values and the
others 5. The floor is therefore loadtxt on two pre-filtered copies (the 4-value lines and the
5-value lines, split outside the timing), i.e. only the number parsing a reader cannot avoid.

Timed:

* ``loadtxt``: the floor above (two loadtxt calls);
* ``parse``: cummins' tokeniser alone (``cummins.io.wamit._parse_table``: header skip, counts,
  conversion, NaN checks) on the original file;
* ``read_wamit (.1 only)``: the whole reader on a copy of ``fpso.1`` alone (ρ, g, ULEN passed),
  i.e. parsing, grouping, re-dimensionalisation, ``build_hydro`` and validation;
* ``read_wamit (case)``: the whole case folder (.1, .3 with 19 headings, .hst, .out, .gdf, .frc,
  .cfg), for context;
* the tokeniser on ``fpso.3`` (600 kB, 7 values on every line) against ``numpy.loadtxt`` of
  the unmodified file, to show how the parser scales with file size.

Run: ``.venv/bin/python benchmarks/bench_read.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
import timeit
import warnings
from pathlib import Path

import numpy as np

import cummins
from cummins.io.wamit import _LAYOUT_1, _LAYOUT_3, _parse_table

HERE = Path(__file__).resolve().parent
FPSO = HERE.parent / "tests" / "data" / "mss" / "fpso"


def _time(fn, repeat: int, number: int) -> tuple[float, float]:
    """(best, median) seconds per call."""
    runs = timeit.repeat(fn, repeat=repeat, number=number)
    per = [r / number for r in runs]
    return min(per), statistics.median(per)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15, help="timing repeats (default 15)")
    ap.add_argument("--number", type=int, default=10, help="calls per repeat (default 10)")
    args = ap.parse_args(argv)

    src = FPSO / "fpso.1"
    text = src.read_text()
    lines = [ln for ln in text.splitlines() if ln.strip()]
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        four = t / "fpso_4col.txt"
        five = t / "fpso_5col.txt"
        four.write_text("\n".join(ln for ln in lines if len(ln.split()) == 4) + "\n")
        five.write_text("\n".join(ln for ln in lines if len(ln.split()) == 5) + "\n")
        alone = t / "alone"
        alone.mkdir()
        shutil.copy(src, alone / "fpso.1")

        def floor():
            np.loadtxt(four)
            np.loadtxt(five)

        def parse():
            _parse_table(src, src.read_text(), (4, 5), _LAYOUT_1)

        def read_alone():
            with warnings.catch_warnings():
                # the FPSO's real negative-damping warnings are not what is timed
                warnings.simplefilter("ignore")
                cummins.read_wamit(alone / "fpso.1", rho=1025.0, g=9.81, ulen=1.0)

        def read_case():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                cummins.read_wamit(src, rho=1025.0)

        # correctness guard: the floor and the reader read the same numbers
        a4, a5 = np.loadtxt(four), np.loadtxt(five)
        tab = _parse_table(src, text, (4, 5), _LAYOUT_1)
        assert tab.values.shape[0] == a4.shape[0] + a5.shape[0]
        np.testing.assert_array_equal(tab.values[tab.counts == 5], a5)
        np.testing.assert_array_equal(tab.values[tab.counts == 4, :4], a4)

        src3 = FPSO / "fpso.3"

        def floor3():
            np.loadtxt(src3)

        def parse3():
            _parse_table(src3, src3.read_text(), (7,), _LAYOUT_3)

        for fn in (floor, parse, read_alone, read_case):  # warm-up (imports, caches)
            fn()
        results = {
            "loadtxt floor (2 calls, pre-split copies)": _time(floor, args.repeat, args.number),
            "cummins tokeniser alone": _time(parse, args.repeat, args.number),
            "read_wamit(.1 only, rho/g/ulen given)": _time(read_alone, args.repeat, args.number),
            "read_wamit(whole case folder)": _time(read_case, args.repeat,
                                                   max(1, args.number // 5)),
        }
        n3 = max(1, args.number // 5)
        results3 = {
            "loadtxt(fpso.3)": _time(floor3, args.repeat, n3),
            "cummins tokeniser on fpso.3": _time(parse3, args.repeat, n3),
        }
    n_lines = len(lines)
    print(f"FPSO .1: {src.stat().st_size} bytes, {n_lines} data lines "
          f"({args.repeat} repeats x {args.number} calls; best / median per call)")
    base = results["loadtxt floor (2 calls, pre-split copies)"][0]
    for name, (best, med) in results.items():
        print(f"  {name:44s} {best * 1e3:8.3f} ms  {med * 1e3:8.3f} ms   "
              f"ratio to floor (best) {best / base:6.2f}")
    print(f"FPSO .3: {(FPSO / 'fpso.3').stat().st_size} bytes")
    base3 = results3["loadtxt(fpso.3)"][0]
    for name, (best, med) in results3.items():
        print(f"  {name:44s} {best * 1e3:8.3f} ms  {med * 1e3:8.3f} ms   "
              f"ratio to floor (best) {best / base3:6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
