"""Move a whole scene description -- camera, light, shapes and leak boxes -- by one similarity transform.

Used by the known-truth checks whose truth is "the image does not change": a scene scaled, turned or
translated as a whole (camera and light with it) has the same one-bounce image
(``tests/test_invariance.py``, ``bench/orientation.py``).
"""
from __future__ import annotations

import copy

import numpy as np

from .geometry import rotate

__all__ = ["transform_scene_data"]


def transform_scene_data(data: dict, *, scale: float = 1.0, rotate_y: float = 0.0,
                         shift=(0.0, 0.0, 0.0), axis=(0.0, 1.0, 0.0)) -> dict:
    """A copy of parsed scene TOML ``data`` with every position p -> R_axis(rotate_y) (scale p) + shift.

    Parameters
    ----------
    data : dict
        A scene file's parsed TOML (``scenes/data/*.toml`` layout); not modified.
    scale : float
        Uniform scale, > 0.  A spot light's intensity is scaled by ``scale**2`` so the irradiance of
        every surface, hence the image, stays the same.
    rotate_y : float
        Degrees about ``axis`` (default the world's +y axis), as Mitsuba's ``rotate = [x, y, z, deg]``
        (right-handed, :func:`scenes.geometry.rotate`); light directions turn too.
    axis : 3 floats
        The rotation axis (normalised here; not zero).  A tilted axis puts every wall of a box scene off
        the world axes, which the techniques' world-axis representations see (bench/orientation.py).
    shift : 3 floats
        World translation.

    Returns
    -------
    dict
        For :func:`scenes.load_scene_dict`.  Each shape's ``to_world`` gets the scale, rotation and
        translation appended (identity steps left out).

    Raises
    ------
    ValueError
        ``rotate_y`` on a leak scene: its zero / lit regions are world-axis boxes that cannot turn.
    """
    if not scale > 0:
        raise ValueError(f"scale must be > 0, got {scale}")
    d = copy.deepcopy(data)
    if rotate_y and "leak" in d:
        raise ValueError("a leak scene's zero/lit regions are world-axis boxes and cannot be turned")
    k = np.asarray(axis, dtype=np.float64)
    if not np.linalg.norm(k) > 0:
        raise ValueError(f"axis must not be zero, got {axis}")
    k = [float(x) for x in k / np.linalg.norm(k)]
    r = rotate(k, rotate_y)[:3, :3]  # the loader's own rotate step, so shapes, camera and light turn alike

    def turn(v):
        return [float(x) for x in (r @ np.asarray(v, dtype=np.float64))] if rotate_y else [float(x) for x in v]

    def move(p):
        q = turn([float(x) * scale for x in p])
        return [q[i] + float(shift[i]) for i in range(3)]

    cam = d["camera"]
    cam["position"], cam["target"] = move(cam["position"]), move(cam["target"])
    if "up" in cam:
        cam["up"] = turn(cam["up"])
    light = d["light"]
    for key in ("position", "target"):
        if key in light:
            light[key] = move(light[key])
    if "direction" in light:
        light["direction"] = turn(light["direction"])
    if light.get("type") == "spot" and "intensity" in light:
        light["intensity"] = [x * scale * scale for x in light["intensity"]]
    steps = ([{"scale": [scale] * 3}] if scale != 1.0 else []) \
        + ([{"rotate": [*k, rotate_y]}] if rotate_y else []) \
        + ([{"translate": [float(x) for x in shift]}] if any(shift) else [])
    for shape in d["shapes"]:
        shape["to_world"] = list(shape.get("to_world", [])) + copy.deepcopy(steps)
    for key in ("zero", "lit"):
        for box in d.get("leak", {}).get(key, []):
            box["min"], box["max"] = move(box["min"]), move(box["max"])
    return d
