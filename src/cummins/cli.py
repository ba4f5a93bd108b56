"""The ``cummins`` command line: inspect, fit, check, simulate, export, report, demo.

``main(argv=None) -> int`` never raises for a user error: it prints ``cummins: error: ...`` on
stderr and returns an exit code (see :data:`EXIT_CODES`); ``--debug`` shows the traceback.
Heavy modules (the fitting, matplotlib) are imported only by the subcommands that need them.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import math
import os
import sys
import time
import traceback
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, cast

from . import __version__
from . import errors as _errors
from .errors import CumminsError, FileFormatError, FitError, HydroDataError, ModelError

__all__ = ["main", "EXIT_CODES"]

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


# ----------------------------------------------------------------------------- output


def _jsonable(obj: Any) -> Any:
    # numpy is imported with the JSON helper, so only by commands that print or write JSON
    from ._json import jsonable

    return jsonable(obj)


class _Console:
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


def _print_json(con: _Console, obj: Any) -> None:
    con.out(json.dumps(_jsonable(obj), indent=2, allow_nan=False))


# ----------------------------------------------------------------------------- helpers


def _check_output(path: str | Path, force: bool) -> Path:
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


def _output_path(args: argparse.Namespace, name: str, *, binary: str = "") -> tuple[Path, bool]:
    """The file to write -o to, and whether it goes to stdout (``-o -``, text formats only:
    written to a temporary ``name``, then copied out by :func:`_send_to_stdout`)."""
    if str(args.output) != "-":
        return _check_output(args.output, args.force), False
    if binary:
        raise OutputError(f"-o -: {binary}, which cannot be written to stdout; give a file name")
    if getattr(args, "json", False):
        raise UsageError("-o - puts the output itself on stdout; it cannot take --json too")
    import tempfile

    return Path(tempfile.mkdtemp(prefix="cummins-")) / name, True


def _send_to_stdout(path: Path) -> None:
    import shutil

    try:
        sys.stdout.write(path.read_text(encoding="utf-8"))
        sys.stdout.flush()
    finally:
        shutil.rmtree(path.parent, ignore_errors=True)


def _make_folder(path: Path) -> None:
    """Create the output folder ``path`` (not its parents: a missing parent is a typo)."""
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"{parent}: the parent folder does not exist")
    path.mkdir()


def _api(name: str) -> Any:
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


def _check_input(path: str | Path) -> Path:
    p = Path(path)
    if not p.exists():
        raise FileFormatError("no such file or folder; check the path", path=p)
    return p


def _sha256(path: str | Path) -> str:
    from .io._files import file_sha256

    return file_sha256(path)


@contextlib.contextmanager
def _collect_warnings(con: _Console, *, drop: tuple[type[Warning], ...] = ()) -> Iterator[list]:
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


def _reader_kwargs(args: argparse.Namespace, cfg: Mapping[str, Any] | None = None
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


def _read_hydro(path: str | Path, args: argparse.Namespace, con: _Console, *,
                drop_data_warnings: bool = False, cfg: Mapping[str, Any] | None = None) -> Any:
    from .errors import HydroDataWarning

    read_hydro = _api("read_hydro")

    p = _check_input(path)
    kw = _reader_kwargs(args, cfg)
    con.progress(f"reading {p}")
    drop = (HydroDataWarning,) if drop_data_warnings else ()
    with _collect_warnings(con, drop=drop):
        try:
            return read_hydro(p, **kw)
        except FileFormatError as exc:
            if not exc.missing:
                raise
            # the reader names its keyword arguments; say which options give them here
            opts = " ".join(f"--{name} VALUE" for name in exc.missing)
            raise FileFormatError(f"{exc} (command line: {opts})") from None


def _dofs(hydro: Any) -> list[str]:
    return [str(d) for d in hydro["influenced_dof"].values]


def _parse_coupling(token: str, dofs: Sequence[str]) -> tuple[str, str]:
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


def _parse_dof(token: str, dofs: Sequence[str]) -> str:
    """A DOF by name or 1-based index."""
    t = token.strip()
    if t in dofs:
        return t
    if t.isdigit() and 1 <= int(t) <= len(dofs):
        return dofs[int(t) - 1]
    raise UsageError(f"DOF {token!r}: give a name ({', '.join(dofs)}) or an index 1..{len(dofs)}")


def _parse_value(text: str) -> Any:
    """A TOML value (number, bool, string, array, inline table), or the bare text."""
    from .config import _load_toml

    try:
        return _load_toml(f"v = {text}")["v"]
    except ValueError:
        return text


def _fit_signature() -> set[str] | None:
    from .config import _fit_parameters

    _api("fit_radiation")  # a clear MissingFeature if the fitting is not there
    return _fit_parameters()


def _fit_kwargs(args: argparse.Namespace, hydro: Any, cfg: Mapping[str, Any]) -> dict[str, Any]:
    """fit_radiation keywords: the config's [fit] table, overridden by the command line."""
    from .config import fit_options_from_config

    dofs = _dofs(hydro)
    kw: dict[str, Any] = fit_options_from_config(cfg, path=getattr(args, "config", None))
    if getattr(args, "order", None):
        tokens = args.order
        if len(tokens) == 1 and tokens[0] == "auto":
            kw["order"] = "auto"
        elif len(tokens) == 1 and tokens[0].isdigit() and "=" not in tokens[0]:
            kw["order"] = int(tokens[0])
        else:
            orders: dict[tuple[str, str], int] = {}
            for tok in tokens:
                if "=" not in tok:
                    raise UsageError(
                        f"--order {tok!r}: give 'auto', one order for all, or COUPLING=N "
                        "pairs such as 33=8 15=5"
                    )
                c, n = tok.rsplit("=", 1)
                if not n.strip().isdigit():
                    raise UsageError(f"--order {tok!r}: the order must be a positive integer")
                orders[_parse_coupling(c, dofs)] = int(n)
            kw["order"] = orders
    if getattr(args, "band", None):
        lo, hi = args.band
        if not (0 <= lo < hi):
            raise UsageError(f"--band {lo} {hi}: need 0 <= LOW < HIGH [rad/s]")
        kw["band"] = (lo, hi)
    if getattr(args, "max_order", None) is not None:
        kw["max_order"] = args.max_order
    if getattr(args, "ainf", None):
        kw["ainf"] = args.ainf
    if getattr(args, "passivity", None):
        kw["passivity"] = args.passivity
    if getattr(args, "workers", None):
        w = args.workers
        if w != "auto" and not (w.isdigit() and int(w) >= 1):
            raise UsageError(f"--workers {w!r}: give 'auto' or a number of processes >= 1")
        kw["workers"] = w if w == "auto" else int(w)
    if getattr(args, "couplings", None):
        kw["couplings"] = [_parse_coupling(c, dofs) for c in args.couplings]
    for item in getattr(args, "set", None) or []:
        if "=" not in item:
            raise UsageError(f"--set {item!r}: write KEY=VALUE (VALUE in TOML syntax)")
        k, v = item.split("=", 1)
        kw[k.strip()] = _parse_value(v.strip())
    known = _fit_signature()
    if known is not None:
        bad = sorted(k for k in kw if k not in known)
        if bad:
            raise UsageError(
                f"unknown fit option(s) {bad} (from --set or the config's [fit] table); "
                f"fit_radiation takes {sorted(known)}"
            )
    return kw


def _load_config(args: argparse.Namespace) -> dict[str, Any]:
    if not getattr(args, "config", None):
        return {}
    from .config import read_config

    return read_config(args.config)


