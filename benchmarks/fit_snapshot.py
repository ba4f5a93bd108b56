"""Snapshot of fitted models, to check that a refactor of ``identify`` changes no result.

Run: ``.venv/bin/python benchmarks/fit_snapshot.py save BEFORE.npz`` on the old code, then
``.venv/bin/python benchmarks/fit_snapshot.py compare BEFORE.npz`` on the new. The snapshot
holds num/den (and A∞, the order) of every coupling of :func:`cummins.fit_radiation` on the
MSS semisub, the MSS FPSO and the IEA 15 MW UMaine semi (the shared copy, skipped if absent),
of :func:`cummins.fit_coupling` with A∞ estimated (section 9, :mod:`cummins.identify.joint`)
for a few couplings of each, and the common-pole model of :func:`cummins.fit_compact` of the
semisub. ``compare`` prints, per array, whether it is bit for bit the same and else the
largest difference relative to the array's largest entry.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

import cummins

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "semisub": (ROOT / "tests/data/mss/semisub/semisub.1", {}),
    "fpso": (ROOT / "tests/data/mss/fpso/fpso.1", {"rho": 1025.0, "g": 9.81, "ulen": 1.0}),
    "iea_semi": (
        ROOT.parent / "shared/data/iea15_umainesemi/IEA-15-240-RWT-UMaineSemi.1",
        {"rho": 1025.0, "g": 9.80665, "ulen": 1.0},
    ),
}
JOINT = [("Surge", "Surge"), ("Heave", "Heave"), ("Surge", "Pitch")]


def _read(path: Path, kw: dict) -> object:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        try:
            return cummins.read_hydro(path)
        except cummins.FileFormatError:
            return cummins.read_hydro(path, **kw)


def snapshot() -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name, (path, kw) in CASES.items():
        if not path.exists():
            print(f"skip {name}: no {path}", file=sys.stderr)
            continue
        ds = _read(path, kw)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = cummins.fit_radiation(ds, workers=1)
        for (i, j), c in fit.couplings.items():
            for field in ("num", "den", "added_mass_inf", "order"):
                out[f"{name}/radiation/{i}-{j}/{field}"] = np.atleast_1d(
                    np.asarray(getattr(c, field), float))
        for i, j in JOINT:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                c = cummins.fit_coupling(ds, i, j, ainf="estimate")
            for field in ("num", "den", "added_mass_inf", "order"):
                out[f"{name}/joint/{i}-{j}/{field}"] = np.atleast_1d(
                    np.asarray(getattr(c, field), float))
        if name == "semisub":
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                m = cummins.fit_compact(ds, reference=fit)
            for field in ("A", "B", "C"):
                out[f"{name}/compact/{field}"] = np.asarray(getattr(m, field), float)
    return out


def save_or_compare(argv: list[str], snapshot, doc: str | None) -> int:
    """``save PATH`` or ``compare PATH`` for a ``snapshot()`` of named arrays."""
    if len(argv) != 2 or argv[0] not in ("save", "compare"):
        print(doc)
        return 2
    snap = snapshot()
    if argv[0] == "save":
        np.savez(argv[1], **snap)
        print(f"saved {len(snap)} arrays to {argv[1]}")
        return 0
    old = dict(np.load(argv[1]))
    same = differ = 0
    for key in sorted(set(old) | set(snap)):
        if key not in old or key not in snap:
            print(f"{key}: only in {'new' if key in snap else 'old'}")
            differ += 1
            continue
        a, b = old[key], snap[key]
        if a.shape == b.shape and np.array_equal(a, b, equal_nan=True):
            same += 1
            continue
        differ += 1
        if a.shape != b.shape:
            print(f"{key}: shape {a.shape} -> {b.shape}")
        else:
            scale = max(float(np.nanmax(np.abs(a))), 1e-300)
            print(f"{key}: max |diff| / max |a| = {float(np.nanmax(np.abs(a - b))) / scale:.3g}")
    print(f"{same} arrays bit for bit the same, {differ} differ")
    return 0 if differ == 0 else 1


def main(argv: list[str]) -> int:
    return save_or_compare(argv, snapshot, __doc__)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
