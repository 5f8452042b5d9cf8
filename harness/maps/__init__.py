"""Artifact maps: each returns a :class:`MapResult` (values, colour picture, summary, how to read it)."""
from .colormaps import LUMINANCE_WEIGHTS, MapResult, apply_colormap, luminance
from .leak import LEAK_DARK_RELATIVE, LEAK_LIT_RELATIVE, LEAK_REFERENCE_BLUR_PX, leak_map
from .region_leak import REGION_LEAK_DISPLAY_MAX, region_leak_map
from .metric_maps import DE2000_DISPLAY_MAX, DE2000_JND, SSIM_POOR, de2000_map, flip_map, ssim_map
from .signed_error import SIGNED_ERROR_CMAP, SIGNED_ERROR_DEADBAND, SIGNED_ERROR_PERCENTILE, signed_error_map
from .stripes import (
    STRIPE_FLANK_BINS,
    STRIPE_MAX_PERIOD_PX,
    STRIPE_MIN_PERIOD_PX,
    STRIPE_PEAK_FACTOR,
    stripe_map,
)

__all__ = [
    "MapResult",
    "apply_colormap",
    "luminance",
    "signed_error_map",
    "ssim_map",
    "flip_map",
    "de2000_map",
    "leak_map",
    "region_leak_map",
    "REGION_LEAK_DISPLAY_MAX",
    "stripe_map",
    "LUMINANCE_WEIGHTS",
    "SIGNED_ERROR_PERCENTILE",
    "SIGNED_ERROR_CMAP",
    "DE2000_DISPLAY_MAX",
    "DE2000_JND",
    "SSIM_POOR",
    "SIGNED_ERROR_DEADBAND",
    "LEAK_DARK_RELATIVE",
    "LEAK_LIT_RELATIVE",
    "LEAK_REFERENCE_BLUR_PX",
    "STRIPE_MIN_PERIOD_PX",
    "STRIPE_MAX_PERIOD_PX",
    "STRIPE_FLANK_BINS",
    "STRIPE_PEAK_FACTOR",
]
