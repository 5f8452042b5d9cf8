#version 450 core
// Guide of the bilateral blur (lrsm_blur.frag), written once per frame so each blur tap reads one texel
// for its weights instead of two: xyz = the G-buffer's shading normal as stored, w = the camera
// distance of the pixel's surface, or -1 where no surface was hit.
#include "counters.glsl"
in vec2 v_uv;
layout(location = 0) out vec4 o_guide;

uniform sampler2D u_g_position;   // xyz world, w coverage
uniform sampler2D u_g_normal;
uniform vec3 u_camera_position;

void main() {
    COUNTERS_BEGIN();
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 p = texelFetch(u_g_position, px, 0);
    COUNT_GBUFFER(1);
    if (p.w <= 0.0) { o_guide = vec4(0.0, 0.0, 0.0, -1.0); COUNTERS_FLUSH(); return; }
    vec3 n = texelFetch(u_g_normal, px, 0).xyz;
    COUNT_GBUFFER(1);
    o_guide = vec4(n, distance(p.xyz, u_camera_position));
    COUNTERS_FLUSH();
}
