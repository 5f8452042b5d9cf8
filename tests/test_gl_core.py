"""GL core: context, shader loader, resources, passes, GLRenderer hook, CLI render."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from renderers.gl.base import GLRenderer, check_size
from renderers.gl.context import GLContext
from renderers.gl.direct import DirectRenderer
from renderers.gl.errors import GLResourceError, GLUnavailableError, ShaderCompileError
from renderers.gl.shaders import load_program, preprocess
from renderers.gl.timing import PassTimer
from scenes import load_scene
from scenes.model import Camera, DirectionalLight, Material, Mesh, Scene, Texture

SIZE = (64, 48)


@pytest.fixture(scope="module")
def gl():
    return GLContext.shared()


@pytest.fixture(scope="module")
def cornell():
    return load_scene("cornell", size=SIZE)


@pytest.fixture()
def renderer(gl):
    r = DirectRenderer(gl)
    yield r
    r.close()


# -- context ---------------------------------------------------------------------------------------

def test_shared_context_is_created_once(gl):
    assert GLContext.shared() is gl
    assert gl.renderer_string and gl.renderer_string != "unknown"
    assert gl.max_texture_size >= 4096


def test_missing_egl_names_debian_packages(monkeypatch):
    import moderngl

    def boom(**kw):
        raise OSError("libEGL.so.1: cannot open shared object file: No such file or directory")

    monkeypatch.setattr(moderngl, "create_standalone_context", boom)
    with pytest.raises(GLUnavailableError) as ei:
        GLContext()
    msg = str(ei.value)
    for pkg in ("libegl1", "libegl-mesa0", "libgl1-mesa-dri"):
        assert pkg in msg
    assert "libEGL.so.1" in msg


@pytest.mark.parametrize("reason", ["eglCreateContext failed (0x3009)",
                                    "Requested OpenGL version 450, got version 420"])
@pytest.mark.parametrize("override", [None, "3.3"])
def test_no_45_context_names_the_driver_and_the_mesa_override(monkeypatch, reason, override):
    """EGL and Mesa are there but the context is refused (EGL_BAD_MATCH, or an older version comes back):
    no install advice; a MESA_*_OVERRIDE that is set is named, with the fix to unset it."""
    import moderngl

    from renderers.gl.errors import MESA_OVERRIDE_VARS

    def refuse(**kw):
        raise Exception(reason)

    for var in MESA_OVERRIDE_VARS:
        monkeypatch.delenv(var, raising=False)
    if override is not None:
        monkeypatch.setenv("MESA_GL_VERSION_OVERRIDE", override)
    monkeypatch.setattr(moderngl, "create_standalone_context", refuse)
    with pytest.raises(GLUnavailableError) as ei:
        GLContext()
    msg = str(ei.value)
    assert reason in msg and "cannot offer an OpenGL 4.5 core context" in msg, msg
    assert "apt-get" not in msg and not ei.value.missing, msg
    if override is None:
        assert "MESA_GL_VERSION_OVERRIDE" not in msg and ei.value.overrides == {}
    else:
        assert f"MESA_GL_VERSION_OVERRIDE={override}" in msg and "unset MESA_GL_VERSION_OVERRIDE" in msg, msg
        assert ei.value.overrides == {"MESA_GL_VERSION_OVERRIDE": override}


# -- shader loader ---------------------------------------------------------------------------------

def _write(path, text):
    path.write_text(text)
    return path


def test_include_resolution_and_guard(tmp_path):
    _write(tmp_path / "a.glsl", "float fa() { return 1.0; }\n")
    _write(tmp_path / "b.glsl", '#include "a.glsl"\nfloat fb() { return fa() + 1.0; }\n')
    top = _write(tmp_path / "top.frag", '#version 450 core\n#include "a.glsl"\n#include "b.glsl"\n'
                 '#include "common.glsl"\nout vec4 o;\nvoid main() { o = vec4(fb() * PI); }\n')
    src, files = preprocess(top, defines={"N": 3})
    assert src.count("float fa()") == 1          # included once although included twice
    assert src.splitlines()[0].startswith("#version")
    assert "#define N 3" in src.splitlines()[1]
    assert [f.split("/")[-1] for f in files] == ["top.frag", "a.glsl", "b.glsl", "common.glsl"]


def test_compile_error_names_included_file_and_line(gl, tmp_path):
    _write(tmp_path / "helper.glsl", "// line 1\n// line 2\nfloat h() { return undeclared_thing; }\n")
    frag = _write(tmp_path / "main.frag", '#version 450 core\n#include "helper.glsl"\nout vec4 o;\n'
                  "void main() { o = vec4(h()); }\n")
    vert = _write(tmp_path / "v.vert", "#version 450 core\nvoid main() { gl_Position = vec4(0.0); }\n")
    with pytest.raises(ShaderCompileError) as ei:
        load_program(gl.ctx, vertex=vert, fragment=frag)
    assert ei.value.file.endswith("helper.glsl")
    assert ei.value.line == 3
    assert "helper.glsl:3" in str(ei.value)


def test_compile_error_in_top_file_after_include(gl, tmp_path):
    _write(tmp_path / "ok.glsl", "float ok() { return 1.0; }\n// two\n// three\n")
    frag = _write(tmp_path / "top.frag", '#version 450 core\n#include "ok.glsl"\nout vec4 o;\n'
                  "void main() {\n  o = vec4(ok()) + nope;\n}\n")
    vert = _write(tmp_path / "v.vert", "#version 450 core\nvoid main() { gl_Position = vec4(0.0); }\n")
    with pytest.raises(ShaderCompileError) as ei:
        load_program(gl.ctx, vertex=vert, fragment=frag)
    assert ei.value.file.endswith("top.frag") and ei.value.line == 5


def test_missing_include_is_reported(tmp_path):
    top = _write(tmp_path / "t.frag", '#version 450 core\n#include "nowhere.glsl"\n')
    with pytest.raises(ShaderCompileError, match="nowhere.glsl"):
        preprocess(top)


# -- frame -----------------------------------------------------------------------------------------

def test_render_is_deterministic_and_leaks_nothing(renderer, cornell):
    f1 = renderer.render(cornell)
    n1 = renderer.objects.live_count()
    f2 = renderer.render(cornell)
    assert renderer.objects.live_count() == n1
    for c in ("direct", "indirect", "total"):
        assert np.array_equal(f1.images[c], f2.images[c])
    # another size reallocates targets, then back: same count again
    renderer.render(cornell.with_camera(cornell.camera.with_size(32, 32)))
    renderer.render(cornell)
    assert renderer.objects.live_count() == n1
    renderer.close()
    assert renderer.objects.live_count() == 0


def test_frame_contents(renderer, cornell):
    f = renderer.render(cornell)
    h, w = SIZE[1], SIZE[0]
    assert f.shape == (h, w)
    assert f.renderer == "direct" and f.device == renderer.gl.renderer_string
    for k in ("upload", "shadow", "gbuffer", "direct"):
        assert f.timings_ms[k] > 0.0
    assert set(DirectRenderer.Config.knobs()) <= set(f.config)
    # scene: 34 triangles; the G-buffers alone hold 4 RGBA32F targets at 2x and 1x
    w2, h2 = 2 * SIZE[0], 2 * SIZE[1]
    assert f.stats["gpu_bytes"] > 4 * 16 * (w2 * h2 + SIZE[0] * SIZE[1])
    assert f.stats["scene_gpu_bytes"] == sum(m.positions.shape[0] * 32 + m.faces.size * 4 for m in cornell.meshes)
    assert np.all(f.images["indirect"] == 0)
    assert np.array_equal(f.images["total"], f.images["direct"])
    d = f.images["direct"]
    assert np.isfinite(d).all() and d.min() >= 0 and d.max() > 0.05


def test_image_orientation_row0_is_top(renderer, cornell):
    d = renderer.render(cornell, config={"supersample": 1}).images["direct"]
    h, w = d.shape[:2]
    # red wall is at x=-1: the left image columns are red-dominated, the right ones green
    left, right = d[:, : w // 8].reshape(-1, 3).sum(0), d[:, -w // 8:].reshape(-1, 3).sum(0)
    assert left[0] > 3 * left[1] and right[1] > 2 * right[0]
    # the spot points down from the ceiling: the ceiling (top rows) is unlit, the floor (bottom) lit
    assert d[:2].max() == 0.0
    assert d[-3:].mean() > 0.01


def _quad_scene(texture: np.ndarray, *, alpha=None) -> Scene:
    # unit quad at z=0 facing +z, uv v=0 at the TOP (y=+1)
    p = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    n = np.tile(np.float32([0, 0, 1]), (4, 1))
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)
    f = np.array([[0, 1, 2], [2, 3, 0]], np.uint32)
    mat = Material("tex", albedo=(0.5, 0.5, 0.5), albedo_texture=Texture("t", texture),
                   alpha_mask=None if alpha is None else Texture("a", alpha), alpha_cutoff=0.5)
    mesh = Mesh("quad", p, n, uv, f, np.zeros(2, np.int32))
    cam = Camera((0.0, 0.0, 3.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 60.0, 32, 32)
    return Scene("quad", (mesh,), (mat,), DirectionalLight((0.0, 0.0, -1.0), (1.0, 1.0, 1.0)), cam)


def test_texture_orientation_and_albedo(renderer):
    tex = np.zeros((8, 8, 3), np.float32)
    tex[:4] = (0.8, 0.0, 0.0)   # top rows red
    tex[4:] = (0.0, 0.6, 0.0)   # bottom rows green
    d = renderer.render(_quad_scene(tex), config={"supersample": 1}).images["direct"]
    # facing directional light, E = 1: L = albedo / pi (cos 1)
    top, bottom = d[12, 16], d[19, 16]
    assert top[0] == pytest.approx(0.8 / np.pi, rel=2e-3) and top[1] == pytest.approx(0.0, abs=1e-4)
    assert bottom[1] == pytest.approx(0.6 / np.pi, rel=2e-3) and bottom[0] == pytest.approx(0.0, abs=1e-4)


def test_alpha_mask_cuts_geometry(renderer):
    tex = np.full((8, 8, 3), 0.5, np.float32)
    alpha = np.ones((8, 8), np.float32)
    alpha[:, :4] = 0.0    # left half cut out
    d = renderer.render(_quad_scene(tex, alpha=alpha), config={"supersample": 1}).images["direct"]
    assert d[16, 12].max() == 0.0
    assert d[16, 20, 0] == pytest.approx(0.5 / np.pi, rel=2e-3)


def _striped_quad(theta_deg: float, *, n: int = 1024, period: int = 16) -> Scene:
    # the unit quad of _quad_scene with rows of 0.8 / 0.2 albedo (period texels, mean 0.5), lit by a
    # directional light theta_deg from its normal, tilted about y: the light sees x foreshortened by cos
    tex = np.full((n, n, 3), 0.2, np.float32)
    tex[(np.arange(n) // (period // 2)) % 2 == 0] = 0.8
    s = _quad_scene(tex)
    t = np.radians(theta_deg)
    return dataclasses.replace(s, light=DirectionalLight((float(np.sin(t)), 0.0, -float(np.cos(t))), (1.0, 1.0, 1.0)))


def test_light_view_samples_albedo_isotropically_and_keeps_its_mean(gl):
    """Light-space maps sample albedo with an isotropic trilinear sampler (resources.VIEWS): the texels
    still hold the footprint's mean albedo (known truth 0.5 of the stripes), and at grazing incidence
    the stripes the light's footprint spans are averaged (with the camera's 16x anisotropic filter they
    survive, std 0.19); the camera's view is untouched by a light-space draw."""
    from renderers.gl import resources
    from renderers.lrsm.renderer import LRSMRenderer

    r = LRSMRenderer(gl)
    d = DirectRenderer(gl)
    try:
        camera_before = d.render(_striped_quad(0.0), config={"supersample": 1}).images["direct"]
        spread = {}
        for theta in (0.0, 60.0, 84.0):
            r.render(_striped_quad(theta), config={"layers": 1, "rsm_size": 256})
            layer = r.last_rsm.read_layer(0)
            full = layer["coverage"] > 0.99
            albedo = layer["flux"][..., 0][full] * np.pi / np.cos(np.radians(theta))  # E = 1: L = a E cos / pi
            assert full.sum() > 5000
            assert albedo.mean() == pytest.approx(0.5, rel=3e-3), theta
            spread[theta] = albedo.std()
        assert spread[84.0] < 0.01          # footprint 10x longer along x than y: averaged
        assert spread[0.0] > 0.1            # not a blur: an isotropic footprint keeps what it resolves
        camera_after = d.render(_striped_quad(0.0), config={"supersample": 1}).images["direct"]
        np.testing.assert_array_equal(camera_before, camera_after)
        with pytest.raises(ValueError, match="view must be one of"):
            r.resources.draw(None, view="sideways")
        assert resources.VIEWS == ("camera", "light")
    finally:
        r.close()
        d.close()


