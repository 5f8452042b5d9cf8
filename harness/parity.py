"""Direct-light parity: the GL ``direct`` image against Mitsuba's ``direct`` (``path``, max_depth=2).

Both sides render the same scene arrays with hard shadows and box-filtered
pixels (GL: ``shadow='hard'``, ``supersample`` x supersampling box-downsampled).
Metrics, each over the whole image and outside an *edge band*:

* relMSE = mean((gl - ref)^2 / (ref^2 + 0.01)) on linear radiance
  (:func:`harness.metrics.relmse`);
* SSIM on tone-mapped images (:func:`harness.tonemap.tonemap` with the
  scene's exposure; scikit-image, ``channel_axis=-1``, ``data_range=1``).

The edge band holds pixels where the two renderers legitimately differ by
pixel integration or shadow-map quantisation: silhouettes, creases and
material boundaries (from discontinuities of the GL G-buffer's coverage,
material id, geometric normal and plane distance) and hard-shadow boundaries
(transitions of the shadow-map visibility), found on the supersampled
G-buffer and dilated by :data:`EDGE_DILATE_PX` pixels.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from scenes.model import Scene

from .tonemap import tonemap

__all__ = [
    "BARS",
    "DEFAULT_BARS",
    "parse_bar",
    "ParityResult",
    "edge_mask",
    "compare_direct",
    "run_parity",
    "EDGE_NORMAL_DEG",
    "EDGE_PLANE_REL",
    "EDGE_VISIBILITY_STEP",
    "EDGE_DILATE_PX",
    "DEFAULT_SPP",
]

#: Geometric normals of neighbouring samples further apart than this (degrees) mark a crease.
EDGE_NORMAL_DEG = 10.0
#: A neighbour farther than this fraction of the camera distance from a sample's tangent plane marks a
#: depth discontinuity (the plane test keeps grazing but continuous surfaces out of the band).
EDGE_PLANE_REL = 0.01
#: Shadow-map visibility changing by more than this between neighbouring samples marks a shadow edge.
EDGE_VISIBILITY_STEP = 0.5
#: Extra pixels the band is grown by on each side.  0: the band is the pixels whose footprint holds an
#: edge (1-2 pixels wide: "a 1-pixel band"); measured margins at 0 are ample (see the report).
EDGE_DILATE_PX = 0
#: Mitsuba samples per pixel used by ``lrsm parity`` unless told (direct light from a delta light is
#: nearly noise-free: the noise left is pixel-footprint integration of edges and textures).
DEFAULT_SPP = 256

#: The acceptance bars per scene (issue 3): metric name -> (comparison, threshold).
#: ``*_masked`` = outside the edge band.
BARS: dict[str, dict[str, tuple[str, float]]] = {
    "cornell": {"ssim_masked": (">=", 0.98), "relmse_masked": ("<=", 0.01)},
    "cornell-glossy": {"ssim_masked": (">=", 0.98), "relmse_masked": ("<=", 0.01)},
    "sponza": {"ssim": (">=", 0.95)},
}

#: The bars of a scene without its own entry in :data:`BARS` (a user's scene): SSIM of the whole image
#: and the image means agreeing within 3 % (``mean_rel_diff`` = the largest over R, G, B of
#: ``|mean_gl - mean_ref| / mean_ref``).  ``lrsm parity --bar`` replaces them.
DEFAULT_BARS: dict[str, tuple[str, float]] = {"ssim": (">=", 0.95), "mean_rel_diff": ("<=", 0.03)}

#: Metrics a bar may name.
BAR_METRICS = ("relmse", "relmse_masked", "ssim", "ssim_masked", "mean_rel_diff")


def parse_bar(text: str) -> tuple[str, tuple[str, float]]:
    """``"ssim>=0.97"`` -> ``("ssim", (">=", 0.97))``; ValueError naming the metrics on anything else."""
    import re

    m = re.fullmatch(r"\s*([a-z_]+)\s*(>=|<=)\s*([0-9.eE+-]+)\s*", text or "")
    if not m or m.group(1) not in BAR_METRICS:
        raise ValueError(f"expected METRIC>=VALUE or METRIC<=VALUE with METRIC one of {', '.join(BAR_METRICS)}, "
                         f"got {text!r}")
    try:
        v = float(m.group(3))
    except ValueError:
        raise ValueError(f"{m.group(3)!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"bar value must be finite, got {v}")
    return m.group(1), (m.group(2), v)


@dataclass
class ParityResult:
    """Parity metrics of one scene.

    Attributes
    ----------
    scene : str
    width, height : int
    spp : int
        Mitsuba samples per pixel.
    relmse, relmse_masked : float
        Whole image / outside the edge band; lower is better.
    ssim, ssim_masked : float
        Whole image / outside the edge band; higher is better, 1 = identical.
    edge_fraction : float
        Fraction of pixels in the edge band.
    mean_gl, mean_ref : list of float
        Mean linear RGB of each image (a global brightness check).
    mean_rel_diff : float
        Largest over R, G, B of ``|mean_gl - mean_ref| / mean_ref``; 0 = same brightness.
    bars : dict
        metric -> {"op", "threshold", "value", "pass"} for the scene's bars (empty if none).
    gl_config : dict
    timings_ms : dict
        GL pass timings.
    """

    scene: str
    width: int
    height: int
    spp: int
    relmse: float
    relmse_masked: float
    ssim: float
    ssim_masked: float
    edge_fraction: float
    mean_gl: list
    mean_ref: list
    mean_rel_diff: float = math.nan
    bars: dict = field(default_factory=dict)
    gl_config: dict = field(default_factory=dict)
    timings_ms: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """True when every bar of the scene holds (True when the scene has no bars)."""
        return all(b["pass"] for b in self.bars.values())

    def to_dict(self) -> dict:
        d = asdict(self)
        d["passed"] = self.passed
        return d


def _neighbour_edges(pa, pb, na, nb, ca, cb, ma, mb, va, vb, cam) -> np.ndarray:
    cos_thr = math.cos(math.radians(EDGE_NORMAL_DEG))
    both = ca & cb
    e = ca != cb
    e |= both & (ma != mb)
    e |= both & (np.sum(na * nb, axis=-1) < cos_thr)
    dist = np.linalg.norm(pa - cam, axis=-1)
    plane = np.abs(np.sum((pb - pa) * na, axis=-1))
    e |= both & (plane > EDGE_PLANE_REL * dist)
    e |= both & (np.abs(va - vb) > EDGE_VISIBILITY_STEP)
    return e


def edge_mask(buffers: dict, camera_position, *, width: int, height: int) -> np.ndarray:
    """Boolean (height, width) edge band from a GL frame's captured buffers.

    Parameters
    ----------
    buffers : dict
        ``frame.aux['buffers']`` of a GL render with ``capture_buffers=True`` (supersampled
        position, normal, geometry, visibility; ``supersample``).
    camera_position : sequence of 3 float
    width, height : int, keyword-only
        Output (camera) resolution; the buffers are ``supersample`` times larger.
    """
    s = int(buffers["supersample"])
    pos = buffers["position"].astype(np.float64)
    p, cov = pos[..., :3], pos[..., 3] > 0
    mid = np.rint(buffers["normal"][..., 3]).astype(np.int64)
    ng = buffers["geometry"][..., :3].astype(np.float64)
    vis = buffers["visibility"].astype(np.float64)
    cam = np.asarray(camera_position, dtype=np.float64)
    H, W = cov.shape
    if (H, W) != (height * s, width * s):
        raise ValueError(f"buffers are {W}x{H}, expected {width * s}x{height * s}")
    fine = np.zeros((H, W), dtype=bool)
    for axis in (0, 1):
        sl_a = (slice(None, -1), slice(None)) if axis == 0 else (slice(None), slice(None, -1))
        sl_b = (slice(1, None), slice(None)) if axis == 0 else (slice(None), slice(1, None))
        ab = _neighbour_edges(p[sl_a], p[sl_b], ng[sl_a], ng[sl_b], cov[sl_a], cov[sl_b],
                              mid[sl_a], mid[sl_b], vis[sl_a], vis[sl_b], cam)
        ba = _neighbour_edges(p[sl_b], p[sl_a], ng[sl_b], ng[sl_a], cov[sl_b], cov[sl_a],
                              mid[sl_b], mid[sl_a], vis[sl_b], vis[sl_a], cam)
        e = ab | ba
        fine[sl_a] |= e
        fine[sl_b] |= e
    coarse = fine.reshape(height, s, width, s).any(axis=(1, 3))
    out = coarse.copy()
    r = EDGE_DILATE_PX
    padded = np.pad(coarse, r)
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            out |= padded[r + dy:r + dy + height, r + dx:r + dx + width]
    return out


def _bars(scene_name: str, values: dict, bars: dict | None = None) -> dict:
    out = {}
    chosen = bars if bars is not None else BARS.get(scene_name, DEFAULT_BARS)
    for metric, (op, thr) in chosen.items():
        v = values[metric]
        ok = v >= thr if op == ">=" else v <= thr
        out[metric] = {"op": op, "threshold": thr, "value": v, "pass": bool(ok)}
    return out


def compare_direct(scene: Scene, gl_direct: np.ndarray, ref_direct: np.ndarray, mask: np.ndarray, *,
                   spp: int = 0, gl_config: dict | None = None, timings_ms: dict | None = None,
                   bars: dict | None = None) -> ParityResult:
    """Metrics of a GL direct image against a reference direct image, whole and outside ``mask``.

    ``bars`` (metric -> (op, threshold)) replaces the scene's bars: :data:`BARS` for the shipped scenes,
    :data:`DEFAULT_BARS` for any other.
    """
    from .metrics import relmse, ssim

    keep = ~np.asarray(mask, dtype=bool)
    if not keep.any():
        raise ValueError("the edge band covers the whole image; render larger")
    # the parity bars (relMSE <= 0.01) were set on the absolute-epsilon form (r^2 + 0.01): keep it here
    r = relmse(ref_direct, gl_direct, eps=0.01, scale=1.0)
    s = ssim(tonemap(ref_direct, scene.exposure), tonemap(gl_direct, scene.exposure), data_range=1.0)
    # relmse map is the per-pixel ratio averaged over channels, so its masked mean is the masked relMSE
    values = {"relmse": float(r.value), "relmse_masked": float(r.map[keep].mean()),
              "ssim": float(s.value), "ssim_masked": float(s.map[keep].mean())}
    mg = gl_direct.reshape(-1, 3).astype(np.float64).mean(axis=0)
    mr = ref_direct.reshape(-1, 3).astype(np.float64).mean(axis=0)
    values["mean_rel_diff"] = float(np.max(np.abs(mg - mr) / np.maximum(mr, 1e-12)))
    h, w = gl_direct.shape[:2]
    return ParityResult(
        scene=scene.name, width=w, height=h, spp=int(spp), edge_fraction=float(1.0 - keep.mean()),
        mean_gl=[float(x) for x in gl_direct.reshape(-1, 3).mean(axis=0)],
        mean_ref=[float(x) for x in ref_direct.reshape(-1, 3).mean(axis=0)],
        bars=_bars(scene.name, values, bars), gl_config=dict(gl_config or {}), timings_ms=dict(timings_ms or {}),
        **values)


def run_parity(scene: Scene, *, spp: int = DEFAULT_SPP, seed: int = 0, gl_config: dict | None = None,
               renderer=None, cache_dir=None, use_cache: bool = True, progress=None, variant: str = "auto",
               bars: dict | None = None):
    """Render GL ``direct`` and fetch (or render) the Mitsuba reference of ``scene``; compare them.

    Parameters
    ----------
    scene : Scene
        Camera resolution = comparison resolution.
    spp, seed : int, keyword-only
        Reference samples per pixel and seed (see :func:`harness.references.get_reference`).
    gl_config : dict, keyword-only
        Knobs for the GL direct renderer; ``shadow`` must stay ``'hard'`` for parity.
    renderer : DirectRenderer, keyword-only, optional
        GL renderer to reuse (default: a new ``direct`` on the shared context, closed afterwards).
    cache_dir, use_cache, progress, variant
        Passed to :func:`harness.references.get_reference`.
    bars : dict, keyword-only, optional
        Replaces the scene's bars (see :func:`compare_direct`).

    Returns
    -------
    (ParityResult, dict)
        The metrics and the images: ``gl``, ``ref`` (linear), ``edge_mask`` (bool).
    """
    from renderers.registry import create_renderer

    from .references import get_reference

    cfg = dict(gl_config or {})
    own = renderer is None
    r = renderer or create_renderer("direct")
    try:
        frame = r.render(scene, config=cfg, capture_buffers=True)
    finally:
        if own:
            r.close()
    if frame.config.get("shadow") != "hard":
        from scenes.errors import ConfigError

        raise ConfigError("parity", "shadow", "parity compares hard shadows with Mitsuba's exact ones",
                          "drop --set shadow=pcf")
    ref, _prov, _hit = get_reference(scene, spp=spp, seed=seed, cache_dir=cache_dir, use_cache=use_cache,
                                     progress=progress, variant=variant,
                                     check_leak=False)  # direct light only: a leak scene's zero region is not parity's
    cam = scene.camera
    mask = edge_mask(frame.aux["buffers"], cam.position, width=cam.width, height=cam.height)
    res = compare_direct(scene, frame.images["direct"], ref.images["direct"], mask, spp=spp,
                         gl_config=frame.config, timings_ms=frame.timings_ms, bars=bars)
    return res, {"gl": frame.images["direct"], "ref": ref.images["direct"], "edge_mask": mask}
