"""Argument groups several commands share (general, reading the data, the body, fitting)."""

from __future__ import annotations

import argparse
from typing import Any


def common_options() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_argument_group("general options")
    g.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                   help="no progress or warnings on stderr (errors are still printed)")
    g.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                   help="log diagnostics on stderr (-vv for iteration details)")
    g.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                   help="show the traceback of an error")
    return p


def reader_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("reading the data")
    g.add_argument("--format", choices=["wamit", "capytaine", "mss", "nemoh", "bemio", "cummins"],
                   help="force the input format instead of sniffing it")
    g.add_argument("--rho", type=float, help="water density [kg/m^3] if the file lacks it")
    g.add_argument("--g", type=float, help="gravity [m/s^2] if the file lacks it")
    g.add_argument("--ulen", type=float, help="WAMIT length scale ULEN [m] if the file lacks it")
    g.add_argument("--speed", type=float, metavar="U",
                   help="forward speed [m/s] to read from an MSS file with several speeds")
    g.add_argument("--iperout", type=int, choices=[1, 2, 3, 4],
                   help="WAMIT .1: what the first column holds, as WAMIT's IPEROUT (1 period, "
                        "2 frequency, 3/4 wavenumber; default the .cfg's, else 1)")


def body_options(p: argparse.ArgumentParser, *, moorings: bool = True) -> None:
    g = p.add_argument_group("the body (when neither the data nor the model hold the mass"
                             + ("; moorings)" if moorings else ")"))
    g.add_argument("--mass", type=float, metavar="KG",
                   help="rigid-body mass [kg] (with --inertia: a diagonal mass matrix)")
    g.add_argument("--inertia", nargs="+", metavar="DOF=KGM2",
                   help="moments of inertia [kg m^2] of the rotations, e.g. Roll=1e9 Pitch=1e9 "
                        "Yaw=2e9")
    g.add_argument("--mass-from", metavar="FILE",
                   help="take the mass matrix from this hydrodynamic data file")
    if moorings:
        g.add_argument("--stiffness", nargs="+", metavar="DOF=VALUE",
                       help="extra (mooring) stiffness per DOF [N/m | N m/rad], e.g. "
                            "Surge=1e5 Sway=1e5 Yaw=1e8")
        g.add_argument("--damping", nargs="+", metavar="DOF=VALUE",
                       help="extra linear damping per DOF [N s/m | N m s/rad], e.g. Surge=1e5")


def fit_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("fit options (override the config's [fit] table)")
    g.add_argument("--config", metavar="TOML", help="read run options from a TOML run config")
    g.add_argument("--save-config", metavar="TOML",
                   help="write every choice of this run (with the orders chosen) to a TOML file")
    g.add_argument("--order", nargs="+", metavar="N",
                   help="'auto' (default), one order for all, or COUPLING=N pairs (33=8 15=5)")
    g.add_argument("--max-order", type=int, metavar="N", help="highest order the search tries")
    g.add_argument("--band", nargs=2, type=float, metavar=("LOW", "HIGH"),
                   help="frequency band to fit [rad/s]")
    g.add_argument("--ainf", choices=["data", "estimate"],
                   help="A∞ from the data, or estimated jointly (section 9; automatic when the "
                        "data have none)")
    g.add_argument("--passivity", choices=["diagonal", "mimo", "check"],
                   help="enforce passivity of the whole MIMO model (mimo, default), only per "
                        "diagonal coupling (diagonal), or only decide it (check)")
    g.add_argument("--couplings", nargs="+", metavar="IJ",
                   help="fit only these couplings (33 15 or Heave,Heave ...)")
    g.add_argument("--workers", metavar="N",
                   help="processes to fit the couplings on: 'auto' (default: one per core) or "
                        "N (1: serial); the model does not depend on it")
    g.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="any other fit_radiation option (VALUE in TOML syntax); repeatable")


def command_parser(sub: Any, common: argparse.ArgumentParser, name: str, summary: str, *,
                   description: str, epilog: str) -> argparse.ArgumentParser:
    """The subparser of command ``name``: the general options, its help line ``summary``, and
    the epilog printed as written (examples keep their line breaks)."""
    parser: argparse.ArgumentParser = sub.add_parser(
        name, parents=[common], formatter_class=argparse.RawDescriptionHelpFormatter,
        help=summary, description=description, epilog=epilog)
    return parser
