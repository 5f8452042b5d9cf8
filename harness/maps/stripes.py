"""Stripe/banding detector: periodic structure in the error image.

The LRSM paper reports "striped artifacts".  Stripes are a periodic error: in
the power spectrum of the error along image rows or columns they appear as
narrow peaks above the smooth spectrum that noise, bias gradients and edges
produce.  The score is the fraction of the (high-passed) error energy that
sits in such peaks.

Method
------
1. ``e = Y'(test) - Y'(reference)``: Rec. 709 weighted sum of the tone-mapped
   (sRGB-encoded) channels, so errors count as they are seen.
2. For each axis, every line (column for axis 0, row for axis 1) has its mean
   removed, is multiplied by a Hann window (no leakage from the image border)
   and Fourier transformed; the power spectra of all lines are averaged.
   Averaging L lines shrinks the relative scatter of white-noise bins to
   ``1/sqrt(L)``, so noise does not form peaks.
3. The *band* is the bins whose period lies in
   [``STRIPE_MIN_PERIOD_PX``, ``STRIPE_MAX_PERIOD_PX``] (the high pass: slower
   variations are smooth bias, not stripes).  The smooth spectrum at a bin is
   the larger of the medians of its two flanks (``STRIPE_FLANK_BINS`` bins on
   each side beyond its main-lobe neighbours), so a decaying spectrum never
   counts as a peak; a *peak* bin exceeds it by more than ``STRIPE_PEAK_FACTOR``.
4. ``score_axis = sum(P - baseline over peak bins) / sum(P over the band)``
   in [0, 1]; ``stripe_score = max`` of the two axes.

Caveat: a periodic albedo texture (bricks, tiles) multiplying a smooth error
also forms peaks; compare the score with that of another technique on the
same scene, and with the reference's own noise floor.
"""
from __future__ import annotations

import math

import numpy as np

from .colormaps import MapResult, apply_colormap, luminance

__all__ = [
    "stripe_map",
    "STRIPE_MIN_PERIOD_PX",
    "STRIPE_MAX_PERIOD_PX",
    "STRIPE_FLANK_BINS",
    "STRIPE_PEAK_FACTOR",
]

#: Shortest stripe period considered (pixels): the Nyquist limit.
STRIPE_MIN_PERIOD_PX = 2.0

#: Longest stripe period considered (pixels).  Banding of shadow-map layers
#: or sample patterns repeats every few to a few tens of pixels; slower
#: variation is treated as smooth bias (the high-pass cut-off).
STRIPE_MAX_PERIOD_PX = 32.0

#: Bins on each side of a candidate peak (beyond its two main-lobe neighbours:
#: a Hann-windowed sinusoid spreads over 3 bins) whose median estimates the
#: smooth spectrum there; 4 bins make the median robust to one stray bin.
STRIPE_FLANK_BINS = 4

#: A bin is a peak when its averaged power exceeds the smooth spectrum by this
#: factor.  White noise averaged over L >= 32 lines stays within ~1.5x of its
#: median (relative scatter 1/sqrt(L) ~ 0.18); 4x leaves a wide margin.
STRIPE_PEAK_FACTOR = 4.0

#: Smallest Gaussian radius (pixels) of the local-energy map, so one-pixel
#: periods still give a smooth picture.
_MAP_MIN_SIGMA_PX = 2.0

#: Colour range used when no stripes were found (the colour bar needs vmax > 0).
_EMPTY_RANGE = 1e-6

#: Lowest band bin index: bin 1 holds the Hann window's leakage of the line mean.
_MIN_BIN = 2


def _axis_spectrum(err: np.ndarray, axis: int):
    lines = np.moveaxis(err, axis, -1)  # (L, N): Fourier transform along the last axis
    n = lines.shape[-1]
    x = lines - lines.mean(axis=-1, keepdims=True)
    spec = np.fft.rfft(x * np.hanning(n), axis=-1)
    power = (np.abs(spec) ** 2).mean(axis=0)
    k = np.arange(power.size)
    with np.errstate(divide="ignore"):
        period = np.where(k > 0, n / np.maximum(k, 1), np.inf)
    band = (k >= _MIN_BIN) & (period >= STRIPE_MIN_PERIOD_PX) & (period <= STRIPE_MAX_PERIOD_PX)
    return power, band, period


def _flank_baseline(power: np.ndarray) -> np.ndarray:
    """Smooth spectrum level at each bin: the larger of the medians of its two flanks.

    A flank is the ``STRIPE_FLANK_BINS`` bins beyond the bin's main-lobe
    neighbours on one side (DC excluded).  A monotonically decaying spectrum
    (smooth bias, blobs) has a high flank on its low-frequency side, so it
    never forms a peak; a bin lacking one of its flanks gets ``inf`` (it
    cannot be told from a decaying spectrum).
    """
    n = power.size
    base = np.full(n, np.inf)
    h = STRIPE_FLANK_BINS
    for k in range(n):
        left = power[max(1, k - 1 - h):max(1, k - 1)]
        right = power[k + 2:k + 2 + h]
        if left.size and right.size:
            base[k] = max(float(np.median(left)), float(np.median(right)))
    return base


