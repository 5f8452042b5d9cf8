"""GPU passes of the plain RSM technique: the light-view map, the per-pixel gather, the interpolation."""
from .gather import RSMGatherPass
from .interpolate import RSMInterpolatePass
from .rsm_map import RSMMapPass, RSMMaps

__all__ = ["RSMMapPass", "RSMMaps", "RSMGatherPass", "RSMInterpolatePass"]
