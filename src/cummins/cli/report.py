"""``cummins report``: the self-contained HTML report of a fit."""

from __future__ import annotations

import argparse
import time
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ._common import (
    EXIT_OK,
    Console,
    OutputError,
    UsageError,
    check_input,
    check_output,
    collect_warnings,
    make_folder,
    need_matplotlib,
    output_path,
    parse_workers,
    print_json,
    read_data,
    reader_kwargs,
    send_to_stdout,
)
from ._data import hydro_for_model, read_model_file, try_body_model
from ._fitting import do_fit, fit_kwargs, fit_summary, input_from_config, load_config, save_config
from ._options import command_parser, fit_options, reader_options

if TYPE_CHECKING:
    import xarray as xr

    from ..models import RadiationFit

_REPORT_EPILOG = """\
examples:
  cummins report semisub.1 -o report.html                   fit with defaults, then report
  cummins report semisub.1 -o report.html --config run.toml
  cummins report --model model.nc -o report.html            report a saved model
  cummins report a.1 b.nc c.mat -o reports/                 one page per dataset
The page is self-contained (figures embedded, no network): open it from disk.
"""


def cmd_report(args: argparse.Namespace, con: Console) -> int:
    need_matplotlib()
    cfg = load_config(args)
    files = list(args.file or [])
    if len(files) > 1:
        return _report_many(files, args, cfg, con)
    args.file = files[0] if files else None
    out, to_stdout = output_path(args, "report.html")
    if args.save_config:
        check_output(args.save_config, args.force)
    if args.model:
        fit = read_model_file(args.model)
        if args.file is not None:
            args.data = args.file
        hydro = hydro_for_model(fit, args, con)
    else:
        path = input_from_config(args, cfg, con)
        hydro = read_data(path, args, con, cfg=cfg)
        fit = do_fit(hydro, fit_kwargs(args, hydro, cfg), con, path, reader_kwargs(args, cfg))
    if args.save_config:
        save_config(args.save_config, fit, args.force, args, cfg)
    _write_one_report(hydro, fit, out, args, con, shown="the report to stdout" if to_stdout
                      else None)
    if to_stdout:
        send_to_stdout(out)
        return EXIT_OK
    if args.json:
        print_json(con, fit_summary(fit, {"report": str(out)}))
    return EXIT_OK


def _write_one_report(hydro: xr.Dataset, fit: RadiationFit, out: Path, args: argparse.Namespace,
                      con: Console, shown: str | None = None) -> None:
    from ..report import write_report

    model = try_body_model(fit, hydro, con)
    con.progress(f"drawing {len(fit.couplings)} couplings ...")
    t0 = time.perf_counter()
    with collect_warnings(con):
        write_report(hydro, fit, out, model=model, overwrite=args.force,
                     options={"command": "report", "model": args.model},
                     progress=con.progress, workers=parse_workers(args))
    con.progress(f"wrote {shown or out} in {time.perf_counter() - t0:.1f} s")


def _report_many(files: list[str], args: argparse.Namespace, cfg: Mapping[str, Any],
                 con: Console) -> int:
    """One page per dataset, <name>.html in the folder -o; the same fit options for all."""
    if args.model or args.save_config:
        raise UsageError("--model and --save-config take one data file, not several")
    outdir = Path(args.output)
    if str(args.output) == "-":
        raise OutputError("-o -: several data files give several pages; give a folder")
    if outdir.exists() and not outdir.is_dir():
        raise OutputError(f"{outdir}: with several data files, -o must be a folder")
    if not outdir.exists():
        make_folder(outdir)
    stems = [Path(f).stem or Path(f).name for f in files]
    dup = sorted({s for s in stems if stems.count(s) > 1})
    if dup:
        raise UsageError(f"several data files share the name {dup}: their pages would collide")
    outs = [check_output(outdir / f"{s}.html", args.force) for s in stems]
    for f in files:
        check_input(f)
    summaries = []
    for k, (f, out) in enumerate(zip(files, outs, strict=True), 1):
        con.progress(f"[{k}/{len(files)}] {f}")
        hydro = read_data(f, args, con, cfg=cfg)
        fit = do_fit(hydro, fit_kwargs(args, hydro, cfg), con, Path(f),
                     reader_kwargs(args, cfg))
        _write_one_report(hydro, fit, out, args, con)
        summaries.append(fit_summary(fit, {"report": str(out)}))
    if args.json:
        print_json(con, {"cummins_version": __version__, "reports": summaries})
    return EXIT_OK


def add_parser(sub: Any, common: argparse.ArgumentParser, summary: str) -> None:
    """The ``report`` subcommand and its options (``summary``: its line in ``cummins --help``)."""
    p = command_parser(sub, common, "report", summary,
                       description="Fit (or read a saved model) and write one self-contained "
                                   "HTML page: data summary and warnings, couplings table, "
                                   "every figure, options, version and input hash.",
                       epilog=_REPORT_EPILOG)
    p.add_argument("file", nargs="*", help="hydrodynamic data (several: one page each, -o a "
                                           "folder)")
    p.add_argument("-o", "--output", required=True, metavar="REPORT.html",
                   help="page to write (a folder for several data files)")
    p.add_argument("--model", metavar="MODEL.nc", help="report this saved model instead of fitting")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--json", action="store_true", help="print a per-coupling JSON summary")
    fit_options(p)
    reader_options(p)
    p.set_defaults(func=cmd_report)
