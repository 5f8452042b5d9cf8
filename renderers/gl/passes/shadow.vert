#version 450 core
// Light-view shadow map: linear light depth (world units).
uniform mat4 u_light_view;
uniform mat4 u_light_proj;
in vec3 in_position;
in vec2 in_uv;
out vec3 v_view;
out vec2 v_uv;
void main() {
    vec4 pv = u_light_view * vec4(in_position, 1.0);
    v_view = pv.xyz;
    v_uv = in_uv;
    gl_Position = u_light_proj * pv;
}
