"""Asset lookup: scene folder, then ``$LRSM_ASSETS`` (os.pathsep list), then ``../shared/assets``."""
from __future__ import annotations

import os
from pathlib import Path

from .errors import AssetNotFoundError, SceneError

__all__ = ["ENV_VAR", "search_path", "resolve_asset", "check_asset_inside", "set_extra_asset_dirs",
           "extra_asset_dirs"]

ENV_VAR = "LRSM_ASSETS"
_PROJECT_ROOT = Path(__file__).resolve().parent.parent
_extra: list[Path] = []


def set_extra_asset_dirs(dirs) -> None:
    """Asset folders given on the command line (``--assets``); searched before the environment."""
    _extra[:] = [Path(d) for d in dirs]


def extra_asset_dirs() -> list[Path]:
    """The folders set by :func:`set_extra_asset_dirs` (to hand them to worker processes)."""
    return list(_extra)


def search_path(scene_file: Path | None = None) -> list[Path]:
    """Folders searched for assets, in order."""
    out: list[Path] = []
    if scene_file is not None:
        out.append(Path(scene_file).resolve().parent)
    out += _extra
    env = os.environ.get(ENV_VAR, "")
    out += [Path(p) for p in env.split(os.pathsep) if p]
    # the default: ../shared/assets next to the project checkout, and from the working directory
    out.append(_PROJECT_ROOT.parent / "shared" / "assets")
    out.append(Path.cwd().parent / "shared" / "assets")
    seen, uniq = set(), []
    for p in out:
        k = str(p.resolve()) if p.exists() else str(p)
        if k not in seen:
            seen.add(k)
            uniq.append(p)
    return uniq


def _inside(path: Path, folder: Path) -> bool:
    p, d = path.resolve(), folder.resolve()
    return p == d or d in p.parents


def check_asset_inside(path: Path, folders, *, file, key: str | None) -> Path:
    """Return ``path`` if, symlinks resolved, it lies inside one of ``folders``; else a SceneError naming
    ``file`` and ``key``.  For files that assets name in turn (an OBJ's MTL, an MTL's textures): pass the
    referring file's folder plus :func:`search_path`."""
    folders = [Path(f) for f in folders]
    if any(_inside(path, d) for d in folders):
        return Path(path)
    raise SceneError(file, key, f"'{path}' resolves to {Path(path).resolve()}, outside the allowed asset folders "
                     f"({', '.join(str(d) for d in folders)})",
                     "keep assets inside the scene's folder or an asset folder (LRSM_ASSETS / --assets); "
                     "no '..' or symbolic links leaving them")


def resolve_asset(rel: str, *, scene_file: Path | None, key: str) -> Path:
    """Return the first existing ``dir / rel`` along :func:`search_path`, or raise naming every place.

    Assets are read only from the scene's folder and the asset folders: the file, with every
    symlink resolved, must lie inside the folder it was found in (an absolute path: inside one of
    them), else :class:`~scenes.errors.SceneError` names the file, the key and the escape.
    """
    p = Path(rel)
    folders = search_path(scene_file)
    if p.is_absolute():
        if p.is_file():
            if any(_inside(p, d) for d in folders):
                return p
            raise SceneError(scene_file, key, f"asset '{rel}' (resolves to {p.resolve()}) is outside the scene's "
                             "folder and the asset folders", "copy it next to the scene or into an asset folder "
                             "(LRSM_ASSETS / --assets) and give its relative path")
        raise AssetNotFoundError(scene_file, key, rel, [p])
    tried = []
    for d in folders:
        cand = d / p
        tried.append(cand)
        if cand.is_file():
            if not _inside(cand, d):
                raise SceneError(scene_file, key, f"asset '{rel}' resolves to {cand.resolve()}, outside the folder "
                                 f"{d} it was found in ('..' or a symbolic link leaving it)",
                                 "give a path inside the scene's folder or an asset folder (LRSM_ASSETS / --assets)")
            return cand
    raise AssetNotFoundError(scene_file, key, rel, tried)
