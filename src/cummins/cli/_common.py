"""What every ``cummins`` command shares: exit codes, the console, output paths, reading the
data, parsing DOF and coupling tokens."""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
import warnings
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import errors as _errors
from ..errors import CumminsError, FileFormatError

if TYPE_CHECKING:
    import xarray as xr

EXIT_OK = 0
EXIT_REQUIREMENT = 1
EXIT_USAGE = 2
EXIT_INPUT = 3
EXIT_FIT = 4
EXIT_MODEL = 5
EXIT_OUTPUT = 6
EXIT_MISSING = 7
EXIT_INTERNAL = 70
EXIT_INTERRUPT = 130


#: Exit codes, documented in ``cummins --help``.
EXIT_CODES: dict[int, str] = {
    EXIT_OK: "success",
    EXIT_REQUIREMENT: "a requirement failed (check: unstable, not passive, metric below threshold)",
    EXIT_USAGE: "usage error (unknown option, bad value)",
    EXIT_INPUT: "input or data error (missing/unreadable file, bad format, bad data, bad config)",
    EXIT_FIT: "fit error (no model meets the requirements)",
    EXIT_MODEL: "model error (malformed model file, model misused)",
    EXIT_OUTPUT: "output error (exists without --force, folder missing or not writable)",
    EXIT_MISSING: "a feature this command needs is not available (missing optional package)",
    EXIT_INTERNAL: "internal error (a bug: rerun with --debug and report it)",
    EXIT_INTERRUPT: "interrupted",
}


log = logging.getLogger("cummins.cli")


class UsageError(CumminsError):
    """A bad option value found after argparse (exit 2)."""


# An output cannot be written (exit 6): the library's class, so API writes map there too.
OutputError = _errors.OutputError


class RequirementFailed(CumminsError):
    """``check`` found a requirement not met (exit 1); the report is already printed."""


class MissingFeature(CumminsError):
    """A library piece or optional package the command needs is missing (exit 7)."""


class Console:
    """stdout for results, stderr for progress, warnings and errors; quiet drops progress."""

    def __init__(self, quiet: bool = False) -> None:
        self.quiet = quiet

    def out(self, text: str = "") -> None:
        print(text, file=sys.stdout)

    def progress(self, text: str) -> None:
        if not self.quiet:
            print(f"cummins: {text}", file=sys.stderr, flush=True)

    def warn(self, text: str) -> None:
        if not self.quiet:
            print(f"cummins: warning: {text}", file=sys.stderr, flush=True)

    def error(self, text: str) -> None:
        print(f"cummins: error: {text}", file=sys.stderr, flush=True)


def print_json(con: Console, obj: Any) -> None:
    # numpy comes with the JSON converter, so only commands that print JSON import it
    from ..io.json_write import dumps

    con.out(dumps(obj, indent=2))


def check_output(path: str | Path, force: bool) -> Path:
    """Fail early (before any work) if ``path`` cannot be written."""
    p = Path(path)
    if p.is_dir():
        raise OutputError(f"{p}: is a folder; give a file name")
    if p.exists() and not force:
        raise OutputError(f"{p}: exists; pass --force to replace it")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.exists():
        raise OutputError(f"{parent}: the output folder does not exist; create it first")
    if not parent.is_dir():
        raise OutputError(f"{parent}: is not a folder, so {p.name} cannot be written there")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{parent}: the output folder is not writable")
    return p


def output_path(args: argparse.Namespace, name: str, *, binary: str = "") -> tuple[Path, bool]:
    """The file to write -o to, and whether it goes to stdout (``-o -``, text formats only:
    written to a temporary ``name``, then copied out by :func:`send_to_stdout`)."""
    if str(args.output) != "-":
        return check_output(args.output, args.force), False
    if binary:
        raise OutputError(f"-o -: {binary}, which cannot be written to stdout; give a file name")
    if getattr(args, "json", False):
        raise UsageError("-o - puts the output itself on stdout; it cannot take --json too")
    import tempfile

    return Path(tempfile.mkdtemp(prefix="cummins-")) / name, True


def send_to_stdout(path: Path) -> None:
    import shutil

    try:
        sys.stdout.write(path.read_text(encoding="utf-8"))
        sys.stdout.flush()
    finally:
        shutil.rmtree(path.parent, ignore_errors=True)


def make_folder(path: Path) -> None:
    """Create the output folder ``path`` (not its parents: a missing parent is a typo)."""
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"{parent}: the parent folder does not exist")
    path.mkdir()


def api(name: str) -> Any:
    """A public function of cummins, or MissingFeature if this installation lacks it."""
    import importlib

    import cummins

    try:
        if ":" in name:
            mod, attr = name.split(":")
            return getattr(importlib.import_module(mod), attr)
        return getattr(cummins, name)
    except (ImportError, AttributeError) as exc:
        raise MissingFeature(f"{name} is not available in this version of cummins ({exc})"
                             ) from exc


