"""``cummins check``: a saved model against the requirements (exit 1 if one fails)."""

from __future__ import annotations

import argparse
import math
from typing import Any

from .. import __version__
from ._common import EXIT_OK, EXIT_REQUIREMENT, Console, UsageError, print_json
from ._data import model_data, read_model_file
from ._fitting import fit_rows, fit_table, mimo_check
from ._options import reader_options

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


def _structure_failures(c: Any) -> list[str]:
    """Table 2, properties 1-3: K̂(0) = 0 and relative degree exactly one (D = 0 is checked by
    CouplingFit itself)."""
    import numpy as np

    out = []
    scale = float(np.abs(c.num).max()) if c.num.size else 0.0
    if c.num.size and abs(float(c.num[-1])) > 1e-12 * max(scale, np.finfo(float).tiny):
        out.append("K̂(0) != 0 (no zero at s = 0)")
    if c.num.size != c.order or not scale or c.num[0] == 0:
        out.append(f"relative degree != 1 (deg num = {np.trim_zeros(c.num, 'f').size - 1}, "
                   f"deg den = {c.order})")
    return out


def _passivity_of(c: Any) -> tuple[bool | None, str]:
    """Passivity of one diagonal coupling decided again, exactly, from num/den."""
    from ..validate.passivity import siso_passivity

    res = siso_passivity(c.num, c.den)
    passive = getattr(res, "passive", None)
    return (None if passive is None else bool(passive)), "exact test"


def cmd_check(args: argparse.Namespace, con: Console) -> int:
    import numpy as np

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
    fit = read_model_file(args.model)
    hydro, data_note = model_data(fit, args, con)
    if hydro is not None:
        from ..identify.radiation import fitted_hydro

        hydro = fitted_hydro(hydro, fit)  # the data as the fit saw them
    results: list[dict[str, Any]] = []
    failures: list[str] = []
    stable_all = True
    for row in fit_rows(fit):
        key = tuple(row["coupling"].split(","))
        c = fit.couplings[key]
        against = _against_data(c, hydro) if hydro is not None else {}
        stable = bool(np.all(np.real(np.linalg.eigvals(c.A)) < 0))
        if not c.is_diagonal:
            passive, how = None, "not required"
        elif not stable:
            passive, how = None, "not tested (unstable)"  # passivity presumes stability
        else:
            passive, how = _passivity_of(c)
        r = {**row, "stable": stable, "passive": passive, "passivity_test": how, "failed": []}
        r["failed"] += _structure_failures(c)
        if c.info.get("requirements_met") is False:  # what fit reported (and exited 1 for)
            r["failed"] += [f"as fitted: {why}" for why in
                            (c.info.get("requirements_not_met") or ["requirements not met"])]
        if not stable:
            r["failed"].append("unstable")
        stable_all = stable_all and stable
        if c.is_diagonal and stable and args.passive and passive is not True:
            r["failed"].append("not passive")
        for name, low in (("R2A", args.min_r2), ("R2B", args.min_r2)):
            if low is not None and (row[name] is None or row[name] < low):
                r["failed"].append(f"{name} < {low}")
        if args.max_relerr is not None and (row["relerrK"] is None
                                            or row["relerrK"] > args.max_relerr):
            r["failed"].append(f"relerrK > {args.max_relerr}")
        if against:
            r["data"] = against
            if args.max_peak_ratio is not None and against["peak_ratio"] > args.max_peak_ratio:
                r["failed"].append(f"max|K̂| = {against['peak_ratio']:.3g} × max|K data| > "
                                   f"{args.max_peak_ratio}")
            stored = row["relerrK"]
            if stored is not None and not math.isclose(against["relerrK"], stored, rel_tol=1e-6,
                                                       abs_tol=1e-12):
                r["failed"].append(f"stored relerrK {stored:.4g} != {against['relerrK']:.4g} "
                                   "on the data (fitted on other data?)")
        if r["failed"]:
            failures.append(f"{row['coupling'].replace(',', '–')}: {', '.join(r['failed'])}")
        results.append(r)
    mimo: dict[str, Any] = {"checked": False, "reason": "--no-mimo"}
    if args.mimo or args.require_mimo:
        mimo = mimo_check(fit) if stable_all else {"checked": False,
                                                     "reason": "a coupling is unstable"}
        if args.require_mimo and mimo.get("passive") is not True:
            failures.append("MIMO model: not passive" if mimo.get("checked")
                            else f"MIMO model: passivity not checked ({mimo.get('reason')})")
    ok = not failures
    if args.json:
        print_json(con, {"cummins_version": __version__, "model": str(args.model),
                          "source": dict(fit.source), "ok": ok, "couplings": results,
                          "mimo": mimo, "failures": failures, "data": data_note,
                          "requirements": {"stable": True, "passive": args.passive,
                                           "mimo_passive": args.require_mimo,
                                           "min_r2": args.min_r2, "max_relerr": args.max_relerr,
                                           "max_peak_ratio": args.max_peak_ratio}})
    else:
        con.out(f"{args.model}: {len(results)} couplings, fitted by cummins {fit.version} on "
                f"{dict(fit.source).get('file', '?')}")
        con.out(fit_table(fit))
        con.out(f"against the data: {data_note}")
        if hydro is not None:
            worst = max(results, key=lambda r: r.get("data", {}).get("peak_ratio", 0.0))
            if worst.get("data"):
                con.out(f"  largest max|K̂(jω)| / max|K data|: {worst['data']['peak_ratio']:.3g} "
                        f"({worst['coupling'].replace(',', '–')}; required <= "
                        f"{args.max_peak_ratio:g})")
        if mimo.get("checked"):
            con.out(f"MIMO passivity: {mimo['text']}"
                    + ("" if mimo["passive"] or args.require_mimo else
                       " -- not required (--require-mimo); refit with --passivity mimo "
                       "to enforce it"))
        else:
            con.out(f"MIMO passivity: not checked ({mimo.get('reason')})")
        if ok:
            con.out("all requirements met")
        else:
            con.out("FAILED:")
            for f in failures:
                con.out(f"  {f}")
    return EXIT_OK if ok else EXIT_REQUIREMENT


