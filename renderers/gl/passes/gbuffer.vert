#version 450 core
// Camera G-buffer: world-space attributes of the visible surface.
uniform mat4 u_view_proj;   // world -> clip
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;
void main() {
    v_position = in_position;
    v_normal = in_normal;
    v_uv = in_uv;
    gl_Position = u_view_proj * vec4(in_position, 1.0);
}
