#version 450 core
#include "material.glsl"
uniform int u_shadow_ortho;
uniform float u_shadow_near;
in vec3 v_view;
in vec2 v_uv;
layout(location = 0) out float o_depth;
void main() {
    if (material_cut(v_uv)) discard;
    o_depth = (u_shadow_ortho == 1) ? (-v_view.z - u_shadow_near) : -v_view.z;
}
