"""Renderer layer: every technique behind one interface (scene + camera + config -> Frame)."""
from .base import Renderer
from .config import KnobConfig, knob
from .frame import COMPONENTS, Frame
from .registry import RENDERERS, create_renderer, renderer_class

__all__ = ["Renderer", "KnobConfig", "knob", "COMPONENTS", "Frame", "RENDERERS", "create_renderer", "renderer_class"]
