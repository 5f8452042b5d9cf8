"""Atomic file writes: temp file in the same folder, fsync, rename.

Temp files are named ``.<name>.<pid>.<random>.tmp<suffix>`` (the suffix keeps the
extension, which some writers use to pick the format), so a writer can tell its
own temp files, and those of a dead process, from another live writer's:
:func:`remove_stale_temps` deletes only those.

A write that fails because the file system is full, read-only or forbids it
raises :class:`~scenes.errors.DiskError` naming the destination and the fix
(the CLI exits with status 3); the temp file is removed and the destination is
unchanged.
"""
from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import tempfile
from pathlib import Path

from scenes.errors import DiskError

__all__ = ["atomic_path", "write_bytes", "write_text", "write_json", "remove_stale_temps", "disk_error", "disk_errors",
           "DISK_ERRNOS", "is_temp_name", "pid_alive"]

_UMASK = os.umask(0)
os.umask(_UMASK)

#: errno values that mean "the file system refuses the write" (full, quota, read-only, permission).
DISK_ERRNOS = {errno.ENOSPC: "no space left on the device",
               errno.EDQUOT: "disk quota exceeded",
               errno.EROFS: "the file system is read-only",
               errno.EACCES: "permission denied",
               errno.EPERM: "operation not permitted"}
_FIX = {errno.ENOSPC: "free space there, or pass another output folder with --out",
        errno.EDQUOT: "free space there, or pass another output folder with --out",
        errno.EROFS: "pass an output folder on a writable file system with --out",
        errno.EACCES: "make the folder writable for this user, or pass another output folder with --out",
        errno.EPERM: "make the folder writable for this user, or pass another output folder with --out"}
_TEMP = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.[A-Za-z0-9_]+\.tmp(\.[A-Za-z0-9]+)?$")


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this machine (a zombie counts as alive)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def is_temp_name(name: str) -> bool:
    """True for a name :func:`atomic_path` gives its temp files."""
    return _TEMP.match(name) is not None


def _probe(folder: Path) -> int | None:
    """errno of a full / read-only / unwritable ``folder`` (for writers that raise non-OSError), else None."""
    folder = Path(folder)
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        st = os.statvfs(folder)
    except OSError:
        return None
    if st.f_flag & os.ST_RDONLY:
        return errno.EROFS
    if not os.access(folder, os.W_OK):
        return errno.EACCES
    if st.f_bavail * st.f_frsize < 64 * 1024:
        return errno.ENOSPC
    return None


def disk_error(exc: BaseException, path: Path | str) -> DiskError | None:
    """A :class:`DiskError` for ``path`` if ``exc`` is (or, for a non-OSError, the folder shows) a full,
    read-only or forbidden file system; else None."""
    if isinstance(exc, DiskError):
        return exc
    code = exc.errno if isinstance(exc, OSError) else None
    if code not in DISK_ERRNOS and isinstance(exc, RuntimeError):  # e.g. Mitsuba's Bitmap.write
        code = _probe(Path(path).parent)
    if code not in DISK_ERRNOS:
        return None
    return DiskError(path, DISK_ERRNOS[code], _FIX[code])


@contextlib.contextmanager
def disk_errors(path: Path | str):
    """Re-raise an OSError of the block as :func:`disk_error`'s :class:`DiskError` for ``path`` when the
    file system refused the write (full, read-only, forbidden); any other OSError passes unchanged."""
    try:
        yield
    except OSError as exc:
        err = disk_error(exc, path)
        if err is not None and err is not exc:
            raise err from exc
        raise


@contextlib.contextmanager
def atomic_path(path: Path, suffix: str | None = None):
    """Yield a temporary path beside ``path``; on success it is renamed over ``path``.

    Raises
    ------
    DiskError
        The folder is full, read-only or not writable (``path`` is left as it was).
    """
    path = Path(path)
    with disk_errors(path):
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp" + (suffix or path.suffix),
                                   dir=path.parent)
        os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp creates 0600; give the file normal permissions
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        err = disk_error(exc, path) if isinstance(exc, Exception) else None
        if err is not None and err is not exc:
            raise err from exc
        raise


def remove_stale_temps(folder: Path | str) -> list[Path]:
    """Delete temp files of :func:`atomic_path` under ``folder`` left by dead processes; return them.

    Files of live processes (another writer, or this one) are never touched, nor is any file whose
    name is not a temp name.
    """
    out = []
    folder = Path(folder)
    if not folder.is_dir():
        return out
    for dirpath, _dirs, files in os.walk(folder):
        for f in files:
            m = _TEMP.match(f)
            if m and not pid_alive(int(m.group("pid"))):
                p = Path(dirpath) / f
                with contextlib.suppress(FileNotFoundError):
                    p.unlink()
                    out.append(p)
    return out


def write_bytes(path: Path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)


def write_text(path: Path, text: str) -> None:
    write_bytes(path, text.encode("utf-8"))


def write_json(path: Path, obj) -> None:
    write_text(path, json.dumps(obj, indent=2, sort_keys=True, default=_default) + "\n")


def _default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
