"""Example data bundled with cummins (see ``README.md`` in this folder for provenance).

>>> import cummins
>>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["path", "names"]

#: example name -> the file to read (relative to this folder)
_FILES = {
    "semisub": "semisub/semisub.1",
}


def names() -> list[str]:
    """The names of the bundled examples."""
    return sorted(_FILES)


def path(name: str) -> Path:
    """The data file of a bundled example, to pass to :func:`cummins.read_hydro`.

    Parameters
    ----------
    name
        ``"semisub"``: the semi-submersible of Perez & Fossen (2009), section 10.1 (WAMIT
        ``semisub.1`` with its ``.3``, ``.hst``, ``.frc``, ``.out`` beside it).

    Returns
    -------
    pathlib.Path
        An existing file.
    """
    if name not in _FILES:
        raise ValueError(f"no bundled example {name!r}; the examples are {names()}")
    p = Path(__file__).resolve().parent / _FILES[name]
    if not p.is_file():
        raise FileNotFoundError(f"{p}: the bundled example is missing from this installation; "
                                "reinstall cummins")
    return p
