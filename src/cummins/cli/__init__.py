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
import logging
import os
import sys
import traceback
from collections.abc import Callable, Iterator, Sequence

from .. import __version__
from ..errors import CumminsError, FileFormatError, FitError, HydroDataError, ModelError
from . import check, demo, export, fit, inspect, report, simulate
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

#: The subcommands in the order ``cummins --help`` lists them.
COMMANDS = (inspect, fit, check, simulate, export, report, demo)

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


def build_parser() -> argparse.ArgumentParser:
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
    for command in COMMANDS:
        command.add_parser(sub, common)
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
    parser = build_parser()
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

