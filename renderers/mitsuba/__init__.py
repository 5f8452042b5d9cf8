"""Mitsuba 3 one-bounce reference renderer (registry name ``mitsuba``)."""
from .renderer import MitsubaConfig, MitsubaRenderer
from .variant import choose_variant

__all__ = ["MitsubaConfig", "MitsubaRenderer", "choose_variant"]
