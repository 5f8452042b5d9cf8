"""Hardware-independent work counters: texel lookups, cone samples, bytes touched, triangles.

A counted pass compiles a second program variant with ``#define COUNTERS`` (``glsl/counters.glsl``);
its fragments add their counts to one SSBO of 64-bit sums.  The timed frame never runs that variant:
counters are taken only when the ``counters`` knob is on (e.g. in an extra, untimed frame).

Slots (mirrored in ``glsl/counters.glsl``): 0 fragments, 1 cone samples, 2 G-buffer lookups,
3..6 the pass's texture classes (:class:`FetchClass`), 7 a pass-specific event count.

Bytes are an *estimate*: lookups x texels a filtered lookup reads x bytes per texel (trilinear on a
2-D mip chain reads 8 texels, quadrilinear on a 3-D one 16, a ``texelFetch`` or NEAREST lookup 1);
caches are not modelled, so the figure is the traffic an uncached sampler would need.
"""
from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = ["FetchClass", "WorkCounters", "CountersUnavailableWarning", "counter_support", "counted", "SLOTS",
           "SLOT_FRAGMENTS", "SLOT_SAMPLES", "SLOT_GBUFFER", "GBUFFER_CLASS", "COUNTER_BINDING",
           "summarize_frame", "technique_work", "Work", "CORE_PASSES"]

#: SSBO binding point of the counters (``glsl/counters.glsl``).
COUNTER_BINDING = 7
#: Number of 64-bit counters.
SLOTS = 8
SLOT_FRAGMENTS, SLOT_SAMPLES, SLOT_GBUFFER = 0, 1, 2


@dataclass(frozen=True)
class FetchClass:
    """One kind of texture lookup a pass counts in ``slot``.

    Attributes
    ----------
    name : str
        Short name used in the stats (``moments``, ``voxels``...).
    slot : int
        Counter slot, 2..7.
    texel_bytes : int
        Bytes of one texel of the texture (RGBA32F 16, RGBA16F 8, R32F 4).
    texels_per_lookup : int
        Texels one lookup reads: 1 (texelFetch / NEAREST), 8 (trilinear 2-D mips), 16 (quadrilinear 3-D mips).
    """

    name: str
    slot: int
    texel_bytes: int
    texels_per_lookup: int

    @property
    def bytes_per_lookup(self) -> int:
        return self.texel_bytes * self.texels_per_lookup


#: The core's G-buffer: four RGBA32F textures read with texelFetch / NEAREST.
GBUFFER_CLASS = FetchClass("gbuffer", SLOT_GBUFFER, 16, 1)


class CountersUnavailableWarning(UserWarning):
    """Counters were requested on a context that cannot run them; the frame renders without counters."""


def counter_support(gl) -> str | None:
    """``None`` when ``gl`` can run the counted shaders, else the name of the missing GL feature.

    The counted variants write ``atomicAdd`` into a shader storage buffer from fragment shaders:
    they need GL 4.3 or ``GL_ARB_shader_storage_buffer_object`` and at least one fragment-shader
    storage block (``GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS``).
    """
    ctx = gl.ctx
    exts = set(getattr(ctx, "extensions", ()) or ())
    version = int(getattr(ctx, "version_code", 0) or 0)
    if version < 430 and "GL_ARB_shader_storage_buffer_object" not in exts:
        return (f"GL_ARB_shader_storage_buffer_object (shader storage buffers with atomicAdd; GL {version // 100}."
                f"{version % 100 // 10} context, 4.3 needed)")
    info = getattr(ctx, "info", {}) or {}
    blocks = int(info.get("GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS", 1) or 0)
    if blocks < 1:
        return ("GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS = 0 (fragment shaders cannot write shader storage "
                "buffers, so atomicAdd counters are unavailable)")
    return None


