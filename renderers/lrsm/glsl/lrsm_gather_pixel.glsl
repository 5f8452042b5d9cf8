// LRSM final gather of one camera pixel: N diffuse cones (+ one glossy cone) through the layered RSM.
// Shared by the full-screen gather (lrsm_gather.frag) and the full-resolution re-gather of the pixels
// the half-resolution upsample cannot reconstruct (lrsm_regather.comp, knob edge_regather).
// Result: one-bounce indirect radiance towards the camera (W m^-2 sr^-1), i.e. Mitsuba's `indirect`:
//   L_ind = (1 - w) albedo * sum_k weight_k L_k  +  w * L_glossy
// with weight_k the cosine weights of renderers/gl/cones.py (sum 1: the cos(theta) of the rendering
// equation and the 1/pi of Lambert are in them), L_k the radiance gathered along cone k (lrsm_cone.glsl)
// and L_glossy the radiance along the mirror direction, for a GGX F = 1 conductor lobe of weight w.
#include "common.glsl"
#include "cones.glsl"
#include "lrsm_cone.glsl"
#include "lrsm_interleave.glsl"

// The core's G-buffer (renderers/gl/passes/gbuffer.py), bound by GBuffer.use(prefix="u_g_").
uniform sampler2D u_g_position;      // xyz world position, w = 1 where a surface was hit
uniform sampler2D u_g_normal;        // xyz unit shading normal, w = material id
uniform sampler2D u_g_albedo;        // rgb diffuse albedo, w = glossy weight
uniform sampler2D u_g_geometry;      // xyz geometric normal, w = GGX alpha
uniform vec3 u_camera_position;
uniform float u_normal_offset;       // cone apex offset along the normal, world units
uniform int u_only_cone;             // -1: all cones; k: only diffuse cone k (debug view); N: only glossy
uniform bool u_glossy;
uniform float u_glossy_spread;      // glossy half-angle = clamp(spread * alpha, min, max), see passes/gather.py
uniform float u_glossy_min_half;     // radians
uniform float u_glossy_max_half;     // radians

// The indirect light of G-buffer pixel px (rgb; a = 1, or 0 where no surface was hit).
vec4 gatherPixel(ivec2 px) {
    vec4 pw = texelFetch(u_g_position, px, 0);
    COUNT_GBUFFER(1);
    if (pw.w <= 0.0) return vec4(0.0);
    vec3 p = pw.xyz;
    vec3 n = normalize(texelFetch(u_g_normal, px, 0).xyz);
    vec4 alb = texelFetch(u_g_albedo, px, 0);
    vec3 albedo = alb.rgb;
    float gw = alb.w;
    float ggx_alpha = texelFetch(u_g_geometry, px, 0).w;
    COUNT_GBUFFER(3);
    vec3 o = p + n * u_normal_offset;
    u_solid_normal = n;  // issue 15: receiver plane for the solid self-test (lrsm_cone.glsl)
    mat3 frame = tangentFrame(n);
    vec3 diffuse = vec3(0.0);
    cone_axis_cutoff = u_axis_cutoff;  // cost knob, diffuse cones only
    for (int k = 0; k < u_cone_count; ++k) {
        if (u_only_cone >= 0 && u_only_cone != k) continue;
        float iw = interleaveWeight(k, px);
        if (iw == 0.0) continue;
        g_dither_px = px;
        g_dither_cone = k;
        diffuse += iw * coneWeight(k) * traceCone(o, coneDirection(k, frame), u_cone_tan_half);
    }
    vec3 result = (1.0 - gw) * albedo * diffuse;
    if (u_glossy && gw > 0.0 && (u_only_cone < 0 || u_only_cone == u_cone_count)) {
        vec3 v = normalize(u_camera_position - p);
        vec3 r = reflect(-v, n);
        float half_angle = clamp(u_glossy_spread * ggx_alpha, u_glossy_min_half, u_glossy_max_half);
        cone_axis_cutoff = 0.0;  // a narrow glossy lobe weighs every axis it moves along (not skipped)
        g_dither_px = px;
        g_dither_cone = u_cone_count;
        result += gw * traceCone(o, r, tan(half_angle));
    }
    return vec4(result, 1.0);
}
