#version 450 core
// Interleaved cone sampling, step 1 (interleave knob k > 1): permute the G-buffer into k x k sub-images.
// Sub-image (px, py) holds the source pixels of phase (px, py) of every k x k tile, so neighbouring
// fragments of the gather (one SIMD group / warp) trace the SAME cone subset; a per-pixel phase would
// make every group run all cones with most lanes idle.  Fragment f: phase p = f / B, tile t = f mod B
// (B = u_block = ceil(size / k)), source pixel t * k + p; outside the image -> background (w = 0).
// Inverse: lrsm_reinterleave.frag.  renderers/lrsm/passes/interleave.py.
#include "counters.glsl"
layout(location = 0) out vec4 o_position;
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec4 o_albedo;
layout(location = 3) out vec4 o_geometry;

uniform sampler2D u_g_position;
uniform sampler2D u_g_normal;
uniform sampler2D u_g_albedo;
uniform sampler2D u_g_geometry;
uniform int u_k;
uniform ivec2 u_block;

void main() {
    COUNTERS_BEGIN();
    ivec2 f = ivec2(gl_FragCoord.xy);
    ivec2 src = (f % u_block) * u_k + f / u_block;
    ivec2 size = textureSize(u_g_position, 0);
    if (any(greaterThanEqual(src, size))) {
        o_position = vec4(0.0); o_normal = vec4(0.0, 0.0, 1.0, 0.0); o_albedo = vec4(0.0); o_geometry = vec4(0.0, 0.0, 1.0, 0.0);
        COUNTERS_FLUSH();
        return;
    }
    o_position = texelFetch(u_g_position, src, 0);
    o_normal = texelFetch(u_g_normal, src, 0);
    o_albedo = texelFetch(u_g_albedo, src, 0);
    o_geometry = texelFetch(u_g_geometry, src, 0);
    COUNT_GBUFFER(4);
    COUNTERS_FLUSH();
}