def _input_from_config(args: argparse.Namespace, cfg: Mapping[str, Any], con: _Console) -> Path:
    """FILE from the command line, else the config's [input] file (relative to the config)."""
    file = getattr(args, "file", None)
    inp = cfg.get("input", {})
    if file is None:
        if not inp.get("file"):
            raise UsageError("give the data FILE (or a --config whose [input] table names it)")
        p = Path(str(inp["file"]))
        if not p.is_absolute() and getattr(args, "config", None):
            cand = Path(args.config).parent / p
            p = cand if cand.exists() else p
        file = p
    p = _check_input(file)
    want = inp.get("sha256")
    if want:
        got = _sha256(p)
        if got != want:
            con.warn(
                f"{p}: SHA-256 {got[:12]}… differs from the config's {str(want)[:12]}…; the "
                "input changed since the config was written, so the run will not repeat exactly"
            )
    return p


def _do_fit(hydro: Any, kw: Mapping[str, Any], con: _Console, source: Path,
            reader: Mapping[str, Any] | None = None) -> Any:

    fit_radiation = _api("fit_radiation")

    n = len(kw.get("couplings") or _fitted_couplings(hydro, kw))
    mode = kw.get("ainf", "data" if "added_mass_inf" in hydro else "estimate")
    con.progress(f"fitting {source.name} ({n} non-zero couplings, A∞: {mode}) ...")
    t0 = time.perf_counter()
    with _collect_warnings(con):
        fit = fit_radiation(hydro, **kw)
    dt = time.perf_counter() - t0
    con.progress(f"fitted {len(fit.couplings)} couplings in {dt:.2f} s "
                 f"(orders sum to {fit.total_order})")
    fit = _with_source(fit, source, hydro, reader)
    skipped = fit.options.get("negligible_couplings") or []
    if skipped:
        st = fit.options.get("negligible_strengths") or [None] * len(skipped)
        con.progress(f"skipped {len(skipped)} coupling(s) below {fit.options.get('negligible')} "
                     "of sqrt(max|K_ii| max|K_jj|) as numerical noise: " + ", ".join(
                         f"{i}–{j}" + ("" if s is None else f" ({s:.2g})")
                         for (i, j), s in zip(skipped, st, strict=False)))
    bad = [f"{i}–{j}" for (i, j), c in fit.couplings.items() if not c.stable]
    if bad:
        con.warn(f"{len(bad)} coupling(s) not stable: {', '.join(bad)}")
    bad = [f"{i}–{j}" for (i, j), c in fit.couplings.items() if c.is_diagonal and not c.passive]
    if bad:
        con.warn(f"{len(bad)} diagonal coupling(s) not passive: {', '.join(bad)} "
                 "('cummins check MODEL' exits 1 on this)")
    return fit


def _with_source(fit: Any, source: Path, hydro: Any,
                 reader: Mapping[str, Any] | None = None) -> Any:
    """Record in the fit what later commands need of its data (cummins.io.model.source_record:
    absolute path, hash, ρ, g, ULEN, the reader options, M when the data hold it)."""
    import dataclasses

    from .io.model import source_record

    src = dict(fit.source)
    rec = source_record(hydro, source, reader_options=dict(reader or {}),
                        sha256=src.get("sha256") or None)
    if src.get("format"):
        rec["format"] = src["format"]
    src.update(rec)
    if not fit.version:
        fit = dataclasses.replace(fit, version=__version__)
    return dataclasses.replace(fit, source=src)


def _save_config(path: str | Path, fit: Any, force: bool, args: argparse.Namespace,
                 cfg: Mapping[str, Any] | None = None,
                 extra: Mapping[str, Mapping[str, Any]] | None = None) -> Path:
    from .config import fit_config, write_config

    run = fit_config(fit, extra=extra)
    reader = {k: v for k, v in _reader_kwargs(args, cfg).items() if k != "format"}
    if reader:
        run.setdefault("input", {}).update(reader)
    return write_config(run, path, overwrite=force)


def _coupling_rows(fit: Any) -> list[dict[str, Any]]:
    from .report import coupling_rows

    return coupling_rows(fit)


def _fit_table(fit: Any) -> str:
    rows = _coupling_rows(fit)
    head = f"{'coupling':<24} {'n':>3} {'R2A':>8} {'R2B':>8} {'relerrK':>9} {'stable':>6} " \
           f"{'passive':>7} {'A_inf':>12} {'est':>4}"
    lines = [head, "-" * len(head)]

    def f(x: Any, spec: str) -> str:
        return "–" if x is None else format(x, spec)

    for r in rows:
        pas = "n/a" if r["passive"] is None else ("yes" if r["passive"] else "NO")
        lines.append(
            f"{r['coupling'].replace(',', '–'):<24} {r['order']:>3} {f(r['R2A'], '.5f'):>8} "
            f"{f(r['R2B'], '.5f'):>8} {f(r['relerrK'], '.3%'):>9} "
            f"{'yes' if r['stable'] else 'NO':>6} {pas:>7} {r['added_mass_inf']:>12.5g} "
            f"{'yes' if r['ainf_estimated'] else 'no':>4}"
            + ("" if r.get("ainf_well_determined") in (None, True) else
               f"  A∞ poorly determined (spread {100 * r['ainf_relative_spread']:.1f} %, tail "
               f"up to {100 * (r.get('ainf_tail_sensitivity') or 0.0):.1f} %)")
            + ("" if r.get("data_causal") in (None, True) else
               f"  data not causal (free poles fit {100 * r['cost_free_poles']:.2f} %)")
        )
    return "\n".join(lines)


def _fit_summary(fit: Any, extra: Mapping[str, Any] | None = None,
                 mimo: Mapping[str, Any] | None = None) -> dict[str, Any]:
    from .report import passivity_summary

    out = {
        "cummins_version": __version__,
        "fit_version": fit.version,
        "source": dict(fit.source),
        "options": dict(fit.options),
        "ainf_mode": fit.ainf_mode,
        "symmetric": fit.symmetric,
        "all_stable": fit.all_stable,
        **passivity_summary(fit, mimo if mimo is not None else _mimo_check(fit)),
        "total_order": fit.total_order,
        "couplings": _coupling_rows(fit),
    }
    out.update(extra or {})
    return out


def _read_model(path: str | Path) -> Any:
    p = _check_input(path)
    try:
        return _api("read_model")(p)
    except FileFormatError:
        if _is_hydro(p):
            raise FileFormatError(
                "is hydrodynamic data, not a model file; fit it first: "
                f"cummins fit {p} -o model.nc (then give model.nc here)", path=p) from None
        raise


