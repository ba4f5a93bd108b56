"""Fitting from the command line (fit, report, demo): options from the config and the command
line, the fit with its progress lines, the couplings table and the JSON summary."""

from __future__ import annotations

import argparse
import time
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ._common import (
    Console,
    UsageError,
    api,
    check_input,
    collect_warnings,
    dofs_of,
    parse_coupling,
    parse_value,
    reader_kwargs,
    sha256,
)

if TYPE_CHECKING:
    import xarray as xr

    from ..models import RadiationFit


def _fit_signature() -> set[str] | None:
    from ..config import fit_parameters

    api("fit_radiation")  # a clear MissingFeature if the fitting is not there
    return fit_parameters()


def fit_kwargs(args: argparse.Namespace, hydro: xr.Dataset, cfg: Mapping[str, Any]
               ) -> dict[str, Any]:
    """fit_radiation keywords: the config's [fit] table, overridden by the command line."""
    from ..config import fit_options_from_config

    dofs = dofs_of(hydro)
    kw: dict[str, Any] = fit_options_from_config(cfg, path=getattr(args, "config", None))
    if getattr(args, "order", None):
        tokens = args.order
        if len(tokens) == 1 and tokens[0] == "auto":
            kw["order"] = "auto"
        elif len(tokens) == 1 and tokens[0].isdigit() and "=" not in tokens[0]:
            kw["order"] = int(tokens[0])
        else:
            orders: dict[tuple[str, str], int] = {}
            for tok in tokens:
                if "=" not in tok:
                    raise UsageError(
                        f"--order {tok!r}: give 'auto', one order for all, or COUPLING=N "
                        "pairs such as 33=8 15=5"
                    )
                c, n = tok.rsplit("=", 1)
                if not n.strip().isdigit():
                    raise UsageError(f"--order {tok!r}: the order must be a positive integer")
                orders[parse_coupling(c, dofs)] = int(n)
            kw["order"] = orders
    if getattr(args, "band", None):
        lo, hi = args.band
        if not (0 <= lo < hi):
            raise UsageError(f"--band {lo} {hi}: need 0 <= LOW < HIGH [rad/s]")
        kw["band"] = (lo, hi)
    if getattr(args, "max_order", None) is not None:
        kw["max_order"] = args.max_order
    if getattr(args, "ainf", None):
        kw["ainf"] = args.ainf
    if getattr(args, "passivity", None):
        kw["passivity"] = args.passivity
    if getattr(args, "workers", None):
        w = args.workers
        if w != "auto" and not (w.isdigit() and int(w) >= 1):
            raise UsageError(f"--workers {w!r}: give 'auto' or a number of processes >= 1")
        kw["workers"] = w if w == "auto" else int(w)
    if getattr(args, "couplings", None):
        kw["couplings"] = [parse_coupling(c, dofs) for c in args.couplings]
    for item in getattr(args, "set", None) or []:
        if "=" not in item:
            raise UsageError(f"--set {item!r}: write KEY=VALUE (VALUE in TOML syntax)")
        k, v = item.split("=", 1)
        kw[k.strip()] = parse_value(v.strip())
    known = _fit_signature()
    if known is not None:
        bad = sorted(k for k in kw if k not in known)
        if bad:
            raise UsageError(
                f"unknown fit option(s) {bad} (from --set or the config's [fit] table); "
                f"fit_radiation takes {sorted(known)}"
            )
    return kw


def load_config(args: argparse.Namespace) -> dict[str, Any]:
    if not getattr(args, "config", None):
        return {}
    from ..config import read_config

    return read_config(args.config)


def input_from_config(args: argparse.Namespace, cfg: Mapping[str, Any], con: Console) -> Path:
    """FILE from the command line, else the config's [input] file (relative to the config)."""
    file = getattr(args, "file", None)
    inp = cfg.get("input", {})
    if file is None:
        if not inp.get("file"):
            raise UsageError("give the data FILE (or a --config whose [input] table names it)")
        p = Path(str(inp["file"]))
        if not p.is_absolute() and getattr(args, "config", None):
            cand = Path(args.config).parent / p
            p = cand if cand.exists() else p
        file = p
    p = check_input(file)
    want = inp.get("sha256")
    if want:
        got = sha256(p)
        if got != want:
            con.warn(
                f"{p}: SHA-256 {got[:12]}… differs from the config's {str(want)[:12]}…; the "
                "input changed since the config was written, so the run will not repeat exactly"
            )
    return p


