"""A template lrsm technique: GL direct light plus a one-number ambient estimate of the bounce."""
from .technique import AmbientConfig, AmbientTechnique

__all__ = ["AmbientConfig", "AmbientTechnique"]