def _axis_peaks(err: np.ndarray, axis: int) -> dict:
    power, band, period = _axis_spectrum(err, axis)
    out = {"score": 0.0, "peaks": np.zeros_like(band), "period": float("nan"), "band_energy": 0.0}
    if band.sum() == 0:
        return out
    baseline = _flank_baseline(power)
    peaks = band & (power > STRIPE_PEAK_FACTOR * baseline)
    band_energy = float(power[band].sum())
    out["band_energy"] = band_energy
    out["peaks"] = peaks
    if band_energy <= 0.0 or not peaks.any():
        return out
    excess = np.where(peaks, power - baseline, 0.0)
    out["score"] = float(np.clip(excess.sum() / band_energy, 0.0, 1.0))
    out["period"] = float(period[int(np.argmax(excess))])
    return out


def _band_pass(err: np.ndarray, axis: int, peaks: np.ndarray) -> np.ndarray:
    """The part of ``err`` at the peak frequencies along ``axis`` (unwindowed, for localisation)."""
    lines = np.moveaxis(err, axis, -1)
    n = lines.shape[-1]
    x = lines - lines.mean(axis=-1, keepdims=True)
    keep = peaks.copy()
    keep[1:] |= peaks[:-1]  # include the main-lobe neighbours of each peak bin
    keep[:-1] |= peaks[1:]
    bp = np.fft.irfft(np.fft.rfft(x, axis=-1) * keep, n=n, axis=-1)
    return np.moveaxis(bp, -1, axis)


def stripe_map(reference: np.ndarray, test: np.ndarray) -> MapResult:
    """Stripe score of the error ``test - reference`` and a map of where the stripes are.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Tone-mapped (display-referred, [0, 1]) images (H, W, 3) or (H, W),
        validated by the caller; at least 8 pixels on each side.

    Returns
    -------
    MapResult
        ``summary['stripe_score']``: fraction of the high-passed error energy
        in narrow spectral peaks, in [0, 1], **lower is better**; ~0 for
        noise and smooth errors, > 0.5 for a clear stripe pattern.  Also
        ``score_rows`` (stripes that vary down the image, i.e. horizontal
        bands), ``score_cols`` (vertical bands), ``period_px`` (period of the
        strongest peak, NaN if none) and ``amplitude`` (RMS of the periodic
        part of the error, display units).  ``values``: local RMS amplitude of
        the periodic part of the error (display units).
    """
    yr = luminance(reference)
    yt = luminance(test)
    if yr.shape != yt.shape:
        raise ValueError(f"reference and test differ in shape: {yr.shape} vs {yt.shape}")
    if min(yr.shape) < 8:
        raise ValueError(f"stripe detection needs at least 8x8 pixels, got {yr.shape[1]}x{yr.shape[0]}")
    err = yt - yr
    rows = _axis_peaks(err, 0)
    cols = _axis_peaks(err, 1)
    periodic = np.zeros_like(err)
    for axis, res in ((0, rows), (1, cols)):
        if res["score"] > 0.0:
            periodic += _band_pass(err, axis, res["peaks"])
    best = rows if rows["score"] >= cols["score"] else cols
    from scipy.ndimage import gaussian_filter

    # smooth the squared periodic error over about one period: its local energy
    sigma = best["period"] if math.isfinite(best["period"]) else _MAP_MIN_SIGMA_PX
    local = np.sqrt(gaussian_filter(periodic ** 2, sigma=max(sigma, _MAP_MIN_SIGMA_PX), mode="nearest"))
    vmax = float(local.max())
    score = max(rows["score"], cols["score"])
    summary = {
        "stripe_score": score,
        "score_rows": rows["score"],
        "score_cols": cols["score"],
        "period_px": best["period"] if score > 0 else float("nan"),
        "amplitude": float(np.sqrt(np.mean(periodic ** 2))),
        "vmax": vmax,
    }
    return MapResult(
        values=local,
        rgb=apply_colormap(local, cmap="magma", vmin=0.0, vmax=max(vmax, _EMPTY_RANGE)),
        summary=summary,
        description=(f"bright: where the periodic (striped) part of the error lives, yellow = local "
                     f"RMS amplitude {vmax:.3g} (display units); all black: no stripes found "
                     f"(stripe score {score:.2f}: fraction of high-passed error energy in spectral peaks)"),
        legend={"cmap": "magma", "vmin": 0.0, "vmax": max(vmax, _EMPTY_RANGE),
                "label": "local RMS of the periodic error (display units)"},
    )
