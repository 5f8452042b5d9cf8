"""Scene upload: one interleaved VBO + material-sorted IBO per mesh, textures with mipmaps.

:class:`SceneResources` is reusable across frames: :meth:`SceneResources.sync`
re-uploads only meshes whose digest changed and textures that are new, so
moving objects (issue 9) cost one mesh upload.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenes.model import Material, Mesh, Scene, Texture

from .objects import GLObjects, nbytes

__all__ = ["SceneResources", "DrawBatch", "MATERIAL_TEXTURE_UNITS", "VERTEX_FORMAT", "VERTEX_ATTRIBUTES", "VIEWS"]

#: Interleaved vertex layout of every scene VBO: position (3 f32), normal (3 f32), uv (2 f32).
VERTEX_FORMAT = "3f 3f 2f"
#: Attribute names a scene-drawing vertex shader declares, in VERTEX_FORMAT order.
VERTEX_ATTRIBUTES = ("in_position", "in_normal", "in_uv")
#: Texture units used by :meth:`SceneResources.draw` for (albedo texture, alpha mask).
MATERIAL_TEXTURE_UNITS = (0, 1)
#: Maximum texture anisotropy requested (clamped to the implementation's limit) for the camera's views.
MAX_ANISOTROPY = 16.0
#: What :meth:`SceneResources.draw` renders for: ``"camera"`` samples albedo textures with their own
#: anisotropic trilinear filter (the image the user sees); ``"light"`` (the light-space maps: RSM flux
#: map, layered RSM) with an isotropic trilinear sampler.  A light-space texel is only ever re-filtered
#: downstream (box mips, voxel sums, area-weighted samples), so its albedo needs the footprint's mean,
#: not the anisotropic detail; on llvmpipe 16x anisotropic lookups cost Sponza's layered RSM 402 -> 250 ms
#: and VCT's inject 194 -> 124 ms (320x180, docs/ARCHITECTURE.md).
VIEWS = ("camera", "light")


@dataclass
class DrawBatch:
    """Triangles of one mesh with one material: ``first``/``count`` in triangles of the mesh's IBO."""

    mesh_index: int
    material_id: int
    first: int
    count: int


class _MeshGPU:
    def __init__(self, objs: GLObjects, mesh: Mesh):
        self.digest = mesh.digest()
        order = np.argsort(mesh.material_ids, kind="stable")
        faces = np.ascontiguousarray(mesh.faces[order], dtype=np.uint32)
        mids = mesh.material_ids[order]
        verts = np.concatenate([mesh.positions, mesh.normals, mesh.uvs], axis=1).astype(np.float32)
        self.vbo = objs.buffer(np.ascontiguousarray(verts).tobytes())
        self.ibo = objs.buffer(faces.tobytes())
        self.groups: list[tuple[int, int, int]] = []
        if len(mids):
            cuts = np.flatnonzero(np.diff(mids)) + 1
            starts = np.r_[0, cuts]
            ends = np.r_[cuts, len(mids)]
            self.groups = [(int(mids[s]), int(s), int(e - s)) for s, e in zip(starts, ends)]
        self.vaos: dict[int, object] = {}

    def release(self, objs: GLObjects):
        for v in self.vaos.values():
            objs.release(v)
        objs.release(self.vbo)
        objs.release(self.ibo)