def _is_hydro(p: Path) -> bool:
    """Whether ``p`` reads as hydrodynamic data (for the message of a model command)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _api("read_hydro")(p)
    except Exception:
        return False
    return True


def _model_data(fit: Any, args: argparse.Namespace, con: _Console) -> tuple[Any, str]:
    """The data a model was fitted on (--data, else the file recorded in the model) and a note
    on where they came from, or (None, why not)."""
    data = getattr(args, "data", None)
    src = dict(fit.source)
    if data is None:
        data = src.get("file")
        if not data or not Path(str(data)).exists():
            return None, f"not checked (the recorded data {data!r} are not found; pass --data)"
    same = bool(src.get("file")) and Path(str(data)).resolve() == Path(str(src["file"])).resolve()
    hydro = _read_hydro(data, _with_recorded_reader(args, src) if same else args, con,
                        drop_data_warnings=True)
    want = src.get("sha256")
    if want and _sha256(data) != want:
        con.warn(f"{data}: SHA-256 differs from the one recorded in the model: is this the data "
                 "the model was fitted on?")
        return hydro, f"{data} (SHA-256 differs from the model's!)"
    return hydro, f"{data} (SHA-256 matches)" if want else str(data)


def _with_recorded_reader(args: argparse.Namespace, src: Mapping[str, Any]
                          ) -> argparse.Namespace:
    """The command line with the reader options recorded in the model filled in where the
    command line does not give them (so --rho, --g, --ulen are not asked for again)."""
    rec = dict(src.get("reader_options") or {})
    if not rec:
        return args
    merged = argparse.Namespace(**vars(args))
    for k in READER_OPTIONS:
        if getattr(merged, k, None) is None and rec.get(k) is not None:
            setattr(merged, k, rec[k])
    return merged


def _recorded_mass(hydro: Any, fit: Any, con: _Console) -> Any:
    """The data with the mass matrix recorded in the model, when the data lack one."""
    import numpy as np

    src = dict(fit.source)
    if "inertia_matrix" in hydro or "inertia_matrix" not in src:
        return hydro
    dofs = [str(d) for d in src.get("inertia_dofs") or fit.dofs]
    have = _dofs(hydro)
    if sorted(dofs) != sorted(have):
        return hydro
    M = np.asarray(src["inertia_matrix"], dtype=float)
    if M.shape != (len(dofs), len(dofs)):
        return hydro
    order = [dofs.index(d) for d in have]
    hydro = hydro.copy()
    hydro["inertia_matrix"] = (("influenced_dof", "radiating_dof"), M[np.ix_(order, order)],
                               {"units": "kg | kg m | kg m^2", "source": "recorded in the model"})
    con.progress("mass matrix: as recorded in the model (the data hold none)")
    return hydro


def _hydro_for_model(fit: Any, args: argparse.Namespace, con: _Console) -> Any:
    """The data a model was fitted on, or HydroDataError if they are not found."""
    hydro, _ = _model_data(fit, args, con)
    if hydro is None:
        raise HydroDataError(
            f"this command needs the hydrodynamic data of the model (M, G, excitation); "
            f"the model records {dict(fit.source).get('file')!r}, which is not found: "
            "pass --data FILE"
        )
    return _recorded_mass(hydro, fit, con)


# ----------------------------------------------------------------------------- inspect


def _negligible(hydro: Any, kw: Mapping[str, Any] | None = None) -> list[tuple[str, str]]:
    """The off-diagonal couplings the fit leaves out as BEM noise (the fit's own test)."""
    from .identify.radiation import negligible_couplings

    tol = (kw or {}).get("negligible")
    return negligible_couplings(hydro) if tol is None else (
        negligible_couplings(hydro, tolerance=float(tol)) if float(tol) > 0 else [])


def _fitted_couplings(hydro: Any, kw: Mapping[str, Any] | None = None
                      ) -> list[tuple[str, str]]:
    """The non-zero couplings that the fit fits: nonzero_couplings without the negligible."""
    from .hydro import nonzero_couplings

    drop = set(_negligible(hydro, kw))
    return [p for p in nonzero_couplings(hydro) if tuple(p) not in drop]


def _inspect_data(hydro: Any, path: Path) -> dict[str, Any]:
    import numpy as np

    from .hydro import check_hydro, nonzero_couplings

    w = np.asarray(hydro["omega"].values, dtype=float)
    out: dict[str, Any] = {
        "file": str(path),
        "sha256": _sha256(path),
        "format": hydro.attrs.get("source_format"),
        "dofs": _dofs(hydro),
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
        "nonzero_couplings": [list(p) for p in _fitted_couplings(hydro)],
        "negligible_couplings": [list(p) for p in nonzero_couplings(hydro)
                                 if tuple(p) in set(_negligible(hydro))],
        "findings": [
            {"kind": f.kind, "severity": f.severity, "message": f.message, "details": f.details}
            for f in check_hydro(hydro)
        ],
    }
    return out


def cmd_inspect(args: argparse.Namespace, con: _Console) -> int:
    files = list(args.file)
    if len(files) == 1:
        info = _inspect_one(files[0], args, con)
        if args.json:
            _print_json(con, {"cummins_version": __version__, **info})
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
        _print_json(con, {"cummins_version": __version__, "files": results})
    return code


def _inspect_one(file: str, args: argparse.Namespace, con: _Console) -> dict[str, Any]:
    path = _check_input(file)
    hydro = _read_hydro(path, args, con, drop_data_warnings=True)
    return _inspect_data(hydro, path)


def _print_inspect(con: _Console, info: Mapping[str, Any]) -> None:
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
    neg = info.get("negligible_couplings") or []
    if neg:
        from .identify.radiation import NEGLIGIBLE_COUPLING

        con.out(f"  negligible:          {len(neg)} more, below {NEGLIGIBLE_COUPLING:g} of "
                "their diagonals (BEM noise; the fit leaves them out): "
                + ", ".join((f"{idx[i]}{idx[j]}" if short else f"{i}–{j}") for i, j in neg))
    if info["findings"]:
        con.out("  data-quality findings:")
        for f in info["findings"]:
            con.out(f"    [{f['severity']}] {f['message']}")
    else:
        con.out("  data-quality findings: none")


# ----------------------------------------------------------------------------- fit


def cmd_fit(args: argparse.Namespace, con: _Console) -> int:
    write_model = _api("write_model")
    cfg = _load_config(args)
    path = _input_from_config(args, cfg, con)
    out, _ = _output_path(args, "model.nc", binary="a model file is NetCDF (binary)")
    if args.save_config:
        _check_output(args.save_config, args.force)
    hydro = _read_hydro(path, args, con, cfg=cfg)
    kw = _fit_kwargs(args, hydro, cfg)
    fit = _do_fit(hydro, kw, con, path, _reader_kwargs(args, cfg))
    write_model(fit, out, overwrite=args.force)
    con.progress(f"wrote {out}")
    if args.save_config:
        _save_config(args.save_config, fit, args.force, args, cfg)
        con.progress(f"wrote {args.save_config}")
    mimo = _mimo_check(fit)
    if args.json:
        _print_json(con, _fit_summary(fit, {"model_file": str(out)}, mimo))
    elif not args.quiet:
        con.out(_fit_table(fit))
        con.out(f"MIMO passivity: {mimo['text']}")
    short = {k: c.info.get("requirements_not_met") or [] for k, c in fit.couplings.items()
             if c.info.get("requirements_met") is False}
    if short:
        # the model is written (every coupling has its best stable candidate); what fell
        # short is said, and the exit status says it too
        con.warn(f"{len(short)} coupling(s) do not meet the requirements (model written "
                 f"anyway to {out}):")
        for (i, j), why in short.items():
            con.warn(f"  {i}–{j}: {'; '.join(why)}")
        return EXIT_REQUIREMENT
    return EXIT_OK


# ----------------------------------------------------------------------------- check


def _structure_failures(c: Any) -> list[str]:
    """Table 2, properties 1-3: K̂(0) = 0 and relative degree exactly one (D = 0 is checked by
    CouplingFit itself)."""
    import numpy as np

    out = []
    scale = float(np.abs(c.num).max()) if c.num.size else 0.0
    if c.num.size and abs(float(c.num[-1])) > 1e-12 * max(scale, np.finfo(float).tiny):
        out.append("K̂(0) != 0 (no zero at s = 0)")
    if c.num.size != c.order or not scale or c.num[0] == 0:
        out.append(f"relative degree != 1 (deg num = {np.trim_zeros(c.num, 'f').size - 1}, "
                   f"deg den = {c.order})")
    return out


def _passivity_of(c: Any) -> tuple[bool | None, str]:
    """Passivity of one diagonal coupling decided again, exactly, from num/den."""
    from .validate.passivity import siso_passivity

    res = siso_passivity(c.num, c.den)
    passive = getattr(res, "passive", None)
    return (None if passive is None else bool(passive)), "exact test"


def cmd_check(args: argparse.Namespace, con: _Console) -> int:
    import numpy as np

    if args.min_r2 is not None and not (0.0 <= args.min_r2 <= 1.0):
        raise UsageError(f"--min-r2 {args.min_r2:g}: R² is at most 1; give a value in [0, 1] "
                         "(e.g. 0.99)")
    if args.max_relerr is not None and not (args.max_relerr > 0
                                            and math.isfinite(args.max_relerr)):
        raise UsageError(f"--max-relerr {args.max_relerr:g}: give a relative error > 0 "
                         "(e.g. 0.02 for 2 %)")
    if not (args.max_peak_ratio > 0 and math.isfinite(args.max_peak_ratio)):
        raise UsageError(f"--max-peak-ratio {args.max_peak_ratio:g}: give a ratio > 0 "
                         "(e.g. 1.1)")
    fit = _read_model(args.model)
    hydro, data_note = _model_data(fit, args, con)
    if hydro is not None:
        from .identify.radiation import fitted_hydro

        hydro = fitted_hydro(hydro, fit)  # the data as the fit saw them
    results: list[dict[str, Any]] = []
    failures: list[str] = []
    stable_all = True
    for row in _coupling_rows(fit):
        key = tuple(row["coupling"].split(","))
        c = fit.couplings[key]
        against = _against_data(c, hydro) if hydro is not None else {}
        stable = bool(np.all(np.real(np.linalg.eigvals(c.A)) < 0))
        if not c.is_diagonal:
            passive, how = None, "not required"
        elif not stable:
            passive, how = None, "not tested (unstable)"  # passivity presumes stability
        else:
            passive, how = _passivity_of(c)
        r = {**row, "stable": stable, "passive": passive, "passivity_test": how, "failed": []}
        r["failed"] += _structure_failures(c)
        if c.info.get("requirements_met") is False:  # what fit reported (and exited 1 for)
            r["failed"] += [f"as fitted: {why}" for why in
                            (c.info.get("requirements_not_met") or ["requirements not met"])]
        if not stable:
            r["failed"].append("unstable")
        stable_all = stable_all and stable
        if c.is_diagonal and stable and args.passive and passive is not True:
            r["failed"].append("not passive")
        for name, low in (("R2A", args.min_r2), ("R2B", args.min_r2)):
            if low is not None and (row[name] is None or row[name] < low):
                r["failed"].append(f"{name} < {low}")
        if args.max_relerr is not None and (row["relerrK"] is None
                                            or row["relerrK"] > args.max_relerr):
            r["failed"].append(f"relerrK > {args.max_relerr}")
        if against:
            r["data"] = against
            if args.max_peak_ratio is not None and against["peak_ratio"] > args.max_peak_ratio:
                r["failed"].append(f"max|K̂| = {against['peak_ratio']:.3g} × max|K data| > "
                                   f"{args.max_peak_ratio}")
            stored = row["relerrK"]
            if stored is not None and not math.isclose(against["relerrK"], stored, rel_tol=1e-6,
                                                       abs_tol=1e-12):
                r["failed"].append(f"stored relerrK {stored:.4g} != {against['relerrK']:.4g} "
                                   "on the data (fitted on other data?)")
        if r["failed"]:
            failures.append(f"{row['coupling'].replace(',', '–')}: {', '.join(r['failed'])}")
        results.append(r)
    mimo: dict[str, Any] = {"checked": False, "reason": "--no-mimo"}
    if args.mimo or args.require_mimo:
        mimo = _mimo_check(fit) if stable_all else {"checked": False,
                                                     "reason": "a coupling is unstable"}
        if args.require_mimo and mimo.get("passive") is not True:
            failures.append("MIMO model: not passive" if mimo.get("checked")
                            else f"MIMO model: passivity not checked ({mimo.get('reason')})")
    ok = not failures
    if args.json:
        _print_json(con, {"cummins_version": __version__, "model": str(args.model),
                          "source": dict(fit.source), "ok": ok, "couplings": results,
                          "mimo": mimo, "failures": failures, "data": data_note,
                          "requirements": {"stable": True, "passive": args.passive,
                                           "mimo_passive": args.require_mimo,
                                           "min_r2": args.min_r2, "max_relerr": args.max_relerr,
                                           "max_peak_ratio": args.max_peak_ratio}})
    else:
        con.out(f"{args.model}: {len(results)} couplings, fitted by cummins {fit.version} on "
                f"{dict(fit.source).get('file', '?')}")
        con.out(_fit_table(fit))
        con.out(f"against the data: {data_note}")
        if hydro is not None:
            worst = max(results, key=lambda r: r.get("data", {}).get("peak_ratio", 0.0))
            if worst.get("data"):
                con.out(f"  largest max|K̂(jω)| / max|K data|: {worst['data']['peak_ratio']:.3g} "
                        f"({worst['coupling'].replace(',', '–')}; required <= "
                        f"{args.max_peak_ratio:g})")
        if mimo.get("checked"):
            con.out(f"MIMO passivity: {mimo['text']}"
                    + ("" if mimo["passive"] or args.require_mimo else
                       " -- not required (--require-mimo); refit with --passivity mimo "
                       "to enforce it"))
        else:
            con.out(f"MIMO passivity: not checked ({mimo.get('reason')})")
        if ok:
            con.out("all requirements met")
        else:
            con.out("FAILED:")
            for f in failures:
                con.out(f"  {f}")
    return EXIT_OK if ok else EXIT_REQUIREMENT


def _against_data(c: Any, hydro: Any) -> dict[str, float]:
    """relerrK on the frequencies the fit used, and max|K̂(jω)| relative to max|K| of the data,
    the peak found on the dense grid, the data's frequencies and the model's own resonances
    (cummins.identify.guard.peak_response: a fit whose K̂ peaks above 1.1 max|K| between or
    beyond the data points has spikes the data do not show, and is not usable)."""
    import numpy as np

    from .identify.guard import peak_response

    sel = {"influenced_dof": c.influenced_dof, "radiating_dof": c.radiating_dof}
    w_all = np.asarray(hydro["omega"].values, dtype=float)
    A = np.asarray(hydro["added_mass"].sel(sel).values, dtype=float)
    B = np.asarray(hydro["radiation_damping"].sel(sel).values, dtype=float)
    K = B + 1j * w_all * (A - c.added_mass_inf)
    idx = np.abs(w_all[None, :] - np.asarray(c.omega)[:, None]).argmin(axis=1)
    Kd = K[idx]
    Kh = c.frequency_response(w_all[idx])
    peak, _ = peak_response(c.frequency_response, c.poles, extra=w_all)
    return {"relerrK": float(np.linalg.norm(Kd - Kh) / np.linalg.norm(Kd)),
            "peak_ratio": peak / float(np.abs(Kd).max())}


def _mimo_check(fit: Any) -> dict[str, Any]:
    """Exact passivity test of the assembled MIMO model (beyond the paper's per-coupling test):
    cummins.report.mimo_passivity, or why it could not run."""
    if not fit.all_stable:
        return {"checked": False, "passive": None, "reason": "a coupling is unstable",
                "text": "not checked (a coupling is unstable)"}
    try:
        from .report import mimo_passivity
    except ImportError as exc:
        return {"checked": False, "passive": None, "reason": str(exc),
                "text": f"not checked ({exc})"}
    return mimo_passivity(fit)


# ----------------------------------------------------------------------------- simulate

#: Default wave ramp of `cummins simulate`, in peak periods (or periods of a regular wave).
RAMP_PERIODS = 3.0


def _cummins_model(fit: Any, hydro: Any, extra: Mapping[str, Any] | None = None) -> Any:
    missing = [n for n in ("inertia_matrix", "hydrostatic_stiffness") if n not in hydro]
    if missing:
        src = hydro.attrs.get("source_file") or "the data"
        hint = ("; give the rigid-body inertia with --mass KG and --inertia Roll=KGM2 ... "
                "or --mass-from FILE (hydrodynamic data holding the mass matrix)"
                if "inertia_matrix" in missing else "")
        raise HydroDataError(
            f"{src}: the whole-body model needs {' and '.join(missing)}, which the data do not "
            "hold (WAMIT: a .frc in form 2 with the mass matrix, and a .hst, beside the .1)"
            + hint
        )
    return _api("cummins.simulate:cummins_model")(fit, hydro, **dict(extra or {}))


def _per_dof(option: str, tokens: Sequence[str] | None, dofs: Sequence[str],
             unit: Callable[[str], str]) -> dict[str, float]:
    """``DOF=VALUE`` tokens (DOF by name or 1-based index) -> {dof: value}."""
    out: dict[str, float] = {}
    for tok in tokens or ():
        if "=" not in tok:
            raise UsageError(f"{option} {tok!r}: write DOF=VALUE, e.g. {option} "
                             f"{dofs[0]}=1e5 [{unit(dofs[0])}]")
        d, v = tok.rsplit("=", 1)
        dof = _parse_dof(d, dofs)
        try:
            val = float(v)
        except ValueError:
            raise UsageError(f"{option} {tok!r}: {v!r} is not a number") from None
        if not (math.isfinite(val) and val >= 0):
            raise UsageError(f"{option} {tok!r}: the value must be a finite number >= 0 "
                             f"[{unit(dof)}]")
        if dof in out:
            raise UsageError(f"{option}: {dof} is given twice")
        out[dof] = val
    return out


def _diag(values: Mapping[str, float], dofs: Sequence[str]) -> Any:
    import numpy as np

    return np.diag([values.get(d, 0.0) for d in dofs])


def _stiffness_unit(d: str) -> str:
    from .conventions import is_rotation

    return "N m/rad" if is_rotation(d) else "N/m"


def _damping_unit(d: str) -> str:
    from .conventions import is_rotation

    return "N m s/rad" if is_rotation(d) else "N s/m"


def _moorings(args: argparse.Namespace, dofs: Sequence[str]) -> dict[str, Any]:
    """cummins_model keywords extra_stiffness/extra_damping from --stiffness/--damping, and what
    was given (for the output's provenance)."""
    out: dict[str, Any] = {}
    k = _per_dof("--stiffness", getattr(args, "stiffness", None), dofs, _stiffness_unit)
    c = _per_dof("--damping", getattr(args, "damping", None), dofs, _damping_unit)
    if k:
        out["extra_stiffness"] = _diag(k, dofs)
    if c:
        out["extra_damping"] = _diag(c, dofs)
    return out


def _with_mass(hydro: Any, args: argparse.Namespace, con: _Console) -> Any:
    """The data with the rigid-body inertia M of --mass/--inertia or --mass-from, if given."""
    import numpy as np

    from .conventions import is_rotation

    mass = getattr(args, "mass", None)
    inertia = getattr(args, "inertia", None)
    mass_from = getattr(args, "mass_from", None)
    if mass is None and not inertia and mass_from is None:
        return hydro
    dofs = _dofs(hydro)
    if mass_from is not None and (mass is not None or inertia):
        raise UsageError("give either --mass-from FILE or --mass/--inertia, not both")
    if mass_from is not None:
        other = _read_hydro(mass_from, args, con, drop_data_warnings=True)
        if "inertia_matrix" not in other:
            raise HydroDataError(f"{mass_from}: holds no mass matrix (inertia_matrix); "
                                 "give --mass and --inertia instead")
        have = _dofs(other)
        lost = [d for d in dofs if d not in have]
        if lost:
            raise HydroDataError(f"{mass_from}: its mass matrix has no DOFs {lost} "
                                 f"(it has {have})")
        M = np.asarray(other["inertia_matrix"].sel(influenced_dof=dofs, radiating_dof=dofs)
                       .values, dtype=float)
        how = f"from {mass_from}"
    else:
        rot = [d for d in dofs if is_rotation(d)]
        trans = [d for d in dofs if not is_rotation(d)]
        if trans and mass is None:
            raise UsageError(f"--inertia gives the rotations only; give --mass KG for {trans}")
        if mass is not None and not (math.isfinite(mass) and mass > 0):
            raise UsageError(f"--mass must be a positive number [kg], got {mass}")
        moments = _per_dof("--inertia", inertia, dofs, lambda d: "kg m^2")
        wrong = [d for d in moments if not is_rotation(d)]
        if wrong:
            raise UsageError(f"--inertia {wrong[0]}=...: {wrong[0]} is a translation; its "
                             "inertia is --mass")
        lacking = [d for d in rot if not moments.get(d, 0.0) > 0]
        if lacking:
            raise UsageError(f"--inertia: give a positive moment of inertia [kg m^2] for "
                             f"{lacking} (e.g. --inertia {lacking[0]}=1e9)")
        # (mass is not None when trans is non-empty: checked above; mypy cannot follow that)
        M = _diag({**{d: float(cast(float, mass)) for d in trans}, **moments}, dofs)
        how = "diagonal, from --mass/--inertia (no centre-of-gravity offset terms)"
    if "inertia_matrix" in hydro:
        con.warn("the data hold a mass matrix; the one given on the command line replaces it")
    hydro = hydro.copy()
    hydro["inertia_matrix"] = (("influenced_dof", "radiating_dof"), M,
                               {"units": "kg | kg m | kg m^2", "source": how})
    return hydro


def cmd_simulate(args: argparse.Namespace, con: _Console) -> int:
    import numpy as np

    out, to_stdout = _output_path(args, "motions.csv")  # -o -: CSV on stdout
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
    fit = _read_model(args.model)
    hydro = _with_mass(_hydro_for_model(fit, args, con), args, con)
    _check_heading(hydro, args.heading)
    extra = _moorings(args, _dofs(hydro))
    model = _cummins_model(fit, hydro, extra)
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
    res, dt = _simulate_waves(hydro, model, t, wave, con)
    con.progress(f"simulated in {dt:.2f} s (real-time factor {args.duration / max(dt, 1e-9):.0f})")
    wave_out = {k: v for k, v in wave.items() if k != "heading"}
    options = {"wave": {**wave_out, "heading_deg": args.heading}, "duration": args.duration,
               "dt": args.dt, "ramp_s": ramp,
               "extra_stiffness": _per_dof("--stiffness", args.stiffness, model.dofs,
                                           _stiffness_unit),
               "extra_damping": _per_dof("--damping", args.damping, model.dofs, _damping_unit),
               "mass": hydro["inertia_matrix"].attrs.get("source", "from the data")}
    meta = {
        "cummins_version": __version__,
        "model_file": str(args.model),
        "source_file": str(dict(fit.source).get("file", "")),
        "source_sha256": str(dict(fit.source).get("sha256", "")),
        "ramp_s": repr(float(ramp)),
        "options": json.dumps(_jsonable(options)),
    }
    _write_motions(res, out, meta, args.force)
    summary = _motion_summary(res, model)
    if to_stdout:
        _send_to_stdout(out)
        return EXIT_OK
    con.progress(f"wrote {out}")
    if args.json:
        _print_json(con, {**meta, "ramp_s": ramp, "options": options, "output": str(out),
                          "wall_time_s": dt, "statistics": summary})
    elif not args.quiet:
        con.out(f"{'DOF':<20} {'mean':>12} {'std':>12} {'max |x|':>12}")
        for d, st in summary.items():
            con.out(f"{d:<20} {st['mean']:>12.4g} {st['std']:>12.4g} {st['max_abs']:>12.4g}"
                    + ("   DRIFTS (no restoring)" if st.get("drifts") else ""))
    return EXIT_OK


def _check_heading(hydro: Any, heading_deg: float) -> None:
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


def _simulate_waves(hydro: Any, model: Any, t: Any, wave: Mapping[str, Any], con: _Console
                    ) -> tuple[Any, float]:
    """The motions of ``model`` in the wave (wave_excitation keywords) on the times ``t`` [s],
    and the wall time [s] it took."""
    wave_excitation = _api("cummins.simulate:wave_excitation")
    simulate = _api("cummins.simulate:simulate")
    t0 = time.perf_counter()
    with _collect_warnings(con):
        force = wave_excitation(hydro, t, **wave)
        res = simulate(model, t, force=force)
    return res, time.perf_counter() - t0


def _motion_summary(res: Any, model: Any = None) -> dict[str, dict[str, Any]]:
    """Mean, standard deviation and largest |ξ| of each DOF's displacement [m | rad] and, for a
    DOF without restoring, its trend and whether it drifts (cummins.simulate.drift)."""
    import numpy as np

    x = res["displacement"]
    dof_dim = [d for d in x.dims if d != "time"][0]
    out: dict[str, dict[str, Any]] = {}
    for d in x[dof_dim].values:
        v = np.asarray(x.sel({dof_dim: d}).values, dtype=float)
        out[str(d)] = {"mean": float(v.mean()), "std": float(v.std()),
                       "max_abs": float(np.abs(v).max())}
    if model is not None:
        drift = _api("cummins.simulate:drift")
        for d, v in drift(model, res).items():
            out[d].update(no_restoring=True, trend=v["trend"], drifts=v["drifts"])
    return out


def _write_motions(res: Any, out: Path, meta: Mapping[str, str], force: bool) -> None:
    """NetCDF with the run's provenance as attributes, or CSV with it as '#' comment lines."""
    from .io._files import atomic_output

    write_motions = _api("cummins.simulate:write_motions")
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


# ----------------------------------------------------------------------------- export


def _hydrodyn_companions(fit: Any, out: Path, to_stdout: bool, args: argparse.Namespace,
                         con: _Console) -> None:
    """With --wamit, the .1/.3/.hst HydroDyn reads beside the .ss; without, say when needed."""
    if getattr(args, "wamit", False):
        if to_stdout:
            raise UsageError("--wamit writes files beside the .ss: give -o PLATFORM.ss, not -")
        hydro = _hydro_for_model(fit, args, con)
        files = _api("write_wamit")(hydro, out.with_suffix(""), model=fit, overwrite=args.force)
        for path in files.values():
            con.progress(f"wrote {path}")
        con.progress(_api("cummins.io.wamit_write:hydrodyn_note")(hydro, fit)
                     + f"; PotFile = {out.with_suffix('').name}")
        return
    try:
        hydro, _ = _model_data(fit, args, con)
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


def cmd_export(args: argparse.Namespace, con: _Console) -> int:
    binary = {"bemio": "a BEMIO file is HDF5 (binary)", "mss": "an MSS file is MATLAB .mat "
              "(binary)"}.get(args.to, "")
    out, to_stdout = _output_path(args, "model.ss" if args.to == "hydrodyn" else "model.json",
                                  binary=binary)
    fit = _read_model(args.model)
    to = args.to
    if to == "json":
        from .io._files import atomic_output

        data = _model_json(fit)
        with atomic_output(out, overwrite=args.force) as tmp:
            tmp.write_text(json.dumps(_jsonable(data), indent=1, allow_nan=False) + "\n",
                           encoding="utf-8")
    else:
        if to == "hydrodyn":
            dofs = None
            if args.dofs:
                dofs = [_parse_dof(d, fit.dofs) for d in args.dofs]
            _api("write_hydrodyn_ss")(fit, out, dofs=dofs, dt=args.dt, overwrite=args.force)
            _hydrodyn_companions(fit, out, to_stdout, args, con)
        elif to == "bemio":
            writer = _api("write_bemio_h5")
            writer(_with_mass(_hydro_for_model(fit, args, con), args, con), fit, out,
                   overwrite=args.force)
        elif to == "mss":
            writer = _api("write_mss_abc")
            writer(fit, _with_mass(_hydro_for_model(fit, args, con), args, con), out,
                   overwrite=args.force)
    if to_stdout:
        _send_to_stdout(out)
        return EXIT_OK
    con.progress(f"wrote {out}")
    if args.json:
        _print_json(con, {"cummins_version": __version__, "output": str(out), "to": to,
                          "source": dict(fit.source)})
    return EXIT_OK


def _model_json(fit: Any) -> dict[str, Any]:
    """A plain JSON form of a fit: every coupling's K̂ as num/den and (A, B, C, D)."""
    return {
        "cummins_model_json": 1,
        "cummins_version": __version__,
        "fit_version": fit.version,
        "source": dict(fit.source),
        "options": dict(fit.options),
        "dofs": list(fit.dofs),
        "ainf_mode": fit.ainf_mode,
        "symmetric": fit.symmetric,
        "added_mass_inf": fit.added_mass_inf,
        "couplings": [
            {
                "influenced_dof": c.influenced_dof, "radiating_dof": c.radiating_dof,
                "order": c.order, "num": c.num, "den": c.den, "A": c.A, "B": c.B, "C": c.C,
                "D": c.D, "stable": c.stable, "passive": c.passive, "metrics": dict(c.metrics),
                "band": list(c.band), "added_mass_inf": c.added_mass_inf,
                "ainf_estimated": c.ainf_estimated,
                "dropped": [list(d) for d in c.dropped],
            }
            for c in fit.couplings.values()
        ],
    }


# ----------------------------------------------------------------------------- report


def _workers(args: argparse.Namespace) -> Any:
    """--workers as run_items takes it ('auto' when not given)."""
    w = getattr(args, "workers", None)
    if not w or w == "auto":
        return "auto"
    if not (str(w).isdigit() and int(w) >= 1):
        raise UsageError(f"--workers {w!r}: give 'auto' or a number of processes >= 1")
    return int(w)


def _need_matplotlib() -> None:
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:
        raise MissingFeature(
            "the report needs matplotlib: pip install 'cummins[plot]'"
        ) from exc


def _try_cummins_model(fit: Any, hydro: Any, con: _Console) -> Any:
    if not all(n in hydro for n in ("inertia_matrix", "hydrostatic_stiffness")):
        return None
    try:
        return _cummins_model(fit, hydro)
    except MissingFeature:
        return None
    except CumminsError as exc:
        con.warn(f"no whole-body model for the report: {exc}")
        return None


def cmd_report(args: argparse.Namespace, con: _Console) -> int:
    _need_matplotlib()
    cfg = _load_config(args)
    files = list(args.file or [])
    if len(files) > 1:
        return _report_many(files, args, cfg, con)
    args.file = files[0] if files else None
    out, to_stdout = _output_path(args, "report.html")
    if args.save_config:
        _check_output(args.save_config, args.force)
    if args.model:
        fit = _read_model(args.model)
        if args.file is not None:
            args.data = args.file
        hydro = _hydro_for_model(fit, args, con)
    else:
        path = _input_from_config(args, cfg, con)
        hydro = _read_hydro(path, args, con, cfg=cfg)
        fit = _do_fit(hydro, _fit_kwargs(args, hydro, cfg), con, path, _reader_kwargs(args, cfg))
    if args.save_config:
        _save_config(args.save_config, fit, args.force, args, cfg)
    _write_one_report(hydro, fit, out, args, con, shown="the report to stdout" if to_stdout
                      else None)
    if to_stdout:
        _send_to_stdout(out)
        return EXIT_OK
    if args.json:
        _print_json(con, _fit_summary(fit, {"report": str(out)}))
    return EXIT_OK


def _write_one_report(hydro: Any, fit: Any, out: Path, args: argparse.Namespace,
                      con: _Console, shown: str | None = None) -> None:
    from .report import write_report

    model = _try_cummins_model(fit, hydro, con)
    con.progress(f"drawing {len(fit.couplings)} couplings ...")
    t0 = time.perf_counter()
    with _collect_warnings(con):
        write_report(hydro, fit, out, model=model, overwrite=args.force,
                     options={"command": "report", "model": args.model},
                     progress=con.progress, workers=_workers(args))
    con.progress(f"wrote {shown or out} in {time.perf_counter() - t0:.1f} s")


def _report_many(files: list[str], args: argparse.Namespace, cfg: Mapping[str, Any],
                 con: _Console) -> int:
    """One page per dataset, <name>.html in the folder -o; the same fit options for all."""
    if args.model or args.save_config:
        raise UsageError("--model and --save-config take one data file, not several")
    outdir = Path(args.output)
    if str(args.output) == "-":
        raise OutputError("-o -: several data files give several pages; give a folder")
    if outdir.exists() and not outdir.is_dir():
        raise OutputError(f"{outdir}: with several data files, -o must be a folder")
    if not outdir.exists():
        _make_folder(outdir)
    stems = [Path(f).stem or Path(f).name for f in files]
    dup = sorted({s for s in stems if stems.count(s) > 1})
    if dup:
        raise UsageError(f"several data files share the name {dup}: their pages would collide")
    outs = [_check_output(outdir / f"{s}.html", args.force) for s in stems]
    for f in files:
        _check_input(f)
    summaries = []
    for k, (f, out) in enumerate(zip(files, outs, strict=True), 1):
        con.progress(f"[{k}/{len(files)}] {f}")
        hydro = _read_hydro(f, args, con, cfg=cfg)
        fit = _do_fit(hydro, _fit_kwargs(args, hydro, cfg), con, Path(f),
                      _reader_kwargs(args, cfg))
        _write_one_report(hydro, fit, out, args, con)
        summaries.append(_fit_summary(fit, {"report": str(out)}))
    if args.json:
        _print_json(con, {"cummins_version": __version__, "reports": summaries})
    return EXIT_OK


# ----------------------------------------------------------------------------- demo


def example_path() -> Any:
    """The bundled semi-submersible of the paper (section 10.1), WAMIT ``semisub.1``."""
    from importlib import resources

    return resources.files("cummins") / "examples" / "semisub" / "semisub.1"


#: The sea state of the demo's simulation (a moderate North Sea state; Hs [m], Tp [s]).
DEMO_SEA = {"hs": 3.0, "tp": 9.0, "duration": 600.0, "dt": 0.1, "seed": 1}


def cmd_demo(args: argparse.Namespace, con: _Console) -> int:
    from importlib import resources

    write_model = _api("write_model")
    _need_matplotlib()
    from .report import write_report

    cfg = _load_config(args)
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
        _make_folder(outdir)
    for n in names.values():
        _check_output(outdir / n, True)
    t_all = time.perf_counter()
    steps: dict[str, Any] = {}
    written: list[str] = []
    with resources.as_file(example_path()) as src:
        hydro = _read_hydro(src, args, con, cfg=cfg)
        kw = _fit_kwargs(args, hydro, cfg)
        fit = _do_fit(hydro, kw, con, src)
        write_model(fit, outdir / names["model"], overwrite=True)
        _save_config(outdir / names["config"], fit, True, args, cfg)
        written += [names["model"], names["config"]]
        _api("write_hydrodyn_ss")(fit, outdir / names["hydrodyn"], overwrite=True)
        written.append(names["hydrodyn"])
        model = _try_cummins_model(fit, hydro, con)
        if model is None:
            steps["simulation"] = ("skipped: the bundled data have no rigid-body inertia "
                                   "(a WAMIT .frc with the mass matrix beside the .1)")
        else:
            steps["simulation"] = _demo_simulation(fit, hydro, model, outdir / names["motions"],
                                                   con)
            written.append(names["motions"])
        con.progress(f"drawing {len(fit.couplings)} couplings ...")
        with _collect_warnings(con):
            write_report(hydro, fit, outdir / names["report"], model=model, overwrite=True,
                         options={"command": "demo"}, progress=con.progress,
                         workers=_workers(args))
        written.append(names["report"])
    steps["files"] = [str(outdir / n) for n in written]
    mimo = _mimo_check(fit)
    summary = _fit_summary(fit, {"outputs": steps,
                                 "wall_time_s": time.perf_counter() - t_all,
                                 "example": "semi-submersible, Perez & Fossen (2009) 10.1"},
                           mimo)
    from .io._files import atomic_output

    with atomic_output(outdir / names["summary"], overwrite=True) as tmp:
        tmp.write_text(json.dumps(_jsonable(summary), indent=2, allow_nan=False) + "\n",
                       encoding="utf-8")
    written.append(names["summary"])
    if args.json:
        _print_json(con, summary)
    elif not args.quiet:
        con.out(_fit_table(fit))
        con.out(f"MIMO passivity: {mimo['text']}")
        con.out("")
        if isinstance(steps["simulation"], str):
            con.out(f"simulation {steps['simulation']}")
        con.out(f"wrote {outdir}/: {', '.join(written)}")
        con.out(f"open {outdir / names['report']} in a browser")
    return EXIT_OK


def _demo_simulation(fit: Any, hydro: Any, model: Any, out: Path, con: _Console
                     ) -> dict[str, Any]:
    """An irregular-sea run of the demo's Cummins model, written like `cummins simulate`."""
    import numpy as np

    sea = DEMO_SEA
    t = np.arange(0.0, sea["duration"] + 0.5 * sea["dt"], sea["dt"])
    con.progress(f"simulating {sea['duration']:g} s in Hs = {sea['hs']:g} m, "
                 f"Tp = {sea['tp']:g} s ...")
    ramp = RAMP_PERIODS * sea["tp"]
    wave = {"hs": sea["hs"], "tp": sea["tp"], "heading": 0.0, "seed": sea["seed"], "ramp": ramp}
    res, wall = _simulate_waves(hydro, model, t, wave, con)
    meta = {"cummins_version": __version__, "source_file": str(fit.source.get("file", "")),
            "source_sha256": str(fit.source.get("sha256", "")), "ramp_s": repr(ramp),
            "options": json.dumps({"wave": {**sea, "heading_deg": 0.0}, "ramp_s": ramp})}
    _write_motions(res, out, meta, True)
    stats = _motion_summary(res, model)
    drifting = [d for d, st in stats.items() if st.get("drifts")]
    return {"sea": sea, "ramp_s": ramp, "wall_time_s": wall, "statistics": stats,
            "drifting_dofs": drifting,
            "note": (f"{', '.join(drifting)} without restoring (no mooring in the data): the "
                     "motion drifts and is not a response statistic; give --stiffness/--damping "
                     "to `cummins simulate`" if drifting else "")}


# ----------------------------------------------------------------------------- parser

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

_FIT_EPILOG = """\
examples:
  cummins fit semisub.1 -o model.nc
  cummins fit semisub.1 -o model.nc --order 33=8 15=5 --band 0.05 1.4
  cummins fit supply.mat -o model.nc --ainf estimate
  cummins fit semisub.1 -o model.nc --passivity mimo         # the whole K̂(s) passive
  cummins fit semisub.1 -o model.nc --save-config run.toml   # record every choice
  cummins fit --config run.toml -o again.nc                   # repeat the run exactly
  cummins fit semisub.1 -o model.nc --set max_iter=50          # any fit_radiation option

couplings are named by two 1-based DOF indices ("33", "15") or two DOF names
("Heave,Heave"). A run config (TOML) has the tables [input] (file, format, sha256), [fit]
(fit_radiation options) and [fit.order] ("Heave,Heave" = 8, ...).
"""

_CHECK_EPILOG = """\
requirements: every coupling has a zero at s = 0 and relative degree one, is stable, and every
diagonal coupling is passive (Table 2; decided again exactly from the stored coefficients;
--no-passive to skip); against the data (recorded in the model, or --data): the stored
relerrK is reproduced and max|K̂(jω)| stays within 1.1 max|K| (the guard against spikes
between or beyond the data points); optional metric thresholds.
The assembled MIMO model is tested for passivity too and the result printed; it is a
requirement only with --require-mimo (per-coupling passivity does not imply it).
examples:
  cummins check model.nc
  cummins check model.nc --min-r2 0.99 --max-relerr 0.02 --json
exit status 1 when a requirement fails.
"""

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

_EXPORT_EPILOG = """\
examples:
  cummins export model.nc --to hydrodyn -o semisub.ss       OpenFAST HydroDyn state space
  cummins export model.nc --to bemio -o semisub.h5          WEC-Sim BEMIO tree + state space
  cummins export model.nc --to mss -o semisubABC.mat        MSS vesselABC (MSS axes)
  cummins export model.nc --to json -o model.json           plain JSON of every coupling
Outputs are written atomically and never over an existing file without --force.
"""

_REPORT_EPILOG = """\
examples:
  cummins report semisub.1 -o report.html                   fit with defaults, then report
  cummins report semisub.1 -o report.html --config run.toml
  cummins report --model model.nc -o report.html            report a saved model
  cummins report a.1 b.nc c.mat -o reports/                 one page per dataset
The page is self-contained (figures embedded, no network): open it from disk.
"""

_DEMO_EPILOG = """\
example:
  cummins demo -o demo-out
Fits the bundled semi-submersible of Perez & Fossen (2009, section 10.1; WAMIT data from the
Marine Systems Simulator) and writes into the folder: semisub-model.nc (the model), run.toml
(every choice, to repeat the run), semisub.ss (OpenFAST HydroDyn), motions.nc (600 s in
Hs = 3 m, Tp = 9 s, when the data hold the rigid-body inertia), report.html and summary.json.
"""


def _common() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_argument_group("general options")
    g.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                   help="no progress or warnings on stderr (errors are still printed)")
    g.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                   help="log diagnostics on stderr (-vv for iteration details)")
    g.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                   help="show the traceback of an error")
    return p


