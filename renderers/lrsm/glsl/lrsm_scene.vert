#version 450 core
// Scene geometry seen from the light (histogram, depth and attribute passes of the layered RSM).
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;

uniform mat4 u_rsm_view;   // see lrsm_lightspace.glsl
uniform mat4 u_rsm_proj;

out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;

void main() {
    v_world = in_position;
    v_normal = in_normal;
    v_uv = in_uv;
    gl_Position = u_rsm_proj * (u_rsm_view * vec4(in_position, 1.0));
}
