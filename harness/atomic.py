"""Atomic file writes: temp file in the same folder, fsync, rename.

Temp files are named ``.<name>.<pid>.<random>.tmp<suffix>`` (the suffix keeps the
extension, which some writers use to pick the format), so a writer can tell its
own temp files, and those of a dead process, from another live writer's:
:func:`remove_stale_temps` deletes only those.

A write that fails because the file system is full, read-only or forbids it
raises :class:`~scenes.errors.DiskError` naming the destination and the fix
(the CLI exits with status 3); the temp file is removed and the destination is
unchanged.  A folder that cannot be created for another reason (a file in the way, a
pseudo file system such as ``/proc``) raises :class:`~scenes.errors.ConfigError` (exit status 2).

Files and folders this module creates get the usual permissions, ``0o666`` / ``0o777`` less the
process umask (``tempfile`` alone would leave them ``0600`` / ``0700``).  The fix of a message names
the command-line option that chose the folder: ``--out`` unless :func:`output_option` says otherwise.
"""
from __future__ import annotations

import contextlib
import contextvars
import errno
import json
import os
import re
import tempfile
from pathlib import Path

from scenes.errors import ConfigError, DiskError

__all__ = ["atomic_path", "write_bytes", "write_text", "write_json", "remove_stale_temps", "disk_error", "disk_errors",
           "DISK_ERRNOS", "is_temp_name", "pid_alive", "make_dir", "make_temp_dir", "folder_error", "output_option",
           "FILE_MODE", "DIR_MODE", "nearest_existing", "file_in_the_way"]

_UMASK = os.umask(0)
os.umask(_UMASK)
#: Mode of the files and folders written here: the usual 0o666 / 0o777 less the umask.
FILE_MODE = 0o666 & ~_UMASK
DIR_MODE = 0o777 & ~_UMASK
#: The command-line option that names the output folder, for the fix of a message (see output_option).
_OPTION: contextvars.ContextVar[str] = contextvars.ContextVar("lrsm_output_option", default="--out")

#: errno values that mean "the file system refuses the write" (full, quota, read-only, permission).
DISK_ERRNOS = {errno.ENOSPC: "no space left on the device",
               errno.EDQUOT: "disk quota exceeded",
               errno.EROFS: "the file system is read-only",
               errno.EACCES: "permission denied",
               errno.EPERM: "operation not permitted"}
_FIX = {errno.ENOSPC: "free space there, or pass another output folder with {option}",
        errno.EDQUOT: "free space there, or pass another output folder with {option}",
        errno.EROFS: "pass an output folder on a writable file system with {option}",
        errno.EACCES: "make the folder writable for this user, or pass another output folder with {option}",
        errno.EPERM: "make the folder writable for this user, or pass another output folder with {option}"}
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
    folder = nearest_existing(folder)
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


@contextlib.contextmanager
def output_option(option: str):
    """Within the block, the fix of a :class:`DiskError` or folder error names ``option`` (e.g. ``--maps``)
    as the option that chooses the output folder, instead of ``--out``."""
    token = _OPTION.set(option)
    try:
        yield
    finally:
        _OPTION.reset(token)


def disk_error(exc: BaseException, path: Path | str, *, option: str | None = None) -> DiskError | None:
    """A :class:`DiskError` for ``path`` if ``exc`` is (or, for a non-OSError, the folder shows) a full,
    read-only or forbidden file system; else None.  The fix names ``option`` (default: the one of
    :func:`output_option`, ``--out``)."""
    if isinstance(exc, DiskError):
        return exc
    code = exc.errno if isinstance(exc, OSError) else None
    if code not in DISK_ERRNOS and isinstance(exc, RuntimeError):  # e.g. Mitsuba's Bitmap.write
        code = _probe(Path(path).parent)
    if code not in DISK_ERRNOS:
        return None
    return DiskError(path, DISK_ERRNOS[code], _FIX[code].format(option=option or _OPTION.get()))


def nearest_existing(path: Path | str) -> Path:
    """The first of ``path`` and its parents that exists (a dangling link counts: it is in the way)."""
    p = Path(path)
    return next((q for q in [p, *p.parents] if q.exists() or q.is_symlink()), p.parents[-1] if p.parents else p)


def file_in_the_way(path: Path | str) -> Path | None:
    """The nearest existing one of ``path`` and its parents when it is not a folder (so ``path`` cannot be a
    folder), else None."""
    q = nearest_existing(path)
    return None if q.is_dir() or not (q.exists() or q.is_symlink()) else q


def folder_error(exc: OSError, path: Path | str, *, option: str | None = None) -> ConfigError | DiskError | None:
    """The error to report when creating folder ``path`` failed with ``exc``: a :class:`DiskError` (exit 3)
    for a full, read-only or forbidden file system, a :class:`ConfigError` (exit 2) naming ``option``
    when a file is in the way or the file system takes no folders there (e.g. ``/proc``); None when
    ``exc`` is not an OSError."""
    if not isinstance(exc, OSError):
        return None
    option = option or _OPTION.get()
    err = disk_error(exc, path, option=option)
    if err is not None:
        return err
    p = Path(path)
    blocker = file_in_the_way(p)
    if blocker is not None:
        return ConfigError(option, None, f"{p} is not a folder ({blocker} is a file)",
                           f"pass a folder with {option}; it is created if missing")
    parent = next((q for q in p.parents if q.is_dir()), None)
    where = f"{parent} takes no new folders" if parent is not None else "no folder of the path exists"
    reason = exc.strerror or type(exc).__name__
    return ConfigError(option, None, f"cannot create the folder {p}: {reason} ({where})",
                       f"pass a folder on a writable disk with {option}, e.g. under your home folder or /tmp")


def make_dir(path: Path | str, *, option: str | None = None) -> Path:
    """Create folder ``path`` and its parents (mode :data:`DIR_MODE`) if missing; return it.

    Raises
    ------
    DiskError
        The file system is full, read-only or not writable (exit status 3).
    ConfigError
        A file is in the way, or the file system takes no folders there; names the path and ``option``.
    """
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        err = folder_error(exc, path, option=option)
        raise err from exc
    return path


def make_temp_dir(parent: Path | str, prefix: str) -> Path:
    """A new uniquely named folder inside ``parent`` (``tempfile.mkdtemp``) with the usual mode
    :data:`DIR_MODE` instead of mkdtemp's 0700, so that it can be renamed into place as a result."""
    tmp = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
    os.chmod(tmp, DIR_MODE)
    return tmp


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
    make_dir(path.parent)
    with disk_errors(path):
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp" + (suffix or path.suffix),
                                   dir=path.parent)
        os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, FILE_MODE)  # mkstemp creates 0600; give the file normal permissions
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
