"""TOML run configuration: every choice of a run, so that it can be repeated exactly.

A run configuration is a small TOML file with flat tables::

    # cummins run configuration, written by cummins 0.1.0
    [input]
    file = "semisub.1"
    format = "wamit"
    sha256 = "3f5c..."

    [fit]
    ainf = "data"
    max_order = 12

    [fit.order]            # per-coupling orders; keys are "influenced,radiating"
    "Surge,Surge" = 6
    "Surge,Pitch" = 5

    [simulate]
    hs = 3.0
    tp = 9.0

``[fit]`` holds keyword arguments of :func:`cummins.fit_radiation` exactly as that function
records them in ``RadiationFit.options`` (:func:`fit_run_from_config` makes them a checked
:class:`cummins.FitOptions` and the arguments of the call); ``[fit.order]`` pins the order
of each coupling (``cummins fit --save-config`` writes the orders the automatic selection
chose, so the saved file reproduces the same models without re-running the order search).

Reading uses :mod:`tomllib` (Python >= 3.11) and writing a tiny writer of our own for the
value types a run needs (strings, numbers, booleans, arrays, nested tables); TOML has no null,
so ``None`` values are left out (and mean "the default" when read back).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import FileFormatError

if TYPE_CHECKING:
    from .identify.options import FitOptions

__all__ = [
    "read_config",
    "write_config",
    "dumps_toml",
    "coupling_key",
    "parse_coupling_key",
    "fit_options_from_config",
    "fit_run_from_config",
    "run_config",
    "fit_config",
    "load_toml",
    "fit_parameters",
]

#: Separator of the two DOF names in a coupling key ("Heave,Heave"); DOF names never hold a
#: comma (Capytaine's names are letters, digits and "__").
COUPLING_SEPARATOR = ","

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def coupling_key(influenced: str, radiating: str) -> str:
    """The config key of coupling (influenced, radiating): ``"influenced,radiating"``."""
    return f"{influenced}{COUPLING_SEPARATOR}{radiating}"


def parse_coupling_key(key: str, *, path: object = None) -> tuple[str, str]:
    """Inverse of :func:`coupling_key`; a clear error for a key that is not two DOF names."""
    parts = [p.strip() for p in str(key).split(COUPLING_SEPARATOR)]
    if len(parts) != 2 or not all(parts):
        raise FileFormatError(
            f"coupling key {key!r} is not 'influenced,radiating' (e.g. \"Heave,Heave\")",
            path=path,
        )
    return parts[0], parts[1]


# ----------------------------------------------------------------------------- writing


def _plain(value: Any) -> Any:
    """numpy scalars/arrays and tuples -> plain Python, so the writer sees few types."""
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for k, v in value.items():
            if isinstance(k, tuple) and len(k) == 2:
                k = coupling_key(str(k[0]), str(k[1]))
            out[str(k)] = _plain(v)
        return out
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _key(k: str) -> str:
    if _BARE_KEY.fullmatch(k):  # not match: "$" also matches before a final newline
        return k
    return _string(k)


def _string(s: str) -> str:
    esc = (
        s.replace("\\", "\\\\")
        .replace('"', '\\"')
        .replace("\n", "\\n")
        .replace("\t", "\\t")
        .replace("\r", "\\r")
    )
    # TOML basic strings allow no control characters (U+0000-U+001F, U+007F) unescaped
    esc = "".join(f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F else c for c in esc)
    return f'"{esc}"'


def _value(v: Any, where: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest repr that round-trips exactly
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x, where) for x in v if x is not None) + "]"
    if isinstance(v, dict):
        items = [f"{_key(k)} = {_value(x, where)}" for k, x in v.items() if x is not None]
        return "{" + ", ".join(items) + "}"
    raise TypeError(f"{where}: cannot write a {type(v).__name__} to TOML")


def dumps_toml(data: Mapping[str, Any], *, header: str = "") -> str:
    """TOML text of ``data`` (nested mappings become ``[a.b]`` tables).

    Scalars of a table come before its sub-tables, as TOML requires; ``None`` is left out.
    """
    lines: list[str] = [f"# {h}" if h else "#" for h in header.splitlines()] if header else []

    def table(name: str, tab: Mapping[str, Any]) -> None:
        scalars = [(k, v) for k, v in tab.items() if v is not None and not isinstance(v, dict)]
        subs = [(k, v) for k, v in tab.items() if isinstance(v, dict)]
        if name and (scalars or not subs):
            if lines:
                lines.append("")
            lines.append(f"[{name}]")
        for k, v in scalars:
            lines.append(f"{_key(k)} = {_value(v, f'{name}.{k}' if name else k)}")
        for k, v in subs:
            table(f"{name}.{_key(k)}" if name else _key(k), v)

    table("", _plain(data))
    return "\n".join(lines) + "\n"


def write_config(data: Mapping[str, Any], path: str | Path, *, overwrite: bool = False) -> Path:
    """Write a run configuration to ``path`` atomically (never over a file unless ``overwrite``)."""
    from . import __version__
    from .io._files import atomic_output

    text = dumps_toml(data, header=f"cummins run configuration, written by cummins {__version__}")
    with atomic_output(path, overwrite=overwrite) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


# ----------------------------------------------------------------------------- reading


def load_toml(text: str) -> dict[str, Any]:
    """The TOML document ``text`` as a dict (tomllib; tomli on Python 3.10)."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ModuleNotFoundError as exc:
            raise FileFormatError(
                "reading TOML needs Python >= 3.11 (tomllib) or the 'tomli' package"
            ) from exc
    return tomllib.loads(text)