class SceneResources:
    """GPU copy of a scene's meshes and materials.

    Parameters
    ----------
    gl : GLContext
        Context to upload into.
    objects : GLObjects
        Owner of the created GL objects (the renderer's).

    Attributes
    ----------
    batches : list of DrawBatch
        One per (mesh, material) group, in draw order.
    materials : tuple of Material
        The scene's materials (index = material id).
    """

    def __init__(self, gl, *, objects: GLObjects):
        self.gl = gl
        self.objs = objects
        self._meshes: list[_MeshGPU] = []
        self._textures: dict[int, tuple[Texture, object]] = {}  # id(Texture) -> (Texture kept alive, GL texture)
        self.materials: tuple[Material, ...] = ()
        self.batches: list[DrawBatch] = []
        self.bounds = (np.zeros(3), np.zeros(3))
        self.uploads = 0  # number of mesh uploads so far (for tests / stats)
        self.triangles_drawn = 0  # scene triangles submitted by draw() since the last reset (work counters)
        self._light_sampler = None  # isotropic trilinear sampler of view="light", made on first use

    # -- upload -----------------------------------------------------------------------------------
    def sync(self, scene: Scene) -> None:
        """Make the GPU copy match ``scene`` (re-uploads changed meshes and new textures only)."""
        old: dict[str, list[_MeshGPU]] = {}
        for g in self._meshes:
            old.setdefault(g.digest, []).append(g)
        new: list[_MeshGPU] = []
        for mesh in scene.meshes:
            same = old.get(mesh.digest())
            if same:
                g = same.pop()
            else:
                g = _MeshGPU(self.objs, mesh)
                self.uploads += 1
            new.append(g)
        for gs in old.values():
            for g in gs:
                g.release(self.objs)
        self._meshes = new
        keep: dict[int, tuple[Texture, object]] = {}
        for mat in scene.materials:
            for tex, kind in ((mat.albedo_texture, "albedo"), (mat.alpha_mask, "alpha")):
                if tex is None:
                    continue
                key = id(tex)
                entry = self._textures.pop(key, None) or keep.get(key)
                if entry is None or entry[0] is not tex:
                    entry = (tex, self._upload_texture(tex, kind))
                keep[key] = entry
        for _, t in self._textures.values():
            self.objs.release(t)
        self._textures = keep
        self.materials = tuple(scene.materials)
        self.batches = [DrawBatch(i, mid, first, count) for i, g in enumerate(self._meshes) for mid, first, count in g.groups]
        self.bounds = scene.bounds()

    def _upload_texture(self, tex: Texture, kind: str):
        import moderngl

        h, w, c = tex.shape
        data = tex.data.reshape(h, w, c)
        if kind == "albedo":
            rgba = np.ones((h, w, 4), dtype=np.float16)
            rgba[..., :3] = data[..., :3].astype(np.float16)
            t = self.objs.texture((w, h), 4, rgba.tobytes(), dtype="f2")
        else:
            t = self.objs.texture((w, h), 1, np.ascontiguousarray(data[..., 0], dtype=np.float16).tobytes(), dtype="f2")
        # rows are uploaded in order: texture row 0 (t = 0) is image row 0 (top), matching uv v = 0 = top
        t.repeat_x = t.repeat_y = True
        if kind == "albedo":
            t.build_mipmaps()
            t.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            t.anisotropy = min(MAX_ANISOTROPY, self.gl.max_anisotropy)
        else:
            # alpha test on the NEAREST level-0 texel: exactly Mitsuba's mask (opacity binarised at the
            # cut-off, 'nearest' lookup, see renderers/mitsuba/scene_builder.py), per sample
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return t

    def texture_for(self, tex: Texture | None):
        """The GL texture uploaded for a scene :class:`Texture` (or None)."""
        return None if tex is None else self._textures[id(tex)][1]

    # -- drawing ----------------------------------------------------------------------------------
    def vao(self, program, mesh_index: int):
        """The (cached) vertex array binding mesh ``mesh_index`` to ``program``.

        The program's vertex shader must declare the attributes of :data:`VERTEX_ATTRIBUTES`
        it uses (unused ones are skipped).
        """
        g = self._meshes[mesh_index]
        key = program.glo
        v = g.vaos.get(key)
        if v is None:
            names = [n if n in program else None for n in VERTEX_ATTRIBUTES]
            fmt_parts = VERTEX_FORMAT.split()
            # unused attributes become padding ("3f" -> "3x4")
            fmt = " ".join(p if n else f"{p[0]}x4" for p, n in zip(fmt_parts, names))
            attrs = [n for n in names if n]
            v = self.objs.vertex_array(program, [(g.vbo, fmt, *attrs)], index_buffer=g.ibo, index_element_size=4)
            g.vaos[key] = v
        return v

    def forget_program(self, program) -> None:
        """Release the vertex arrays made for ``program`` (call before releasing the program)."""
        for g in self._meshes:
            v = g.vaos.pop(program.glo, None)
            self.objs.release(v)

    def draw(self, program, *, materials: bool = True, batches=None, view: str = "camera") -> None:
        """Draw the scene's triangles with ``program``.

        Parameters
        ----------
        program : moderngl.Program
            Uses ``in_position`` [, ``in_normal``, ``in_uv``] and optionally the uniforms of
            ``glsl/material.glsl``, which are set per batch when present.
        materials : bool, keyword-only
            Set material uniforms and bind textures to :data:`MATERIAL_TEXTURE_UNITS`.
        batches : iterable of DrawBatch, keyword-only
            Subset to draw (default: all).
        view : {'camera', 'light'}, keyword-only
            ``'light'`` for a light-space map: albedo textures are sampled isotropically (:data:`VIEWS`).
        """
        import moderngl

        if view not in VIEWS:
            raise ValueError(f"SceneResources.draw: view must be one of {VIEWS}, got {view!r}")
        ua, um = MATERIAL_TEXTURE_UNITS
        sampler = self._sampler_for(view) if materials else None
        for b in (self.batches if batches is None else batches):
            if materials:
                m = self.materials[b.material_id]
                at = self.texture_for(m.albedo_texture)
                mt = self.texture_for(m.alpha_mask)
                _set(program, "u_albedo", tuple(m.albedo))
                _set(program, "u_has_albedo_tex", at is not None)
                _set(program, "u_has_alpha_tex", mt is not None)
                _set(program, "u_alpha_cutoff", float(m.alpha_cutoff))
                _set(program, "u_glossy_weight", float(m.glossy_weight))
                _set(program, "u_glossy_alpha", float(m.glossy_alpha))
                _set(program, "u_material_id", int(b.material_id))
                _set(program, "u_albedo_tex", ua)
                _set(program, "u_alpha_tex", um)
                if at is not None:
                    at.use(location=ua)
                if mt is not None:
                    mt.use(location=um)
            self.vao(program, b.mesh_index).render(moderngl.TRIANGLES, vertices=3 * b.count, first=3 * b.first)
            self.triangles_drawn += int(b.count)
        if sampler is not None:
            sampler.clear(location=ua)

    def _sampler_for(self, view: str):
        """The sampler bound over the albedo unit for ``view`` (None: the texture's own parameters)."""
        import moderngl

        if view == "camera":
            return None
        if self._light_sampler is None:
            self._light_sampler = self.objs.sampler(repeat_x=True, repeat_y=True, anisotropy=1.0,
                                                    filter=(moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR))
        self._light_sampler.use(location=MATERIAL_TEXTURE_UNITS[0])
        return self._light_sampler

    def gpu_bytes(self) -> int:
        """Bytes of vertex, index and texture data uploaded."""
        total = sum(g.vbo.size + g.ibo.size for g in self._meshes)
        return int(total + sum(nbytes(t) for _, t in self._textures.values()))

    def release(self) -> None:
        """Release every GL object of the scene copy.  Idempotent."""
        for g in self._meshes:
            g.release(self.objs)
        for _, t in self._textures.values():
            self.objs.release(t)
        self.objs.release(self._light_sampler)
        self._meshes, self._textures, self.batches = [], {}, []
        self._light_sampler = None


def _set(program, name, value):
    if name in program:
        program[name].value = value