def test_resources_reupload_only_changed_meshes(renderer, cornell):
    renderer.render(cornell)
    n = renderer.resources.uploads
    renderer.render(cornell)
    assert renderer.resources.uploads == n
    shift = np.eye(4)
    shift[0, 3] = 0.01
    moved = dataclasses.replace(cornell, meshes=(cornell.meshes[0].transformed(shift),) + cornell.meshes[1:])
    live = renderer.objects.live_count()
    renderer.render(moved)
    assert renderer.resources.uploads == n + 1
    assert renderer.objects.live_count() == live      # the old copy of the moved mesh was released


@pytest.mark.parametrize("size", [(0, 10), (-4, 10), (20000, 10), (9000, 10)])
def test_bad_sizes_rejected_before_gl(renderer, cornell, size):
    before = renderer.objects.live_count()
    cam = dataclasses.replace(cornell.camera, width=size[0], height=size[1])
    with pytest.raises(GLResourceError, match="size"):
        renderer.render(cornell.with_camera(cam))
    assert renderer.objects.live_count() == before


def test_check_size_considers_supersample():
    check_size(4096, 4096, 4, 16384)
    with pytest.raises(GLResourceError, match="supersample 4"):
        check_size(4097, 10, 4, 16384)


def test_pcf_softens_only_shadow_edges(renderer, cornell):
    hard = renderer.render(cornell, config={"shadow": "hard"}).images["direct"]
    soft = renderer.render(cornell, config={"shadow": "pcf", "pcf_radius": 2.0}).images["direct"]
    diff = np.abs(hard - soft).max(axis=2)
    assert diff.max() > 0.01                     # the shadow boundaries changed
    assert (diff > 1e-4).mean() < 0.15           # ... but not the lit or shadowed interiors