class WorkCounters:
    """The counter SSBO of one renderer plus the per-pass results of the current frame.

    Usage per counted pass::

        counters.begin()                 # zero + bind at COUNTER_BINDING
        vao.render(...)                  # the COUNTERS variant of the pass's program
        counters.collect("lrsm.gather", classes)

    Parameters
    ----------
    gl : GLContext

    Attributes
    ----------
    objects : GLObjects
        Owner of the SSBO and of the passes' counted program variants (create them through it).  It is
        not the renderer's GLObjects, so ``Frame.stats['gpu_bytes']`` / ``['gl_objects']`` of uncounted
        frames are the same whether a counted frame ran before or not; :meth:`release` frees it all.
    """

    def __init__(self, gl):
        from .objects import GLObjects

        self.gl = gl
        self.objects = GLObjects(gl.ctx)
        self.buffer = self.objects.buffer(reserve=SLOTS * 2 * 4)
        self.passes: dict[str, dict] = {}
        self.programs: dict = {}

    def program(self, key, make):
        """The counted variant ``key`` of a pass, made once by ``make(objects)``."""
        if key not in self.programs:
            self.programs[key] = make(self.objects)
        return self.programs[key]

    def release(self) -> None:
        self.objects.release_all()
        self.programs = {}

    def reset_frame(self) -> None:
        self.passes = {}

    def begin(self) -> None:
        self.buffer.write(np.zeros(SLOTS * 2, dtype=np.uint32).tobytes())
        self.buffer.bind_to_storage_buffer(COUNTER_BINDING)

    def read_raw(self) -> np.ndarray:
        """The SLOTS 64-bit sums (uint64)."""
        self.gl.ctx.finish()
        w = np.frombuffer(self.buffer.read(), dtype=np.uint32).astype(np.uint64).reshape(SLOTS, 2)
        return w[:, 0] + (w[:, 1] << np.uint64(32))

    def collect(self, name: str, classes=(), *, event: str | None = None) -> dict:
        """Read the sums after pass ``name`` and keep them; returns its raw counts dict."""
        raw = self.read_raw()
        rec = {"fragments": int(raw[SLOT_FRAGMENTS]), "samples": int(raw[SLOT_SAMPLES]), "lookups": {}}
        for c in (GBUFFER_CLASS, *classes):
            rec["lookups"][c.name] = int(raw[c.slot])
        rec["bytes"] = int(sum(int(raw[c.slot]) * c.bytes_per_lookup for c in (GBUFFER_CLASS, *classes)))
        rec["texels"] = int(sum(int(raw[c.slot]) * c.texels_per_lookup for c in (GBUFFER_CLASS, *classes)))
        if event:
            rec[event] = int(raw[7])
        self.passes[name] = rec
        return rec


def summarize_frame(passes: dict, pixels: int, *, triangles: int, primitives: int | None = None) -> tuple[dict, dict]:
    """Per-pixel figures of a frame's counted passes.

    Parameters
    ----------
    passes : dict
        ``WorkCounters.passes`` (pass name -> raw counts).
    pixels : int
        Output pixels (camera width x height) the per-pixel figures are divided by.
    triangles : int
        Scene triangles submitted to the rasteriser this frame (every pass).
    primitives : int, optional
        GL_PRIMITIVES_GENERATED over the frame (hardware count, includes full-screen triangles).

    Returns
    -------
    nested : dict
        For ``Frame.aux['counters']``: per pass fetches/samples/bytes per pixel and lookups by class.
    flat : dict
        For ``Frame.stats``: ``work.fetches_per_px`` (texture lookups), ``work.texels_per_px`` (texel
        fetches: lookups x the texels each filtered lookup reads), ``work.samples_per_px``,
        ``work.bytes_per_px``, ``work.triangles`` (+ ``work.primitives``) and ``work.<pass>.fetches_per_px``,
        ``work.<pass>.texels_per_px`` ...
    """
    px = max(int(pixels), 1)
    nested = {"pixels": int(pixels), "triangles": int(triangles), "passes": {}}
    flat = {"work.triangles": int(triangles)}
    if primitives is not None:
        nested["primitives"] = int(primitives)
        flat["work.primitives"] = int(primitives)
    tf = ts = tb = tt = 0
    for name, rec in passes.items():
        f = sum(rec["lookups"].values())
        t = rec["texels"]
        tf, ts, tb, tt = tf + f, ts + rec["samples"], tb + rec["bytes"], tt + t
        nested["passes"][name] = {"fetches_per_px": f / px, "texels_per_px": t / px, "samples_per_px": rec["samples"] / px,
                                  "bytes_per_px": rec["bytes"] / px, "fragments": rec["fragments"],
                                  "samples": rec["samples"], "bytes": rec["bytes"], "texels": t,
                                  "lookups": dict(rec["lookups"]),
                                  **{k: v for k, v in rec.items()
                                     if k not in ("lookups", "fragments", "samples", "bytes", "texels")}}
        flat[f"work.{name}.fetches_per_px"] = f / px
        flat[f"work.{name}.texels_per_px"] = t / px
        flat[f"work.{name}.samples_per_px"] = rec["samples"] / px
    nested.update(fetches_per_px=tf / px, texels_per_px=tt / px, samples_per_px=ts / px, bytes_per_px=tb / px)
    flat.update({"work.fetches_per_px": tf / px, "work.texels_per_px": tt / px, "work.samples_per_px": ts / px,
                 "work.bytes_per_px": tb / px})
    return nested, flat


