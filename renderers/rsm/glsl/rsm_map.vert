#version 450 core
// Reflective shadow map: scene seen from the light (renderers/rsm/passes/rsm_map.py).
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
uniform mat4 u_rsm_view_proj;   // world -> light clip
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
void main() {
    v_world = in_position;
    v_normal = in_normal;
    v_uv = in_uv;
    gl_Position = u_rsm_view_proj * vec4(in_position, 1.0);
}
