"""The one output type of every renderer."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Frame", "COMPONENTS"]

#: Image components a Frame may carry, in display order.
COMPONENTS = ("direct", "indirect", "total")


@dataclass
class Frame:
    """Linear float32 HDR images (H, W, 3) of one render, plus how they were made.

    Attributes
    ----------
    images : dict
        Component name (``direct``, ``indirect``, ``total``) -> float32 (H, W, 3) radiance.
    timings_ms : dict
        Pass name -> wall-clock milliseconds (GPU-synchronised for GL passes).
    config : dict
        The configuration actually used (every knob, after defaults and validation).
    renderer : str
        Technique name (``direct``, ``lrsm``, ``rsm``, ``vct``, ``mitsuba``).
    device : str
        GL renderer string (``GL_RENDERER``) or Mitsuba variant.
    aux : dict
        Technique-specific extras (e.g. reference halves for the noise floor, debug buffers).
    stats : dict
        Scalars such as GPU memory of the technique's resources in bytes.
    """

    images: dict[str, np.ndarray]
    timings_ms: dict[str, float] = field(default_factory=dict)
    config: dict = field(default_factory=dict)
    renderer: str = ""
    device: str = ""
    aux: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)

    def __post_init__(self):
        for k, v in self.images.items():
            if k not in COMPONENTS:
                raise ValueError(f"unknown frame component '{k}'; expected one of {COMPONENTS}")
            a = np.asarray(v, dtype=np.float32)
            if a.ndim != 3 or a.shape[2] != 3:
                raise ValueError(f"frame component '{k}' must be (H, W, 3), got {a.shape}")
            self.images[k] = a
        shapes = {a.shape for a in self.images.values()}
        if len(shapes) > 1:
            raise ValueError(f"frame components have different shapes: {shapes}")

    @property
    def shape(self) -> tuple[int, int]:
        h, w, _ = next(iter(self.images.values())).shape
        return h, w

    @property
    def total_ms(self) -> float:
        return float(sum(self.timings_ms.values()))
