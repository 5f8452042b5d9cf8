"""Shader permutations (renderers/gl/variants.py, shaders.fold_constants): knob uniforms compiled as
constants give bit for bit the image of the uniform program, compile once per knob set, and a
mistyped name or an unrepresentable value is refused with the name in the message."""
from __future__ import annotations

import numpy as np
import pytest

from renderers.gl.context import GLContext
from renderers.gl.errors import ShaderCompileError
from renderers.gl.objects import GLObjects
from renderers.gl.shaders import fold_constants, load_program
from renderers.gl.variants import ProgramVariants, folding, folding_enabled, variant_key
from renderers.registry import create_renderer
from scenes import load_scene

SRC = """#version 450 core
uniform bool u_flag;   // a comment
uniform int u_mode;
uniform uint u_bits;
  uniform float u_gain;
uniform vec3 u_colour;
out vec4 o;
void main() { o = vec4(u_flag ? u_gain : float(u_mode), float(u_bits), 0.0, 1.0); }
"""


def test_fold_writes_typed_literals():
    out = fold_constants(SRC, {"u_flag": True, "u_mode": 3, "u_bits": 5, "u_gain": 2})
    assert "const bool u_flag = true;" in out
    assert "const int u_mode = 3;" in out
    assert "const uint u_bits = 5u;" in out
    assert "  const float u_gain = 2.0;" in out      # indentation kept, int value written as a float literal
    assert "uniform vec3 u_colour;" in out            # untouched
    assert out.count("uniform ") == 1                   # only u_colour is left a uniform
    assert fold_constants(SRC, {"u_gain": 1e-5}).count("const float u_gain = 1e-05;") == 1


def test_fold_rewrites_each_branch_of_a_conditional_declaration():
    src = "#ifdef A\nuniform int u_k;\n#else\nuniform int u_k;\n#endif\n"
    out = fold_constants(src, {"u_k": 4})
    assert out.count("const int u_k = 4;") == 2 and "uniform" not in out


@pytest.mark.parametrize("consts, words", [
    ({"u_flg": True}, ["u_flg", "check the name"]),             # mistyped: would leave u_flag unset
    ({"u_colour": 1.0}, ["u_colour"]),                          # not a scalar uniform
    ({"u_gain": float("nan")}, ["u_gain", "no literal"]),
    ({"u_mode": 1.5}, ["u_mode", "non-integer"]),
    ({"u_bits": -1}, ["u_bits", "negative"]),
    ({"u_flag": 2}, ["u_flag", "True/False"]),
])
def test_fold_refuses_bad_names_and_values(consts, words):
    with pytest.raises(ShaderCompileError) as ei:
        fold_constants(SRC, consts, where="x.frag")
    for w in words:
        assert w in str(ei.value)
    assert "x.frag" in str(ei.value)


def test_program_refuses_a_name_no_stage_declares(tmp_path):
    gl = GLContext.shared()
    v = tmp_path / "v.vert"
    v.write_text("#version 450 core\nuniform int u_n;\nvoid main() { gl_Position = vec4(float(u_n)); }\n")
    f = tmp_path / "f.frag"
    f.write_text(SRC)
    prog = load_program(gl.ctx, vertex=v, fragment=f, constants={"u_n": 2, "u_flag": True})  # one name per stage
    assert "u_n" not in prog and "u_flag" not in prog and "u_gain" in prog
    prog.release()
    with pytest.raises(ShaderCompileError, match="u_nope"):
        load_program(gl.ctx, vertex=v, fragment=f, constants={"u_nope": 1})


def test_variants_cache_and_evict(tmp_path):
    gl = GLContext.shared()
    objs = GLObjects(gl.ctx)
    made = []
    v = tmp_path / "v.vert"
    v.write_text("#version 450 core\nuniform int u_x;\nuniform bool u_y;\n"
                 "void main() { gl_Position = vec4(u_y ? float(u_x) : 0.0); }\n")

    def make(owner, consts, defines):
        made.append(consts)
        return (owner.track(load_program(gl.ctx, vertex=v, defines=defines, constants=consts)),)

    pv = ProgramVariants(objs, make, limit=2)
    a = pv.get({"u_x": 1, "u_y": True})
    assert pv.get({"u_y": True, "u_x": 1}) is a          # key ignores order
    pv.get({"u_x": 2, "u_y": True})
    pv.get({"u_x": 3, "u_y": True})                      # evicts u_x=1, releases its objects
    assert pv.compiled == 3 and len(pv) == 2 and objs.live_count() == 2
    assert made[0] == {"u_x": 1, "u_y": True}
    with folding(False):
        assert not folding_enabled()
        (prog,) = pv.get({"u_x": 9, "u_y": True})
        assert made[-1] == {}                            # unfolded: the program keeps its uniforms ...
        assert prog["u_x"].value == 9                     # ... and get() set their values
    assert folding_enabled()
    assert variant_key({"b": 1, "a": 2}) == (("a", 2), ("b", 1))
    objs.release_all()


