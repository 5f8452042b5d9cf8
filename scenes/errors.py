"""Exception types shared by every layer.

Library code never prints or exits: it raises one of these and the CLI
formats it.  Every message names *where* (file and key), *what* was expected
and *how to fix it*.
"""
from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = [
    "LrsmError",
    "SceneError",
    "AssetNotFoundError",
    "ConfigError",
    "DiskError",
    "SceneWarning",
    "suggest",
]


class LrsmError(Exception):
    """Base class of every error the ``lrsm`` tool reports to its user."""

    #: Exit status the CLI uses for this error (2: usage or environment).
    exit_code = 2


class SceneError(LrsmError, ValueError):
    """A scene file is malformed: names the file, the key and the fix."""

    def __init__(self, file, key: str | None, message: str, fix: str | None = None):
        self.file = str(file) if file is not None else "<scene>"
        self.key = key
        self.fix = fix
        where = f"{self.file}" + (f": key '{key}'" if key else "")
        text = f"{where}: {message}"
        if fix:
            text += f" (fix: {fix})"
        super().__init__(text)


class AssetNotFoundError(SceneError, FileNotFoundError):
    """An asset referenced by a scene was not found in any search location."""

    def __init__(self, file, key: str | None, asset: str, searched: Iterable[str], fix: str | None = None):
        self.asset = asset
        self.searched = [str(s) for s in searched]
        places = "\n  ".join(self.searched)
        super().__init__(
            file,
            key,
            f"asset '{asset}' not found; looked in:\n  {places}\n",
            fix or "put the asset in one of these places or set LRSM_ASSETS=/path/to/assets "
            "(or pass --assets DIR)",
        )


class SceneWarning(UserWarning):
    """Something in a scene or asset file is not rendered, or approximated; names the file and the keys.

    Loaders emit at most one per file (``warnings.warn``); ``lrsm inspect`` lists them all.
    """


class ConfigError(LrsmError, ValueError):
    """A renderer or run configuration is invalid (unknown knob, bad range...)."""

    def __init__(self, source: str, key: str | None, message: str, fix: str | None = None):
        self.source = source
        self.key = key
        self.message = message
        self.fix = fix
        where = source + (f": key '{key}'" if key else "")
        text = f"{where}: {message}"
        if fix:
            text += f" (fix: {fix})"
        super().__init__(text)


class DiskError(LrsmError, OSError):
    """Writing failed because of the file system: full (ENOSPC, EDQUOT), read-only (EROFS) or not
    permitted (EACCES, EPERM).  Names the path and the fix; the CLI exits with status 3."""

    #: Exit status of a full, read-only or forbidden output location.
    exit_code = 3

    def __init__(self, path, reason: str, fix: str):
        self.path = str(path)
        self.reason = reason
        self.fix = fix
        super().__init__(f"{self.path}: {reason} (fix: {fix})")

    def __str__(self) -> str:  # OSError's own __str__ would print the args tuple
        return f"{self.path}: {self.reason} (fix: {self.fix})"

    def __reduce__(self):  # picklable across pool / Dask workers
        return (type(self), (self.path, self.reason, self.fix))


def suggest(name: str, choices: Iterable[str]) -> str:
    """Return ``" did you mean 'x'?"`` for the closest of *choices*, or ``""``."""
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""
