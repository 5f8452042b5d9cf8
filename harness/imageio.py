"""Image I/O: linear EXR (through Mitsuba's Bitmap) and tone-mapped PNG previews, written atomically."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from scenes.errors import LrsmError

from .atomic import atomic_path
from .tonemap import tonemap, to_uint8

__all__ = ["write_exr", "read_exr", "write_png", "write_preview", "ImageReadError"]


class ImageReadError(LrsmError):
    """An image file is missing, truncated or not the expected format."""


def _mi():
    import mitsuba as mi

    if mi.variant() is None:
        mi.set_variant("scalar_rgb")
    return mi


def write_exr(path: Path, image: np.ndarray) -> None:
    """Write a float32 (H, W, 3) linear image as an EXR (atomic)."""
    # a real C-ordered copy: ascontiguousarray keeps a flipped 1-pixel-high view (negative stride, still
    # flagged contiguous), which mi.Bitmap rejects
    a = np.array(image, dtype=np.float32, order="C", copy=True)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"write_exr expects (H, W, 3), got {a.shape}")
    mi = _mi()
    with atomic_path(Path(path), ".exr") as tmp:
        mi.Bitmap(a, mi.Bitmap.PixelFormat.RGB).write(str(tmp))


def read_exr(path: Path) -> np.ndarray:
    """Read an RGB EXR as float32 (H, W, 3); raises :class:`ImageReadError` if unreadable."""
    p = Path(path)
    if not p.is_file():
        raise ImageReadError(f"{p}: image file not found")
    mi = _mi()
    try:
        bmp = mi.Bitmap(str(p))
        a = np.array(bmp, dtype=np.float32)
    except Exception as exc:  # Mitsuba raises RuntimeError for truncated files
        raise ImageReadError(f"{p}: cannot read EXR ({exc})") from exc
    if a.ndim == 2:
        a = a[..., None]
    if a.shape[2] == 4:
        a = a[..., :3]
    if a.shape[2] != 3:
        raise ImageReadError(f"{p}: expected 3 channels, got {a.shape[2]}")
    return a


def write_png(path: Path, ldr: np.ndarray) -> None:
    """Write a [0, 1] float or uint8 image (H, W[, 3]) as PNG (atomic)."""
    from PIL import Image

    a = ldr if np.asarray(ldr).dtype == np.uint8 else to_uint8(ldr)
    with atomic_path(Path(path), ".png") as tmp:
        Image.fromarray(np.asarray(a)).save(tmp, format="PNG")


def write_preview(path: Path, linear: np.ndarray, exposure: float = 1.0) -> None:
    """Tone-map a linear image with :func:`~harness.tonemap.tonemap` and write it as PNG."""
    write_png(path, tonemap(linear, exposure))
