"""File helpers shared by the readers and writers: atomic output (built in memory, moved into
place, OutputError on failure), input hashing, and the translation of an unusable-data error
into one that names the file."""

from __future__ import annotations

import contextlib
import errno
import hashlib
import os
import re
import secrets
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import (
    CumminsError,
    FileFormatError,
    HydroDataError,
    OutputError,
    OutputExistsError,
)

__all__ = [
    "atomic_output",
    "check_output_target",
    "output_error",
    "remove_stale_temporaries",
    "hdf5_checksum_failure",
    "checksum_error",
    "unreadable_hdf5",
    "refuse_unphysical",
    "PHYSICAL_BOUND",
    "file_sha256",
    "data_error_names_file",
]

#: First 8 bytes of every HDF5 file (NetCDF-4 and BEMIO .h5 files included).
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


#: Temporary files of a write in progress: ``.<target name>.cummins-<pid>-<token>.tmp``.
_TMP_RE = r"\.{name}\.cummins-(\d+)-[A-Za-z0-9_]+\.tmp"

#: Temporary names of earlier cummins versions (``.<target name>.<mkstemp token><suffix>``),
#: removed when older than this many seconds (no process writes one any more).
_LEGACY_TMP_AGE = 600.0


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, owned by another user
        return True
    return True


def remove_stale_temporaries(target: str | Path) -> list[Path]:
    """Remove the temporary files that killed writes of ``target`` left beside it.

    A temporary file names the process that writes it; one whose process is gone is stale.
    Returns the files removed.
    """
    target = Path(target)
    parent = target.parent if str(target.parent) else Path(".")
    own = re.compile(_TMP_RE.format(name=re.escape(target.name)))
    legacy = re.compile(rf"\.{re.escape(target.name)}\.[A-Za-z0-9_]{{8}}(\.[A-Za-z0-9]+)?")
    removed: list[Path] = []
    now = time.time()
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return removed
    for entry in entries:
        name = entry.name
        if not name.startswith(f".{target.name}."):
            continue
        m = own.fullmatch(name)
        stale = False
        if m:
            stale = not _alive(int(m.group(1)))
        elif legacy.fullmatch(name):
            with contextlib.suppress(OSError):
                stale = now - entry.stat().st_mtime > _LEGACY_TMP_AGE
        if stale:
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed


def _staging_root() -> str:
    """A folder in memory (``/dev/shm``) where libraries build files, else the temp folder.

    HDF5 (through h5py or netCDF4) crashes or leaves a broken library state when the disk
    fills under it (measured: ``h5py`` segfaults on ENOSPC at close); building the file in
    memory and copying its bytes with plain writes turns a full disk into a clean error.
    """
    shm = "/dev/shm"
    root = shm if os.path.isdir(shm) and os.access(shm, os.W_OK | os.X_OK) else \
        tempfile.gettempdir()
    # staging folders of killed writes (their process is gone)
    with contextlib.suppress(OSError):
        for entry in os.scandir(root):
            m = re.fullmatch(r"cummins-(\d+)-[A-Za-z0-9_]+", entry.name)
            if m and entry.is_dir(follow_symlinks=False) and not _alive(int(m.group(1))):
                shutil.rmtree(entry.path, ignore_errors=True)
    return root


def _describe(exc: OSError) -> str:
    if exc.errno == errno.ENOSPC:
        return "the disk is full (no space left on the device); free space and run again"
    if exc.errno == errno.EDQUOT:
        return "the disk quota is exceeded; free space and run again"
    if exc.errno in (errno.EACCES, errno.EPERM):
        return "permission denied: the folder is not writable; choose another output path"
    if exc.errno == errno.EROFS:
        return "the file system is read-only; choose another output path"
    return f"{exc.strerror or exc}; check the output path"


def output_error(target: str | Path, exc: OSError) -> OutputError:
    """An :class:`OutputError` naming ``target`` for a failed write (``exc``)."""
    return OutputError(f"cannot be written: {_describe(exc)}", path=target)


