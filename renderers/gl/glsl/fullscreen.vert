#version 450 core
// Full-screen triangle without vertex buffers: draw 3 vertices with an empty VAO.
// v_uv: [0, 1]^2 over the viewport, (0, 0) = bottom-left (GL convention).
out vec2 v_uv;
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    v_uv = p;
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
