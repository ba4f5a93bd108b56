"""File helpers shared by the readers and writers: atomic output, input hashing, and the
translation of an unusable-data error into one that names the file."""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ..errors import FileFormatError, HydroDataError

__all__ = ["atomic_output", "file_sha256", "data_error_names_file"]

#: First 8 bytes of every HDF5 file (NetCDF-4 and BEMIO .h5 files included).
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


@contextlib.contextmanager
def atomic_output(path: str | Path, *, overwrite: bool = False, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it onto ``path`` only if the block succeeds.

    A failed write therefore leaves no partial file, and an existing file is kept unless
    ``overwrite`` is true.
    """
    target = Path(path)
    if target.exists() and not overwrite:
        raise FileExistsError(f"{target}: exists; pass overwrite=True (CLI: --force) to replace it")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise FileFormatError("the output folder does not exist; create it first", path=parent)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix or target.suffix, dir=parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp creates the file 0600; give it the permissions a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)
        os.replace(tmp_path, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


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
