#version 450 core
// Attachments (all RGBA32F), see renderers/gl/passes/gbuffer.py:
//   0 position: world xyz, w = 1 covered (0 = background)
//   1 normal:   unit SHADING normal (interpolated vertex normal, geometric orientation kept), w = material id
//   2 albedo:   linear albedo rgb, w = glossy weight
//   3 geometry: unit GEOMETRIC normal (winding orientation), w = glossy alpha
#include "material.glsl"
in vec3 v_position;
in vec3 v_normal;
in vec2 v_uv;
layout(location = 0) out vec4 o_position;
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec4 o_albedo;
layout(location = 3) out vec4 o_geometry;
void main() {
    if (material_cut(v_uv)) discard;
    // cross(dp/dx, dp/dy) points towards the viewer; the winding normal does so only for front faces
    vec3 c = normalize(cross(dFdx(v_position), dFdy(v_position)));
    vec3 ng = gl_FrontFacing ? c : -c;
    o_position = vec4(v_position, 1.0);
    o_normal = vec4(normalize(v_normal), float(u_material_id));
    o_albedo = vec4(material_albedo(v_uv), u_glossy_weight);
    o_geometry = vec4(ng, u_glossy_alpha);
}
