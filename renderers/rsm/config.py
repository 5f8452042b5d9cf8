"""Knobs of the plain reflective-shadow-map gather (Dachsbacher & Stamminger 2005)."""
from __future__ import annotations

from dataclasses import dataclass

from renderers.config import knob
from renderers.gl.base import GLConfig

from .pattern import SAMPLINGS

__all__ = ["RSMConfig", "WEIGHTINGS"]

#: Sample weightings: 'paper' is the paper's xi1^2 weight; 'unbiased' is xi1, the exact inverse of the
#: polar pattern's density (density of offset r is proportional to 1/r), i.e. an unbiased disc estimate.
WEIGHTINGS = ("paper", "unbiased")


@dataclass(frozen=True)
class RSMConfig(GLConfig):
    """Configuration of :class:`renderers.rsm.renderer.RSMRenderer` (plus the shared :class:`GLConfig` knobs).

    Attributes
    ----------
    samples : int
        S, virtual point lights gathered per pixel (the paper uses 400).
    radius : float
        r_max, sampling-disc radius as a fraction of the RSM's width (0, 1].
    rsm_size : int
        Width = height of the reflective shadow map in texels.
    seed : int
        Seed of the fixed polar sample pattern (the same pattern for every pixel, as in the paper).
    weighting : str
        ``'paper'`` (xi1^2) or ``'unbiased'`` (xi1); weights are normalised to sum 1 and scaled
        by the number of RSM texels in the disc.
    interpolate : bool
        The paper's screen-space interpolation: gather on a G-buffer ``interp_factor`` times smaller
        per axis, blend the (at least 3 of 4) low-resolution results whose normal and position are
        within ``interp_cos_tolerance`` / ``interp_distance`` of the pixel's, and gather the other
        pixels at full resolution.
    interp_factor, interp_cos_tolerance, interp_distance
        See ``interpolate``.
    sampling : str
        ``'disc'`` (the 2005 algorithm: the polar pattern around the pixel's projection),
        ``'uniform'`` or ``'flux'`` (the whole map, uniformly or proportionally to flux, weights
        ``1/(S p)``; receivers off the map or behind the light's plane gather too).
    min_distance : float
        Distances below this fraction of the scene's bounding-box diagonal are clamped in the
        1/d^2 term (the usual VPL singularity clamp; without it texels next to the receiver blow up).
    """

    samples: int = knob(400, lo=1, hi=4096, doc="S, VPLs gathered per pixel")
    radius: float = knob(0.5, lo=1e-3, hi=1.0, doc="r_max: sampling-disc radius, fraction of the RSM width")
    rsm_size: int = knob(512, lo=16, hi=4096, doc="RSM width = height in texels")
    seed: int = knob(1, lo=0, hi=2**31 - 1, doc="seed of the fixed polar sample pattern")
    weighting: str = knob("paper", choices=WEIGHTINGS, doc="sample weight: paper (xi1^2) or unbiased (xi1)")
    interpolate: bool = knob(False, doc="gather at 1/interp_factor resolution and interpolate (paper Sec. 4)")
    interp_factor: int = knob(4, lo=2, hi=16, doc="low-resolution gather is this many times smaller per axis")
    interp_cos_tolerance: float = knob(0.9, lo=-1.0, hi=1.0,
                                       doc="smallest normal cosine of a low-resolution sample used")
    interp_distance: float = knob(0.1, lo=0.0, hi=1.0,
                                  doc="largest position distance of a sample used, fraction of the scene diagonal")
    sampling: str = knob("disc", choices=SAMPLINGS,
                         doc="VPL source: disc (2005), or the whole map uniform / proportional to flux")
    min_distance: float = knob(0.01, lo=0.0, hi=1.0,
                               doc="1/d^2 clamp distance, fraction of the scene bounding-box diagonal")
