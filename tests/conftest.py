"""Shared fixtures: paths to the bundled real data (tests/data, copies of ../shared/data)."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

# netCDF4's wheels up to 1.7.4 (the lower-bounds job tests 1.7.1.post2) were built with a
# Cython that, on import, warns "numpy.ndarray size changed, may indicate binary
# incompatibility. Expected 16 from C header, got 96": the runtime type is larger than the
# header's opaque one, which is compatible, and numpy filters the message out itself. It still
# reaches a test whose pytest.warns block happens to import netCDF4 first (pytest.warns
# records every warning), so it is imported here, once, with the message ignored.
with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message="numpy.ndarray size changed", category=RuntimeWarning)
    import netCDF4  # noqa: F401

DATA = Path(__file__).parent / "data"

# every record made under test refuses an entry it does not declare (cummins.records.STRICT):
# a path the tests reach that records an undeclared entry fails here, not in a user's fit
import cummins.records  # noqa: E402

cummins.records.STRICT = True


@pytest.fixture(scope="session")
def data_dir() -> Path:
    return DATA
