"""``AmbientTechnique``: the smallest complete technique, to copy when you evaluate your own.

It reuses the shared GL frame (shadow map, G-buffer, direct light) of
:class:`renderers.gl.base.GLRenderer` and implements only the indirect hook.
Its indirect light is the classic constant-ambient guess: every visible point
receives the mean direct radiance of the image times its albedo times
``strength`` (a crude one-bounce estimate with no visibility; a baseline, not a
method).  What it shows:

* knobs as a frozen dataclass extending the GL knobs, each with a range
  (``knob(...)``), so ``--set`` values and run-config values are validated;
* a pass timed with ``inputs.timer(...)`` (it appears in ``Frame.timings_ms``
  next to ``shadow``, ``gbuffer`` and ``direct``);
* the hook's output convention (H, W, 3) float32, row 0 = top, linear radiance;
* statistics returned through ``_stats`` (they land in ``Frame.stats``).

Use it as ``--renderer lrsm_example_technique:AmbientTechnique`` with this
folder on ``PYTHONPATH``, or ``pip install -e examples/technique-template`` and
``--renderer ambient`` (the entry point in its pyproject.toml).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from renderers.config import knob
from renderers.gl.base import FrameInputs, GLConfig, GLRenderer

__all__ = ["AmbientConfig", "AmbientTechnique"]


@dataclass(frozen=True)
class AmbientConfig(GLConfig):
    """Knobs of :class:`AmbientTechnique` (plus every GL knob: shadow, supersample, ...)."""

    strength: float = knob(0.5, lo=0.0, hi=10.0, doc="ambient = strength x mean direct radiance x albedo")


class AmbientTechnique(GLRenderer):
    """Direct light (shared GL frame) + constant ambient indirect light."""

    name: ClassVar[str] = "ambient"
    Config: ClassVar[type] = AmbientConfig

    def _indirect(self, inputs: FrameInputs):
        with inputs.timer("ambient"):
            w, h = inputs.direct.size
            direct = np.frombuffer(inputs.direct.read(), dtype=np.float32).reshape(h, w, 4)[::-1, :, :3]
            albedo = inputs.gbuffer.read("albedo")[..., :3]
            covered = inputs.gbuffer.read("position")[..., 3] > 0
            mean = direct[covered].mean(axis=0) if covered.any() else np.zeros(3, np.float32)
            out = inputs.config.strength * albedo * mean[None, None, :]
            out[~covered] = 0.0
        self._last_mean = [float(x) for x in mean]
        return np.ascontiguousarray(out, dtype=np.float32)

    def _stats(self, inputs: FrameInputs) -> dict:
        return {"ambient_mean_direct": getattr(self, "_last_mean", [0.0, 0.0, 0.0])}
