"""The ``cummins`` command line: inspect, fit, check, simulate, export, report, demo.

``main(argv=None) -> int`` never raises for a user error: it prints ``cummins: error: ...`` on
stderr and returns an exit code (see :data:`EXIT_CODES`); ``--debug`` shows the traceback.
Heavy modules (the fitting, matplotlib) are imported only by the subcommands that need them.

One module per command (:mod:`.inspect`, :mod:`.fit`, :mod:`.check`, :mod:`.simulate`,
:mod:`.export`, :mod:`.report`, :mod:`.demo`), each with its ``add_parser`` and its ``cmd_*``;
what several share sits in :mod:`._common` (console, exit codes, reading, token parsing),
:mod:`._options` (shared argument groups), :mod:`._fitting` and :mod:`._data`.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import os
import sys
import traceback
from collections.abc import Callable, Iterator, Sequence

from .. import __version__
from ..errors import CumminsError, FileFormatError, FitError, HydroDataError, ModelError
from ._common import (
    EXIT_CODES,
    EXIT_FIT,
    EXIT_INPUT,
    EXIT_INTERNAL,
    EXIT_INTERRUPT,
    EXIT_MISSING,
    EXIT_MODEL,
    EXIT_OK,
    EXIT_OUTPUT,
    EXIT_REQUIREMENT,
    EXIT_USAGE,
    Console,
    MissingFeature,
    OutputError,
    RequirementFailed,
    UsageError,
)
from ._options import common_options

__all__ = ["main", "EXIT_CODES"]

#: The subcommands in the order ``cummins --help`` lists them, with the line it gives each. A
#: command's module (``cummins.cli.<name>``) is imported only when that command is parsed, so
#: ``cummins --help`` loads none of them.
COMMANDS: dict[str, str] = {
    "inspect": "show what a hydrodynamic data file holds",
    "fit": "fit every non-zero coupling and save the model",
    "check": "check stability, passivity and metrics of a saved model",
    "simulate": "simulate the Cummins equation in waves",
    "export": "export a model to HydroDyn, WEC-Sim BEMIO, MSS or JSON",
    "report": "write the self-contained HTML report of a fit",
    "demo": "run the whole pipeline on the bundled semi-submersible",
}

_MAIN_EPILOG = """\
commands work together:
  cummins inspect semisub.1                      what the file holds, data-quality warnings
  cummins fit semisub.1 -o model.nc              fit every non-zero coupling, save the model
  cummins check model.nc                         stable? passive? (exit 1 if not)
  cummins report semisub.1 -o report.html        fit and write the HTML report
  cummins simulate model.nc --hs 3 --tp 9 --duration 3600 -o motions.nc
  cummins export model.nc --to hydrodyn -o semisub.ss
  cummins demo -o demo-out                       the whole pipeline on the bundled example

exit codes:
""" + "\n".join(f"  {k:<4} {v}" for k, v in EXIT_CODES.items()) + """

Errors are one line on stderr ("cummins: error: ..."); --debug shows the traceback.
Progress goes to stderr (silence it with --quiet), results to stdout (--json for scripts).
"""


def _command_named(argv: Sequence[str]) -> str | None:
    """The command ``argv`` runs: its first token that is not an option (the top level has
    flags only, so no option takes that token as its value)."""
    return next((str(tok) for tok in argv if not str(tok).startswith("-")), None)


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The ``cummins`` parser. Only the command ``argv`` names gets its options (all of them
    when ``argv`` is None); the others are listed with their help line."""
    common = common_options()
    fmt = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(
        prog="cummins",
        description="Identify state-space fluid-memory models for the Cummins equation from "
                    "frequency-domain BEM data (Perez & Fossen 2009), check, simulate, export "
                    "and report them.",
        epilog=_MAIN_EPILOG, formatter_class=fmt, parents=[common],
    )
    parser.add_argument("--version", action="version", version=f"cummins {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    wanted = None if argv is None else _command_named(argv)
    for name, summary in COMMANDS.items():
        if argv is None or name == wanted:
            importlib.import_module(f".{name}", __name__).add_parser(sub, common, summary)
        else:
            sub.add_parser(name, help=summary)
    return parser


def _exit_code(exc: BaseException) -> int:
    if isinstance(exc, RequirementFailed):
        return EXIT_REQUIREMENT
    if isinstance(exc, UsageError):
        return EXIT_USAGE
    if isinstance(exc, (OutputError, FileExistsError)):
        return EXIT_OUTPUT
    if isinstance(exc, MissingFeature):
        return EXIT_MISSING
    if isinstance(exc, FitError):
        return EXIT_FIT
    if isinstance(exc, ModelError):
        return EXIT_MODEL
    if isinstance(exc, (FileFormatError, HydroDataError, FileNotFoundError, IsADirectoryError,
                        NotADirectoryError, PermissionError, OSError)):
        return EXIT_INPUT
    return EXIT_INTERNAL



@contextlib.contextmanager
def _logging(level: int) -> Iterator[None]:
    logger = logging.getLogger("cummins")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("cummins: %(name)s: %(message)s"))
    old_level, old_prop = logger.level, logger.propagate
    logger.addHandler(handler)
    logger.setLevel(level)
    logger.propagate = False
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(old_level)
        logger.propagate = old_prop



def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``cummins`` command line; returns the exit code (see :data:`EXIT_CODES`)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) and usage errors (2)
        return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
    for name, default in (("quiet", False), ("verbose", 0), ("debug", False)):
        if not hasattr(args, name):
            setattr(args, name, default)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    con = Console(quiet=args.quiet)
    if args.quiet:
        level = logging.ERROR
    else:
        level = {0: logging.WARNING, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    func: Callable[[argparse.Namespace, Console], int] = args.func
    with _logging(level):
        try:
            return func(args, con)
        except KeyboardInterrupt:
            con.error("interrupted")
            return EXIT_INTERRUPT
        except BrokenPipeError:
            # the reader of stdout went away (`cummins inspect ... | head`): not an error
            with contextlib.suppress(OSError):
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())
            return EXIT_OK
        except Exception as exc:
            code = _exit_code(exc)
            if args.debug:
                traceback.print_exc(file=sys.stderr)
            msg = str(exc) or type(exc).__name__
            if code == EXIT_INTERNAL:
                msg = f"internal error ({type(exc).__name__}: {msg}); rerun with --debug and " \
                      "report it"
            elif isinstance(exc, OSError) and not isinstance(exc, CumminsError) and exc.filename:
                msg = f"{exc.filename}: {exc.strerror or msg}"
            con.error(msg)
            if code == EXIT_USAGE:
                print(f"(see 'cummins {args.command} --help')", file=sys.stderr)
            return code

