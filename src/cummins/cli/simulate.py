"""``cummins simulate``: the Cummins equation in waves."""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ..errors import HydroDataError
from ._common import (
    EXIT_OK,
    Console,
    UsageError,
    api,
    collect_warnings,
    dofs_of,
    output_path,
    print_json,
    send_to_stdout,
)
from ._data import (
    body_model,
    damping_unit,
    hydro_for_model,
    mooring_options,
    per_dof,
    read_model_file,
    stiffness_unit,
    with_mass,
)
from ._options import body_options, command_parser, reader_options

if TYPE_CHECKING:
    import xarray as xr

    from ..models import CumminsModel

_SIM_EPILOG = """\
examples:
  cummins simulate model.nc --hs 3 --tp 9 --duration 3600 -o motions.nc
  cummins simulate model.nc --hs 3 --tp 9 --spectrum pm --heading 90 -o motions.csv
  cummins simulate model.nc --amplitude 1 --period 10 --duration 600 -o regular.nc
  cummins simulate model.nc --hs 3 --tp 9 --stiffness Surge=1e5 Sway=1e5 Yaw=1e8 -o moored.nc
  cummins simulate model.nc --hs 3 --tp 9 --mass 5e7 --inertia Roll=6e10 Pitch=6e10 Yaw=1e11
      -o motions.nc                      (data without a mass matrix)
The data the model was fitted on (for M, G and the excitation) are read from the file recorded
in the model, or from --data. The wave is faded in over --ramp seconds (default 3 peak
periods): a sudden start sets a DOF without restoring (surge, sway, yaw of an unmoored body)
drifting. Such a DOF is checked: when the mean or trend of its motion exceeds 3 standard
deviations of its motion about the trend, a warning says so and the summary marks it
"drifts"; add a mooring with --stiffness/--damping.
"""


#: Default wave ramp of `cummins simulate`, in peak periods (or periods of a regular wave).
RAMP_PERIODS = 3.0


