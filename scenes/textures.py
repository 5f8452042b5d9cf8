"""Texture decoding: 8-bit sRGB files to linear float32, once per file."""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from .errors import SceneError

__all__ = ["srgb_to_linear", "linear_to_srgb", "load_rgba", "load_mask", "decode_rgba_bytes"]


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """The exact sRGB EOTF (IEC 61966-2-1), as Mitsuba's ``bitmap`` applies it to 8-bit sRGB data."""
    c = np.asarray(c, dtype=np.float32)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    """Inverse of :func:`srgb_to_linear` (input clipped to [0, 1])."""
    c = np.clip(np.asarray(c, dtype=np.float32), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(c, 1.0 / 2.4) - 0.055).astype(np.float32)


_SRGB_LUT = srgb_to_linear(np.arange(256, dtype=np.float32) / 255.0)


@lru_cache(maxsize=64)
def _decode(path: str, mtime_ns: int) -> tuple[np.ndarray, np.ndarray | None]:
    import warnings

    from PIL import Image

    try:
        with warnings.catch_warnings():
            # PIL warns above MAX_IMAGE_PIXELS and raises above twice that: both are refused here
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(path) as im:
                has_alpha = im.mode in ("RGBA", "LA") or "transparency" in im.info
                rgba = np.asarray(im.convert("RGBA"), dtype=np.uint8)
    except (Image.DecompressionBombError, Image.DecompressionBombWarning) as exc:
        raise SceneError(path, None, f"texture is too large to decode safely (a decompression bomb?): {exc}",
                         f"use a texture of at most {Image.MAX_IMAGE_PIXELS} pixels") from exc
    except (OSError, ValueError, SyntaxError) as exc:  # PIL raises SyntaxError for some malformed headers
        raise SceneError(path, None, f"cannot decode texture: {exc}", "re-export it as PNG or JPEG") from exc
    rgb = _SRGB_LUT[rgba[..., :3]]  # exact EOTF of each of the 256 codes
    alpha = rgba[..., 3].astype(np.float32) / 255.0 if has_alpha else None
    rgb.setflags(write=False)
    if alpha is not None:
        alpha.setflags(write=False)
    return rgb, alpha


def load_rgba(path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """Decode an image file: linear RGB float32 (H, W, 3) and alpha (H, W) or None.

    Row 0 is the top of the image.  Decoded arrays are cached per (path, mtime).
    """
    p = Path(path)
    return _decode(str(p.resolve()), p.stat().st_mtime_ns)


def decode_rgba_bytes(data: bytes) -> tuple[np.ndarray, np.ndarray | None]:
    """Like :func:`load_rgba` for an encoded image held in memory (e.g. inside a ``.glb``).

    Raises ``ValueError`` when the bytes are no image Pillow can decode.
    """
    import io

    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(io.BytesIO(data)) as im:
            has_alpha = im.mode in ("RGBA", "LA") or "transparency" in im.info
            rgba = np.asarray(im.convert("RGBA"), dtype=np.uint8)
    except (OSError, UnidentifiedImageError) as exc:
        raise ValueError(str(exc)) from exc
    rgb = _SRGB_LUT[rgba[..., :3]]
    alpha = rgba[..., 3].astype(np.float32) / 255.0 if has_alpha else None
    return rgb, alpha


@lru_cache(maxsize=64)
def _decode_mask(path: str, mtime_ns: int) -> tuple[np.ndarray, str]:
    from PIL import Image

    try:
        with Image.open(path) as im:
            if im.mode in ("RGBA", "LA", "PA") or "transparency" in im.info:
                a, how = np.asarray(im.convert("RGBA"), dtype=np.uint8)[..., 3], "alpha"
            else:
                a, how = np.asarray(im.convert("L"), dtype=np.uint8), "grey"
    except OSError as exc:
        raise SceneError(path, None, f"cannot decode texture: {exc}", "re-export it as PNG or JPEG") from exc
    out = a.astype(np.float32) / 255.0
    out.setflags(write=False)
    return out, how


def load_mask(path: Path) -> tuple[np.ndarray, str]:
    """An opacity mask (H, W) in [0, 1] from an image file, and which channel gave it.

    The alpha channel when the image has one (``"alpha"``), else its grey value
    (``"grey"``: luma of an RGB image, the value of a greyscale one), as MTL
    ``map_d`` files are commonly written.  Values are used as stored (no sRGB
    decoding: an opacity is not a colour).
    """
    p = Path(path)
    return _decode_mask(str(p.resolve()), p.stat().st_mtime_ns)