def test_pass_timer_accumulates(gl):
    t = PassTimer(gl, mode="finish")
    for _ in range(2):
        with t("a"):
            gl.ctx.finish()
    t.add("cpu", 2.0)
    r = t.results()
    assert r["a"] > 0 and r["cpu"] == 2.0


class _ConstIndirect(GLRenderer):
    name = "const-indirect"

    def __init__(self, gl_context, *, as_texture: bool):
        super().__init__(gl_context)
        self.as_texture = as_texture
        self.seen = None

    def _indirect(self, inputs):
        self.seen = inputs
        w, h = inputs.width, inputs.height
        img = np.zeros((h, w, 3), np.float32)
        img[0, :] = (0.25, 0.5, 1.0)    # top row
        if not self.as_texture:
            return img
        with inputs.timer("const"):
            tex = inputs.objects.texture((w, h), 4, np.concatenate([img[::-1], np.ones((h, w, 1), np.float32)],
                                                                    axis=2).tobytes(), dtype="f4")
        self._tex = tex
        return tex


@pytest.mark.parametrize("as_texture", [False, True])
def test_indirect_hook_composes_total(gl, cornell, as_texture):
    with _ConstIndirect(gl, as_texture=as_texture) as r:
        f = r.render(cornell)
        inp = r.seen
        assert (inp.gbuffer.width, inp.gbuffer.height) == SIZE
        assert (inp.gbuffer_ss.width, inp.gbuffer_ss.height) == (2 * SIZE[0], 2 * SIZE[1])
        assert inp.shadow.light.view.shape == (4, 4) and not inp.shadow.light.ortho
        pos = inp.gbuffer.read("position")
        assert pos.shape == (SIZE[1], SIZE[0], 4) and pos[..., 3].max() == 1.0
        assert np.allclose(f.images["indirect"][0], (0.25, 0.5, 1.0))
        assert np.all(f.images["indirect"][1:] == 0)
        assert np.allclose(f.images["total"], f.images["direct"] + f.images["indirect"])
        if as_texture:
            assert f.timings_ms["const"] > 0