def do_fit(hydro: xr.Dataset, kw: Mapping[str, Any], con: Console, source: Path,
           reader: Mapping[str, Any] | None = None) -> RadiationFit:

    fit_radiation = api("fit_radiation")
    from ..identify.options import FitOptions

    # the options checked (a FitError naming a bad one) before any work
    options, rest = FitOptions.split(kw)
    n = len(kw.get("couplings") or fitted_couplings(hydro, kw))
    mode = kw.get("ainf", "data" if "added_mass_inf" in hydro else "estimate")
    con.progress(f"fitting {source.name} ({n} non-zero couplings, A∞: {mode}) ...")
    t0 = time.perf_counter()
    with collect_warnings(con):
        fit = fit_radiation(hydro, options=options, **rest)
    dt = time.perf_counter() - t0
    con.progress(f"fitted {len(fit.couplings)} couplings in {dt:.2f} s "
                 f"(orders sum to {fit.total_order})")
    fit = _with_source(fit, source, hydro, reader)
    _say_skipped(con, fit)
    bad = [f"{i}–{j}" for (i, j), c in fit.couplings.items() if not c.stable]
    if bad:
        con.warn(f"{len(bad)} coupling(s) not stable: {', '.join(bad)}")
    bad = [f"{i}–{j}" for (i, j), c in fit.couplings.items() if c.is_diagonal and not c.passive]
    if bad:
        con.warn(f"{len(bad)} diagonal coupling(s) not passive: {', '.join(bad)} "
                 "('cummins check MODEL' exits 1 on this)")
    return fit


def _with_source(fit: RadiationFit, source: Path, hydro: xr.Dataset,
                 reader: Mapping[str, Any] | None = None) -> RadiationFit:
    """Record in the fit what later commands need of its data (cummins.io.model.source_record:
    absolute path, hash, ρ, g, ULEN, the reader options, M when the data hold it)."""
    import dataclasses

    from ..io.model import source_record

    src = dict(fit.source)
    rec = source_record(hydro, source, reader_options=dict(reader or {}),
                        sha256=src.get("sha256") or None)
    if src.get("format"):
        rec["format"] = src["format"]
    src.update(rec)
    if not fit.version:
        fit = dataclasses.replace(fit, version=__version__)
    return dataclasses.replace(fit, source=src)


def save_config(path: str | Path, fit: RadiationFit, force: bool, args: argparse.Namespace,
                cfg: Mapping[str, Any] | None = None,
                extra: Mapping[str, Mapping[str, Any]] | None = None) -> Path:
    from ..config import fit_config, write_config

    run = fit_config(fit, extra=extra)
    reader = {k: v for k, v in reader_kwargs(args, cfg).items() if k != "format"}
    if reader:
        run.setdefault("input", {}).update(reader)
    return write_config(run, path, overwrite=force)


def fit_rows(fit: RadiationFit) -> list[dict[str, Any]]:
    from ..report import coupling_rows

    return coupling_rows(fit)


