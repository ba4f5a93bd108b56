"""Shared checks for the reader tests: expected data-quality warnings and error messages."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from cummins import FileFormatError, HydroDataWarning

_NEG = re.compile(
    r"radiation_damping\[(?P<dof>[^,\]]+), (?P=dof)\] is negative at (?P<n>\d+) frequencies "
    r"\(omega = (?P<w>[^;]+) rad/s"
)


def read_expecting(reader: Callable, path: Path, kinds: set[str], **kwargs):
    """Read ``path`` and require exactly the HydroDataWarning kinds in ``kinds``.

    Each warning must name what it is about: negative damping names frequencies at which the
    dataset's B_kk really is negative; asymmetry names the worst pair; the KH.dat density check
    names both densities.
    """
    if not kinds:
        return reader(path, **kwargs)
    with pytest.warns(HydroDataWarning) as rec:
        ds = reader(path, **kwargs)
    found: set[str] = set()
    for r in rec:
        assert issubclass(r.category, HydroDataWarning), r
        msg = str(r.message)
        # every warning says which file it is about
        assert Path(ds.attrs["source_file"]).name in msg, msg
        m = _NEG.search(msg)
        if m:
            found.add("negative_damping")
            dof = m.group("dof")
            listed = [float(x) for x in m.group("w").replace("...", "").split(",") if x.strip()]
            assert 1 <= len(listed) <= 8 and len(listed) <= int(m.group("n"))
            w = ds.omega.values
            B = ds.radiation_damping.sel(influenced_dof=dof, radiating_dof=dof).values
            for x in listed:
                k = int(np.argmin(np.abs(w - x)))
                # printed with 4 significant digits
                assert abs(w[k] - x) <= 5e-4 * abs(x), (x, w[k])
                assert B[k] < 0, (dof, x, B[k])
        elif "radiation_damping is not positive semidefinite at " in msg:
            found.add("damping_not_psd")
            listed = re.search(r"\(omega = (?P<w>[^;]+) rad/s;", msg).group("w")
            w = ds.omega.values
            Bm = ds.radiation_damping.values
            Bs = 0.5 * (Bm + np.swapaxes(Bm, 1, 2))
            peak = np.abs(np.diagonal(Bs, axis1=1, axis2=2)).max(axis=0)
            nz = peak > 0
            d = 1.0 / np.sqrt(peak[nz])
            for x in [float(v) for v in listed.replace("...", "").split(",") if v.strip()]:
                k = int(np.argmin(np.abs(w - x)))
                Bk = d[:, None] * Bs[k][np.ix_(nz, nz)] * d[None, :]
                # the DOF-scaled symmetric damping really has a negative eigenvalue there
                assert np.linalg.eigvalsh(Bk)[0] < 0, (x, np.linalg.eigvalsh(Bk)[0])
        elif "is not symmetric: worst pair (" in msg:
            found.add("asymmetry")
        elif "implies rho =" in msg and "Nemoh.cal has rho" in msg:
            found.add("kh_rho")
        else:
            raise AssertionError(f"unexpected warning: {msg}")
    assert found == kinds, (found, kinds)
    return ds


def expect_format_error(func: Callable, path: Path, *fragments: str, line: int | None = None):
    """``func()`` raises FileFormatError naming ``path`` (and ``line``) with the fragments."""
    with pytest.raises(FileFormatError) as info:
        func()
    err = info.value
    msg = str(err)
    assert isinstance(err, ValueError)
    assert Path(path).name in msg, msg
    if line is not None:
        assert err.line == line, (err.line, line, msg)
        assert f"line {line}" in msg, msg
    for frag in fragments:
        assert frag in msg, (frag, msg)
    return err