def _against_data(c: Any, hydro: Any) -> dict[str, float]:
    """relerrK on the frequencies the fit used, and max|K̂(jω)| relative to max|K| of the data,
    the peak found on the dense grid, the data's frequencies and the model's own resonances
    (cummins.identify.guard.peak_response: a fit whose K̂ peaks above 1.1 max|K| between or
    beyond the data points has spikes the data do not show, and is not usable)."""
    import numpy as np

    from ..identify.guard import peak_response

    sel = {"influenced_dof": c.influenced_dof, "radiating_dof": c.radiating_dof}
    w_all = np.asarray(hydro["omega"].values, dtype=float)
    A = np.asarray(hydro["added_mass"].sel(sel).values, dtype=float)
    B = np.asarray(hydro["radiation_damping"].sel(sel).values, dtype=float)
    K = B + 1j * w_all * (A - c.added_mass_inf)
    idx = np.abs(w_all[None, :] - np.asarray(c.omega)[:, None]).argmin(axis=1)
    Kd = K[idx]
    Kh = c.frequency_response(w_all[idx])
    peak, _ = peak_response(c.frequency_response, c.poles, extra=w_all)
    return {"relerrK": float(np.linalg.norm(Kd - Kh) / np.linalg.norm(Kd)),
            "peak_ratio": peak / float(np.abs(Kd).max())}


def add_parser(sub: Any, common: argparse.ArgumentParser) -> None:
    """The ``check`` subcommand and its options."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = sub.add_parser("check", parents=[common], formatter_class=fmt,
                       help="check stability, passivity and metrics of a saved model",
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
