"""``cummins demo``: the whole pipeline on the bundled semi-submersible."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ._common import (
    EXIT_OK,
    Console,
    OutputError,
    api,
    check_output,
    collect_warnings,
    make_folder,
    need_matplotlib,
    parse_workers,
    print_json,
    read_data,
)
from ._data import try_body_model
from ._fitting import (
    do_fit,
    fit_kwargs,
    fit_summary,
    fit_table,
    load_config,
    mimo_check,
    save_config,
)
from ._options import command_parser
from .simulate import RAMP_PERIODS, motion_summary, simulate_waves, write_motions_file

if TYPE_CHECKING:
    import xarray as xr

    from ..models import CumminsModel, RadiationFit

_DEMO_EPILOG = """\
example:
  cummins demo -o demo-out
Fits the bundled semi-submersible of Perez & Fossen (2009, section 10.1; WAMIT data from the
Marine Systems Simulator) and writes into the folder: semisub-model.nc (the model), run.toml
(every choice, to repeat the run), semisub.ss (OpenFAST HydroDyn), motions.nc (600 s in
Hs = 3 m, Tp = 9 s, when the data hold the rigid-body inertia), report.html and summary.json.
"""


def example_path() -> Any:
    """The bundled semi-submersible of the paper (section 10.1), WAMIT ``semisub.1``."""
    from importlib import resources

    return resources.files("cummins") / "examples" / "semisub" / "semisub.1"


#: The sea state of the demo's simulation (a moderate North Sea state; Hs [m], Tp [s]).
DEMO_SEA = {"hs": 3.0, "tp": 9.0, "duration": 600.0, "dt": 0.1, "seed": 1}


def cmd_demo(args: argparse.Namespace, con: Console) -> int:
    from importlib import resources

    write_model = api("write_model")
    need_matplotlib()
    from ..report import write_report

    cfg = load_config(args)
    outdir = Path(args.output)
    if str(args.output) == "-":
        raise OutputError("-o -: the demo writes a folder of files; give a folder name")
    if outdir.exists() and not outdir.is_dir():
        raise OutputError(f"{outdir}: exists and is not a folder")
    names = {"model": "semisub-model.nc", "report": "report.html", "summary": "summary.json",
             "config": "run.toml", "hydrodyn": "semisub.ss", "motions": "motions.nc"}
    if outdir.is_dir():
        clash = [n for n in names.values() if (outdir / n).exists()]
        if clash and not args.force:
            raise OutputError(f"{outdir}: already holds {', '.join(clash)}; pass --force to "
                              "replace them or choose another folder")
    else:
        make_folder(outdir)
    for n in names.values():
        check_output(outdir / n, True)
    t_all = time.perf_counter()
    steps: dict[str, Any] = {}
    written: list[str] = []
    with resources.as_file(example_path()) as src:
        hydro = read_data(src, args, con, cfg=cfg)
        kw = fit_kwargs(args, hydro, cfg)
        fit = do_fit(hydro, kw, con, src)
        write_model(fit, outdir / names["model"], overwrite=True)
        save_config(outdir / names["config"], fit, True, args, cfg)
        written += [names["model"], names["config"]]
        api("write_hydrodyn_ss")(fit, outdir / names["hydrodyn"], overwrite=True)
        written.append(names["hydrodyn"])
        model = try_body_model(fit, hydro, con)
        if model is None:
            steps["simulation"] = ("skipped: the bundled data have no rigid-body inertia "
                                   "(a WAMIT .frc with the mass matrix beside the .1)")
        else:
            steps["simulation"] = _demo_simulation(fit, hydro, model, outdir / names["motions"],
                                                   con)
            written.append(names["motions"])
        con.progress(f"drawing {len(fit.couplings)} couplings ...")
        with collect_warnings(con):
            write_report(hydro, fit, outdir / names["report"], model=model, overwrite=True,
                         options={"command": "demo"}, progress=con.progress,
                         workers=parse_workers(args))
        written.append(names["report"])
    steps["files"] = [str(outdir / n) for n in written]
    mimo = mimo_check(fit)
    summary = fit_summary(fit, {"outputs": steps,
                                "wall_time_s": time.perf_counter() - t_all,
                                "example": "semi-submersible, Perez & Fossen (2009) 10.1"},
                          mimo)
    from ..io._files import atomic_output
    from ..io.json_write import dumps

    with atomic_output(outdir / names["summary"], overwrite=True) as tmp:
        tmp.write_text(dumps(summary, indent=2) + "\n", encoding="utf-8")
    written.append(names["summary"])
    if args.json:
        print_json(con, summary)
    elif not args.quiet:
        con.out(fit_table(fit))
        con.out(f"MIMO passivity: {mimo['text']}")
        con.out("")
        if isinstance(steps["simulation"], str):
            con.out(f"simulation {steps['simulation']}")
        con.out(f"wrote {outdir}/: {', '.join(written)}")
        con.out(f"open {outdir / names['report']} in a browser")
    return EXIT_OK


def _demo_simulation(fit: RadiationFit, hydro: xr.Dataset, model: CumminsModel, out: Path,
                     con: Console) -> dict[str, Any]:
    """An irregular-sea run of the demo's Cummins model, written like `cummins simulate`."""
    import numpy as np

    sea = DEMO_SEA
    t = np.arange(0.0, sea["duration"] + 0.5 * sea["dt"], sea["dt"])
    con.progress(f"simulating {sea['duration']:g} s in Hs = {sea['hs']:g} m, "
                 f"Tp = {sea['tp']:g} s ...")
    ramp = RAMP_PERIODS * sea["tp"]
    wave = {"hs": sea["hs"], "tp": sea["tp"], "heading": 0.0, "seed": sea["seed"], "ramp": ramp}
    res, wall = simulate_waves(hydro, model, t, wave, con)
    meta = {"cummins_version": __version__, "source_file": str(fit.source.get("file", "")),
            "source_sha256": str(fit.source.get("sha256", "")), "ramp_s": repr(ramp),
            "options": json.dumps({"wave": {**sea, "heading_deg": 0.0}, "ramp_s": ramp})}
    write_motions_file(res, out, meta, True)
    stats = motion_summary(res, model)
    drifting = [d for d, st in stats.items() if st.get("drifts")]
    return {"sea": sea, "ramp_s": ramp, "wall_time_s": wall, "statistics": stats,
            "drifting_dofs": drifting,
            "note": (f"{', '.join(drifting)} without restoring (no mooring in the data): the "
                     "motion drifts and is not a response statistic; give --stiffness/--damping "
                     "to `cummins simulate`" if drifting else "")}


def add_parser(sub: Any, common: argparse.ArgumentParser, summary: str) -> None:
    """The ``demo`` subcommand and its options (``summary``: its line in ``cummins --help``)."""
    p = command_parser(sub, common, "demo", summary,
                       description="Fit, model and report the bundled semi-submersible.",
                       epilog=_DEMO_EPILOG)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write into")
    p.add_argument("--force", action="store_true", help="replace files in the folder")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--config", metavar="TOML", help="fit options from a TOML run config")
    p.set_defaults(func=cmd_demo, file=None, format=None, rho=None, g=None, ulen=None)
