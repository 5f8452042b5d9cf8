"""Colour-mapping of scalar maps (matplotlib colormaps, no pyplot) and the map result type."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["MapResult", "apply_colormap", "luminance", "LUMINANCE_WEIGHTS"]

#: Rec. ITU-R BT.709 luminance weights of linear sRGB primaries.
LUMINANCE_WEIGHTS = (0.2126, 0.7152, 0.0722)


@dataclass(frozen=True)
class MapResult:
    """One artifact map: the values, their colour picture, summary numbers, how to read it.

    Attributes
    ----------
    values : numpy.ndarray
        (H, W) float64 scalar map (units in ``legend['label']``).
    rgb : numpy.ndarray
        (H, W, 3) uint8 colour-mapped picture of ``values``, ready for PNG.
    summary : dict
        Summary numbers, str -> float.
    description : str
        One line saying how to read the picture.
    legend : dict
        ``cmap`` (matplotlib name), ``vmin``, ``vmax`` (values at the ends of
        the colour bar) and ``label`` (quantity and units).
    """

    values: np.ndarray
    rgb: np.ndarray
    summary: dict
    description: str
    legend: dict = field(default_factory=dict)


def luminance(rgb: np.ndarray) -> np.ndarray:
    """(H, W, 3) -> (H, W) Rec. 709 weighted sum (float64); (H, W) passes through."""
    a = np.asarray(rgb, dtype=np.float64)
    if a.ndim == 2:
        return a
    if a.ndim == 3 and a.shape[2] == 1:
        return a[..., 0]
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"luminance needs an (H, W, 3) image, got shape {a.shape}")
    return a @ np.asarray(LUMINANCE_WEIGHTS, dtype=np.float64)


def apply_colormap(values: np.ndarray, *, cmap: str, vmin: float, vmax: float) -> np.ndarray:
    """Map (H, W) scalars to uint8 RGB with a matplotlib colormap.

    Parameters
    ----------
    values : numpy.ndarray
        (H, W) scalars; NaN is drawn black.
    cmap : str
        Name in ``matplotlib.colormaps`` (e.g. ``"RdBu_r"``, ``"magma"``).
    vmin, vmax : float, keyword-only
        Values mapped to the two ends of the colormap; values beyond are clipped.

    Returns
    -------
    numpy.ndarray
        (H, W, 3) uint8.
    """
    import matplotlib

    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 2:
        raise ValueError(f"apply_colormap needs an (H, W) map, got shape {v.shape}")
    if not vmax > vmin:
        raise ValueError(f"vmax ({vmax}) must be greater than vmin ({vmin})")
    try:
        cm = matplotlib.colormaps[cmap]
    except KeyError:
        raise ValueError(f"unknown colormap {cmap!r} (fix: use a name from matplotlib.colormaps, "
                         f"e.g. 'RdBu_r', 'magma', 'viridis')") from None
    nan = ~np.isfinite(v)
    t = np.clip((np.where(nan, vmin, v) - vmin) / (vmax - vmin), 0.0, 1.0)
    rgb = cm(t)[..., :3]
    rgb[nan] = 0.0
    return np.clip(np.rint(rgb * 255.0), 0, 255).astype(np.uint8)