# The knob sets exercise the folded branches: each technique's default and configurations that switch
# folded features on (solid, its slabs and folded slot rows, lit side, dither, jitter, backface for LRSM; opacity models, isotropic
# mips, no conservative raster for VCT; whole-map sampling for RSM).
CASES = [
    ("lrsm", {}),
    ("lrsm", {"solid": True, "lit_side": True, "mip_filter": "dither", "march_jitter": True,
              "backface_occlusion": True, "interleave": 2}),
    ("lrsm", {"g_form": "paper", "coverage": "light", "falloff": "linear", "step": 0.5, "overlap_layers": False,
              "lit_test": "shadow_map"}),
    # the solid's own slabs and its rows folded into the RSM pass (u_solid_slots), senders on the glossy floor
    ("lrsm", {"solid": True, "solid_slabs": 8, "solid_intervals": 1, "cones": 16, "aperture": 15.0}),
    ("vct", {}),
    ("vct", {"opacity_model": "projected_area", "opacity_interp": "opacity", "conservative": False,
             "grid_border": "clamp", "aniso_blend": "projected"}),
    ("vct", {"mipmap": "isotropic", "specular": False, "lod_bias": -1.0}),
    ("rsm", {}),
    ("rsm", {"sampling": "flux"}),
]


@pytest.mark.parametrize("technique, knobs", CASES, ids=[f"{t}-{i}" for i, (t, _) in enumerate(CASES)])
def test_folded_programs_render_the_same_image(technique, knobs):
    scene = load_scene("cornell-glossy", size=(48, 36))
    r = create_renderer(technique)
    try:
        folded = r.render(scene, config=knobs)
        with folding(False):
            plain = r.render(scene, config=knobs)
    finally:
        r.close()
    for name in ("indirect", "total"):
        a, b = folded.images[name], plain.images[name]
        assert float(np.abs(b).max()) > 0.0
        assert np.array_equal(a, b), f"{technique} {knobs}: {name} differs by {float(np.abs(a - b).max())}"


def test_glossy_mip_chain_is_skipped_only_where_no_glossy_sender_reads_it(monkeypatch):
    """Cornell has no glossy material: its glossy array's mip chain is not built, and the image is the one
    with the chain built (the gather never reads it); cornell-glossy builds it."""
    from renderers.lrsm.passes import layered_rsm as L

    calls = []
    orig = L.LayeredRSMPass.build_mipmaps

    def spy(rsm, *, glossy=True):
        calls.append(glossy)
        return orig(rsm, glossy=glossy)

    def forced(rsm, *, glossy=True):
        return orig(rsm, glossy=True)

    r = create_renderer("lrsm")
    try:
        monkeypatch.setattr(L.LayeredRSMPass, "build_mipmaps", staticmethod(spy))
        for name in ("cornell", "cornell-glossy"):
            r.render(load_scene(name, size=(48, 36)))
        assert calls == [False, True]
        scene = load_scene("cornell", size=(48, 36))
        skipped = r.render(scene).images["indirect"]
        monkeypatch.setattr(L.LayeredRSMPass, "build_mipmaps", staticmethod(forced))
        built = r.render(scene).images["indirect"]
    finally:
        r.close()
    assert skipped.max() > 0 and np.array_equal(skipped, built)


@pytest.mark.parametrize("technique, passes", [
    ("lrsm", {"gather_pass": "variants", "rsm_pass": "variants"}),
    ("vct", {"voxelize_pass": "variants", "inject_pass": "resolve_variants", "mipmap_pass": "variants",
             "trace_pass": "variants"}),
    ("rsm", {"gather_pass": "variants"}),
])
def test_every_technique_compiles_its_knobs_as_constants(technique, passes):
    """A like-for-like cost comparison needs every technique's knob-dependent passes folded: a peer left an
    uber-shader would pay on llvmpipe for code its knobs switch off (LRSM's frame was 1.4-1.7x)."""
    r = create_renderer(technique)
    try:
        r.render(load_scene("cornell", size=(32, 24)))
        for name, attr in passes.items():
            pv = getattr(getattr(r, name), attr)
            assert isinstance(pv, ProgramVariants) and pv.compiled >= 1, f"{technique}.{name}"
    finally:
        r.close()
