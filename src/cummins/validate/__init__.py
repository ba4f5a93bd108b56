"""Judging models: stability, passivity (per coupling and MIMO), fit metrics, force-to-motion.

Submodules: :mod:`.metrics` (section 6 metrics), :mod:`.passivity` (exact passivity tests;
enforcement is fitting, in :mod:`cummins.identify`), :mod:`.response` (force-to-motion
responses (19)-(23)), :mod:`.check` (a fitted model against the requirements of Table 2 and
the data), :mod:`.guard` (the peak of |K̂(jω)|, where a model can peak: the bound every fit
and check holds a model to).
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "fit_metrics": "metrics",
    "check_passivity": "passivity",
    "siso_passivity": "passivity",
    "force_to_motion": "response",
    "check_model": "check",
    "ModelCheck": "check",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'cummins.validate' has no attribute {name!r}")
    return getattr(importlib.import_module(f".{mod}", __name__), name)