def cmd_simulate(args: argparse.Namespace, con: Console) -> int:
    import numpy as np

    from ..io.json_write import jsonable

    out, to_stdout = output_path(args, "motions.csv")  # -o -: CSV on stdout
    if out.suffix.lower() not in (".nc", ".csv"):
        raise UsageError(f"{out}: the motions file must end in .nc (NetCDF) or .csv (or give "
                         "-o - for CSV on stdout)")
    if args.duration <= 0 or args.dt <= 0 or args.dt >= args.duration:
        raise UsageError("--duration and --dt must be > 0 with dt < duration")
    regular = args.amplitude is not None or args.period is not None
    if regular and (args.amplitude is None or args.period is None):
        raise UsageError("a regular wave needs both --amplitude and --period")
    if regular and (args.hs is not None or args.tp is not None):
        raise UsageError("give either --hs/--tp (irregular) or --amplitude/--period (regular)")
    if not regular and (args.hs is None or args.tp is None):
        raise UsageError("give --hs and --tp for irregular waves, or --amplitude and --period "
                         "for a regular wave")
    for name in ("hs", "tp", "amplitude", "period"):
        v = getattr(args, name)
        if v is not None and not v > 0:
            raise UsageError(f"--{name} must be > 0, got {v}")
    if args.ramp is not None and not (math.isfinite(args.ramp) and args.ramp >= 0):
        raise UsageError(f"--ramp must be a duration >= 0 [s], got {args.ramp}")
    ramp = args.ramp if args.ramp is not None else min(
        RAMP_PERIODS * (args.period if regular else args.tp), 0.5 * args.duration)
    if ramp >= args.duration:
        raise UsageError(f"--ramp {ramp:g} s is not shorter than --duration {args.duration:g} s")
    fit = read_model_file(args.model)
    hydro = with_mass(hydro_for_model(fit, args, con), args, con)
    _check_heading(hydro, args.heading)
    extra = mooring_options(args, dofs_of(hydro))
    model = body_model(fit, hydro, extra)
    t = np.arange(0.0, args.duration + 0.5 * args.dt, args.dt)
    wave: dict[str, Any] = {"heading": math.radians(args.heading), "seed": args.seed,
                            "ramp": ramp}
    if regular:
        wave["regular"] = (args.amplitude, 2 * math.pi / args.period)
    else:
        wave.update(hs=args.hs, tp=args.tp, spectrum=args.spectrum)
        if args.gamma is not None:
            wave["gamma"] = args.gamma
    con.progress(f"simulating {args.duration:g} s at dt = {args.dt:g} s "
                 f"({t.size} steps, {model.radiation.n_states} radiation states), heading "
                 f"{args.heading:g} deg, wave faded in over {ramp:g} s ...")
    res, dt = simulate_waves(hydro, model, t, wave, con)
    con.progress(f"simulated in {dt:.2f} s (real-time factor {args.duration / max(dt, 1e-9):.0f})")
    wave_out = {k: v for k, v in wave.items() if k != "heading"}
    options = {"wave": {**wave_out, "heading_deg": args.heading}, "duration": args.duration,
               "dt": args.dt, "ramp_s": ramp,
               "extra_stiffness": per_dof("--stiffness", args.stiffness, model.dofs,
                                          stiffness_unit),
               "extra_damping": per_dof("--damping", args.damping, model.dofs, damping_unit),
               "mass": hydro["inertia_matrix"].attrs.get("source", "from the data")}
    meta = {
        "cummins_version": __version__,
        "model_file": str(args.model),
        "source_file": str(dict(fit.source).get("file", "")),
        "source_sha256": str(dict(fit.source).get("sha256", "")),
        "ramp_s": repr(float(ramp)),
        "options": json.dumps(jsonable(options)),
    }
    write_motions_file(res, out, meta, args.force)
    summary = motion_summary(res, model)
    if to_stdout:
        send_to_stdout(out)
        return EXIT_OK
    con.progress(f"wrote {out}")
    if args.json:
        print_json(con, {**meta, "ramp_s": ramp, "options": options, "output": str(out),
                         "wall_time_s": dt, "statistics": summary})
    elif not args.quiet:
        con.out(f"{'DOF':<20} {'mean':>12} {'std':>12} {'max |x|':>12}")
        for d, st in summary.items():
            con.out(f"{d:<20} {st['mean']:>12.4g} {st['std']:>12.4g} {st['max_abs']:>12.4g}"
                    + ("   DRIFTS (no restoring)" if st.get("drifts") else ""))
    return EXIT_OK


def _check_heading(hydro: xr.Dataset, heading_deg: float) -> None:
    """--heading [deg] must be one of the data's wave directions (said in degrees, as given)."""
    import numpy as np

    src = hydro.attrs.get("source_file") or "the data"
    if "excitation_force" not in hydro:
        raise HydroDataError(f"{src}: has no excitation force, so no wave can be simulated "
                             "(WAMIT: the .3 beside the .1)")
    if not math.isfinite(heading_deg):
        raise UsageError(f"--heading {heading_deg}: give a direction in degrees")
    beta = np.degrees(np.asarray(hydro["wave_direction"].values, dtype=float))
    diff = np.abs((beta - heading_deg + 180.0) % 360.0 - 180.0)
    if not np.any(diff < 1e-4):
        have = ", ".join(f"{b:g}" for b in beta)
        raise UsageError(f"--heading {heading_deg:g} deg: the data have excitation for the "
                         f"headings {have} deg only")


def simulate_waves(hydro: xr.Dataset, model: CumminsModel, t: Any, wave: Mapping[str, Any],
                   con: Console) -> tuple[xr.Dataset, float]:
    """The motions of ``model`` in the wave (wave_excitation keywords) on the times ``t`` [s],
    and the wall time [s] it took."""
    wave_excitation = api("cummins.timedomain:wave_excitation")
    simulate = api("cummins.timedomain:simulate")
    t0 = time.perf_counter()
    with collect_warnings(con):
        force = wave_excitation(hydro, t, **wave)
        res = simulate(model, t, force=force)
    return res, time.perf_counter() - t0