def check_output_target(target: str | Path, *, overwrite: bool = False) -> Path:
    """Refuse an output path that cannot be written, before any work is spent on it."""
    target = Path(target)
    if target.is_dir():
        raise OutputError("is a folder; give a file name", path=target)
    if (target.exists() or target.is_symlink()) and not overwrite:
        raise OutputExistsError(
            "exists; pass overwrite=True (CLI: --force) to replace it", path=target
        )
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.exists():
        raise OutputError(
            f"cannot be written: the output folder {parent} does not exist; create it first",
            path=target,
        )
    if not parent.is_dir():
        raise OutputError(
            f"cannot be written: {parent} is not a folder", path=target
        )
    return target


@contextlib.contextmanager
def atomic_output(path: str | Path, *, overwrite: bool = False, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path to write; put its content at ``path`` only if the block succeeds.

    The block writes the file in memory (a file in ``/dev/shm``, see :func:`_staging_root`);
    its bytes are then written beside ``path`` into ``.<name>.cummins-<pid>-<token>.tmp``,
    synced and renamed onto ``path``. So a failed write leaves no partial file, an existing
    file is kept unless ``overwrite`` is true, a full disk or a read-only folder is an
    :class:`~cummins.errors.OutputError` naming ``path`` (never the temporary name), and the
    temporary files of a killed earlier write of the same target are removed first.
    """
    target = check_output_target(path, overwrite=overwrite)
    parent = target.parent if str(target.parent) else Path(".")
    remove_stale_temporaries(target)
    # Reserve the temporary file beside the target now: a folder that cannot take it fails
    # before the caller spends any work.
    token = secrets.token_hex(4)
    tmp = parent / f".{target.name}.cummins-{os.getpid()}-{token}.tmp"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as exc:
        raise output_error(target, exc) from exc
    stage = Path(tempfile.mkdtemp(prefix=f"cummins-{os.getpid()}-", dir=_staging_root()))
    staged = stage / ("output" + (suffix or target.suffix))
    try:
        try:
            yield staged
        except OSError as exc:
            if isinstance(exc, CumminsError):
                raise
            raise output_error(target, exc) from exc
        try:
            with open(staged, "rb") as src, os.fdopen(fd, "wb", closefd=False) as dst:
                shutil.copyfileobj(src, dst, 1 << 20)
                dst.flush()
                os.fsync(dst.fileno())
            os.close(fd)
            fd = -1
            if not overwrite and (target.exists() or target.is_symlink()):
                raise OutputExistsError(
                    "exists (written by another process meanwhile); pass overwrite=True "
                    "(CLI: --force) to replace it",
                    path=target,
                )
            os.replace(tmp, target)
        except OutputError:
            raise
        except OSError as exc:
            raise output_error(target, exc) from exc
    finally:
        if fd >= 0:
            with contextlib.suppress(OSError):
                os.close(fd)
        with contextlib.suppress(OSError):
            tmp.unlink()
        shutil.rmtree(stage, ignore_errors=True)


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file, or of every file in a folder (sorted by relative path)."""
    p = Path(path)
    h = hashlib.sha256()
    files = sorted(q for q in p.rglob("*") if q.is_file()) if p.is_dir() else [p]
    for q in files:
        if p.is_dir():
            h.update(str(q.relative_to(p)).encode())
        with q.open("rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()


@contextlib.contextmanager
def data_error_names_file(path: str | Path, *, source: str | Path | None = None) -> Iterator[None]:
    """Re-raise a :class:`HydroDataError` of the block (``build_hydro``) as a FileFormatError.

    The data a reader assembled were parsed fine but are not usable (NaN, a bad ω grid, ...);
    the user needs the file named, so the error becomes "``path``: the data are not usable:
    ...", without the ``source`` prefix (default ``path``) that ``build_hydro`` puts in front.
    """
    try:
        yield
    except HydroDataError as exc:
        msg = str(exc).removeprefix(f"{path if source is None else source}: ")
        raise FileFormatError(f"the data are not usable: {msg}", path=path) from exc


def hdf5_checksum_failure(path: str | Path) -> str | None:
    """Where an HDF5 file (NetCDF-4 included) fails its stored checksums, else None.

    HDF5 keeps a checksum of its metadata and, for datasets written with the fletcher32
    filter (every array cummins writes), of each chunk of data. netCDF4 reports a failed
    check only as "NetCDF: HDF error", so the file is read again with h5py to tell a damaged
    file from other errors. Returns "the file's metadata" or "variable /<name>".
    """
    try:
        import h5py
    except ImportError:  # pragma: no cover - h5py is a dependency
        return None
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        return "the file's metadata" if "checksum" in str(exc).lower() else None
    failed: list[str] = []

    def visit(name: str, obj: object) -> bool | None:
        if isinstance(obj, h5py.Dataset) and obj.size and obj.fletcher32:
            try:
                obj[()]
            except OSError as exc:
                text = str(exc).lower()
                if "filter" in text or "checksum" in text:
                    failed.append(f"variable /{name}")
                    return True
        return None

    try:
        with f:
            f.visititems(visit)
    except (OSError, RuntimeError) as exc:
        if "checksum" in str(exc).lower():
            return "the file's metadata"
    return failed[0] if failed else None


def checksum_error(path: str | Path, where: str) -> FileFormatError:
    """The FileFormatError of a file whose HDF5 checksum failed at ``where``."""
    return FileFormatError(
        f"fails its HDF5 checksum ({where}): the file is damaged (a flipped bit, a broken "
        "copy or a failing disk) and its numbers cannot be trusted; copy it again or "
        "re-create it",
        path=path,
    )


def unreadable_hdf5(path: str | Path, message: str) -> FileFormatError:
    """The error for an HDF5/NetCDF-4 file a library could not read: its failed checksum where
    one failed (:func:`hdf5_checksum_failure`), else ``message``."""
    where = hdf5_checksum_failure(path)
    if where is not None:
        return checksum_error(path, where)
    return FileFormatError(message, path=path)


#: Largest magnitude taken as a physical value, in SI units (kg, kg m^2, N s/m, N/m, N ...).
#: A 1 km barge's added mass is about 1e9 kg and its roll inertia about 1e16 kg m^2, so 1e20
#: is far beyond any floating structure: larger values are damaged digits or an overflow.
PHYSICAL_BOUND = 1e20

_BOUNDED = ("added_mass", "radiation_damping", "added_mass_inf", "added_mass_zero",
            "excitation_force", "hydrostatic_stiffness", "inertia_matrix")


def refuse_unphysical(ds: Any, path: str | Path,
                      where: dict[str, str | Path] | None = None) -> Any:
    """Raise FileFormatError for a value beyond :data:`PHYSICAL_BOUND` in a read dataset.

    ``where`` maps a variable to the file that holds it when a case has several files
    (default: ``path``). Returns ``ds``.
    """
    for name in _BOUNDED:
        if name not in ds:
            continue
        v = ds[name].values
        bad = ~(np.abs(v) <= PHYSICAL_BOUND)
        if not bad.any():
            continue
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        var = ds[name]
        labels = ", ".join(
            f"{d} = {var[d].values[i]:.6g}" if var[d].values.dtype.kind == "f"
            else f"{d} = {var[d].values[i]}"
            for d, i in zip(var.dims, idx, strict=True) if d in var.coords
        )
        raise FileFormatError(
            f"{name} = {complex(v[idx]) if np.iscomplexobj(v) else float(v[idx]):g} "
            f"({labels}) in SI units, beyond the physical bound |x| <= {PHYSICAL_BOUND:g}; the "
            "value is damaged or overflowed: re-export the file",
            path=(where or {}).get(name, path),
        )
    return ds
