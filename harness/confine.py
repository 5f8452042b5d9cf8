"""Where ``lrsm`` may write: every path that a config, scene, knob or option names for writing
resolves inside the output folder of the command.

The rule (see docs/ARCHITECTURE.md):

* a *write path* given by a run config, a ``--set`` knob or an option is a **relative** path,
  taken relative to the output folder it belongs to (``lrsm run``: the job's folder,
  ``jobs/<id>/``; ``lrsm render``: ``--out``);
* after resolving symlinks it must lie inside that folder: absolute paths elsewhere and ``..``
  escapes are rejected with a :class:`~scenes.errors.ConfigError` naming the file, the key and the fix;
* the only absolute write paths are the output folder itself (``--out``) and the reference cache
  (``--cache-dir``, ``$LRSM_CACHE``, ``reference.cache_dir``), which the user names explicitly.

Knobs that name folders to write (:data:`WRITE_PATH_KNOBS`) are checked when a run config is
validated, and resolved into the job's folder by the worker.
"""
from __future__ import annotations

from pathlib import Path, PurePath

from scenes.errors import ConfigError

__all__ = ["WRITE_PATH_KNOBS", "check_relative", "confine", "is_inside", "check_output_root", "check_cache_dir"]

#: Renderer knobs whose value is a folder the renderer writes to.
WRITE_PATH_KNOBS = ("debug_dir",)


def is_inside(path: Path | str, base: Path | str) -> bool:
    """True when ``path`` (symlinks resolved) is ``base`` or lies under it."""
    p, b = Path(path).resolve(), Path(base).resolve()
    return p == b or b in p.parents


def check_relative(value: str, *, source: str, key: str, base_label: str) -> str:
    """Reject an absolute or ``..``-escaping write path before anything runs; return ``value``.

    Parameters
    ----------
    value : str
        The path as written in the config or on the command line.
    source, key : str
        The file (or option) and key, for the message.
    base_label : str
        What the path is relative to, for the message (e.g. "the job's folder").
    """
    if not value:
        return value
    p = PurePath(value)
    if p.is_absolute() or p.anchor:
        raise ConfigError(source, key, f"write path {value!r} is absolute; writes stay inside the output folder",
                          f"give a path relative to {base_label}, e.g. '{p.name or 'debug'}'")
    if ".." in p.parts:
        raise ConfigError(source, key, f"write path {value!r} leaves the output folder ('..')",
                          f"give a path inside {base_label} without '..', e.g. 'debug'")
    return value


def confine(value: str | Path, base: Path | str, *, source: str, key: str, base_label: str | None = None) -> Path:
    """Resolve the write path ``value`` inside ``base``; :class:`ConfigError` if it ends up outside.

    A relative ``value`` is taken relative to ``base``; an absolute one is accepted only when it
    already lies inside ``base``.  Symlinks are resolved before the check, so a link inside
    ``base`` that points elsewhere is rejected too.
    """
    base = Path(base).resolve()
    p = Path(value).expanduser()
    cand = (p if p.is_absolute() else base / p).resolve()
    if not is_inside(cand, base):
        label = base_label or f"the output folder {base}"
        raise ConfigError(source, key, f"write path {str(value)!r} resolves to {cand}, outside {label}",
                          f"give a path inside {label} (relative to it, without '..' or links that leave it)")
    return cand


def check_output_root(out_dir: Path, *, option: str = "--out") -> None:
    """The output folder ``out_dir`` (given with ``option``) must be a folder, or a folder that can be
    created there; checked before any work, and nothing is left behind.

    Raises
    ------
    ConfigError
        ``out_dir`` or a parent is a file, or the file system takes no new folders there (e.g. ``/proc``);
        names the path and ``option`` (exit status 2).
    DiskError
        The nearest existing folder is read-only, full or not writable (exit status 3).
    """
    import shutil
    import tempfile

    from harness.atomic import file_in_the_way, folder_error, nearest_existing

    p = Path(out_dir)
    blocker = file_in_the_way(p)
    if blocker is not None:
        raise ConfigError(option, None, f"{p} is not a folder ({blocker} is a file)",
                          f"pass a folder with {option}; it is created if missing")
    q = nearest_existing(p)
    if q != p and q.is_dir():  # to be created: try a folder there now rather than fail after the work
        try:
            probe = tempfile.mkdtemp(prefix=".lrsm-probe.", dir=q)
        except OSError as exc:
            err = folder_error(exc, p, option=option)
            if err is not None:
                raise err from exc
            raise
        shutil.rmtree(probe, ignore_errors=True)


def check_cache_dir(path: Path, *, source: str = "reference cache") -> Path:
    """Fail before any rendering when the reference cache ``path`` (or a parent) is a file, not a folder."""
    import os

    from harness.references import CACHE_ENV

    from harness.atomic import file_in_the_way

    p = Path(path).expanduser()
    q = file_in_the_way(p)
    if q is not None:
        via = f" (${CACHE_ENV}={os.environ[CACHE_ENV]})" if os.environ.get(CACHE_ENV) else ""
        raise ConfigError(source, None, f"the reference cache folder {p}{via} cannot be created: {q} is a file",
                          f"point {CACHE_ENV} / --cache-dir / reference.cache_dir at a folder")
    return p
