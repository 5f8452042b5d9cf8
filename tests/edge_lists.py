"""Shared checks of a half-resolution pass's edge re-run over the upsample's pixel list (renderers/gl/pixel_list.py):
LRSM's ``edge_regather`` (tests/test_lrsm_edge_regather.py) and VCT's ``edge_retrace`` (tests/test_vct_edge_retrace.py)."""
from __future__ import annotations

import numpy as np

THRESHOLDS = (0.02, 0.1, 0.5)


def listed_mask(pixel_list, height: int, width: int) -> np.ndarray:
    """The last frame's listed pixels as a (H, W) bool mask, row 0 at the top (the images' orientation)."""
    px = pixel_list.pixels()
    mask = np.zeros((height, width), bool)
    mask[height - 1 - px[:, 1], px[:, 0]] = True
    assert len(px) == mask.sum(), "a pixel was listed twice"
    return mask


def check_listed_split(indirect_at, pixel_list, full: np.ndarray, half: np.ndarray) -> None:
    """``indirect_at(t)`` renders the indirect image at threshold ``t`` (blur off): at every threshold the listed
    pixels are the full-resolution image's and the rest the plain half-resolution one's; a higher threshold lists
    a superset; edges exist, most pixels are not edges; and the listed pixels are where the half-resolution image
    is wrong (their error against the full image over 3x that of the pixels left alone)."""
    h, w = full.shape[:2]
    masks = {}
    for t in THRESHOLDS:
        img = indirect_at(t)
        m = listed_mask(pixel_list, h, w)
        masks[t] = m
        np.testing.assert_array_equal(img[m], full[m])
        np.testing.assert_array_equal(img[~m], half[~m])
    lo, mid, hi = (masks[t] for t in THRESHOLDS)
    assert (lo <= mid).all() and (mid <= hi).all()
    assert 0 < lo.sum() < hi.sum() < 0.5 * w * h
    err = np.abs(half - full).sum(-1) / (full.sum(-1) + 1e-4)
    assert err[mid].mean() > 3 * err[~mid].mean()
