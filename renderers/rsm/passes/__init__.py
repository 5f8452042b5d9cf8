"""GPU passes of the plain RSM technique: the light-view map and the per-pixel gather."""
from .gather import RSMGatherPass
from .rsm_map import RSMMapPass, RSMMaps

__all__ = ["RSMMapPass", "RSMMaps", "RSMGatherPass"]
