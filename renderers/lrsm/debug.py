"""Debug views of one LRSM frame (the paper's figures 2 and 3), written as PNGs.

Files in ``debug_dir``:

``layer{k}.flux.png``      exitant radiance stored in layer k (level 0, seen from the light)
``layer{k}.normal.png``    area-weighted mean normal of layer k, ``0.5 n + 0.5``
``layer{k}.depth.png``     linear light depth of layer k, black = the split's first boundary, white = last;
                           empty texels are dark blue
``layers.camera.png``      which layer each camera pixel falls in (one colour per layer, background black)
``cone{c}.png``            indirect light gathered by diffuse cone c alone (weighted as in the sum)
``cone.glossy.png``        the glossy cone alone (only when the scene has a glossy material)
``indirect.png``           the whole indirect image
``layers.txt``             the layer boundaries

Radiance images share one exposure (the 99th percentile of ``indirect`` maps to 0.8) so cones compare.
Written atomically (temp file + rename), mode 0o666 less the umask.  Renderers stay below the harness
layer, so this module uses PIL and ``scenes.textures.linear_to_srgb`` (the sRGB curve of
``harness/tonemap.py``) directly.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from scenes.textures import linear_to_srgb

from .layers import layer_index

__all__ = ["write_debug_views", "LAYER_COLOURS", "DEBUG_PERCENTILE", "DEBUG_PERCENTILE_TARGET"]

#: Percentile of the indirect image that the debug exposure maps to DEBUG_PERCENTILE_TARGET.
DEBUG_PERCENTILE = 99.0
DEBUG_PERCENTILE_TARGET = 0.8
#: Layer colours of layers.camera.png (cycled beyond 8 layers).
LAYER_COLOURS = np.array([[0.90, 0.10, 0.10], [0.10, 0.70, 0.10], [0.15, 0.35, 0.95], [0.95, 0.80, 0.10],
                          [0.80, 0.20, 0.80], [0.10, 0.80, 0.80], [0.95, 0.55, 0.15], [0.60, 0.60, 0.60]],
                         dtype=np.float32)
_EMPTY = np.array([0.0, 0.0, 0.25], dtype=np.float32)
_UMASK = os.umask(0)
os.umask(_UMASK)
#: Mode of the debug files: the usual 0o666 less the umask, like harness.atomic (mkstemp alone gives 0600).
FILE_MODE = 0o666 & ~_UMASK


def _png(path: Path, rgb01: np.ndarray) -> None:
    from PIL import Image

    a = np.clip(np.rint(np.asarray(rgb01, dtype=np.float32) * 255.0), 0, 255).astype(np.uint8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        Image.fromarray(a).save(tmp, format="PNG")
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _exposure(img: np.ndarray) -> float:
    v = float(np.percentile(img, DEBUG_PERCENTILE)) if img.size else 0.0
    return DEBUG_PERCENTILE_TARGET / v if v > 0 else 1.0


def write_debug_views(debug_dir, renderer, inputs, rsm, settings, indirect: np.ndarray) -> list[Path]:
    """Write the debug views of the frame just rendered; returns the files written.

    Parameters
    ----------
    debug_dir : str or Path
    renderer : LRSMRenderer
        Its gather pass is re-run once per cone (``only_cone``).
    inputs : FrameInputs
    rsm : LayeredRSM
    settings : GatherSettings
    indirect : ndarray (H, W, 3)
        The frame's indirect image, row 0 = top.
    """
    from renderers.gl.passes.targets import read_rgb

    out = Path(debug_dir)
    files: list[Path] = []
    exposure = _exposure(indirect)
    b = rsm.split.boundaries
    for k in range(rsm.layers):
        d = rsm.read_layer(k)
        lit = d["flux"]
        files.append(out / f"layer{k}.flux.png")
        _png(files[-1], linear_to_srgb(lit * _exposure(lit[lit > 0]) if np.any(lit > 0) else lit))
        files.append(out / f"layer{k}.normal.png")
        n = d["normal"]
        nn = n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-20)
        _png(files[-1], np.where((d["coverage"] > 0)[..., None], 0.5 * nn + 0.5, _EMPTY))
        files.append(out / f"layer{k}.depth.png")
        t = (d["depth"] - b[0]) / max(b[-1] - b[0], 1e-20)
        _png(files[-1], np.where(np.isfinite(t)[..., None], np.clip(np.nan_to_num(t), 0, 1)[..., None].repeat(3, -1),
                                 _EMPTY))
    pos = inputs.gbuffer.read("position")
    pv = np.c_[pos[..., :3].reshape(-1, 3), np.ones(pos.shape[0] * pos.shape[1])] @ rsm.light.view.T
    z = (-pv[:, 2] - rsm.light.near) if rsm.light.ortho else -pv[:, 2]
    idx = layer_index(z, b).reshape(pos.shape[:2])
    cam = LAYER_COLOURS[idx % len(LAYER_COLOURS)]
    files.append(out / "layers.camera.png")
    _png(files[-1], np.where((pos[..., 3] > 0)[..., None], cam, 0.0))
    cam_pos = inputs.camera.position
    for c in range(settings.cones):
        tex = renderer.gather_pass.run(inputs.gbuffer, rsm, settings, light=inputs.scene.light,
                                       camera_position=cam_pos, only_cone=c)
        files.append(out / f"cone{c}.png")
        _png(files[-1], linear_to_srgb(read_rgb(tex) * exposure))
    if settings.glossy and any(m.is_glossy for m in inputs.scene.materials):
        tex = renderer.gather_pass.run(inputs.gbuffer, rsm, settings, light=inputs.scene.light, camera_position=cam_pos,
                                       only_cone=settings.cones)
        files.append(out / "cone.glossy.png")
        _png(files[-1], linear_to_srgb(read_rgb(tex) * exposure))
    files.append(out / "indirect.png")
    _png(files[-1], linear_to_srgb(indirect * exposure))
    txt = out / "layers.txt"
    fd, tmp = tempfile.mkstemp(prefix=".layers.txt.", dir=out)
    with os.fdopen(fd, "w") as fh:
        fh.write(f"split {rsm.split.mode}, {rsm.layers} layers, linear light depth (world units)\n")
        for k in range(rsm.layers):
            fh.write(f"layer {k}: [{b[k]:.6g}, {b[k + 1]:.6g})\n")
    os.chmod(tmp, FILE_MODE)
    os.replace(tmp, txt)
    files.append(txt)
    return files
