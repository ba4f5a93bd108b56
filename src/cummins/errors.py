"""Exceptions and warnings raised by cummins.

Every exception also subclasses the builtin it means, so ``except ValueError`` in user code
keeps working.
"""

from __future__ import annotations

__all__ = [
    "CumminsError",
    "FileFormatError",
    "HydroDataError",
    "FitError",
    "ModelError",
    "OutputError",
    "CumminsWarning",
    "HydroDataWarning",
    "ConvergenceWarning",
    "PassivityWarning",
]


class CumminsError(Exception):
    """Base class of every error raised by cummins."""


class FileFormatError(ValueError, CumminsError):
    """A file could not be read: names the file, the line where it applies, what was expected.

    Parameters
    ----------
    message
        What was wrong and what to do.
    path
        The file concerned (optional).
    line
        1-based line number (optional).
    missing
        Names of reader keyword arguments whose values the file lacks (e.g. ``("rho",)``), so
        that a front end can name its own options for them.
    """

    def __init__(self, message: str, *, path: object = None, line: int | None = None,
                 missing: tuple[str, ...] = ()):
        self.path = None if path is None else str(path)
        self.line = line
        self.missing = tuple(missing)
        where = ""
        if self.path is not None:
            where = f"{self.path}"
            if line is not None:
                where += f", line {line}"
            where += ": "
        super().__init__(where + message)


class HydroDataError(ValueError, CumminsError):
    """Hydrodynamic data that are inconsistent or unusable (shapes, NaN, missing A∞, ...)."""


class FitError(RuntimeError, CumminsError):
    """An identification could not produce a model that meets its requirements."""


class ModelError(ValueError, CumminsError):
    """A model object (fit, radiation model, Cummins model) is malformed or misused."""


class OutputError(OSError, CumminsError):
    """An output file could not be written: names the file meant (never a temporary name),
    what went wrong and what to do. Also an ``OSError``, like the failure it reports.

    No partial file is left at the target: it is either the complete new file or untouched.
    """

    def __init__(self, message: str, *, path: object = None):
        self.path = None if path is None else str(path)
        super().__init__(message if self.path is None else f"{self.path}: {message}")

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class OutputExistsError(OutputError, FileExistsError):
    """The output file exists and replacing it was not asked for."""


class CumminsWarning(UserWarning):
    """Base class of cummins warnings."""


class HydroDataWarning(CumminsWarning):
    """Data-quality problem that does not stop the work (asymmetry, negative damping, ...)."""


class ConvergenceWarning(CumminsWarning):
    """An iteration stopped at its cap before meeting its convergence test."""


class PassivityWarning(CumminsWarning):
    """A model is not passive, or passivity could not be enforced."""


class DriftWarning(CumminsWarning):
    """A simulated DOF without restoring drifts away (add mooring stiffness or damping)."""
