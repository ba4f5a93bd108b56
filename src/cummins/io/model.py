"""cummins' own model file: a RadiationFit in NetCDF-4, read back exactly.

Layout: global attributes ``cummins_model_version``, ``cummins_version``, ``dofs``,
``ainf_mode``, ``symmetric``, ``options``, ``source`` (JSON); variable ``added_mass_inf``
(dof, dof); one group per coupling (``c000``, ``c001``, ...) with the variables ``num``,
``den``, ``A``, ``B``, ``C``, ``D``, ``omega``, ``dropped_omega`` and the attributes
``influenced_dof``, ``radiating_dof``, ``order``, ``stable``, ``passive``, ``band``,
``added_mass_inf``, ``ainf_estimated`` and the JSON attributes ``metrics``,
``dropped_reason``, ``order_selection``, ``info``. Floats are stored as float64 variables or as
JSON numbers (Python's repr round-trips every float64), so :func:`read_model` returns an
equal object.

The ``source`` attribute is what later commands need of the data, so that they never ask for
it again (:func:`source_record`): ``file`` (absolute path), ``sha256``, ``format``, ``rho``
[kg/m³], ``g`` [m/s²], ``water_depth`` [m], ``ulen`` [m] (WAMIT), ``reader_options`` (the
options the data had to be read with, e.g. ρ, g, ULEN of a WAMIT file without ``.out``) and,
when the data hold it, ``inertia_matrix`` (the rigid-body mass matrix M [kg | kg m | kg m²],
rows and columns in ``dofs`` order).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FileFormatError, ModelError
from ..models import CouplingFit, RadiationFit
from ..records import FitInfo
from ._files import atomic_output, unreadable_hdf5

__all__ = ["write_model", "read_model", "source_record", "MODEL_FILE_VERSION"]

#: Version of the layout above; bumped when it changes incompatibly.
MODEL_FILE_VERSION = "1"


def _dumps(value: Any) -> str:
    return json.dumps(value, allow_nan=True, sort_keys=False)


def _loads(text: str, path: Path, what: str) -> Any:
    try:
        return json.loads(text)
    except (TypeError, ValueError) as exc:
        raise FileFormatError(f"attribute {what} is not valid JSON ({exc})", path=path) from exc


def write_model(fit: RadiationFit, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write a :class:`RadiationFit` to a NetCDF-4 model file (atomically).

    Parameters
    ----------
    fit
        The fits to store.
    path
        Output file (``.nc``).
    overwrite
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    import netCDF4

    from .. import __version__

    target = Path(path)
    with atomic_output(target, overwrite=overwrite, suffix=".nc") as tmp:
        with netCDF4.Dataset(tmp, "w", format="NETCDF4") as nc:
            nc.setncattr("cummins_model_version", MODEL_FILE_VERSION)
            nc.setncattr("cummins_version", fit.version or __version__)
            nc.setncattr("dofs", _dumps(list(fit.dofs)))
            nc.setncattr("ainf_mode", fit.ainf_mode)
            nc.setncattr("symmetric", int(bool(fit.symmetric)))
            nc.setncattr("options", _dumps(fit.options))
            nc.setncattr("source", _dumps(fit.source))
            nc.setncattr("coupling_order", _dumps([list(k) for k in fit.couplings]))
            n = len(fit.dofs)
            nc.createDimension("dof", n)
            # HDF5's fletcher32 checksum on every variable: read_model sees a flipped bit
            v = nc.createVariable("added_mass_inf", "f8", ("dof", "dof"), fletcher32=True)
            v[:] = np.asarray(fit.added_mass_inf)
            v.setncattr("units", "kg | kg m | kg m^2")
            for idx, c in enumerate(fit.couplings.values()):
                g = nc.createGroup(f"c{idx:03d}")
                nord = c.order
                g.createDimension("order", nord)
                g.createDimension("order1", nord + 1)
                g.createDimension("num_len", c.num.size)
                g.createDimension("one", 1)
                g.createDimension("omega", c.omega.size)
                g.createDimension("n_dropped", len(c.dropped))
                for name, dims, val in (
                    ("num", ("num_len",), c.num),
                    ("den", ("order1",), c.den),
                    ("A", ("order", "order"), c.A),
                    ("B", ("order", "one"), c.B),
                    ("C", ("one", "order"), c.C),
                    ("D", ("one", "one"), c.D),
                    ("omega", ("omega",), c.omega),
                    ("dropped_omega", ("n_dropped",), np.array([d[0] for d in c.dropped], float)),
                ):
                    var = g.createVariable(name, "f8", dims, fletcher32=True)
                    var[:] = np.asarray(val, dtype=float)
                g.setncattr("influenced_dof", c.influenced_dof)
                g.setncattr("radiating_dof", c.radiating_dof)
                g.setncattr("order", int(nord))
                g.setncattr("stable", int(bool(c.stable)))
                g.setncattr("passive", _dumps(c.passive))
                g.setncattr("band", _dumps(list(c.band)))
                g.setncattr("added_mass_inf", _dumps(float(c.added_mass_inf)))
                g.setncattr("ainf_estimated", int(bool(c.ainf_estimated)))
                g.setncattr("metrics", _dumps(dict(c.metrics)))
                g.setncattr("dropped_reason", _dumps([d[1] for d in c.dropped]))
                g.setncattr("order_selection", _dumps(dict(c.order_selection)))
                g.setncattr("info", _dumps(dict(c.info)))
    return target


def read_model(path: str | Path) -> RadiationFit:
    """Read a model file written by :func:`write_model` into an equal :class:`RadiationFit`.

    A file whose HDF5 checksums fail (a flipped bit: every variable is written with
    fletcher32) is a :class:`~cummins.errors.FileFormatError` that says so.
    """
    p = Path(path)
    if not p.is_file():
        raise FileFormatError("no such file; check the path", path=p)
    try:
        return _read_model(p)
    except (OSError, RuntimeError) as exc:
        if isinstance(exc, FileFormatError):
            raise
        raise unreadable_hdf5(
            p, f"is not a readable model file ({type(exc).__name__}: {exc}); re-create it with "
            "`cummins fit`",
        ) from exc


def _read_model(p: Path) -> RadiationFit:
    import netCDF4

    try:
        nc = netCDF4.Dataset(p, "r")
    except OSError as exc:
        raise unreadable_hdf5(p, f"is not a readable NetCDF file ({exc})") from exc
    with nc:
        nc.set_auto_mask(False)
        attrs = set(nc.ncattrs())
        if "cummins_model_version" not in attrs:
            raise FileFormatError(
                "is not a cummins model file (no global attribute cummins_model_version); "
                "hydrodynamic data are read with cummins.read_hydro",
                path=p,
            )
        ver = str(nc.getncattr("cummins_model_version"))
        if ver != MODEL_FILE_VERSION:
            raise FileFormatError(
                f"model file layout version {ver} is not supported (this cummins reads "
                f"{MODEL_FILE_VERSION}); re-create it with `cummins fit`",
                path=p,
            )
        dofs = tuple(_loads(nc.getncattr("dofs"), p, "dofs"))
        order = [tuple(k) for k in _loads(nc.getncattr("coupling_order"), p, "coupling_order")]
        couplings: dict[tuple[str, str], CouplingFit] = {}
        groups = nc.groups
        for idx in range(len(order)):
            name = f"c{idx:03d}"
            if name not in groups:
                raise FileFormatError(f"group {name} (coupling {order[idx]}) is missing", path=p)
            try:
                fit = _read_coupling(groups[name], name, p)
            except ModelError as exc:
                raise FileFormatError(f"group {name} (coupling {order[idx]}): {exc}",
                                      path=p) from None
            couplings[fit.key] = fit
        return RadiationFit(
            couplings=couplings,
            dofs=dofs,
            added_mass_inf=np.array(nc.variables["added_mass_inf"][:], dtype=float),
            ainf_mode=str(nc.getncattr("ainf_mode")),
            symmetric=bool(int(nc.getncattr("symmetric"))),
            options=_loads(nc.getncattr("options"), p, "options"),
            source=_loads(nc.getncattr("source"), p, "source"),
            version=str(nc.getncattr("cummins_version")),
        )


def _read_coupling(g: Any, name: str, p: Path) -> CouplingFit:
    """The CouplingFit stored in group ``name`` of a model file."""

    def arr(var: str, g: Any = g) -> np.ndarray:
        return np.array(g.variables[var][:], dtype=float)

    reasons = _loads(g.getncattr("dropped_reason"), p, f"{name}.dropped_reason")
    dropped_omega = arr("dropped_omega").tolist()
    if len(reasons) != len(dropped_omega):
        raise FileFormatError(
            f"{name}: {len(dropped_omega)} dropped_omega values but "
            f"{len(reasons)} dropped_reason entries",
            path=p,
        )
    dropped = tuple(
        (float(w), str(r)) for w, r in zip(dropped_omega, reasons, strict=True)
    )
    band = _loads(g.getncattr("band"), p, f"{name}.band")
    info = _loads(g.getncattr("info"), p, f"{name}.info")
    if not isinstance(info, dict):
        raise FileFormatError(f"attribute {name}.info is not a JSON object", path=p)
    return CouplingFit(
        influenced_dof=str(g.getncattr("influenced_dof")),
        radiating_dof=str(g.getncattr("radiating_dof")),
        order=int(g.getncattr("order")),
        num=arr("num"),
        den=arr("den"),
        A=arr("A"),
        B=arr("B"),
        C=arr("C"),
        D=arr("D"),
        stable=bool(int(g.getncattr("stable"))),
        passive=_loads(g.getncattr("passive"), p, f"{name}.passive"),
        metrics=_loads(g.getncattr("metrics"), p, f"{name}.metrics"),
        band=(float(band[0]), float(band[1])),
        omega=arr("omega"),
        dropped=dropped,
        order_selection=_loads(
            g.getncattr("order_selection"), p, f"{name}.order_selection"
        ),
        added_mass_inf=float(
            _loads(g.getncattr("added_mass_inf"), p, f"{name}.added_mass_inf")
        ),
        ainf_estimated=bool(int(g.getncattr("ainf_estimated"))),
        # entries another version wrote and this one does not declare are kept as read
        info=FitInfo.of(info, strict=False),
    )


def source_record(
    hydro: Any, path: str | Path | None = None, *, reader_options: dict[str, Any] | None = None,
    sha256: str | None = None,
) -> dict[str, Any]:
    """What a model file records of the data it was fitted on (the ``source`` attribute).

    Parameters
    ----------
    hydro
        The hydrodynamic dataset as read.
    path
        The file it was read from (default its ``source_file`` attribute); recorded absolute.
    reader_options
        Options it had to be read with (``format``, ``rho``, ``g``, ``ulen``), replayed by the
        commands that read the data again.
    sha256
        Its SHA-256, if already known (else computed from ``path``).

    Returns
    -------
    dict
        JSON-ready: ``file``, ``format``, ``sha256``, ``rho``, ``g``, ``water_depth``, ``ulen``,
        ``forward_speed`` [m/s] (the speed the data are at; a speed-dependent file is read at
        the one the user chose), ``reader_options`` and, if the data hold it,
        ``inertia_matrix`` and ``inertia_dofs``.
    """
    from ._files import file_sha256

    attrs = dict(hydro.attrs)
    f = path if path is not None else attrs.get("source_file")
    out: dict[str, Any] = {"file": "", "format": str(attrs.get("source_format", "")),
                           "sha256": sha256 or ""}
    if f:
        p = Path(str(f))
        out["file"] = str(p.resolve()) if p.exists() else str(p)
        if not out["sha256"] and p.is_file():
            out["sha256"] = file_sha256(p)
    for key, attr in (("rho", "rho"), ("g", "g"), ("water_depth", "water_depth"),
                      ("ulen", "wamit_ulen"), ("forward_speed", "forward_speed")):
        v = attrs.get(attr)
        if v is not None:
            try:
                out[key] = float(v)
            except (TypeError, ValueError):
                pass
    out["reader_options"] = {k: (v if k == "format" else float(v))
                             for k, v in (reader_options or {}).items() if v is not None}
    if "inertia_matrix" in hydro:
        dofs = [str(d) for d in hydro["influenced_dof"].values]
        M = np.asarray(hydro["inertia_matrix"].sel(influenced_dof=dofs, radiating_dof=dofs)
                       .values, dtype=float)
        if np.all(np.isfinite(M)):
            out["inertia_matrix"] = M.tolist()
            out["inertia_dofs"] = dofs
    return out
