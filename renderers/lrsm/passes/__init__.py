"""LRSM passes: depth histogram + layered RSM generation, mip-maps, cone gather (optionally at 1/gather_scale
resolution: the GL core's subsample + joint bilateral upsample, and a full-res re-gather of the pixels it
lists), blur."""
from .blur import BlurPass
from .gather import GatherPass, GatherSettings
from .histogram import HistogramPass
from .interleave import InterleavePass
from .layered_rsm import LayeredRSM, LayeredRSMPass
from .regather import RegatherPass

__all__ = ["HistogramPass", "LayeredRSM", "LayeredRSMPass", "GatherPass", "GatherSettings", "BlurPass", "InterleavePass",
           "RegatherPass"]