def check_input(path: str | Path) -> Path:
    p = Path(path)
    if not p.exists():
        raise FileFormatError("no such file or folder; check the path", path=p)
    return p


def sha256(path: str | Path) -> str:
    from ..io._files import file_sha256

    return file_sha256(path)


@contextlib.contextmanager
def collect_warnings(con: Console, *, drop: tuple[type[Warning], ...] = ()) -> Iterator[list]:
    """Turn Python warnings of a step into ``cummins: warning:`` lines (after the step)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield caught
    seen = set()
    for w in caught:
        if drop and issubclass(w.category, drop):
            continue
        msg = str(w.message)
        if msg not in seen:
            seen.add(msg)
            con.warn(msg)


#: Reader options: recorded in a run config's [input] table, since they change the data.
READER_OPTIONS = ("format", "rho", "g", "ulen", "speed", "iperout")


def reader_kwargs(args: argparse.Namespace, cfg: Mapping[str, Any] | None = None
                   ) -> dict[str, Any]:
    """read_hydro options from the command line, else from the config's [input] table."""
    inp = dict((cfg or {}).get("input", {}))
    kw = {}
    for k in READER_OPTIONS:
        v = getattr(args, k, None)
        if v is None and k in ("rho", "g", "ulen"):
            v = inp.get(k)
        if v is not None:
            kw[k] = v
    return kw


def read_data(path: str | Path, args: argparse.Namespace, con: Console, *,
              drop_data_warnings: bool = False, cfg: Mapping[str, Any] | None = None
              ) -> xr.Dataset:
    from ..errors import HydroDataWarning

    read_hydro = api("read_hydro")

    p = check_input(path)
    kw = reader_kwargs(args, cfg)
    con.progress(f"reading {p}")
    drop = (HydroDataWarning,) if drop_data_warnings else ()
    with collect_warnings(con, drop=drop):
        try:
            return read_hydro(p, **kw)
        except FileFormatError as exc:
            if not exc.missing:
                raise
            # the reader names its keyword arguments; say which options give them here
            opts = " ".join(f"--{name} VALUE" for name in exc.missing)
            raise FileFormatError(f"{exc} (command line: {opts})") from None


def dofs_of(hydro: xr.Dataset) -> list[str]:
    return [str(d) for d in hydro["influenced_dof"].values]


def parse_coupling(token: str, dofs: Sequence[str]) -> tuple[str, str]:
    """``"33"`` (1-based DOF indices, up to 9 DOFs) or ``"Heave,Heave"`` -> DOF names."""
    t = token.strip()
    if "," in t:
        i, j = (x.strip() for x in t.split(",", 1))
        for d in (i, j):
            if d not in dofs:
                raise UsageError(
                    f"coupling {token!r}: unknown DOF {d!r}; the data have {list(dofs)}")
        return i, j
    if len(t) == 2 and t.isdigit() and len(dofs) <= 9:
        a, b = int(t[0]), int(t[1])
        if not (1 <= a <= len(dofs) and 1 <= b <= len(dofs)):
            raise UsageError(f"coupling {token!r}: DOF indices must be 1..{len(dofs)}")
        return dofs[a - 1], dofs[b - 1]
    raise UsageError(
        f"coupling {token!r}: write it as two DOF indices (\"33\", 1-based) or two DOF names "
        "(\"Heave,Heave\")"
    )


def parse_dof(token: str, dofs: Sequence[str]) -> str:
    """A DOF by name or 1-based index."""
    t = token.strip()
    if t in dofs:
        return t
    if t.isdigit() and 1 <= int(t) <= len(dofs):
        return dofs[int(t) - 1]
    raise UsageError(f"DOF {token!r}: give a name ({', '.join(dofs)}) or an index 1..{len(dofs)}")


def parse_value(text: str) -> Any:
    """A TOML value (number, bool, string, array, inline table), or the bare text."""
    from ..config import load_toml

    try:
        return load_toml(f"v = {text}")["v"]
    except ValueError:
        return text


def parse_workers(args: argparse.Namespace) -> Any:
    """--workers as run_items takes it ('auto' when not given)."""
    w = getattr(args, "workers", None)
    if not w or w == "auto":
        return "auto"
    if not (str(w).isdigit() and int(w) >= 1):
        raise UsageError(f"--workers {w!r}: give 'auto' or a number of processes >= 1")
    return int(w)


def need_matplotlib() -> None:
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:
        raise MissingFeature(
            "the report needs matplotlib: pip install 'cummins[plot]'"
        ) from exc
