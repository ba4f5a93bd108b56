"""``cummins export``: a saved model to HydroDyn, WEC-Sim BEMIO, MSS or JSON."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ..errors import CumminsError
from ._common import (
    EXIT_OK,
    Console,
    UsageError,
    api,
    collect_warnings,
    output_path,
    parse_dof,
    print_json,
    send_to_stdout,
)
from ._data import hydro_for_model, model_data, read_model_file, with_mass
from ._options import body_options, command_parser, reader_options

if TYPE_CHECKING:
    from ..models import RadiationFit

_EXPORT_EPILOG = """\
examples:
  cummins export model.nc --to hydrodyn -o semisub.ss       OpenFAST HydroDyn state space
  cummins export model.nc --to bemio -o semisub.h5          WEC-Sim BEMIO tree + state space
  cummins export model.nc --to mss -o semisubABC.mat        MSS vesselABC (MSS axes)
  cummins export model.nc --to json -o model.json           plain JSON of every coupling
Outputs are written atomically and never over an existing file without --force.
"""


def _hydrodyn_companions(fit: RadiationFit, out: Path, to_stdout: bool, args: argparse.Namespace,
                         con: Console) -> None:
    """With --wamit, the .1/.3/.hst HydroDyn reads beside the .ss; without, say when needed."""
    if getattr(args, "wamit", False):
        if to_stdout:
            raise UsageError("--wamit writes files beside the .ss: give -o PLATFORM.ss, not -")
        hydro = hydro_for_model(fit, args, con)
        files = api("write_wamit")(hydro, out.with_suffix(""), model=fit, overwrite=args.force)
        for path in files.values():
            con.progress(f"wrote {path}")
        con.progress(api("cummins.io.wamit_write:hydrodyn_note")(hydro, fit)
                     + f"; PotFile = {out.with_suffix('').name}")
        return
    try:
        hydro, _ = model_data(fit, args, con)
    except CumminsError:  # only a hint: the export itself is done
        return
    if hydro is None:
        return
    lacking = [name for var, name in (("added_mass_zero", "A(0)"), ("added_mass_inf", "A∞"))
               if var not in hydro]
    if lacking or hydro.attrs.get("source_format") != "wamit":
        why = (f"the data lack {' and '.join(lacking)}, which HydroDyn requires in the .1"
               if lacking else "the data are not WAMIT files")
        con.progress(f"note: HydroDyn reads <PotFile>.1/.3/.hst beside the .ss and {why}; "
                     "add --wamit to write them (limits from the model)")


def _write(fit: Any, to: str, out: Any, to_stdout: bool, args: argparse.Namespace,
           con: Console) -> None:
    if to == "json":
        api("cummins.io.json_write:write_model_json")(fit, out, overwrite=args.force)
    else:
        if to == "hydrodyn":
            dofs = None
            if args.dofs:
                dofs = [parse_dof(d, fit.dofs) for d in args.dofs]
            api("write_hydrodyn_ss")(fit, out, dofs=dofs, dt=args.dt, overwrite=args.force)
            _hydrodyn_companions(fit, out, to_stdout, args, con)
        elif to == "bemio":
            writer = api("write_bemio_h5")
            writer(with_mass(hydro_for_model(fit, args, con), args, con), fit, out,
                   overwrite=args.force)
        elif to == "mss":
            writer = api("write_mss_abc")
            writer(fit, with_mass(hydro_for_model(fit, args, con), args, con), out,
                   overwrite=args.force)


def cmd_export(args: argparse.Namespace, con: Console) -> int:
    binary = {"bemio": "a BEMIO file is HDF5 (binary)", "mss": "an MSS file is MATLAB .mat "
              "(binary)"}.get(args.to, "")
    out, to_stdout = output_path(args, "model.ss" if args.to == "hydrodyn" else "model.json",
                                 binary=binary)
    fit = read_model_file(args.model)
    to = args.to
    # the writers' warnings (e.g. the HydroDyn RdtnDT advice) as "cummins: warning:" lines
    with collect_warnings(con):
        _write(fit, to, out, to_stdout, args, con)
    if to_stdout:
        send_to_stdout(out)
        return EXIT_OK
    con.progress(f"wrote {out}")
    if args.json:
        print_json(con, {"cummins_version": __version__, "output": str(out), "to": to,
                         "source": dict(fit.source)})
    return EXIT_OK


def add_parser(sub: Any, common: argparse.ArgumentParser, summary: str) -> None:
    """The ``export`` subcommand and its options (``summary``: its line in ``cummins --help``)."""
    p = command_parser(sub, common, "export", summary,
                       description="Export a saved model to the tools engineers run.",
                       epilog=_EXPORT_EPILOG)
    p.add_argument("model", help="model file written by 'cummins fit'")
    p.add_argument("--to", required=True, choices=["hydrodyn", "bemio", "mss", "json"],
                   help="target format")
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="file to write")
    p.add_argument("--data", metavar="FILE",
                   help="hydrodynamic data for bemio/mss (default: as recorded in the model)")
    p.add_argument("--dofs", nargs="+", metavar="DOF",
                   help="hydrodyn: DOFs to model, the others written as zero (names or 1-based "
                        "indices; default all)")
    p.add_argument("--dt", type=float, default=0.05, metavar="S",
                   help="hydrodyn: the RdtnDT [s] HydroDyn will run the file at; the export "
                        "refuses a model its integrator cannot integrate at that step "
                        "(default 0.05)")
    p.add_argument("--wamit", action="store_true",
                   help="hydrodyn: also write the <PotFile>.1/.3/.hst HydroDyn reads beside the "
                        ".ss (from the model's data), with A(0) and A∞ in the .1 (the model's "
                        "where the data lack them)")
    body_options(p, moorings=False)
    p.add_argument("--force", action="store_true", help="replace an existing output file")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    reader_options(p)
    p.set_defaults(func=cmd_export)
