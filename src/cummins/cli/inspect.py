"""``cummins inspect``: what a hydrodynamic data file holds."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ..errors import FileFormatError, HydroDataError
from ._common import (
    EXIT_INPUT,
    EXIT_OK,
    Console,
    check_input,
    dofs_of,
    print_json,
    read_data,
    sha256,
)
from ._fitting import fitted_couplings, negligible_of
from ._options import command_parser, reader_options

if TYPE_CHECKING:
    import xarray as xr


def _noise_dofs(hydro: xr.Dataset) -> dict[str, float]:
    from ..identify.prepare import noise_dofs

    return noise_dofs(hydro)


def _inspect_data(hydro: xr.Dataset, path: Path) -> dict[str, Any]:
    import numpy as np

    from ..hydro import check_hydro, nonzero_couplings

    w = np.asarray(hydro["omega"].values, dtype=float)
    out: dict[str, Any] = {
        "file": str(path),
        "sha256": sha256(path),
        "format": hydro.attrs.get("source_format"),
        "dofs": dofs_of(hydro),
        "n_omega": int(w.size),
        "omega_min": float(w.min()),
        "omega_max": float(w.max()),
        "added_mass_inf": "added_mass_inf" in hydro,
        "added_mass_zero": "added_mass_zero" in hydro,
        "excitation_force": "excitation_force" in hydro,
        "wave_directions_deg": (
            [float(np.degrees(b)) for b in hydro["wave_direction"].values]
            if "excitation_force" in hydro else []
        ),
        "hydrostatic_stiffness": "hydrostatic_stiffness" in hydro,
        "inertia_matrix": "inertia_matrix" in hydro,
        "rho": hydro.attrs.get("rho"),
        "g": hydro.attrs.get("g"),
        "water_depth": hydro.attrs.get("water_depth"),
        "nonzero_couplings": [list(p) for p in fitted_couplings(hydro)],
        "negligible_couplings": [list(p) for p in nonzero_couplings(hydro)
                                 if tuple(p) in set(negligible_of(hydro))],
        "negligible_dofs": _noise_dofs(hydro),
        "findings": [
            {"kind": f.kind, "severity": f.severity, "message": f.message, "details": f.details}
            for f in check_hydro(hydro)
        ],
    }
    return out


def cmd_inspect(args: argparse.Namespace, con: Console) -> int:
    files = list(args.file)
    if len(files) == 1:
        info = _inspect_one(files[0], args, con)
        if args.json:
            print_json(con, {"cummins_version": __version__, **info})
        else:
            _print_inspect(con, info)
        return EXIT_OK
    # several files: one result each, an unreadable file reported and the rest still shown
    results: list[dict[str, Any]] = []
    code = EXIT_OK
    for k, f in enumerate(files, 1):
        con.progress(f"[{k}/{len(files)}] {f}")
        try:
            info = _inspect_one(f, args, con)
        except (FileFormatError, HydroDataError, OSError) as exc:
            con.error(str(exc))
            code = EXIT_INPUT
            results.append({"file": str(f), "error": str(exc)})
            continue
        results.append(info)
        if not args.json:
            _print_inspect(con, info)
            con.out("")
    if args.json:
        print_json(con, {"cummins_version": __version__, "files": results})
    return code


def _inspect_one(file: str, args: argparse.Namespace, con: Console) -> dict[str, Any]:
    path = check_input(file)
    hydro = read_data(path, args, con, drop_data_warnings=True)
    return _inspect_data(hydro, path)


def _print_inspect(con: Console, info: Mapping[str, Any]) -> None:
    path = info["file"]
    yes = {True: "yes", False: "no"}
    dofs = info["dofs"]
    nz = info["nonzero_couplings"]
    idx = {d: k + 1 for k, d in enumerate(dofs)}
    con.out(f"{path}  ({info['format']}, SHA-256 {info['sha256'][:16]}…)")
    con.out(f"  DOFs ({len(dofs)}):           {', '.join(dofs)}")
    con.out(f"  frequencies:         {info['n_omega']} in {info['omega_min']:.4g} … "
            f"{info['omega_max']:.4g} rad/s")
    con.out(f"  A∞ (ω = ∞):          {yes[info['added_mass_inf']]}"
            + ("" if info["added_mass_inf"] else "   -> fit with --ainf estimate (section 9)"))
    con.out(f"  A(0) (ω = 0):        {yes[info['added_mass_zero']]}")
    dirs = info["wave_directions_deg"]
    con.out(f"  excitation force:    {yes[info['excitation_force']]}"
            + (f" ({len(dirs)} headings: {', '.join(f'{d:g}' for d in dirs[:8])}"
               f"{' …' if len(dirs) > 8 else ''} deg)" if dirs else ""))
    con.out(f"  hydrostatics:        {yes[info['hydrostatic_stiffness']]}")
    con.out(f"  inertia matrix:      {yes[info['inertia_matrix']]}")
    con.out(f"  rho, g, depth:       {info['rho']} kg/m^3, {info['g']} m/s^2, "
            f"{info['water_depth']} m")
    short = all(len(d) > 0 for d in dofs) and len(dofs) <= 9
    shown = ", ".join(
        (f"{idx[i]}{idx[j]}" if short else f"{i}–{j}") for i, j in nz
    )
    con.out(f"  non-zero couplings:  {len(nz)} of {len(dofs) ** 2}: {shown}")
    quiet = info.get("negligible_dofs") or {}
    if quiet:
        from ..identify.prepare import NEGLIGIBLE_DOF

        con.out(f"  radiate nothing:     {', '.join(quiet)} (below {NEGLIGIBLE_DOF:g} of their "
                "body's translation at its length scale: BEM noise; the fit leaves them and "
                "their couplings out)")
    neg = [(i, j) for i, j in info.get("negligible_couplings") or []
           if i not in quiet and j not in quiet]
    if neg:
        from ..identify.radiation import NEGLIGIBLE_COUPLING

        con.out(f"  negligible:          {len(neg)} more, below {NEGLIGIBLE_COUPLING:g} of "
                "their diagonals (BEM noise; the fit leaves them out): "
                + ", ".join((f"{idx[i]}{idx[j]}" if short else f"{i}–{j}") for i, j in neg))
    if info["findings"]:
        con.out("  data-quality findings:")
        for f in info["findings"]:
            con.out(f"    [{f['severity']}] {f['message']}")
    else:
        con.out("  data-quality findings: none")


def add_parser(sub: Any, common: argparse.ArgumentParser, summary: str) -> None:
    """The ``inspect`` subcommand and its options (``summary``: its line in ``cummins --help``)."""
    p = command_parser(sub, common, "inspect", summary,
                       description="Show the DOFs, frequencies, what the file holds (A∞, A(0), "
                                   "excitation, hydrostatics, inertia), the non-zero couplings "
                                   "and the data-quality findings.",
                       epilog="examples:\n  cummins inspect semisub.1\n"
                              "  cummins inspect barge.nc --json | jq .nonzero_couplings\n"
                              "  cummins inspect data/*.nc data/*.1   (several files)\n")
    p.add_argument("file", nargs="+", help="WAMIT .1, Capytaine/cummins .nc, MSS .mat, BEMIO "
                                           ".h5 or a Nemoh folder (several: one result each)")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")
    reader_options(p)
    p.set_defaults(func=cmd_inspect)