#: Counted passes of the GL core that every technique runs (not a technique's own work).
CORE_PASSES = ("direct",)


class Work(NamedTuple):
    """Per-pixel work of a technique's own counted passes (:func:`technique_work`)."""

    lookups: float   #: texture lookups (``fetches_per_px``)
    samples: float   #: cone / VPL samples
    texels: float    #: texel fetches: lookups x texels each filtered lookup reads (NaN where a pass lacks it)


def technique_work(stats: dict, *, prefix: str = "work.") -> Work | None:
    """:class:`Work` per pixel of the technique's own counted passes, from :func:`summarize_frame`'s flat
    figures: the sum over ``<prefix><pass>.fetches_per_px`` / ``.samples_per_px`` / ``.texels_per_px`` of
    every pass but :data:`CORE_PASSES` (the frame totals ``<prefix>fetches_per_px`` are not a pass).
    None without any.

    ``prefix`` is ``"work."`` for ``Frame.stats`` and ``"stats.work."`` for a result row.
    """
    f = s = 0.0
    texels: dict[str, float] = {}
    passes: set[str] = set()
    for k, v in stats.items():
        if not k.startswith(prefix):
            continue
        name, _, figure = k[len(prefix):].rpartition(".")
        # a result row holds NaN where another technique's pass ran: not this technique's work
        if not name or name in CORE_PASSES or not isinstance(v, (int, float)) or isinstance(v, bool) \
                or not math.isfinite(v):
            continue
        if figure == "fetches_per_px":
            f += float(v)
            passes.add(name)
        elif figure == "samples_per_px":
            s += float(v)
        elif figure == "texels_per_px":
            texels[name] = float(v)
    if not passes:
        return None
    # a record written before texel counts existed has none: NaN, not a silent undercount
    t = sum(texels.values()) if passes <= set(texels) else math.nan
    return Work(f, s, t)


def warn_unavailable(renderer: str, missing: str) -> str:
    """Warn that counters are off for this frame; returns the message."""
    msg = (f"{renderer}: work counters requested (counters=true) but this GL context lacks {missing}; "
           "the frame is rendered without counters (fix: a GL 4.3+ context, or counters=false)")
    warnings.warn(msg, CountersUnavailableWarning, stacklevel=3)
    return msg


@contextlib.contextmanager
def counted(counters, name: str, classes=()):
    """Count the draws of the block as pass ``name`` (``counters.begin()`` before, ``collect`` after);
    a no-op when ``counters`` is None (an uncounted frame)."""
    if counters is None:
        yield
        return
    counters.begin()
    yield
    counters.collect(name, classes)
