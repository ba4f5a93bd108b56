"""cummins: identify state-space radiation models for the Cummins equation from BEM data.

Public functions are imported lazily on first use, so ``import cummins`` is cheap and never
imports optional dependencies (matplotlib, python-control).
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS: dict[str, str] = {
    # errors and warnings
    "CumminsError": "errors",
    "FileFormatError": "errors",
    "HydroDataError": "errors",
    "FitError": "errors",
    "ModelError": "errors",
    "HydroDataWarning": "errors",
    "ConvergenceWarning": "errors",
    "PassivityWarning": "errors",
    "DriftWarning": "errors",
    # data model
    "build_hydro": "hydro",
    "validate_hydro": "hydro",
    "check_hydro": "hydro",
    "nonzero_couplings": "hydro",
    "select_dofs": "hydro",
    # readers and writers
    "read_hydro": "io",
    "write_hydro": "io",
    "read_wamit": "io.wamit",
    "read_capytaine": "io.capytaine",
    "read_mss": "io.mss",
    "read_nemoh": "io.nemoh",
    "read_bemio": "io.bemio",
    "read_model": "io.model",
    "write_model": "io.model",
    "write_hydrodyn_ss": "io.hydrodyn",
    "read_hydrodyn_ss": "io.hydrodyn",
    "write_bemio_h5": "io.bemio_write",
    "write_mss_abc": "io.mss_abc",
    "write_wamit": "io.wamit_write",
    # results
    "CouplingFit": "models",
    "RadiationFit": "models",
    "RadiationModel": "models",
    "CumminsModel": "models",
    "FitInfo": "records",
    # identification
    "fit_radiation": "identify",
    "fit_coupling": "identify",
    "fit_coupling_joint": "identify",
    "FitOptions": "identify",
    "added_mass_inf_matrix": "identify",
    "fit_compact": "identify",
    "enforce_passivity": "identify",
    # kernels
    "kernel_frequency_response": "kernels",
    "retardation_function": "kernels",
    "impulse_response": "kernels",
    "compare_kernels": "kernels",
    # realisation, validation
    "realize": "realize",
    "radiation_model": "realize",
    "check_passivity": "validate",
    "fit_metrics": "validate",
    "force_to_motion": "validate.response",
    "force_to_motion_data": "validate.response",
    "compare_force_to_motion": "validate.response",
    # whole-body model and simulation
    "cummins_model": "timedomain",
    "simulate": "timedomain",
    "simulate_convolution": "timedomain",
    "wave_excitation": "timedomain",
    "wave_spectrum": "timedomain",
    "cummins_state_space": "timedomain",
    "free_decay": "timedomain",
    "mechanical_energy": "timedomain",
    "write_motions": "timedomain",
    # interoperability
    "to_control": "interop",
    "to_scipy": "interop",
}

__all__ = ["__version__", *sorted(_EXPORTS)]

# A public function shares its name with the module that defines it: ``cummins.realize`` is
# the function. Loading a submodule sets its name on the package (``from cummins.realize
# import ...`` does), which would hide the function; the package's class refuses that one
# assignment, so the name keeps resolving to the function through ``__getattr__`` below, and
# nothing heavy (scipy, xarray) is imported by ``import cummins``.
_SHADOWED = ("realize",)


class _Package(types.ModuleType):
    def __setattr__(self, name: str, value: Any) -> None:
        if name in _SHADOWED and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

#: Subpackages reached as attributes (``cummins.examples.path("semisub")``), imported on first use.
_SUBMODULES = ("examples", "plot", "report", "io", "identify", "validate", "timedomain")


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'cummins' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS) | set(_SUBMODULES))
