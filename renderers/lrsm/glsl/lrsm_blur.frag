#version 450 core
// Separable blur of the indirect image (the paper's remedy for striped artifacts); one axis per pass.
//   u_mode 0 ('gaussian'):  plain Gaussian, sigma = radius / 2, taps -radius..radius
//   u_tile k > 1 (interleaved sampling's tile filter, run at the gather resolution): instead of the Gaussian,
//       taps -k/2..k/2 weigh 1 except the two end taps of an even k, 0.5, so that along each axis each of the
//       k interleave phases gets the same weight (k = 2: 1/4, 1/2, 1/4); u_radius is k/2
//   u_mode 1 ('bilateral'): Gaussian (or tile weight) x depth weight x normal weight, so light does not bleed across
//       silhouettes and creases: w_z = exp(-(dz / (u_depth_sigma * z))^2) with dz the camera-distance
//       difference (relative to the centre's distance), w_n = max(dot(n, n_i), 0)^u_normal_power.
// Pixels with no surface are neither blurred nor used.  Normal and camera distance come from the guide
// (lrsm_blur_guide.frag: one texel per tap for the weights).
#include "counters.glsl"
in vec2 v_uv;
layout(location = 0) out vec4 o_color;

uniform sampler2D u_source;          // rgba32f indirect
uniform sampler2D u_guide;           // rgba32f: xyz normal, w camera distance (-1: no surface)
uniform ivec2 u_direction;           // (1, 0) or (0, 1)
uniform int u_radius;                // pixels
uniform int u_mode;
uniform float u_depth_sigma;         // relative camera-distance tolerance
uniform float u_normal_power;
uniform int u_tile;                  // > 1: the tile weights above (interleave k)

void main() {
    COUNTERS_BEGIN();
    ivec2 px = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(u_source, 0);
    vec4 c0 = texelFetch(u_source, px, 0);
    vec4 g0 = texelFetch(u_guide, px, 0);
    COUNT_FETCH(3, 1);
    COUNT_FETCH(4, 1);
    if (g0.w < 0.0 || u_radius <= 0) { o_color = c0; COUNTERS_FLUSH(); return; }
    vec3 n0 = g0.xyz;
    float z0 = g0.w;
    float sigma = max(0.5 * float(u_radius), 0.5);
    vec3 sum = vec3(0.0);
    float wsum = 0.0;
    for (int i = -u_radius; i <= u_radius; ++i) {
        ivec2 q = px + i * u_direction;
        if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) continue;
        vec4 gq = texelFetch(u_guide, q, 0);
        COUNT_FETCH(4, 1);
        if (gq.w < 0.0) continue;
        float w = (u_tile > 1) ? ((2 * abs(i) == u_tile) ? 0.5 : 1.0) : exp(-0.5 * float(i * i) / (sigma * sigma));
        if (u_mode == 1) {
            float dz = (gq.w - z0) / max(u_depth_sigma * z0, 1e-20);
            w *= exp(-dz * dz) * pow(max(dot(n0, gq.xyz), 0.0), u_normal_power);
        }
        sum += w * texelFetch(u_source, q, 0).rgb;
        COUNT_FETCH(3, 1);
        wsum += w;
    }
    o_color = vec4(wsum > 0.0 ? sum / wsum : c0.rgb, c0.a);
    COUNTERS_FLUSH();
}
