"""JSON forms of results for people and scripts: the strict-JSON converter every summary uses
(``cummins ... --json``, the demo's ``summary.json``, the report's metadata) and the plain JSON
export of a fitted model (``cummins export --to json``)."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..models import RadiationFit
from ._files import atomic_output

__all__ = ["jsonable", "dumps", "model_json", "write_model_json", "MODEL_JSON_VERSION"]

#: Version of the layout :func:`model_json` writes (its ``cummins_model_json`` entry).
MODEL_JSON_VERSION = 1


def jsonable(obj: Any) -> Any:
    """A strict-JSON copy of ``obj``: numpy to Python, tuple keys as ``"i,j"``, inf/nan as text.

    JSON has no inf or nan, and ``"inf"`` is unambiguous to a reader, so non-finite floats
    become strings; paths become strings.
    """
    if isinstance(obj, Mapping):
        return {
            (",".join(map(str, k)) if isinstance(k, tuple) else str(k)): jsonable(v)
            for k, v in obj.items()
        }
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dumps(obj: Any, *, indent: int = 2) -> str:
    """``obj`` as strict JSON text (:func:`jsonable` first, so no NaN or inf literals)."""
    return json.dumps(jsonable(obj), indent=indent, allow_nan=False)


def model_json(fit: RadiationFit) -> dict[str, Any]:
    """A plain JSON form of a fit: every coupling's K̂ as num/den and (A, B, C, D).

    Arrays stay numpy arrays here; :func:`dumps` (or :func:`write_model_json`) converts them.
    """
    from .. import __version__

    return {
        "cummins_model_json": MODEL_JSON_VERSION,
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


def write_model_json(fit: RadiationFit, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write :func:`model_json` of ``fit`` to ``path`` (atomically; an existing file only with
    ``overwrite``) and return the path."""
    path = Path(path)
    with atomic_output(path, overwrite=overwrite) as tmp:
        tmp.write_text(dumps(model_json(fit), indent=1) + "\n", encoding="utf-8")
    return path
