"""``cummins fit``: fit every non-zero coupling and save the model."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import (
    EXIT_OK,
    EXIT_REQUIREMENT,
    Console,
    api,
    check_output,
    output_path,
    print_json,
    read_data,
    reader_kwargs,
)
from ._fitting import (
    do_fit,
    fit_kwargs,
    fit_summary,
    fit_table,
    input_from_config,
    load_config,
    mimo_check,
    save_config,
)
from ._options import command_parser, fit_options, reader_options

_FIT_EPILOG = """\
examples:
  cummins fit semisub.1 -o model.nc
  cummins fit semisub.1 -o model.nc --order 33=8 15=5 --band 0.05 1.4
  cummins fit supply.mat -o model.nc --ainf estimate
  cummins fit semisub.1 -o model.nc --passivity diagonal     # each diagonal K̂_ii only
  cummins fit semisub.1 -o model.nc --save-config run.toml   # record every choice
  cummins fit --config run.toml -o again.nc                   # repeat the run exactly
  cummins fit semisub.1 -o model.nc --set max_iter=50          # any fit_radiation option

couplings are named by two 1-based DOF indices ("33", "15") or two DOF names
("Heave,Heave"). A run config (TOML) has the tables [input] (file, format, sha256), [fit]
(fit_radiation options) and [fit.order] ("Heave,Heave" = 8, ...).
"""


def cmd_fit(args: argparse.Namespace, con: Console) -> int:
    write_model = api("write_model")
    cfg = load_config(args)
    path = input_from_config(args, cfg, con)
    out, _ = output_path(args, "model.nc", binary="a model file is NetCDF (binary)")
    if args.save_config:
        check_output(args.save_config, args.force)
    hydro = read_data(path, args, con, cfg=cfg)
    kw = fit_kwargs(args, hydro, cfg)
    fit = do_fit(hydro, kw, con, path, reader_kwargs(args, cfg))
    write_model(fit, out, overwrite=args.force)
    con.progress(f"wrote {out}")
    if args.save_config:
        save_config(args.save_config, fit, args.force, args, cfg)
        con.progress(f"wrote {args.save_config}")
    mimo = mimo_check(fit)
    if args.json:
        print_json(con, fit_summary(fit, {"model_file": str(out)}, mimo))
    elif not args.quiet:
        con.out(fit_table(fit))
        con.out(f"MIMO passivity: {mimo['text']}")
    short = {k: c.info.requirements_not_met or [] for k, c in fit.couplings.items()
             if c.info.requirements_met is False}
    if short:
        # the model is written (every coupling has its best stable candidate); what fell
        # short is said, and the exit status says it too
        con.warn(f"{len(short)} coupling(s) do not meet the requirements (model written "
                 f"anyway to {out}):")
        for (i, j), why in short.items():
            con.warn(f"  {i}–{j}: {'; '.join(why)}")
        return EXIT_REQUIREMENT
    return EXIT_OK


def add_parser(sub: Any, common: argparse.ArgumentParser, summary: str) -> None:
    """The ``fit`` subcommand and its options (``summary``: its line in ``cummins --help``)."""
    p = command_parser(sub, common, "fit", summary,
                       description="Fit K̂_ij(s) for every non-zero coupling (zero at s = 0, "
                                   "relative degree 1, stable, diagonal passive) and write the "
                                   "model file (coefficients, metrics, options, input hash).",
                       epilog=_FIT_EPILOG)
    p.add_argument("file", nargs="?", help="hydrodynamic data (or give it in --config [input])")
    p.add_argument("-o", "--output", required=True, metavar="MODEL.nc", help="model file to write")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--json", action="store_true", help="print a per-coupling JSON summary")
    fit_options(p)
    reader_options(p)
    p.set_defaults(func=cmd_fit)
