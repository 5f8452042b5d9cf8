"""Direct-only GL renderer (registry name ``direct``): indirect = 0, total = direct."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from .base import GLConfig, GLRenderer

__all__ = ["DirectRenderer", "DirectConfig"]


@dataclass(frozen=True)
class DirectConfig(GLConfig):
    """Only the shared GL knobs."""


class DirectRenderer(GLRenderer):
    """Shadow map + G-buffer + direct light, no indirect light (the parity baseline against Mitsuba)."""

    name: ClassVar[str] = "direct"
    Config: ClassVar[type] = DirectConfig
