"""Jobs: one (scene, renderer, knob configuration) each, keyed by a content hash.

A job's id is a hash of everything that determines its result row (apart
from timings): the scene's content hash (geometry, materials, light, camera
at the run's resolution), the renderer name, its *complete* validated knob
dict (defaults included, so changing a renderer's default changes the id),
the resolution, the reference's spp / seed / variant and the comparison
options.  A finished job whose id is unchanged is skipped on a rerun.

The code version is deliberately *not* part of the id (every commit would
otherwise discard every result): a renderer change that adds or re-defaults
a knob changes the ids by itself; after any other change to a renderer's
code, rerun with ``--force``.  Each row records ``git_commit``.

Equal-quality columns are *not* part of the id: they are recomputed from the
stored error and time whenever the table is rebuilt (see
:mod:`harness.equal_quality`), so changing the spp-curve cap never forces a
re-render.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass

from .config import RunConfig, SceneSpec
from .store import safe_name

__all__ = ["PRESET_ALIASES_COLUMN", "JobSpec", "PlannedScene", "job_hash", "expand_jobs", "JOB_SCHEMA", "HASH_LENGTH"]

#: Results column listing, comma-separated, the presets a job also stands for (:attr:`JobSpec.preset_aliases`).
PRESET_ALIASES_COLUMN = "preset.aliases"

#: Bump when the meaning of a job's record changes, so old results are recomputed.
JOB_SCHEMA = 1
#: Hex digits of the sha256 kept in a job id (64 bits: collisions are negligible for any batch).
HASH_LENGTH = 16


@dataclass(frozen=True)
class PlannedScene:
    """A scene of the run after loading: its config entry, folder key, content hash and the Scene."""

    spec: SceneSpec
    key: str
    content_hash: str
    scene: object  # scenes.model.Scene (kept out of job specs, which stay plain data)
    frame: int | None = None  # animation frame of a sequence entry (``scene`` is then that frame's scene)

    @property
    def name(self) -> str:
        """Display name: the scene's, or ``<sequence>-f<frame>`` (= the folder key) for a sequence frame."""
        return self.scene.name if self.frame is None else self.key

    @property
    def sequence(self) -> str | None:
        """The sequence (animated scene) name of a frame, else None."""
        return self.scene.name if self.frame is not None else None


@dataclass(frozen=True)
class JobSpec:
    """Plain-data description of one job (picklable, JSON-able: executors may ship it to other processes).

    Attributes
    ----------
    job_id : str
        ``<scene key>-<renderer>-<hash>``, safe as a folder name.
    scene, scene_key, scene_source : str
        Scene display name, its folder key, shipped name or file path to reload it from.
    size : (int, int)
        Resolution (width, height), pixels.
    scene_hash : str
        ``Scene.content_hash()`` at that resolution.
    renderer : str
        Registry name.
    knobs : dict
        Complete validated knob dict.
    reference : dict
        ``{"spp", "seed", "variant", "cache_dir"}`` of the reference the job is compared with.
    comparison : dict
        ``{"flip", "maps"}``.
    frame : int, optional
        Animation frame of a sequence scene (the worker renders ``scene.at_frame(frame)``); None: still.
    sequence : str, optional
        The sequence's scene name when ``frame`` is set.
    preset : str
        The named preset the knobs came from (``default``, ``paper``, ``tuned``...), ``""`` for a
        plain sweep point.  A label only: not part of the job's id.
    preset_aliases : tuple of str
        The other presets whose knobs are exactly this job's (it stands for them too; results column
        :data:`PRESET_ALIASES_COLUMN`, comma-separated).  Not part of the id.
    camera : dict, optional
        The run config's ``[scenes.camera]`` replacing the scene's camera (the worker reloads the
        scene with it); part of the id through ``scene_hash``, which covers the camera.
    """

    job_id: str
    scene: str
    scene_key: str
    scene_source: str
    size: tuple[int, int]
    scene_hash: str
    renderer: str
    knobs: dict
    reference: dict
    comparison: dict
    frame: int | None = None
    sequence: str | None = None
    preset: str = ""
    preset_aliases: tuple = ()  # other presets with exactly these knobs (RendererSpec.aliases); not in the id
    camera: dict | None = None

    def to_dict(self) -> dict:
        d = asdict(self)
        d["size"] = list(self.size)
        return d


def job_hash(*, scene_hash: str, renderer: str, knobs: dict, size: tuple[int, int],
             reference: dict, comparison: dict, frame: int | None = None) -> str:
    """sha256 (first :data:`HASH_LENGTH` hex digits) of the job's identity, as canonical JSON.

    ``frame`` (a sequence frame's index) is part of the identity only when given, so the
    ids of still-scene jobs are unchanged by it.
    """
    ident = {
        "schema": JOB_SCHEMA,
        "scene": scene_hash,
        "renderer": renderer,
        "knobs": knobs,
        "size": list(size),
        "reference": {k: reference[k] for k in ("spp", "seed", "variant")},
        "comparison": comparison,
    }
    if frame is not None:
        ident["frame"] = int(frame)
    blob = json.dumps(ident, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()[:HASH_LENGTH]


def expand_jobs(config: RunConfig, scenes: list[PlannedScene]) -> list[JobSpec]:
    """Every job of the run, scene by scene, renderer by renderer, in config order."""
    comp = asdict(config.comparison)
    jobs: list[JobSpec] = []
    for ps in scenes:
        ref = asdict(config.reference_for(ps.spec))
        for rs in config.renderers:
            for i, knobs in enumerate(rs.configs):
                label = rs.labels[i] if i < len(rs.labels) else ""
                also = tuple(rs.aliases[i]) if i < len(rs.aliases) else ()
                h = job_hash(scene_hash=ps.content_hash, renderer=rs.name, knobs=knobs,
                             size=ps.spec.size, reference=ref, comparison=comp, frame=ps.frame)
                jobs.append(JobSpec(
                    job_id=f"{ps.key}-{safe_name(rs.name)}-{h}", scene=ps.name, scene_key=ps.key,
                    scene_source=ps.spec.source, size=tuple(ps.spec.size), scene_hash=ps.content_hash,
                    renderer=rs.name, knobs=dict(knobs), reference=ref, comparison=comp,
                    frame=ps.frame, sequence=ps.sequence, preset=label, preset_aliases=also,
                    camera=ps.spec.camera))
    return jobs