#: Tables a run configuration may hold; anything else is a typo the user should hear about.
KNOWN_TABLES = ("input", "fit", "simulate", "report", "export", "run")


def read_config(path: str | Path) -> dict[str, Any]:
    """Read a TOML run configuration.

    Raises
    ------
    FileFormatError
        The file is missing, not TOML (with the line of the error), or has a table this
        version does not know.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise FileFormatError("no such config file; check the path", path=p) from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise FileFormatError(f"cannot be read as UTF-8 text ({exc})", path=p) from exc
    try:
        data = load_toml(text)
    except ValueError as exc:  # tomllib.TOMLDecodeError is a ValueError
        m = re.search(r"line (\d+)", str(exc))
        raise FileFormatError(
            f"is not valid TOML ({exc}); see the format in `cummins fit --help`",
            path=p,
            line=int(m.group(1)) if m else None,
        ) from exc
    unknown = [k for k in data if k not in KNOWN_TABLES]
    if unknown:
        raise FileFormatError(
            f"unknown table(s) {unknown}; a run config holds only {list(KNOWN_TABLES)}", path=p
        )
    for k, v in data.items():
        if not isinstance(v, dict):
            raise FileFormatError(f"{k!r} must be a table ([{k}]), got a {type(v).__name__}",
                                  path=p)
    return data


def fit_options_from_config(cfg: Mapping[str, Any], *, path: object = None) -> dict[str, Any]:
    """Keyword arguments for :func:`cummins.fit_radiation` from the ``[fit]`` table.

    Coupling keys of per-coupling tables (``order``, ``drop``, ...) become (influenced,
    radiating) tuples; a band given as an array becomes a tuple.
    """
    fit = dict(cfg.get("fit", {}))
    out: dict[str, Any] = {}
    for k, v in fit.items():
        if isinstance(v, dict) and v and all(COUPLING_SEPARATOR in str(kk) for kk in v):
            out[k] = {parse_coupling_key(kk, path=path): vv for kk, vv in v.items()}
        elif k == "band" and isinstance(v, list):
            out[k] = tuple(v)
        else:
            out[k] = v
    return out


def fit_run_from_config(cfg: Mapping[str, Any], *, path: object = None
                        ) -> tuple[FitOptions, dict[str, Any]]:
    """The ``[fit]`` table as (the :class:`cummins.FitOptions` of the fit, the other keyword
    arguments of :func:`cummins.fit_radiation`: ``couplings``, ``workers``), ready for
    ``fit_radiation(hydro, options=options, **rest)``.

    Raises
    ------
    FileFormatError
        (naming the file ``path``) a key :func:`cummins.fit_radiation` does not take, or a
        value :class:`cummins.FitOptions` refuses (its message says which and why).
    """
    from .errors import FitError
    from .identify.options import FitOptions

    kw = fit_options_from_config(cfg, path=path)
    known = fit_parameters()
    bad = sorted(k for k in kw if known is not None and k not in known)
    if bad:
        raise FileFormatError(f"[fit]: unknown option(s) {bad}; fit_radiation takes "
                              f"{sorted(known or ())}", path=path)
    try:
        return FitOptions.split(kw)
    except FitError as exc:
        raise FileFormatError(f"[fit]: {exc}", path=path) from None


def run_config(
    *,
    input_file: str | Path | None = None,
    input_format: str | None = None,
    sha256: str | None = None,
    fit_options: Mapping[str, Any] | None = None,
    orders: Mapping[tuple[str, str], int] | None = None,
    extra: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, Any]:
    """Assemble a run configuration mapping (to pass to :func:`write_config`).

    Parameters
    ----------
    fit_options
        ``RadiationFit.options`` (every choice of the fit).
    orders
        The order of each fitted coupling; pins ``[fit.order]`` so the run repeats exactly.
    extra
        Further tables (``simulate``, ``report``, ...).
    """
    cfg: dict[str, Any] = {}
    inp = {"file": None if input_file is None else str(input_file), "format": input_format,
           "sha256": sha256}
    if any(v is not None for v in inp.values()):
        cfg["input"] = inp
    fit = dict(_plain(dict(fit_options or {})))
    if orders:
        fit["order"] = {coupling_key(i, j): int(n) for (i, j), n in orders.items()}
    if fit:
        cfg["fit"] = fit
    for name, tab in (extra or {}).items():
        cfg[name] = dict(tab)
    return cfg



def fit_config(fit: Any, *, extra: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, Any]:
    """The run configuration that repeats ``fit`` (a RadiationFit) exactly.

    Records the input (file, format, SHA-256), every option of the fit, the A∞ mode actually
    used (``"auto"`` resolved to ``"data"`` or ``"estimate"``), the order chosen for each
    coupling and the data points each coupling dropped (``[fit.wild_points]``, frequencies in
    rad/s), so that the repeated run skips the order search and the wild-point search and
    gives the same models.
    """
    src = dict(fit.source)
    options = dict(fit.options)
    known = fit_parameters()
    if known is not None:
        # fit_radiation also records outcomes beside its choices (e.g. which couplings it
        # found negligible); only the choices are options a repeated run can take
        options = {k: v for k, v in options.items() if k in known}
    if options.get("ainf", "auto") == "auto":
        options["ainf"] = fit.ainf_mode
    if known is None or "wild_points" in known:
        # The automatic wild-point test judges the models of the order search, so with the
        # orders pinned it could drop other points: pin the points each coupling dropped.
        options["wild_points"] = {
            coupling_key(i, j): [float(w) for w, _ in c.dropped]
            for (i, j), c in fit.couplings.items()
        }
    return run_config(
        input_file=src.get("file"), input_format=src.get("format"), sha256=src.get("sha256"),
        fit_options=options, extra=extra,
        # the per-coupling fit's order (the MIMO passivity step may add states to a coupling or
        # re-fit its group with common poles; repeated on the same fits, it repeats itself)
        orders={k: int(c.info.order_per_coupling_fit or c.order)
                for k, c in fit.couplings.items()},
    )


def fit_parameters() -> set[str] | None:
    """What a ``[fit]`` table (or ``cummins fit --set``) may set: the fields of
    :class:`cummins.FitOptions` and the other keyword parameters of
    :func:`cummins.fit_radiation` (``couplings``, ``workers``; not ``options`` itself), or None
    if they cannot be listed."""
    import dataclasses
    import inspect

    try:
        from . import fit_radiation
        from .identify.options import FitOptions

        params = inspect.signature(fit_radiation).parameters
    except (ImportError, AttributeError, TypeError, ValueError):
        return None
    if any(p.kind is p.VAR_KEYWORD for p in params.values()):
        return None
    return ({n for n, p in params.items() if p.kind is p.KEYWORD_ONLY and n != "options"}
            | {f.name for f in dataclasses.fields(FitOptions)})
