"""Run OpenFAST's HydroDyn driver on a copy of the example deck with prescribed motion.

The driver and the deck live in ``<repo>/../shared/clients/openfast-hydrodyn/`` (their
README gives the facts used here: ``motion.dat`` has no header line; the radiation memory
force of ``RdtnMod = 2`` is ``B1Rdt* (RdtnMod=2) − B1Rdt* (RdtnMod=0)``; a diverging run still
exits 0, so the output is checked for finite values and the standard output for error
messages: ``Severe``, ``Fatal`` and, since HydroDyn prints its Severe errors as "…:Error in
…", ``Error``).
"""

from __future__ import annotations

import functools
import re
import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

CLIENT = Path(__file__).resolve().parents[2] / ".." / "shared" / "clients" / "openfast-hydrodyn"
DRIVER = CLIENT / "bin" / "hydrodyn_driver"
DECK = CLIENT / "example_deck"
DECK_FILES = ("drv.inp", "drv_HydroDyn.dat", "drv_SeaState.dat")
DOF_CHANNEL = ("Fxi", "Fyi", "Fzi", "Mxi", "Myi", "Mzi")


@functools.lru_cache(maxsize=1)
def driver_problem() -> str | None:
    """None if the driver runs here, else why not (for pytest.skip)."""
    if not DRIVER.is_file():
        return f"OpenFAST HydroDyn driver not found at {DRIVER}"
    if not all((DECK / f).is_file() for f in DECK_FILES):
        return f"HydroDyn example deck incomplete in {DECK}"
    try:
        proc = subprocess.run([str(DRIVER)], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"HydroDyn driver cannot be started: {exc}"
    text = proc.stdout + proc.stderr
    if "HydroDyn Driver" not in text:
        return ("HydroDyn driver cannot run here (missing runtime libraries? it needs the "
                f"Debian packages libgfortran5 liblapack3 libblas3): {text.strip()[:300]}")
    return None


def _set(lines: list[str], key: str, value: str) -> None:
    """Replace the value field of the deck line whose keyword (second field) is ``key``."""
    item = r'(?:"[^"]*"|[^\s,"]+)'
    pat = re.compile(rf"^(\s*)({item}(?:\s*,\s*{item})*)(\s+{re.escape(key)}(?:\s.*)?)$")
    for k, line in enumerate(lines):
        m = pat.match(line)
        if m:
            lines[k] = f"{m.group(1)}{value}{m.group(3)}"
            return
    raise KeyError(f"{key} not found in the deck")


@dataclass
class Platform:
    """What the deck needs to know about the WAMIT files ``plat.1/.3/.hst/.ss``."""

    files: dict[str, Path] | list[dict[str, Path]]
    # {"1": path, "3": path, "hst": path, "ss": path}; a list of them, one per body, for
    # NBodyMod = 3 (separate WAMIT data and .ss per body, no body-to-body coupling)
    rho: float
    g: float
    depth: float  # m; 0 or inf = deep (written as 1000 m, far beyond the wavelengths used)
    volume: Sequence[float]  # displaced volume per body [m³]
    ref: Sequence[tuple[float, float, float]] = ((0.0, 0.0, 0.0),)  # body reference points

    @property
    def n_bodies(self) -> int:
        return len(self.volume)


def write_deck(folder: Path, plat: Platform, *, rdtn_mod: int, rdtn_dt: float, dt: float,
               n_steps: int, rdtn_tmax: float = 100.0) -> Path:
    """Copy the example deck into ``folder`` set up for ``plat``; returns drv.inp."""
    folder.mkdir(parents=True, exist_ok=True)
    separate = isinstance(plat.files, list)
    for b, files in enumerate(plat.files if separate else [plat.files]):
        for ext, src in files.items():
            shutil.copy(src, folder / f"plat{b + 1 if separate else ''}.{ext}")
    nb = plat.n_bodies

    def per_body(values: Sequence[float]) -> str:
        return ", ".join(f"{v:.9g}" for v in values)

    drv = (DECK / "drv.inp").read_text().splitlines()
    _set(drv, "Gravity", f"{plat.g:.9g}")
    _set(drv, "WtrDens", f"{plat.rho:.9g}")
    depth = plat.depth if np.isfinite(plat.depth) and plat.depth > 0 else 1000.0
    _set(drv, "WtrDpth", f"{depth:.9g}")
    _set(drv, "NSteps", str(n_steps))
    _set(drv, "TimeInterval", f"{dt:.9g}")
    (folder / "drv.inp").write_text("\n".join(drv) + "\n")

    hd = (DECK / "drv_HydroDyn.dat").read_text().splitlines()
    _set(hd, "RdtnMod", str(rdtn_mod))
    _set(hd, "RdtnDT", f"{rdtn_dt:.9g}")
    _set(hd, "RdtnTMax", f"{rdtn_tmax:.9g}")
    _set(hd, "NBody", str(nb))
    _set(hd, "PtfmVol0", per_body(plat.volume))
    _set(hd, "PtfmRefxt", per_body([r[0] for r in plat.ref]))
    _set(hd, "PtfmRefyt", per_body([r[1] for r in plat.ref]))
    _set(hd, "PtfmRefzt", per_body([r[2] for r in plat.ref]))
    for key in ("PtfmRefztRot", "PtfmCOBxt", "PtfmCOByt", "NAddDOF"):
        _set(hd, key, per_body([0.0] * nb) if key != "NAddDOF" else ", ".join(["0"] * nb))
    if nb > 1:
        # the additional preload, stiffness and damping: NBodyMod = 1 spans all 6·NBody DOFs
        # (6·NBody rows), NBodyMod > 1 has one 6-row set per body side by side
        a = next(i for i, line in enumerate(hd) if "AddF0" in line)
        b = next(i for i, line in enumerate(hd) if "AddBQuad" in line)
        rows = 6 if separate else 6 * nb
        f0 = ", ".join(["0"] * nb) if separate else "0"
        block = [f0 + ("   AddF0    - Additional preload (N, N-m)" if k == 0 else "")
                 for k in range(rows)]
        for name in ("AddCLin", "AddBLin", "AddBQuad"):
            block += ["   ".join(["0"] * 6 * nb) + (f"   {name}" if k == rows - 1 else "")
                      for k in range(rows)]
        hd[a:b + 1] = block
    if separate:
        _set(hd, "NBodyMod", "3")
        _set(hd, "PotFile", ", ".join(f'"plat{b + 1}"' for b in range(nb)))
        _set(hd, "WAMITULEN", ", ".join(["1.0"] * nb))
    if nb > 1:  # output channels of every body
        k = next(i for i, line in enumerate(hd) if line.startswith("END of output channels"))
        extra = [f"B{b}{kind}{c}" for b in range(2, nb + 1) for kind in ("Rdt", "Add")
                 for c in DOF_CHANNEL]
        hd[k:k] = extra
    (folder / "drv_HydroDyn.dat").write_text("\n".join(hd) + "\n")
    shutil.copy(DECK / "drv_SeaState.dat", folder / "drv_SeaState.dat")
    return folder / "drv.inp"


def write_motion(folder: Path, t: np.ndarray, q: np.ndarray, qd: np.ndarray,
                 qdd: np.ndarray) -> None:
    """motion.dat: no header; time, 6 displacements, 6 velocities, 6 accelerations."""
    table = np.column_stack([t, q, qd, qdd])
    np.savetxt(folder / "motion.dat", table, fmt="%.12e")


@dataclass
class Run:
    stdout: str
    returncode: int
    names: list[str]
    data: np.ndarray

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.names.index(name)]

    def problems(self) -> list[str]:
        """What makes the run unusable: non-zero exit, error messages, NaN output.

        HydroDyn prints its Severe errors without the word (e.g. "SS_Rad_Init:Error in the
        input file .ss: ..."), so any line with Severe, Fatal or Error counts; a clean run
        of this driver prints none of the three.
        """
        out = []
        if self.returncode != 0:
            out.append(f"driver exit code {self.returncode}")
        bad = [ln.strip() for ln in self.stdout.splitlines()
               if re.search(r"severe|fatal|error", ln, flags=re.IGNORECASE)]
        if bad:
            out.append(f"driver printed errors: {bad[:4]}")
        if self.data.size == 0:
            out.append("drv.out has no rows")
        elif not np.all(np.isfinite(self.data)):
            out.append("drv.out has non-finite values")
        return out

    @property
    def text(self) -> str:
        """Standard output with HydroDyn's wrapped message lines joined."""
        return " ".join(self.stdout.split())


def run_driver(drv_inp: Path, timeout: float = 600.0) -> Run:
    """Run the driver in the deck's folder and read drv.out."""
    folder = drv_inp.parent
    proc = subprocess.run([str(DRIVER), drv_inp.name], cwd=folder, capture_output=True,
                          text=True, timeout=timeout)
    text = proc.stdout + proc.stderr
    out = folder / "drv.out"
    names: list[str] = []
    rows: list[list[float]] = []
    if out.is_file():
        lines = out.read_text(errors="replace").splitlines()
        start = next((k for k, ln in enumerate(lines) if ln.split()[:1] == ["Time"]), None)
        if start is not None:
            names = lines[start].split()
            for ln in lines[start + 2:]:
                parts = ln.split()
                if len(parts) == len(names):
                    try:
                        rows.append([float(p) for p in parts])
                    except ValueError:  # "NaN" parses; anything else marks a broken row
                        rows.append([np.nan] * len(names))
    data = np.array(rows) if rows else np.zeros((0, len(names)))
    return Run(stdout=text, returncode=proc.returncode, names=names, data=data)


def rdt_channels(n_bodies: int) -> list[str]:
    return [f"B{b}Rdt{c}" for b in range(1, n_bodies + 1) for c in DOF_CHANNEL]
