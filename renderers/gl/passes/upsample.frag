#version 450 core
// Joint bilateral upsample of a low-resolution indirect image (LRSM gather_scale, VCT trace_scale) to camera resolution,
// guided by the full-resolution G-buffer.  renderers/gl/passes/upsample.py.
//
// Low-res sample q sits at full-res pixel q * s + o (subsample.frag).  A full-res pixel p reads
// the 2x2 low-res samples around it, each weighted by
//   bilinear(p, q) * exp(-(|x_p - x_q| / (u_position_sigma * F))^2) * max(n_p . n_q, 0)^u_normal_power
// with F = s * z_p * u_pixel_angle the world footprint of one low-res pixel at p's camera distance z_p
// (so the position tolerance scales with distance and with the gather scale).  Samples with no
// surface weigh 0.  When every weight is below u_min_weight (p on a surface none of its 4 samples
// lies on: thin objects, silhouettes) p takes the single sample of its 4x4 neighbourhood with the
// best position x normal weight.  Pixels with no surface are 0, as in the full-res gather.
// With PIXEL_LIST defined (LRSM edge_regather), a surface pixel whose total weight is below
// u_list_threshold is also appended to a pixel list (glsl/pixel_list.glsl) for a full-res re-gather.
in vec2 v_uv;
layout(location = 0) out vec4 o_indirect;

uniform sampler2D u_source;          // rgba32f low-res indirect (the technique's gather/trace)
uniform sampler2D u_lo_position;     // low-res G-buffer (subsampled), xyz world, w coverage
uniform sampler2D u_lo_normal;
uniform sampler2D u_g_position;      // full-res G-buffer
uniform sampler2D u_g_normal;
uniform vec3 u_camera_position;
uniform int u_scale;                 // s: 2 or 4
uniform int u_offset;                // o (subsample.frag)
uniform float u_pixel_angle;         // world size of one full-res pixel per unit camera distance
uniform float u_position_sigma;      // position tolerance in low-res footprints
uniform float u_normal_power;
uniform float u_min_weight;          // below: fall back to the best single sample
// Fallback tie-break per squared low-res pixel of distance: far below any real weight difference
// (weights are products of exp() and pow() in [0, 1]), it only orders samples of equal weight.
const float TIE_BREAK = 1e-6;
#ifdef PIXEL_LIST
#include "pixel_list.glsl"
uniform float u_list_threshold;      // total weight below which the pixel is listed
#endif

float surfaceWeight(vec3 xp, vec3 np, ivec2 q, float footprint) {
    vec4 xq = texelFetch(u_lo_position, q, 0);
    if (xq.w <= 0.0) return 0.0;
    float d = distance(xp, xq.xyz) / footprint;
    float wn = pow(max(dot(np, texelFetch(u_lo_normal, q, 0).xyz), 0.0), u_normal_power);
    return exp(-d * d) * wn;
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 pw = texelFetch(u_g_position, px, 0);
    if (pw.w <= 0.0) { o_indirect = vec4(0.0); return; }
    vec3 xp = pw.xyz;
    vec3 np = texelFetch(u_g_normal, px, 0).xyz;
    ivec2 lo_size = textureSize(u_source, 0);
    float s = float(u_scale);
    float footprint = max(u_position_sigma * s * distance(xp, u_camera_position) * u_pixel_angle, 1e-20);
    vec2 f = (vec2(px) - float(u_offset)) / s;      // position in low-res sample units
    ivec2 base = ivec2(floor(f));
    vec2 t = f - vec2(base);
    vec3 sum = vec3(0.0);
    float wsum = 0.0;
    for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < 2; ++i) {
            ivec2 q = clamp(base + ivec2(i, j), ivec2(0), lo_size - 1);
            float wb = (i == 0 ? 1.0 - t.x : t.x) * (j == 0 ? 1.0 - t.y : t.y);
            float w = wb * surfaceWeight(xp, np, q, footprint);
            sum += w * texelFetch(u_source, q, 0).rgb;
            wsum += w;
        }
    }
#ifdef PIXEL_LIST
    if (wsum < u_list_threshold) pixelListAppend(px);
#endif
    if (wsum > u_min_weight) { o_indirect = vec4(sum / wsum, 1.0); return; }
    // fallback: the best-matching sample of the 4x4 neighbourhood (unweighted by distance in the image)
    float best = -1.0;
    vec3 c = vec3(0.0);
    for (int j = -1; j < 3; ++j) {
        for (int i = -1; i < 3; ++i) {
            ivec2 q = clamp(base + ivec2(i, j), ivec2(0), lo_size - 1);
            float w = surfaceWeight(xp, np, q, footprint);
            // ties (all 0: no sample on p's surface) go to the nearest sample with a surface
            float dist2 = dot(vec2(q) - f, vec2(q) - f);
            float score = w - TIE_BREAK * dist2 + (texelFetch(u_lo_position, q, 0).w > 0.0 ? 0.0 : -1.0);
            if (score > best) { best = score; c = texelFetch(u_source, q, 0).rgb; }
        }
    }
    o_indirect = vec4(c, 1.0);
}