def motion_summary(res: xr.Dataset, model: CumminsModel | None = None
                   ) -> dict[str, dict[str, Any]]:
    """Mean, standard deviation and largest |ξ| of each DOF's displacement [m | rad] and, for a
    DOF without restoring, its trend and whether it drifts (cummins.timedomain.drift)."""
    import numpy as np

    x = res["displacement"]
    dof_dim = [d for d in x.dims if d != "time"][0]
    out: dict[str, dict[str, Any]] = {}
    for d in x[dof_dim].values:
        v = np.asarray(x.sel({dof_dim: d}).values, dtype=float)
        out[str(d)] = {"mean": float(v.mean()), "std": float(v.std()),
                       "max_abs": float(np.abs(v).max())}
    if model is not None:
        drift = api("cummins.timedomain:drift")
        for d, v in drift(model, res).items():
            out[d].update(no_restoring=True, trend=v["trend"], drifts=v["drifts"])
    return out


def write_motions_file(res: xr.Dataset, out: Path, meta: Mapping[str, str], force: bool
                       ) -> None:
    """NetCDF with the run's provenance as attributes, or CSV with it as '#' comment lines."""
    from ..io._files import atomic_output

    write_motions = api("cummins.timedomain:write_motions")
    res = res.copy()
    res.attrs.update(meta)
    if out.suffix.lower() == ".nc":
        write_motions(res, out, overwrite=force)
        return
    with atomic_output(out, overwrite=force) as tmp:
        write_motions(res, tmp, overwrite=True)
        body = tmp.read_text(encoding="utf-8")
        head = "".join(f"# {k}: {v}\n" for k, v in meta.items())
        tmp.write_text(head + body, encoding="utf-8")


def add_parser(sub: Any, common: argparse.ArgumentParser, summary: str) -> None:
    """The ``simulate`` subcommand and its options (``summary``: its line in ``cummins --help``)."""
    p = command_parser(sub, common, "simulate", summary,
                       description="Simulate the whole-body Cummins model (4) in irregular "
                                   "(JONSWAP/Pierson-Moskowitz) or regular waves.",
                       epilog=_SIM_EPILOG)
    p.add_argument("model", help="model file written by 'cummins fit'")
    p.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="motions file: .nc (NetCDF) or .csv (provenance in '#' lines)")
    p.add_argument("--data", metavar="FILE", help="hydrodynamic data (default: as recorded in "
                                                  "the model)")
    g = p.add_argument_group("waves")
    g.add_argument("--hs", type=float, help="significant wave height [m]")
    g.add_argument("--tp", type=float, help="peak period [s]")
    g.add_argument("--spectrum", choices=["jonswap", "pm"], default="jonswap",
                   help="wave spectrum (default jonswap)")
    g.add_argument("--gamma", type=float, help="JONSWAP peak enhancement (default 3.3)")
    g.add_argument("--amplitude", type=float, help="regular wave amplitude [m] (with --period)")
    g.add_argument("--period", type=float, help="regular wave period [s]")
    g.add_argument("--heading", type=float, default=0.0, help="wave heading [deg] (default 0)")
    g.add_argument("--seed", type=int, default=0, help="random seed of the phases (default 0)")
    g.add_argument("--duration", type=float, default=3600.0, help="duration [s] (default 3600)")
    g.add_argument("--dt", type=float, default=0.1, help="time step [s] (default 0.1)")
    g.add_argument("--ramp", type=float, metavar="SECONDS",
                   help=f"fade the wave in over this time [s] (default {RAMP_PERIODS:g} Tp, or "
                        f"{RAMP_PERIODS:g} periods of a regular wave, at most half the duration; "
                        "0: start at full strength)")
    body_options(p)
    p.add_argument("--force", action="store_true", help="replace an existing output file")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    reader_options(p)
    p.set_defaults(func=cmd_simulate)
