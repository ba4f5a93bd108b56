"""``cummins check``: a saved model against the requirements (exit 1 if one fails)."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING, Any

from .. import __version__
from ._common import EXIT_OK, EXIT_REQUIREMENT, Console, UsageError, print_json
from ._data import model_data, read_model_file
from ._fitting import fit_rows, fit_table
from ._options import command_parser, reader_options

if TYPE_CHECKING:
    from ..models import RadiationFit
    from ..validate.check import ModelCheck

_CHECK_EPILOG = """\
requirements: every coupling has a zero at s = 0 and relative degree one, is stable, and every
diagonal coupling is passive (Table 2; decided again exactly from the stored coefficients;
--no-passive to skip); against the data (recorded in the model, or --data): the stored
relerrK is reproduced and max|K̂(jω)| stays within 1.1 max|K| (the guard against spikes
between or beyond the data points); optional metric thresholds.
The assembled MIMO model is tested for passivity too and the result printed; it is a
requirement only with --require-mimo (per-coupling passivity does not imply it).
examples:
  cummins check model.nc
  cummins check model.nc --min-r2 0.99 --max-relerr 0.02 --json
exit status 1 when a requirement fails.
"""


def _validate_thresholds(args: argparse.Namespace) -> None:
    """The thresholds, said in the options' names (check_model says it in its own)."""
    if args.min_r2 is not None and not (0.0 <= args.min_r2 <= 1.0):
        raise UsageError(f"--min-r2 {args.min_r2:g}: R² is at most 1; give a value in [0, 1] "
                         "(e.g. 0.99)")
    if args.max_relerr is not None and not (args.max_relerr > 0
                                            and math.isfinite(args.max_relerr)):
        raise UsageError(f"--max-relerr {args.max_relerr:g}: give a relative error > 0 "
                         "(e.g. 0.02 for 2 %)")
    if not (args.max_peak_ratio > 0 and math.isfinite(args.max_peak_ratio)):
        raise UsageError(f"--max-peak-ratio {args.max_peak_ratio:g}: give a ratio > 0 "
                         "(e.g. 1.1)")


def cmd_check(args: argparse.Namespace, con: Console) -> int:
    from ..validate.check import check_model

    _validate_thresholds(args)
    fit = read_model_file(args.model)
    hydro, data_note = model_data(fit, args, con)
    res = check_model(fit, hydro, passive=args.passive, mimo=args.mimo,
                      require_mimo=args.require_mimo, min_r2=args.min_r2,
                      max_relerr=args.max_relerr, max_peak_ratio=args.max_peak_ratio)
    results = _rows(fit, res)
    mimo = dict(res.mimo) if res.mimo is not None else {"checked": False, "reason": "--no-mimo"}
    if args.json:
        print_json(con, {"cummins_version": __version__, "model": str(args.model),
                         "source": dict(fit.source), "ok": res.ok, "couplings": results,
                         "mimo": mimo, "failures": list(res.failures), "data": data_note,
                         "requirements": res.requirements.as_dict()})
    else:
        _print_check(con, args, fit, res, results, mimo, data_note)
    return EXIT_OK if res.ok else EXIT_REQUIREMENT


def _rows(fit: RadiationFit, res: ModelCheck) -> list[dict[str, Any]]:
    """The couplings table's rows with what check_model decided again (JSON and text)."""
    out = []
    for row, c in zip(fit_rows(fit), res.couplings, strict=True):
        r = {**row, "stable": c.stable, "passive": c.passive, "passivity_test": c.passivity_test,
             "failed": list(c.failed)}
        if c.peak_ratio is not None:
            r["data"] = {"relerrK": c.relerr_data, "peak_ratio": c.peak_ratio}
        out.append(r)
    return out


def _print_check(con: Console, args: argparse.Namespace, fit: RadiationFit, res: ModelCheck,
                 results: list[dict[str, Any]], mimo: dict[str, Any], data_note: str) -> None:
    con.out(f"{args.model}: {len(results)} couplings, fitted by cummins {fit.version} on "
            f"{dict(fit.source).get('file', '?')}")
    con.out(fit_table(fit))
    con.out(f"against the data: {data_note}")
    if res.data_checked:
        worst = max(results, key=lambda r: r.get("data", {}).get("peak_ratio", 0.0))
        if worst.get("data"):
            con.out(f"  largest max|K̂(jω)| / max|K data|: {worst['data']['peak_ratio']:.3g} "
                    f"({worst['coupling'].replace(',', '–')}; required <= "
                    f"{args.max_peak_ratio:g})")
    if mimo.get("checked"):
        con.out(f"MIMO passivity: {mimo['text']}"
                + ("" if mimo["passive"] or args.require_mimo else
                   " -- not required (--require-mimo); refit with --passivity mimo "
                   "(the default) to enforce it"))
    else:
        con.out(f"MIMO passivity: not checked ({mimo.get('reason')})")
    if res.ok:
        con.out("all requirements met")
    else:
        con.out("FAILED:")
        for f in res.failures:
            con.out(f"  {f}")


def add_parser(sub: Any, common: argparse.ArgumentParser, summary: str) -> None:
    """The ``check`` subcommand and its options (``summary``: its line in ``cummins --help``)."""
    p = command_parser(sub, common, "check", summary,
                       description="Check a saved model against the requirements; exit 1 if "
                                   "one fails.", epilog=_CHECK_EPILOG)
    p.add_argument("model", help="model file written by 'cummins fit'")
    p.add_argument("--min-r2", type=float, metavar="X", help="require R²A and R²B >= X")
    p.add_argument("--max-relerr", type=float, metavar="X", help="require relerrK <= X")
    p.add_argument("--max-peak-ratio", type=float, default=1.1, metavar="X",
                   help="require max|K̂(jω)| over 1e-4…1e3 rad/s <= X · max|K| of the data "
                        "(default 1.1: the guard against spikes between or beyond the data "
                        "points; needs the data)")
    p.add_argument("--data", metavar="FILE",
                   help="the data the model was fitted on (default: as recorded in the model)")
    p.add_argument("--no-passive", dest="passive", action="store_false",
                   help="do not require passivity of the diagonal couplings")
    p.add_argument("--no-mimo", dest="mimo", action="store_false",
                   help="skip the exact MIMO passivity test of the assembled model")
    p.add_argument("--require-mimo", action="store_true",
                   help="also require the assembled MIMO model to be passive "
                        "(K̂(jω) + K̂(jω)ᴴ ⪰ 0 for all ω)")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")
    reader_options(p)
    p.set_defaults(func=cmd_check)