def fit_table(fit: RadiationFit) -> str:
    rows = fit_rows(fit)
    head = f"{'coupling':<24} {'n':>3} {'R2A':>8} {'R2B':>8} {'relerrK':>9} {'stable':>6} " \
           f"{'passive':>7} {'A_inf':>12} {'est':>4}"
    lines = [head, "-" * len(head)]

    def f(x: Any, spec: str) -> str:
        return "–" if x is None else format(x, spec)

    for r in rows:
        pas = "n/a" if r["passive"] is None else ("yes" if r["passive"] else "NO")
        lines.append(
            f"{r['coupling'].replace(',', '–'):<24} {r['order']:>3} {f(r['R2A'], '.5f'):>8} "
            f"{f(r['R2B'], '.5f'):>8} {f(r['relerrK'], '.3%'):>9} "
            f"{'yes' if r['stable'] else 'NO':>6} {pas:>7} {r['added_mass_inf']:>12.5g} "
            f"{'yes' if r['ainf_estimated'] else 'no':>4}"
            + ("" if r.get("ainf_well_determined") in (None, True) else
               f"  A∞ poorly determined (spread {100 * r['ainf_relative_spread']:.1f} %, tail "
               f"up to {100 * (r.get('ainf_tail_sensitivity') or 0.0):.1f} %)")
            + ("" if r.get("data_causal") in (None, True) else
               f"  data not causal (free poles fit {100 * r['cost_free_poles']:.2f} %)")
        )
    return "\n".join(lines)


def fit_summary(fit: RadiationFit, extra: Mapping[str, Any] | None = None,
                mimo: Mapping[str, Any] | None = None) -> dict[str, Any]:
    from ..report import passivity_summary

    out = {
        "cummins_version": __version__,
        "fit_version": fit.version,
        "source": dict(fit.source),
        "options": dict(fit.options),
        "ainf_mode": fit.ainf_mode,
        "symmetric": fit.symmetric,
        "all_stable": fit.all_stable,
        **passivity_summary(fit, mimo if mimo is not None else mimo_check(fit)),
        "total_order": fit.total_order,
        "couplings": fit_rows(fit),
    }
    out.update(extra or {})
    return out


def mimo_check(fit: RadiationFit) -> dict[str, Any]:
    """Exact passivity test of the assembled MIMO model (beyond the paper's per-coupling test):
    cummins.validate.check.mimo_check, or why it could not run."""
    try:
        from ..validate.check import mimo_check as check
    except ImportError as exc:
        return {"checked": False, "passive": None, "reason": str(exc),
                "text": f"not checked ({exc})"}
    return check(fit)


def _say_skipped(con: Console, fit: RadiationFit) -> None:
    """The couplings the fit skipped as noise, each with the rule and the number that made it
    negligible: DOFs that radiate nothing first, then weak couplings."""
    skipped = [tuple(p) for p in fit.options.get("negligible_couplings") or []]
    st = fit.options.get("negligible_strengths") or [None] * len(skipped)
    dofs = fit.options.get("negligible_dofs") or {}
    if dofs:
        from ..identify.prepare import NEGLIGIBLE_DOF

        con.progress(
            f"skipped {len(dofs)} DOF(s) that radiate nothing (damping and added mass below "
            f"{NEGLIGIBLE_DOF:g} of their body's translation at its length scale), with their "
            "couplings: " + ", ".join(f"{d} ({v:.2g})" for d, v in dofs.items()))
    weak = [(p, s) for p, s in zip(skipped, st, strict=False)
            if p[0] not in dofs and p[1] not in dofs]
    if weak:
        con.progress(f"skipped {len(weak)} coupling(s) below {fit.options.get('negligible')} "
                     "of sqrt(max|K_ii| max|K_jj|) as numerical noise: " + ", ".join(
                         f"{i}–{j}" + ("" if s is None else f" ({s:.2g})") for (i, j), s in weak))


def negligible_of(hydro: xr.Dataset, kw: Mapping[str, Any] | None = None) -> list[tuple[str, str]]:
    """The off-diagonal couplings the fit leaves out as BEM noise (the fit's own test)."""
    from ..identify.radiation import negligible_couplings

    tol = (kw or {}).get("negligible")
    return negligible_couplings(hydro) if tol is None else (
        negligible_couplings(hydro, tolerance=float(tol)) if float(tol) > 0 else [])


def fitted_couplings(hydro: xr.Dataset, kw: Mapping[str, Any] | None = None
                      ) -> list[tuple[str, str]]:
    """The non-zero couplings that the fit fits: nonzero_couplings without the negligible."""
    from ..hydro import nonzero_couplings

    drop = set(negligible_of(hydro, kw))
    return [p for p in nonzero_couplings(hydro) if tuple(p) not in drop]