# -- CLI -------------------------------------------------------------------------------------------

def test_cli_render_writes_components(tmp_path):
    from harness.cli import main
    from harness.imageio import read_exr

    out = tmp_path / "r"
    rc = main(["render", "--scene", "cornell", "--renderer", "direct", "--size", "40x30", "--out", str(out),
               "--set", "supersample=1", "--set", "shadow_map_size=512"])
    assert rc == 0
    for c in ("direct", "indirect", "total"):
        assert (out / f"{c}.png").is_file()
        assert read_exr(out / f"{c}.exr").shape == (30, 40, 3)
    meta = json.loads((out / "frame.json").read_text())
    assert meta["config"]["supersample"] == 1 and meta["config"]["shadow_map_size"] == 512
    assert meta["renderer"] == "direct" and meta["timings_ms"]["direct"] > 0


def test_cli_render_rejects_unknown_knob(tmp_path, capsys):
    from harness.cli import main

    rc = main(["render", "--scene", "cornell", "--size", "40x30", "--out", str(tmp_path), "--set", "supersampel=2"])
    assert rc == 2
    assert "did you mean 'supersample'" in capsys.readouterr().err


def test_cli_render_names_the_flag_of_an_unknown_renderer(tmp_path, capsys):
    from harness.cli import main

    rc = main(["render", "--scene", "cornell", "--renderer", "lrsn", "--size", "40x30", "--out", str(tmp_path)])
    assert rc == 2
    err = capsys.readouterr().err
    assert "--renderer: unknown renderer 'lrsn'; did you mean 'lrsm'?" in err


