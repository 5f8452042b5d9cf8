#version 450 core
// Voxelization: pass world positions through; the geometry shader projects each triangle.
in vec3 in_position;
in vec2 in_uv;
out vec3 v_world;
out vec2 v_uv;
void main() {
    v_world = in_position;
    v_uv = in_uv;
    gl_Position = vec4(in_position, 1.0);
}
