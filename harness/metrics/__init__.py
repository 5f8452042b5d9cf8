"""Image metrics: one small pure function per module, on numpy arrays.

Every metric validates its inputs (:mod:`._validate`) before any library is
called and returns a :class:`MetricResult` (score, parameters used, per-pixel
map, extra statistics).  LDR metrics (PSNR, SSIM, FLIP, CIEDE2000) take
tone-mapped images (:func:`harness.tonemap.tonemap`); relMSE and MARE take
linear radiance.
"""
from ._validate import (
    LDR_TOLERANCE,
    NEGATIVE_ABS_TOLERANCE,
    NEGATIVE_REL_TOLERANCE,
    MetricResult,
    negative_tolerance,
    validate_pair,
)
from .blocked_fraction import blocked_fraction
from .ciede2000 import DE2000_PERCENTILE, ciede2000, srgb_to_lab
from .flip import FLIP_LIT_FRACTION, FLIP_TONEMAPPERS, flip, flip_exposure_range
from .interval import (BOOTSTRAP_LEVEL, BOOTSTRAP_SAMPLES, BOOTSTRAP_SEED, BOOTSTRAP_TILE_PX, REGION_TILE_PX,
                       RatioEstimate, tile_bootstrap)
from .leaked_light import leaked_light
from .mare import MARE_EPSILON, mare
from .noise_floor import noise_floor, noise_floor_pair, psnr_floor_hi, relmse_floor_hi, ssim_noise_floor
from .psnr import psnr
from .relmse import RELMSE_EPSILON, relmse
from .scale_fit import scale_fitted_relmse
from .ssim import SSIM_SIGMA, SSIM_UNIFORM_WIN_SIZE, SSIM_WIN_SIZE, SSIM_WINDOWS, ssim, ssim_window

__all__ = [
    "MetricResult",
    "validate_pair",
    "negative_tolerance",
    "psnr",
    "ssim",
    "relmse",
    "scale_fitted_relmse",
    "mare",
    "flip",
    "ciede2000",
    "srgb_to_lab",
    "noise_floor",
    "tile_bootstrap",
    "BOOTSTRAP_TILE_PX",
    "BOOTSTRAP_SAMPLES",
    "BOOTSTRAP_LEVEL",
    "BOOTSTRAP_SEED",
    "noise_floor_pair",
    "leaked_light",
    "blocked_fraction",
    "RatioEstimate",
    "REGION_TILE_PX",
    "ssim_noise_floor",
    "relmse_floor_hi",
    "psnr_floor_hi",
    "LDR_TOLERANCE",
    "NEGATIVE_ABS_TOLERANCE",
    "NEGATIVE_REL_TOLERANCE",
    "RELMSE_EPSILON",
    "MARE_EPSILON",
    "SSIM_WIN_SIZE",
    "SSIM_SIGMA",
    "SSIM_UNIFORM_WIN_SIZE",
    "SSIM_WINDOWS",
    "ssim_window",
    "DE2000_PERCENTILE",
    "FLIP_TONEMAPPERS",
    "FLIP_LIT_FRACTION",
    "flip_exposure_range",
]