def test_cli_render_rejects_oversized_image(tmp_path, capsys):
    from harness.cli import main

    with pytest.raises(SystemExit) as exc:  # above the one size cap of every entry point (scenes.loader.MAX_SIZE)
        main(["render", "--scene", "cornell", "--size", "9000x100", "--out", str(tmp_path)])
    assert exc.value.code == 2 and "largest accepted side 8192" in capsys.readouterr().err
    # within the cap, but supersampled past the GL texture limit (16384 on llvmpipe): the GL check names it
    from renderers.gl.context import GLContext

    if 8000 * 4 <= GLContext.shared().max_texture_size:
        pytest.skip("this GL's texture limit holds 8000 x supersample 4: the GL check is unreachable below the cap")
    rc = main(["render", "--scene", "cornell", "--size", "8000x100", "--set", "supersample=4", "--out", str(tmp_path)])
    assert rc == 2
    assert "GL_MAX_TEXTURE_SIZE" in capsys.readouterr().err


@dataclasses.dataclass(frozen=True)
class _DebugConfig(DirectRenderer.Config):
    debug_dir: str = ""


class _DebugRenderer(DirectRenderer):
    """A direct renderer with a ``debug_dir`` knob that writes a marker file there."""

    name = "dbg"
    Config = _DebugConfig

    def __init__(self):
        super().__init__(GLContext.shared())

    def _indirect(self, inputs):
        if inputs.config.debug_dir:
            from pathlib import Path

            Path(inputs.config.debug_dir).mkdir(parents=True, exist_ok=True)
            (Path(inputs.config.debug_dir) / "marker.txt").write_text("debug")
        return None


def test_cli_render_passes_debug_dir(tmp_path, monkeypatch):
    from harness.cli import main
    from renderers import registry

    monkeypatch.setitem(registry.RENDERERS, "dbg", "test_gl_core:_DebugRenderer")
    rc = main(["render", "--scene", "cornell", "--renderer", "dbg", "--size", "32x24", "--out", str(tmp_path / "o"),
               "--debug", "dbg"])  # relative to --out: debug views stay inside the output folder
    assert rc == 0
    dbg = (tmp_path / "o" / "dbg").resolve()
    assert (dbg / "marker.txt").read_text() == "debug"
    assert json.loads((tmp_path / "o" / "frame.json").read_text())["config"]["debug_dir"] == str(dbg)
    rc = main(["render", "--scene", "cornell", "--renderer", "dbg", "--size", "32x24", "--out", str(tmp_path / "o"),
               "--debug", str(tmp_path / "elsewhere")])
    assert rc == 2 and not (tmp_path / "elsewhere").exists()


def test_cli_parity_writes_results(tmp_path, reference_cache, capsys):
    from harness.cli import main

    out = tmp_path / "p"
    rc = main(["parity", "--scene", "cornell", "--size", "96x96", "--spp", "16", "--out", str(out)])
    text = capsys.readouterr().out
    res = json.loads((out / "parity.json").read_text())["results"][0]
    assert res["scene"] == "cornell" and res["width"] == 96 and res["spp"] == 16
    assert rc == (0 if res["passed"] else 1)
    assert res["passed"], text
    for f in ("gl_direct.exr", "ref_direct.exr", "absdiff.png", "edge_mask.png"):
        assert (out / "cornell" / f).is_file()
    assert "ssim_masked" in text and "PASS" in text
