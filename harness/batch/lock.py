"""The run-folder lock: one writer per run folder.

``<run folder>/run.lock`` holds the writer's PID, host and start time, and the
writer holds an exclusive ``flock`` on it for as long as it runs.  The kernel
drops the ``flock`` when the process dies (``kill -9`` included), so a lock
file left by a killed run is *stale*: the next writer gets the ``flock``, sees
the dead PID in the file, reports that it took the lock over, and rewrites it.
A second writer while the first is alive either fails at once with
:class:`RunLockedError` naming the holder's PID, or (``wait=True``) blocks
until the holder finishes.

A ``flock`` is per open file: it works between processes on one machine and
on most network file systems that support it; workers of a pool or Dask
cluster write only inside their own job folders and never take the lock.
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import json
import os
import socket
from collections.abc import Callable
from pathlib import Path

from harness.atomic import disk_errors, make_dir, pid_alive
from scenes.errors import LrsmError

__all__ = ["LOCK_FILE", "RunLockedError", "run_lock", "read_lock"]

#: The lock file in the run folder.
LOCK_FILE = "run.lock"


class RunLockedError(LrsmError):
    """Another live process writes the run folder."""


def read_lock(root: Path) -> dict:
    """The holder recorded in ``root/run.lock`` (``{}`` when absent or unreadable)."""
    try:
        info = json.loads((Path(root) / LOCK_FILE).read_text(encoding="utf-8"))
        return info if isinstance(info, dict) else {}
    except (OSError, ValueError):
        return {}


@contextlib.contextmanager
def run_lock(root: Path | str, *, wait: bool = False, note: Callable[[str], None] | None = None,
             what: str = "lrsm run"):
    """Hold the lock of run folder ``root`` (created if missing) for the ``with`` block.

    Parameters
    ----------
    root : Path
        The run folder.
    wait : bool, keyword-only
        Block until the holder finishes instead of failing.
    note : callable, keyword-only, optional
        Called with a message when a stale lock of a dead process is taken over, or when waiting.
    what : str, keyword-only
        The command recorded in the lock file.

    Raises
    ------
    RunLockedError
        ``wait`` is false and a live process holds the lock (names its PID).
    DiskError
        The folder cannot be created or written (read-only, full, not permitted).
    ConfigError
        The folder cannot be created: a file is in the way, or the file system takes no folders there.
    """
    root = Path(root)
    path = root / LOCK_FILE
    make_dir(root)  # a file in the way or /proc: ConfigError; read-only or full: DiskError
    with disk_errors(path):
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = read_lock(root)
            who = f"PID {holder.get('pid', '?')} on {holder.get('host', '?')} ({holder.get('command', '?')}, " \
                  f"since {holder.get('started', '?')})"
            if not wait:
                raise RunLockedError(f"{root}: the run folder is in use by {who} (fix: wait for it to finish, "
                                     "pass --wait to wait for it, or give another --name/--out)") from None
            if note is not None:
                note(f"waiting for {who} to release {path}")
            fcntl.flock(fd, fcntl.LOCK_EX)
        old = read_lock(root)
        if old.get("pid") and old.get("pid") != os.getpid() and note is not None:
            same_host = old.get("host") == socket.gethostname()
            dead = same_host and not pid_alive(int(old["pid"]))
            note(f"took over the stale lock of {'dead ' if dead else ''}PID {old['pid']} ({path})")
        info = {"pid": os.getpid(), "host": socket.gethostname(), "command": what,
                "started": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
        data = (json.dumps(info) + "\n").encode("utf-8")
        with disk_errors(path):
            os.ftruncate(fd, 0)
            os.pwrite(fd, data, 0)
        try:
            yield info
        finally:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, 0)  # released cleanly: an empty lock file is not stale
    finally:
        os.close(fd)  # drops the flock
