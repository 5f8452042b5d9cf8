"""Colour pictures of per-pixel metric maps (SSIM, FLIP, CIEDE2000)."""
from __future__ import annotations

import numpy as np

from .colormaps import MapResult, apply_colormap

__all__ = ["ssim_map", "flip_map", "de2000_map", "DE2000_DISPLAY_MAX", "DE2000_JND", "SSIM_POOR"]

#: ΔE00 drawn at the top of the colour bar: 1 is about one just noticeable
#: difference, 10 a large, obvious one (Sharma et al. 2005); higher is clipped.
DE2000_DISPLAY_MAX = 10.0

#: ΔE00 of about one just noticeable difference (Sharma et al. 2005): the
#: ``frac_above_jnd`` summary counts pixels above it.
DE2000_JND = 1.0

#: SSIM below which a pixel's structure is counted as poorly reproduced
#: (``frac_below_0.5`` summary): midway between unrelated (0) and equal (1).
SSIM_POOR = 0.5


def ssim_map(values: np.ndarray, *, crop: int = 0, window: str = "11x11 Gaussian (sigma 1.5)") -> MapResult:
    """Per-pixel SSIM (H, W), drawn with ``viridis`` on [0, 1] (negative SSIM clipped to 0).

    Parameters
    ----------
    values : numpy.ndarray
        The SSIM map (H, W).
    crop : int, keyword-only
        Border (pixels) left out of the summary numbers, the ``crop`` of
        :func:`harness.metrics.ssim`, so that ``summary['mean']`` equals the SSIM score.
    window : str, keyword-only
        Words naming the window, for the description.
    """
    v = np.asarray(values, dtype=np.float64)
    c = int(crop)
    inner = v[c:v.shape[0] - c, c:v.shape[1] - c] if c > 0 else v
    return MapResult(
        values=v,
        rgb=apply_colormap(v, cmap="viridis", vmin=0.0, vmax=1.0),
        summary={"mean": float(inner.mean()), "p05": float(np.percentile(inner, 5.0)),
                 f"frac_below_{SSIM_POOR:g}": float((inner < SSIM_POOR).mean())},
        description="yellow: structure matches the reference (SSIM 1); dark blue/purple: structure "
                    f"lost or invented (SSIM <= 0); {window} window on the tone-mapped image; "
                    f"summary numbers leave out a {c}-pixel border, as the score does",
        legend={"cmap": "viridis", "vmin": 0.0, "vmax": 1.0, "label": "SSIM"},
    )


def flip_map(values: np.ndarray) -> MapResult:
    """Per-pixel FLIP error (H, W) in [0, 1], drawn with ``magma`` as FLIP itself does."""
    v = np.asarray(values, dtype=np.float64)
    return MapResult(
        values=v,
        rgb=apply_colormap(v, cmap="magma", vmin=0.0, vmax=1.0),
        summary={"mean": float(v.mean()), "p95": float(np.percentile(v, 95.0)),
                 "max": float(v.max())},
        description="black: no visible difference when flipping between the images; bright "
                    "yellow/white: obvious difference (FLIP error 1); 67 pixels per degree",
        legend={"cmap": "magma", "vmin": 0.0, "vmax": 1.0, "label": "FLIP error"},
    )


def de2000_map(values: np.ndarray, *, vmax: float = DE2000_DISPLAY_MAX) -> MapResult:
    """Per-pixel ΔE00 (H, W), drawn with ``inferno`` on [0, ``vmax``]."""
    v = np.asarray(values, dtype=np.float64)
    return MapResult(
        values=v,
        rgb=apply_colormap(v, cmap="inferno", vmin=0.0, vmax=float(vmax)),
        summary={"mean": float(v.mean()), "p95": float(np.percentile(v, 95.0)),
                 "frac_above_jnd": float((v > DE2000_JND).mean())},
        description=f"black: same colour (ΔE00 0); bright: colour differs, yellow = ΔE00 >= "
                    f"{vmax:g} (1 is about one just noticeable difference)",
        legend={"cmap": "inferno", "vmin": 0.0, "vmax": float(vmax), "label": "CIEDE2000 ΔE00"},
    )
