"""Keyframed animation of the light and of rigid mesh groups.

A scene file may carry an ``[animation]`` table::

    [animation]
    frames = 8            # F frames, t = 0 .. F-1
    fps = 24.0

    [[animation.light]]   # light keyframes (any of position / target / direction)
    frame = 0
    position = [-0.5, 0.98, 0.0]
    target = [-0.5, -1.0, 0.0]

    [[animation.objects.small-box]]   # rigid keyframes of the mesh named "small-box"
    frame = 0
    translate = [0.0, 0.0, 0.0]       # world offset from the rest pose
    rotate = [0.0, 1.0, 0.0, 0.0]     # axis + degrees, about the rest-pose bbox centre

Between keyframes positions, targets and translations are interpolated
linearly, rotations by quaternion slerp, light directions by normalised slerp;
before the first / after the last keyframe the end value holds.
:meth:`Animation.scene_at` evaluates the scene at frame ``t`` (float allowed);
both the GL renderers and the Mitsuba reference consume that scene, so the
reference of frame ``t`` is the same scene as the technique's frame ``t``.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .errors import SceneError, suggest
from .model import DirectionalLight, Scene, SpotLight

__all__ = ["Animation", "LightKey", "ObjectKey", "parse_animation", "slerp", "quat_from_axis_angle"]

_ANIM = {"frames", "fps", "light", "objects"}
_LIGHT_KEY = {"frame", "position", "target", "direction"}
_OBJ_KEY = {"frame", "translate", "rotate"}


def quat_from_axis_angle(axis, degrees: float) -> np.ndarray:
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    h = np.radians(degrees) / 2.0
    return np.array([np.cos(h), *(np.sin(h) * a)])


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def slerp(a: np.ndarray, b: np.ndarray, u: float) -> np.ndarray:
    """Spherical linear interpolation of unit vectors or quaternions (shortest arc for quaternions)."""
    a = np.asarray(a, dtype=np.float64) / np.linalg.norm(a)
    b = np.asarray(b, dtype=np.float64) / np.linalg.norm(b)
    d = float(np.dot(a, b))
    if len(a) == 4 and d < 0:
        b, d = -b, -d
    d = min(1.0, max(-1.0, d))
    if d > 0.9995:
        r = a + u * (b - a)
        return r / np.linalg.norm(r)
    th = np.arccos(d)
    return (np.sin((1 - u) * th) * a + np.sin(u * th) * b) / np.sin(th)


@dataclass(frozen=True)
class LightKey:
    frame: float
    position: tuple | None = None
    target: tuple | None = None
    direction: tuple | None = None


@dataclass(frozen=True)
class ObjectKey:
    frame: float
    translate: tuple = (0.0, 0.0, 0.0)
    rotate: tuple = (0.0, 1.0, 0.0, 0.0)


def _bracket(keys, t):
    """Keys around ``t`` and the blend factor."""
    if t <= keys[0].frame:
        return keys[0], keys[0], 0.0
    if t >= keys[-1].frame:
        return keys[-1], keys[-1], 0.0
    for k0, k1 in zip(keys, keys[1:]):
        if k0.frame <= t <= k1.frame:
            return k0, k1, (t - k0.frame) / (k1.frame - k0.frame)
    raise AssertionError("unreachable")


@dataclass(frozen=True, eq=False)
class Animation:
    """F frames at ``fps``; light and per-mesh rigid keyframes (sorted by frame)."""

    frames: int
    fps: float
    light_keys: tuple[LightKey, ...] = ()
    object_keys: dict = dataclasses.field(default_factory=dict)  # mesh name -> tuple[ObjectKey]

    def light_at(self, light, t: float):
        if not self.light_keys:
            return light
        k0, k1, u = _bracket(self.light_keys, t)

        def lerp(attr, base):
            a, b = getattr(k0, attr), getattr(k1, attr)
            if a is None or b is None:
                return base
            return tuple(float(x) for x in (1 - u) * np.asarray(a) + u * np.asarray(b))

        if isinstance(light, SpotLight):
            return dataclasses.replace(light, position=lerp("position", light.position),
                                       target=lerp("target", light.target))
        if k0.direction is None or k1.direction is None:
            return light
        d = slerp(k0.direction, k1.direction, u)
        return dataclasses.replace(light, direction=tuple(float(x) for x in d))

    def object_matrix(self, name: str, centre: np.ndarray, t: float) -> np.ndarray | None:
        keys = self.object_keys.get(name)
        if not keys:
            return None
        k0, k1, u = _bracket(keys, t)
        tr = (1 - u) * np.asarray(k0.translate) + u * np.asarray(k1.translate)
        q = slerp(quat_from_axis_angle(k0.rotate[:3], k0.rotate[3]),
                  quat_from_axis_angle(k1.rotate[:3], k1.rotate[3]), u)
        m = np.eye(4)
        r = _quat_matrix(q)
        m[:3, :3] = r
        m[:3, 3] = centre - r @ centre + tr
        return m

    def scene_at(self, scene: Scene, t: float) -> Scene:
        """The scene at frame ``t`` (0 <= t <= frames - 1)."""
        if not 0 <= t <= self.frames - 1:
            raise ValueError(f"frame {t} outside the animation's range 0..{self.frames - 1}")
        meshes = []
        for m in scene.meshes:
            lo, hi = m.positions.min(axis=0).astype(np.float64), m.positions.max(axis=0).astype(np.float64)
            mat = self.object_matrix(m.name, (lo + hi) / 2.0, t)
            meshes.append(m if mat is None else m.transformed(mat))
        return dataclasses.replace(scene, meshes=tuple(meshes), light=self.light_at(scene.light, t))


def parse_animation(r, table, scene: Scene) -> Scene:
    """Validate an ``[animation]`` table (``r`` is the loader's reader) and attach it to ``scene``."""
    r.check_keys(table, _ANIM, "animation")
    frames = int(r.number(r.require(table, "frames", "animation"), "animation.frames", lo=1))
    fps = r.number(table.get("fps", 24.0), "animation.fps", lo=0, lo_open=True)

    def frame_of(k, key):
        f = r.number(r.require(k, "frame", key), key + ".frame", lo=0, hi=frames - 1)
        return f

    lkeys = []
    for i, k in enumerate(table.get("light", [])):
        key = f"animation.light[{i}]"
        r.check_keys(k, _LIGHT_KEY, key)
        lk = LightKey(
            frame=frame_of(k, key),
            position=r.vec3(k["position"], key + ".position") if "position" in k else None,
            target=r.vec3(k["target"], key + ".target") if "target" in k else None,
            direction=r.vec3(k["direction"], key + ".direction", nonzero=True) if "direction" in k else None,
        )
        if isinstance(scene.light, DirectionalLight) and (lk.position or lk.target):
            raise r.err(key, "a directional light has no position/target", "animate 'direction' instead")
        if isinstance(scene.light, SpotLight) and lk.direction:
            raise r.err(key + ".direction", "a spot light is animated by position/target", "use position and target")
        if lk.position and lk.target and np.allclose(lk.position, lk.target):
            raise r.err(key + ".target", "light target equals its position", "aim the light at a point")
        lkeys.append(lk)
    names = [m.name for m in scene.meshes]
    okeys = {}
    objects = table.get("objects", {})
    if not isinstance(objects, dict):
        raise r.err("animation.objects", "expected tables [[animation.objects.<mesh name>]]")
    for name, keys in objects.items():
        if name not in names:
            raise r.err(f"animation.objects.{name}", f"no shape named '{name}'{suggest(name, names)}",
                        f"animate one of {', '.join(names)}")
        ks = []
        for i, k in enumerate(keys):
            key = f"animation.objects.{name}[{i}]"
            r.check_keys(k, _OBJ_KEY, key)
            rot = k.get("rotate", [0, 1, 0, 0])
            if not isinstance(rot, list) or len(rot) != 4:
                raise r.err(key + ".rotate", f"expected [axis_x, axis_y, axis_z, degrees], got {rot!r}")
            ax = r.vec3(rot[:3], key + ".rotate", nonzero=True)
            ks.append(ObjectKey(frame=frame_of(k, key), translate=r.vec3(k.get("translate", [0, 0, 0]), key + ".translate"),
                                rotate=(*ax, r.number(rot[3], key + ".rotate"))))
        okeys[name] = tuple(sorted(ks, key=lambda k: k.frame))
    anim = Animation(frames=frames, fps=fps, light_keys=tuple(sorted(lkeys, key=lambda k: k.frame)), object_keys=okeys)
    return dataclasses.replace(scene, animation=anim)
