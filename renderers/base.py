"""The one small interface every technique sits behind.

``renderer.render(scene, camera, config) -> Frame`` -- scene data, camera and
configuration in, a :class:`~renderers.frame.Frame` out.  The harness never
special-cases a renderer: LRSM, RSM, VCT, direct-only and the Mitsuba
reference are all created through :mod:`renderers.registry` and called this way.
"""
from __future__ import annotations

import abc
from collections.abc import Mapping
from typing import ClassVar

from scenes.model import Camera, Scene

from .config import KnobConfig
from .frame import Frame

__all__ = ["Renderer"]


class Renderer(abc.ABC):
    """Abstract technique.  Subclasses set ``name`` and ``Config`` and implement ``_render``."""

    #: Registry name, e.g. ``"lrsm"``.
    name: ClassVar[str] = ""
    #: The validated knob dataclass of this technique.
    Config: ClassVar[type[KnobConfig]] = KnobConfig

    def make_config(self, config: KnobConfig | Mapping | None = None, *, source: str = "config") -> KnobConfig:
        if config is None:
            return self.Config()
        if isinstance(config, KnobConfig):
            if not isinstance(config, self.Config):
                raise TypeError(f"{self.name} expects {self.Config.__name__}, got {type(config).__name__}")
            return config
        return self.Config.from_mapping(dict(config), source=source)

    def render(self, scene: Scene, camera: Camera | None = None,
               config: KnobConfig | Mapping | None = None) -> Frame:
        """Render ``scene`` seen by ``camera`` (default: the scene's camera) with ``config``."""
        cfg = self.make_config(config)
        return self._render(scene, camera if camera is not None else scene.camera, cfg)

    @abc.abstractmethod
    def _render(self, scene: Scene, camera: Camera, config: KnobConfig) -> Frame: ...

    def close(self) -> None:
        """Release resources (GL objects, Mitsuba scenes).  Idempotent."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
