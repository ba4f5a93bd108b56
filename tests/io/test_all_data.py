"""Every data set under tests/data loads through cummins.read_hydro (format sniffing).

The data-quality warnings the real files deserve (negative damping at irregular frequencies,
reciprocity errors of coarse meshes, Nemoh's KH.dat density) are expected case by case, caught
with pytest.warns, and checked against the returned data: a warning that names a frequency must
name one where the damping really is negative. Any other warning fails the test.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

import cummins
from cummins.errors import HydroDataWarning
from cummins.io import sniff_format

NEG = re.compile(r"radiation_damping\[(?P<dof>[^,\]]+), (?P=dof)\] is negative at (?P<n>\d+) "
                 r"frequencies \(omega = (?P<w>[^;]+) rad/s")
ASYM = re.compile(r"(?P<var>added_mass|radiation_damping) is not symmetric: worst pair "
                  r"\((?P<i>[^,]+), (?P<j>[^)]+)\) differs from its transpose by (?P<p>[\d.]+)%")


@dataclass(frozen=True)
class Case:
    path: str
    fmt: str
    kwargs: dict = field(default_factory=dict)
    #: (DOF, ω [rad/s]) pairs the READMEs report as negative damping: must be named.
    negative: tuple[tuple[str, float], ...] = ()
    #: further expected warnings: "negative", "asymmetry", or a regex of another message.
    expect: tuple[str, ...] = ()
    #: 1-based (i, j) non-zero couplings documented for symmetric hulls.
    nonzero: frozenset | None = None


SEMISUB_NZ = frozenset({(1, 1), (1, 5), (2, 2), (2, 4), (3, 3), (4, 4), (5, 5), (6, 6),
                        (5, 1), (4, 2)})
# port-starboard symmetry only (FPSO): the couplings listed in formats.md (MSS orders table)
FPSO_NZ = frozenset({(1, 1), (1, 3), (1, 5), (2, 2), (2, 4), (2, 6), (3, 3), (3, 5), (4, 4),
                     (4, 6), (5, 5), (6, 6), (3, 1), (5, 1), (4, 2), (6, 2), (5, 3), (6, 4)})
# tests/data/mss/README.md: B22 -19 % at 3.16 rad/s, B66 -27 % at 3.93 rad/s, B44 -6 %
FPSO_NEG = (("Sway", 3.157), ("Yaw", 3.927), ("Roll", 3.157))
# tests/data/nemoh/rm3_float_v2/README.md: B11 < 0 at 2.54, B44 = B55 < 0 at 2.31, B33 < 0 at 3.00
RM3_NEG = (("Surge", 2.54), ("Roll", 2.31), ("Pitch", 2.31), ("Heave", 3.0))
WAMIT_SI = {"rho": 1025.0, "g": 9.81, "ulen": 1.0}  # wamit_from_capytaine/README.md

# B(ω) not positive semidefinite where every diagonal is (hydro._damping_not_psd, tolerance
# 1e-3 of the DOF-scaled damping): the FPSO (sway-yaw at 2.9-4.5 rad/s, worst -0.01), the RM3
# (surge-pitch at 2.39 and 2.62 rad/s) and WaveStar (heave-pitch at 64-80 rad/s, far above its
# band)
NOT_PSD = r"radiation_damping is not positive semidefinite"
CASES = [
    Case("mss/semisub/semisub.1", "wamit", nonzero=SEMISUB_NZ),
    Case("mss/semisub/semisub.mat", "mss", nonzero=SEMISUB_NZ),
    # fpso.out prints no water density; rho = 1025 from the README / vessel.main
    Case("mss/fpso/fpso.1", "wamit", {"rho": 1025.0}, FPSO_NEG, ("negative", "asymmetry",
         NOT_PSD), FPSO_NZ),
    Case("mss/fpso/fpso.mat", "mss", {}, FPSO_NEG, ("negative", "asymmetry", NOT_PSD), FPSO_NZ),
    Case("mss/supply/supply.mat", "mss"),
    # barge: doubly symmetric mesh (capytaine/README.md); B24/B42 differ by 2 % (mesh error)
    Case("capytaine/barge_6dof_deep.nc", "capytaine", expect=("asymmetry",), nonzero=SEMISUB_NZ),
    Case("capytaine/cylinder_finite_depth.nc", "capytaine"),
    Case("capytaine/cylinder_heave_deep.nc", "capytaine"),
    Case("capytaine/cylinder_heave_deep_nolid.nc", "capytaine"),
    # no symmetry used in that mesh: reciprocity 0.4-0.7 % of max|A| (README), 1.5 % in B
    Case("capytaine/two_cylinders_deep.nc", "capytaine", expect=("asymmetry",)),
    Case("wamit_from_capytaine/barge.1", "wamit", WAMIT_SI, expect=("asymmetry",),
         nonzero=SEMISUB_NZ),
    Case("nemoh/rm3_float_v2", "nemoh", {}, RM3_NEG,
         ("negative", "asymmetry", r"KH\.dat: .*implies rho = 1025", NOT_PSD)),
    # nemoh/sphere_v3.0.2/README.md: B11 < 0 for ω >= 5.12 rad/s, B33 < 0 for ω >= 4.8 rad/s
    Case("nemoh/sphere_v3.0.2", "nemoh", {}, (("Surge", 5.12),), ("negative",)),
    Case("bemio/rm3nemoh.h5", "bemio", {}, RM3_NEG, ("negative", "asymmetry", NOT_PSD)),
    # WAMIT at model scale, 420 ω up to 84 rad/s: small negative B far above the band
    Case("bemio/wavestar.h5", "bemio", {}, (), ("negative", "asymmetry", NOT_PSD)),
    # WAMIT 7.3 hemisphere without irregular-frequency removal (wec_sim_sphere/README.md):
    # negative diagonal damping at its irregular frequencies, B and A not reciprocal there
    Case("wec_sim_sphere/sphere.1", "wamit", {"rho": 1000.0, "g": 9.80665, "ulen": 1.0},
         (("Heave", 7.4), ("Surge", 8.35)), ("negative", "asymmetry", NOT_PSD)),
    # HAMS moonpool cylinder (hams_moonpool/README.md): no warning
    Case("hams_moonpool/Buoy.1", "wamit", {"rho": 1025.0, "g": 9.81, "ulen": 1.0}),
    # HAMS DeepCwind at three periods (hams_deepcwind/README.md): B15 and B51 differ by 4.8 %
    Case("hams_deepcwind/Buoy.1", "wamit", {"rho": 1025.0, "g": 9.81, "ulen": 1.0},
         expect=("asymmetry",)),
]

#: Files that are documentation, licences, or companions read with their case.
DOC_NAMES = re.compile(r"^(README\.md|LICENSE.*|NOTICE.*)$")


def _check_negative(ds, msg: str) -> tuple[str, list[float]]:
    m = NEG.search(msg)
    assert m, msg
    dof = m["dof"]
    listed = [float(x) for x in m["w"].replace("...", "").split(",") if x.strip()]
    assert 1 <= len(listed) <= int(m["n"])
    B = ds["radiation_damping"].sel(influenced_dof=dof, radiating_dof=dof).values
    w = ds["omega"].values
    for x in listed:
        k = int(np.argmin(np.abs(w - x)))
        assert abs(w[k] - x) <= 5e-4 * w[k], f"{x} rad/s is not a data frequency ({msg})"
        assert B[k] < 0, f"B[{dof}] at {w[k]} rad/s is {B[k]}, not negative ({msg})"
    return dof, listed


def _check_asymmetry(ds, msg: str) -> None:
    m = ASYM.search(msg)
    assert m, msg
    M = ds[m["var"]]
    i, j = m["i"], m["j"]
    mij = M.sel(influenced_dof=i, radiating_dof=j).values
    mji = M.sel(influenced_dof=j, radiating_dof=i).values
    dii = np.abs(M.sel(influenced_dof=i, radiating_dof=i).values).max()
    djj = np.abs(M.sel(influenced_dof=j, radiating_dof=j).values).max()
    rel = np.abs(mij - mji).max() / np.sqrt(dii * djj)
    assert rel == pytest.approx(float(m["p"]) / 100, abs=1e-4), msg


@pytest.mark.parametrize("case", CASES, ids=[c.path for c in CASES])
def test_loads_through_read_hydro(data_dir: Path, case: Case):
    path = data_dir / case.path
    assert sniff_format(path) == case.fmt
    if case.expect:
        with pytest.warns(HydroDataWarning) as rec:
            ds = cummins.read_hydro(path, **case.kwargs)
        msgs = [str(r.message) for r in rec]
        assert all(issubclass(r.category, HydroDataWarning) for r in rec)
    else:
        ds = cummins.read_hydro(path, **case.kwargs)  # any warning fails (filterwarnings)
        msgs = []
    assert ds.attrs["source_format"] == case.fmt
    assert "coupling_nonzero" in ds and ds.sizes["omega"] > 0
    named: dict[str, list[float]] = {}
    others = [re.compile(e) for e in case.expect if e not in ("negative", "asymmetry")]
    for msg in msgs:
        if NEG.search(msg) and "negative" in case.expect:
            dof, listed = _check_negative(ds, msg)
            named[dof] = listed
        elif ASYM.search(msg) and "asymmetry" in case.expect:
            _check_asymmetry(ds, msg)
        else:
            assert any(o.search(msg) for o in others), f"unexpected warning: {msg}"
    for kind in case.expect:
        pattern = {"negative": NEG, "asymmetry": ASYM}.get(kind, re.compile(kind))
        assert any(pattern.search(m) for m in msgs), f"expected a {kind!r} warning"
    for dof, w in case.negative:
        assert dof in named and any(abs(x - w) <= 5e-3 * w for x in named[dof]), (dof, w, named)
    if case.nonzero is not None:
        names = [str(d) for d in ds["influenced_dof"].values]
        got = {(names.index(i) + 1, names.index(j) + 1)
               for i, j in cummins.nonzero_couplings(ds)}
        assert got == set(case.nonzero)


def test_every_data_file_has_a_case(data_dir: Path):
    """A new file under tests/data must get a case above (or be a companion/doc file)."""
    claimed: list[Path] = []
    for case in CASES:
        p = data_dir / case.path
        if p.is_dir():
            claimed += [q for q in p.rglob("*") if q.is_file()]
        elif case.fmt == "wamit":
            stem = p.with_suffix("").name
            claimed += [q for q in p.parent.iterdir() if q.is_file() and q.stem == stem]
        else:
            claimed.append(p)
    unclaimed = sorted(
        str(q.relative_to(data_dir))
        for q in data_dir.rglob("*")
        if q.is_file() and q not in claimed and not DOC_NAMES.match(q.name)
    )
    assert unclaimed == []
