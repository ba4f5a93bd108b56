"""JSON output for people and scripts (CLI ``--json``, report summaries)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["jsonable"]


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
