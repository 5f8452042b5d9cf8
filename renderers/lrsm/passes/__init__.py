"""LRSM passes: depth histogram + layered RSM generation, mip-maps, cone gather, blur."""
from .blur import BlurPass
from .gather import GatherPass, GatherSettings
from .histogram import HistogramPass
from .layered_rsm import LayeredRSM, LayeredRSMPass

__all__ = ["HistogramPass", "LayeredRSM", "LayeredRSMPass", "GatherPass", "GatherSettings", "BlurPass"]
