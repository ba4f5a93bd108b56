"""Writes: OutputError naming the target on a full disk, a read-only or a missing folder; no
crash; stale temporary files of killed writes removed; HDF5 checksums written and checked."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import cummins
from cummins.errors import FileFormatError, OutputError
from cummins.io._files import atomic_output

SEMISUB = Path(__file__).resolve().parents[1] / "data" / "mss" / "semisub" / "semisub.1"


def _mount_tmpfs(where: Path, options: str) -> None:
    where.mkdir(parents=True, exist_ok=True)
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)],
                         capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here ({res.stderr.strip() or 'not root'}); "
                    "the full-disk and read-only-folder tests need it")


@pytest.fixture
def full_disk(tmp_path: Path):
    """A 64 kB file system filled to its last bytes."""
    where = tmp_path / "full"
    _mount_tmpfs(where, "size=64k")
    try:
        fd = os.open(where / "filler", os.O_WRONLY | os.O_CREAT)
        try:
            with pytest.raises(OSError, match="No space left"):
                while True:
                    os.write(fd, b"\0" * 512)
        finally:
            os.close(fd)
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


@pytest.fixture
def read_only(tmp_path: Path):
    where = tmp_path / "ro"
    _mount_tmpfs(where, "ro,size=64k")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


# Every writer of the library, run in a child process so that a crash (the old h5py segfault)
# is seen as a crash and not the end of the test run.
_WRITERS = textwrap.dedent(
    """
    import json, sys, warnings
    warnings.simplefilter("ignore")
    import numpy as np
    sys.path.insert(0, {tests!r})
    from known_fits import known_fit
    import cummins
    from cummins.io.bemio_write import write_bemio_h5
    from cummins.io.hydrodyn import write_hydrodyn_ss
    from cummins.io.mss_abc import write_mss_abc
    from cummins.io.model import write_model
    from cummins.timedomain import write_motions
    import xarray as xr
    hydro = cummins.read_wamit({semisub!r})
    dofs = [str(d) for d in hydro["influenced_dof"].values]
    fit = known_fit(dofs, [(d, d) for d in dofs], np.full(6, 1e6))
    motions = xr.Dataset(
        {{"displacement": (("time", "dof"), np.zeros((1000, 6))),
          "velocity": (("time", "dof"), np.zeros((1000, 6)))}},
        coords={{"time": np.arange(1000.0), "dof": dofs}},
    )
    out = {{}}
    for name, call in [
        ("write_hydro", lambda p: cummins.write_hydro(hydro, p)),
        ("write_model", lambda p: write_model(fit, p)),
        ("write_bemio_h5", lambda p: write_bemio_h5(hydro, fit, p)),
        ("write_hydrodyn_ss", lambda p: write_hydrodyn_ss(fit, p)),
        ("write_mss_abc", lambda p: write_mss_abc(fit, hydro, p)),
        ("write_motions", lambda p: write_motions(motions, p)),
    ]:
        target = {folder!r} + "/out_" + name + {suffix!r}[name]
        try:
            call(target)
            out[name] = ["ok", ""]
        except Exception as exc:
            out[name] = [type(exc).__name__, str(exc)]
    print(json.dumps(out))
    """
)
_SUFFIX = {"write_hydro": ".nc", "write_model": ".nc", "write_bemio_h5": ".h5",
           "write_hydrodyn_ss": ".ss", "write_mss_abc": ".mat", "write_motions": ".nc"}


def _run_writers(folder: Path) -> dict[str, list[str]]:
    code = _WRITERS.format(tests=str(Path(__file__).resolve().parents[1]), semisub=str(SEMISUB),
                           folder=str(folder), suffix=_SUFFIX)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, f"writers crashed (exit {res.returncode}): {res.stderr[-2000:]}"
    return json.loads(res.stdout.strip().splitlines()[-1])


def test_full_disk_gives_output_error_from_every_writer(full_disk: Path):
    got = _run_writers(full_disk)
    for name, (kind, msg) in got.items():
        target = f"{full_disk}/out_{name}{_SUFFIX[name]}"
        assert kind == "OutputError", (name, kind, msg)
        assert msg.startswith(f"{target}: ") and "disk is full" in msg, (name, msg)
        assert ".cummins-" not in msg and ".tmp" not in msg, msg
    # no partial output, no temporary file left
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler"]


def test_read_only_folder_gives_output_error(read_only: Path):
    got = _run_writers(read_only)
    for name, (kind, msg) in got.items():
        assert kind == "OutputError", (name, kind, msg)
        assert msg.startswith(f"{read_only}/out_{name}") and "read-only" in msg, (name, msg)


def test_missing_folder_gives_output_error(tmp_path: Path):
    from known_fits import known_fit

    from cummins.io.hydrodyn import write_hydrodyn_ss

    fit = known_fit(["Heave"], [("Heave", "Heave")], np.ones(1))
    target = tmp_path / "nowhere" / "x.ss"
    with pytest.raises(OutputError, match=r"x\.ss: cannot be written: the output folder .*"
                       r"nowhere does not exist"):
        write_hydrodyn_ss(fit, target)


def test_cli_full_disk_exits_6_naming_the_file(full_disk: Path, tmp_path: Path):
    from known_fits import known_fit

    from cummins.io.model import write_model

    dofs = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
    model = write_model(known_fit(dofs, [(d, d) for d in dofs], np.full(6, 1e6)),
                        tmp_path / "m.nc")
    for to, name in (("bemio", "o.h5"), ("hydrodyn", "o.ss"), ("json", "o.json")):
        res = subprocess.run(
            [sys.executable, "-m", "cummins.cli", "-q", "export", str(model), "--to", to,
             "--data", str(SEMISUB), "-o", str(full_disk / name)],
            capture_output=True, text=True, timeout=300,
        )
        assert res.returncode == 6, (to, res.returncode, res.stderr[-1500:])
        assert f"{full_disk / name}: cannot be written: the disk is full" in res.stderr


def test_stale_temporaries_of_killed_writes_are_removed(tmp_path: Path):
    target = tmp_path / "model.nc"
    # a write killed while it wrote: the child dies by SIGKILL inside the block
    code = textwrap.dedent(f"""
        import os, signal
        from cummins.io._files import atomic_output
        with atomic_output({str(target)!r}) as tmp:
            open(tmp, "wb").write(b"half")
            os.kill(os.getpid(), signal.SIGKILL)
    """)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True)
    assert res.returncode == -9
    left = [p.name for p in tmp_path.iterdir()]
    assert len(left) == 1 and left[0].startswith(".model.nc.cummins-"), left
    # a temporary name of an earlier version (mkstemp), old; one of a live process is kept
    legacy = tmp_path / ".model.nc.k3j_x9a2.nc"
    legacy.write_bytes(b"x")
    os.utime(legacy, (time.time() - 3600, time.time() - 3600))
    live = tmp_path / f".model.nc.cummins-{os.getppid()}-abcd1234.tmp"
    live.write_bytes(b"y")
    with atomic_output(target) as tmp:
        tmp.write_bytes(b"complete")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, "model.nc"])
    assert target.read_bytes() == b"complete"


def test_failed_block_leaves_nothing(tmp_path: Path):
    target = tmp_path / "x.ss"
    with pytest.raises(ZeroDivisionError), atomic_output(target) as tmp:
        tmp.write_text("part")
        1 / 0  # noqa: B018
    assert list(tmp_path.iterdir()) == []


def test_output_keeps_plain_permissions(tmp_path: Path):
    target = tmp_path / "x.txt"
    with atomic_output(target) as tmp:
        tmp.write_text("a")
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask


# ------------------------------------------------------------------ HDF5 checksums (fletcher32)


def _flip_in(path: Path, values: np.ndarray) -> None:
    """Flip one bit inside the stored bytes of ``values`` (little-endian float64)."""
    raw = bytearray(path.read_bytes())
    k = raw.find(np.ascontiguousarray(values, dtype="<f8").tobytes())
    assert k >= 0, "array bytes not found in the file"
    raw[k + 3] ^= 0x04
    path.write_bytes(bytes(raw))


def test_model_file_checksum_failure_is_reported(tmp_path: Path):
    from known_fits import known_fit

    from cummins.io.model import read_model, write_model

    dofs = ["Surge", "Heave"]
    fit = known_fit(dofs, [("Surge", "Surge"), ("Heave", "Heave")], np.array([3.0e6, 7.0e6]))
    p = write_model(fit, tmp_path / "m.nc")
    read_model(p)  # intact: reads
    _flip_in(p, np.asarray(fit.added_mass_inf))
    with pytest.raises(FileFormatError, match=r"m\.nc: fails its HDF5 checksum \(variable "
                       r"/added_mass_inf\)"):
        read_model(p)


def test_hydro_file_checksum_failure_is_reported(tmp_path: Path):
    hydro = cummins.read_wamit(SEMISUB)
    p = cummins.write_hydro(hydro, tmp_path / "h.nc")
    _flip_in(p, hydro["omega"].values)
    with pytest.raises(FileFormatError, match=r"h\.nc: fails its HDF5 checksum \(variable "
                       r"/omega\)"):
        cummins.read_hydro(p)


def test_bemio_file_checksum_failure_is_reported(tmp_path: Path):
    from known_fits import known_fit

    from cummins.io.bemio_write import write_bemio_h5

    hydro = cummins.read_wamit(SEMISUB)
    dofs = [str(d) for d in hydro["influenced_dof"].values]
    p = write_bemio_h5(hydro, known_fit(dofs, [(d, d) for d in dofs], np.full(6, 1e6)),
                       tmp_path / "b.h5")
    cummins.read_bemio(p)  # intact: reads
    _flip_in(p, hydro["omega"].values.reshape(-1, 1))
    with pytest.raises(FileFormatError, match=r"b\.h5: fails its HDF5 checksum \(dataset "
                       r"/simulation_parameters/w\)"):
        cummins.read_bemio(p)
