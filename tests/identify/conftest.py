"""Fixtures shared by the identification tests on real data."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

import cummins

IEA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "iea15_umainesemi" / \
    "IEA-15-240-RWT-UMaineSemi.1"


@pytest.fixture(scope="module")
def iea_fit():
    """(data, default fit) of the IEA 15 MW UMaine semi, once per test module."""
    if not IEA.exists():
        pytest.skip("the shared IEA 15 MW semi data are not on this machine")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        # README of the data: g = 9.80665, rho = 1025, ULEN = 1 (from the .out.wamit)
        ds = cummins.read_hydro(IEA, rho=1025.0, g=9.80665, ulen=1.0)
    return ds, cummins.fit_radiation(ds, passivity="diagonal")
