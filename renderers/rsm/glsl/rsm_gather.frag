#version 450 core
// Plain RSM gather (Dachsbacher & Stamminger 2005), no visibility:
//   E(x) = density * sum_k w_k * flux_k * max(0, n_k.(x - x_k)) * max(0, n.(x_k - x)) / (pi * |x - x_k|^4)
//   L_indirect(x) = diffuse_albedo(x) / pi * E(x)
// w_k: normalised pattern weights (xi1^2 or xi1), density: RSM texels in the sampling disc
// (renderers/rsm/pattern.py).  The disc pattern is centred on x's projection into the RSM; a
// whole-map pattern (u_whole_map) holds absolute texels with weights 1 / (S p) and density 1.
#include "common.glsl"
// COUNT_* macros: empty unless compiled with COUNTERS (passes/gather.py)
#include "counters.glsl"

layout(std430, binding = 0) readonly buffer Pattern { vec4 pattern[]; };  // xy offset (uv), z weight

// G-buffer of renderers/gl/passes/gbuffer.py
uniform sampler2D u_g_position;   // world position, w = 1 on geometry
uniform sampler2D u_g_normal;     // unit shading normal
uniform sampler2D u_g_albedo;     // G-buffer albedo rgb, w = glossy weight (only the diffuse lobe gathers)
uniform sampler2D u_rsm_flux;
uniform sampler2D u_rsm_normal;
uniform sampler2D u_rsm_position;
uniform mat4 u_rsm_view_proj;
uniform int u_sample_count;
uniform float u_density;          // RSM texels in the sampling disc
uniform float u_min_dist2;        // clamp of |x - x_k|^2, world units^2
uniform int u_whole_map;          // 1: pattern xy are absolute map coordinates (renderers/rsm/pattern.py)
uniform int u_use_interpolated;   // 1: copy pixels rsm_interpolate.frag could interpolate (alpha 1)
uniform sampler2D u_interpolated;

in vec2 v_uv;
layout(location = 0) out vec4 o_indirect;

void main() {
    COUNTERS_BEGIN();
    if (u_use_interpolated == 1) {
        vec4 ip = texture(u_interpolated, v_uv);
        COUNT_FETCH(5, 1);
        if (ip.a > 0.5) { o_indirect = vec4(ip.rgb, 1.0); COUNTERS_FLUSH(); return; }
    }
    vec4 gp = texture(u_g_position, v_uv);
    COUNT_GBUFFER(1);
    if (gp.w < 0.5) { o_indirect = vec4(0.0); COUNTERS_FLUSH(); return; }
    vec3 x = gp.xyz;
    vec3 n = normalize(texture(u_g_normal, v_uv).xyz);
    COUNT_GBUFFER(1);
    vec2 c = vec2(0.0);
    if (u_whole_map == 0) {
        vec4 clip = u_rsm_view_proj * vec4(x, 1.0);
        if (clip.w <= 0.0) { o_indirect = vec4(0.0); COUNTERS_FLUSH(); return; }
        c = clip.xy / clip.w * 0.5 + 0.5;
    }
    ivec2 size = textureSize(u_rsm_flux, 0);
    vec3 E = vec3(0.0);
    for (int k = 0; k < u_sample_count; ++k) {
        vec2 uv = c + pattern[k].xy;
        COUNT_SAMPLE();
        COUNT_FETCH(4, 1);
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) continue;
        ivec2 t = ivec2(uv * vec2(size));
        vec4 xp = texelFetch(u_rsm_position, t, 0);
        COUNT_FETCH(3, 1);
        if (xp.w < 0.5) continue;
        COUNT_FETCH(3, 2);
        vec3 np = texelFetch(u_rsm_normal, t, 0).xyz;
        vec3 flux = texelFetch(u_rsm_flux, t, 0).rgb;
        vec3 d = x - xp.xyz;
        float d2 = max(dot(d, d), u_min_dist2);
        float g = max(dot(np, d), 0.0) * max(dot(n, -d), 0.0) / (d2 * d2);
        E += pattern[k].z * g * flux;
    }
    E *= u_density * INV_PI;
    vec4 ga = texture(u_g_albedo, v_uv);
    COUNT_GBUFFER(1);
    vec3 albedo = (1.0 - ga.w) * ga.rgb;
    o_indirect = vec4(albedo * INV_PI * E, 1.0);
    COUNTERS_FLUSH();
}
