"""A saved model and the data it was fitted on (check, simulate, export, report): reading both,
the mass matrix and moorings given on the command line, the whole-body model."""

from __future__ import annotations

import argparse
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from ..errors import CumminsError, FileFormatError, HydroDataError
from ._common import (
    READER_OPTIONS,
    Console,
    MissingFeature,
    UsageError,
    api,
    check_input,
    dofs_of,
    parse_dof,
    read_data,
    sha256,
)

if TYPE_CHECKING:
    import xarray as xr

    from ..models import CumminsModel, RadiationFit


def read_model_file(path: str | Path) -> RadiationFit:
    p = check_input(path)
    try:
        return api("read_model")(p)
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
            api("read_hydro")(p)
    except Exception:
        return False
    return True


def model_data(fit: RadiationFit, args: argparse.Namespace, con: Console) -> tuple[Any, str]:
    """The data a model was fitted on (--data, else the file recorded in the model) and a note
    on where they came from, or (None, why not)."""
    data = getattr(args, "data", None)
    src = dict(fit.source)
    if data is None:
        data = src.get("file")
        if not data or not Path(str(data)).exists():
            return None, f"not checked (the recorded data {data!r} are not found; pass --data)"
    same = bool(src.get("file")) and Path(str(data)).resolve() == Path(str(src["file"])).resolve()
    hydro = read_data(data, _with_recorded_reader(args, src) if same else args, con,
                      drop_data_warnings=True)
    want = src.get("sha256")
    if want and sha256(data) != want:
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


def _recorded_mass(hydro: xr.Dataset, fit: RadiationFit, con: Console) -> xr.Dataset:
    """The data with the mass matrix recorded in the model, when the data lack one."""
    import numpy as np

    src = dict(fit.source)
    if "inertia_matrix" in hydro or "inertia_matrix" not in src:
        return hydro
    dofs = [str(d) for d in src.get("inertia_dofs") or fit.dofs]
    have = dofs_of(hydro)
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


def hydro_for_model(fit: RadiationFit, args: argparse.Namespace, con: Console
                    ) -> xr.Dataset:
    """The data a model was fitted on, or HydroDataError if they are not found."""
    hydro, _ = model_data(fit, args, con)
    if hydro is None:
        raise HydroDataError(
            f"this command needs the hydrodynamic data of the model (M, G, excitation); "
            f"the model records {dict(fit.source).get('file')!r}, which is not found: "
            "pass --data FILE"
        )
    return _recorded_mass(hydro, fit, con)


def body_model(fit: RadiationFit, hydro: xr.Dataset, extra: Mapping[str, Any] | None = None
               ) -> CumminsModel:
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
    return api("cummins.timedomain:cummins_model")(fit, hydro, **dict(extra or {}))


def try_body_model(fit: RadiationFit, hydro: xr.Dataset, con: Console
                   ) -> CumminsModel | None:
    if not all(n in hydro for n in ("inertia_matrix", "hydrostatic_stiffness")):
        return None
    try:
        return body_model(fit, hydro)
    except MissingFeature:
        return None
    except CumminsError as exc:
        con.warn(f"no whole-body model for the report: {exc}")
        return None


def per_dof(option: str, tokens: Sequence[str] | None, dofs: Sequence[str],
            unit: Callable[[str], str]) -> dict[str, float]:
    """``DOF=VALUE`` tokens (DOF by name or 1-based index) -> {dof: value}."""
    out: dict[str, float] = {}
    for tok in tokens or ():
        if "=" not in tok:
            raise UsageError(f"{option} {tok!r}: write DOF=VALUE, e.g. {option} "
                             f"{dofs[0]}=1e5 [{unit(dofs[0])}]")
        d, v = tok.rsplit("=", 1)
        dof = parse_dof(d, dofs)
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


def stiffness_unit(d: str) -> str:
    from ..conventions import is_rotation

    return "N m/rad" if is_rotation(d) else "N/m"


def damping_unit(d: str) -> str:
    from ..conventions import is_rotation

    return "N m s/rad" if is_rotation(d) else "N s/m"


def mooring_options(args: argparse.Namespace, dofs: Sequence[str]) -> dict[str, Any]:
    """cummins_model keywords extra_stiffness/extra_damping from --stiffness/--damping, and what
    was given (for the output's provenance)."""
    out: dict[str, Any] = {}
    k = per_dof("--stiffness", getattr(args, "stiffness", None), dofs, stiffness_unit)
    c = per_dof("--damping", getattr(args, "damping", None), dofs, damping_unit)
    if k:
        out["extra_stiffness"] = _diag(k, dofs)
    if c:
        out["extra_damping"] = _diag(c, dofs)
    return out


def with_mass(hydro: xr.Dataset, args: argparse.Namespace, con: Console) -> xr.Dataset:
    """The data with the rigid-body inertia M of --mass/--inertia or --mass-from, if given."""
    import numpy as np

    from ..conventions import is_rotation

    mass = getattr(args, "mass", None)
    inertia = getattr(args, "inertia", None)
    mass_from = getattr(args, "mass_from", None)
    if mass is None and not inertia and mass_from is None:
        return hydro
    dofs = dofs_of(hydro)
    if mass_from is not None and (mass is not None or inertia):
        raise UsageError("give either --mass-from FILE or --mass/--inertia, not both")
    if mass_from is not None:
        other = read_data(mass_from, args, con, drop_data_warnings=True)
        if "inertia_matrix" not in other:
            raise HydroDataError(f"{mass_from}: holds no mass matrix (inertia_matrix); "
                                 "give --mass and --inertia instead")
        have = dofs_of(other)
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
        moments = per_dof("--inertia", inertia, dofs, lambda d: "kg m^2")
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