def _reader_opts(p: argparse.ArgumentParser) -> None:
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


def _body_opts(p: argparse.ArgumentParser, *, moorings: bool = True) -> None:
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


def _fit_opts(p: argparse.ArgumentParser) -> None:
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
                   help="enforce passivity per diagonal coupling (default), also of the whole "
                        "MIMO model, or only decide it")
    g.add_argument("--couplings", nargs="+", metavar="IJ",
                   help="fit only these couplings (33 15 or Heave,Heave ...)")
    g.add_argument("--workers", metavar="N",
                   help="processes to fit the couplings on: 'auto' (default: one per core) or "
                        "N (1: serial); the model does not depend on it")
    g.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="any other fit_radiation option (VALUE in TOML syntax); repeatable")


def build_parser() -> argparse.ArgumentParser:
    common = _common()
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

    p = sub.add_parser("inspect", parents=[common], formatter_class=fmt,
                       help="show what a hydrodynamic data file holds",
                       description="Show the DOFs, frequencies, what the file holds (A∞, A(0), "
                                   "excitation, hydrostatics, inertia), the non-zero couplings "
                                   "and the data-quality findings.",
                       epilog="examples:\n  cummins inspect semisub.1\n"
                              "  cummins inspect barge.nc --json | jq .nonzero_couplings\n"
                              "  cummins inspect data/*.nc data/*.1   (several files)\n")
    p.add_argument("file", nargs="+", help="WAMIT .1, Capytaine/cummins .nc, MSS .mat, BEMIO "
                                           ".h5 or a Nemoh folder (several: one result each)")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")
    _reader_opts(p)
    p.set_defaults(func=cmd_inspect)

    p = sub.add_parser("fit", parents=[common], formatter_class=fmt,
                       help="fit every non-zero coupling and save the model",
                       description="Fit K̂_ij(s) for every non-zero coupling (zero at s = 0, "
                                   "relative degree 1, stable, diagonal passive) and write the "
                                   "model file (coefficients, metrics, options, input hash).",
                       epilog=_FIT_EPILOG)
    p.add_argument("file", nargs="?", help="hydrodynamic data (or give it in --config [input])")
    p.add_argument("-o", "--output", required=True, metavar="MODEL.nc", help="model file to write")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--json", action="store_true", help="print a per-coupling JSON summary")
    _fit_opts(p)
    _reader_opts(p)
    p.set_defaults(func=cmd_fit)

    p = sub.add_parser("check", parents=[common], formatter_class=fmt,
                       help="check stability, passivity and metrics of a saved model",
                       description="Check a saved model against the requirements; exit 1 if "
                                   "one fails.", epilog=_CHECK_EPILOG)
    p.add_argument("model", help="model file written by 'cummins fit'")
    p.add_argument("--min-r2", type=float, metavar="X", help="require R²A and R²B >= X")
    p.add_argument("--max-relerr", type=float, metavar="X", help="require relerrK <= X")
    p.add_argument("--max-peak-ratio", type=float, default=1.1, metavar="X",
                   help="require max|K̂(jω)| over 1e-4…1e3 rad/s <= X · max|K| of the data "
                        "(default 1.1: the guard against spikes between or beyond the data "
                        "points; needs the data)")
    p.add_argument("--data", metavar="FILE",
                   help="the data the model was fitted on (default: as recorded in the model)")
    p.add_argument("--no-passive", dest="passive", action="store_false",
                   help="do not require passivity of the diagonal couplings")
    p.add_argument("--no-mimo", dest="mimo", action="store_false",
                   help="skip the exact MIMO passivity test of the assembled model")
    p.add_argument("--require-mimo", action="store_true",
                   help="also require the assembled MIMO model to be passive "
                        "(K̂(jω) + K̂(jω)ᴴ ⪰ 0 for all ω)")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")
    _reader_opts(p)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("simulate", parents=[common], formatter_class=fmt,
                       help="simulate the Cummins equation in waves",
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
    _body_opts(p)
    p.add_argument("--force", action="store_true", help="replace an existing output file")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    _reader_opts(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("export", parents=[common], formatter_class=fmt,
                       help="export a model to HydroDyn, WEC-Sim BEMIO, MSS or JSON",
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
    _body_opts(p, moorings=False)
    p.add_argument("--force", action="store_true", help="replace an existing output file")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    _reader_opts(p)
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("report", parents=[common], formatter_class=fmt,
                       help="write the self-contained HTML report of a fit",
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
    _fit_opts(p)
    _reader_opts(p)
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("demo", parents=[common], formatter_class=fmt,
                       help="run the whole pipeline on the bundled semi-submersible",
                       description="Fit, model and report the bundled semi-submersible.",
                       epilog=_DEMO_EPILOG)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write into")
    p.add_argument("--force", action="store_true", help="replace files in the folder")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--config", metavar="TOML", help="fit options from a TOML run config")
    p.set_defaults(func=cmd_demo, file=None, format=None, rho=None, g=None, ulen=None)
    return parser


# ----------------------------------------------------------------------------- main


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
    con = _Console(quiet=args.quiet)
    if args.quiet:
        level = logging.ERROR
    else:
        level = {0: logging.WARNING, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    func: Callable[[argparse.Namespace, _Console], int] = args.func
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
