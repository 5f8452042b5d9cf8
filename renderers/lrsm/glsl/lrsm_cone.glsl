// Cone marching through the layered RSM (the paper's final gather, pass 2).
//
// A cone (apex o, unit axis dir, half-angle a) is sampled at distances d_0 = u_start,
// d_{i+1} = d_i + u_step * s_i, s_i = 2 d_i tan(a) the footprint diameter (u_step = 1 is the paper's
// "d += 2U" with U the footprint radius: consecutive sample spheres touch).  At sample q:
//   * project q into the light map: uv, linear light depth z; outside the light frustum the RSM knows
//     nothing (no radiance, no occlusion);
//   * mip level lod = log2(s / texel(z)) so one texel covers the footprint;
//   * the sample's depth range is [d1, d2] = [z - s/2, z + s/2];
//   * for each layer overlapping [d1, d2] (u_overlap_layers; else only the layer containing z):
//       coverage c, mean depth mu = E[z], variance sigma^2 = E[z^2] - mu^2 (moments, as in VSM),
//       G = share of the texel's surface inside [d1, d2]:
//           u_g_form 0 ('cdf'):   Phi((d2-mu)/sigma) - Phi((d1-mu)/sigma)
//           u_g_form 1 ('paper'): |N(d1; mu, sigma) - N(d2; mu, sigma)| clamped to [0, 1] (eq. 4 as
//                                 printed: a difference of densities, which has units 1/length)
//           u_occlusion false:    G = 1
//       the directional texels (lrsm_rsm.frag) give, for the cone axis dir, the projected area of the
//       surfaces facing the receiver F = sum_i |dir_i| a_i(facing sign) and their radiance
//       L = sum_i |dir_i| (a_i L)_i / F (and likewise B for the surfaces facing away);
//       u_coverage 1 ('projected', default): alpha_f = G min(F, 1) -- the share of the cone's
//           cross-section covered by surfaces that face it (a wall grazed by the light covers few RSM
//           texels but a horizontal cone sees it whole);
//       u_coverage 0 ('light', the paper's): alpha_f = G c with c the light-space coverage, counted
//           when the texel's mean normal faces the receiver (-1 <= cos(n, dir) < 0);
//       only surfaces facing the receiver occlude unless u_backface_occlusion (then + G min(B, 1)):
//           a receiver never occludes itself;
//       front-to-back:  L_cone += (1 - A) alpha_f W(d) L,  A += (1 - A) alpha;
//   * glossy senders (u_glossy_senders): their GGX lobe is evaluated towards the cone apex at the
//     surface point p_s on the light ray through q at the texel's mean depth, with the lobe widened by
//     the cone (alpha_eff^2 = alpha^2 + (tan(a)/2)^2: the cone's spread in half-vector angle) so the
//     value stands for the lobe's average over the cone instead of a point sample of a sharp peak;
//     L += w E_perp lit ggx(n_s, to apex, to light) on top of the diffuse L_exit;
//   * stop when A >= ALPHA_DONE, d >= u_d_max or after u_max_steps samples.
// The result is the radiance arriving along the cone (same units as L_exit: W m^-2 sr^-1).
#include "common.glsl"
#include "cones.glsl"
#include "brdf.glsl"
#include "light.glsl"
#include "lrsm_lightspace.glsl"
#include "lrsm_layers.glsl"
// COUNT_* macros: empty unless compiled with COUNTERS (passes/gather.py)
#include "counters.glsl"

uniform sampler2DArray u_rsm_directional; // layer 6 l + 2 i + s: rgb a_i L_exit, a = a_i (see lrsm_rsm.frag)
uniform sampler2DArray u_rsm_moments;  // x z' c, y z'^2 c, z = c  (z' = z - b_layer), w = GGX alpha c of glossy senders
uniform sampler2DArray u_rsm_glossy;   // rgb glossy weight * E_perp * lit * c, a = glossy coverage
uniform bool u_glossy_senders;
uniform mat3 u_facing_frame;   // world -> the facing textures' axes (knob facing_axes; identity = world axes)
uniform float u_rsm_max_lod;

uniform float u_start;         // first sample distance, world units
uniform float u_d_max;         // last sample distance, world units
uniform float u_step;          // step as a multiple of the footprint diameter
uniform int u_max_steps;
uniform int u_falloff;         // 0: W = 1, 1: W = 1 - d / d_max (linear)
uniform int u_g_form;          // 0: cdf, 1: paper
uniform bool u_occlusion;
uniform bool u_backface_occlusion;
uniform bool u_overlap_layers;
uniform float u_min_sigma;     // world units
uniform int u_coverage;        // 0: light-space coverage, 1: projected along the cone
uniform float u_axis_cutoff;   // skip the facing lookups of axes with |dir_axis| <= this (0: exact zeros only)
float cone_axis_cutoff = 0.0;   // the cutoff traceCone applies, set by the caller: u_axis_cutoff for the diffuse cones, 0 for the glossy one
uniform bool u_skip_empty_layers;   // skip the lookups of array layers the attribute draw wrote nothing to:
layout(std430, binding = 4) readonly buffer LayerPresent { uint layer_present[]; };  // lrsm_rsm.frag's bits
uniform float u_g_skip;        // skip the facing/glossy lookups of a layer whose depth share G < this (0: G == 0 only, < 0: never)

// --- issue 15: occlusion beyond the paper (knobs lod_bias, solid*, see renderers/lrsm/README.md) ---
// mip_filter 'dither' (issue 19 cost knob): a sample reads one whole mip level, floor(lod) or floor(lod) + 1
// with probability fract(lod), so its expectation is the trilinear lookup at half the texels; the
// caller sets g_dither_px / g_dither_cone, the textures' min filter is LINEAR_MIPMAP_NEAREST (passes/gather.py).
uniform bool u_mip_dither;
ivec2 g_dither_px = ivec2(0);
int g_dither_cone = 0;
// uniform in [0, 1) from (pixel, cone, sample): an integer hash (xorshift-multiply, "lowbias32")
float ditherUniform(ivec2 p, int cone, int i) {
    uint h = uint(p.x) * 73856093u ^ uint(p.y) * 19349663u ^ uint(cone) * 83492791u ^ uint(i) * 2654435761u;
    h ^= h >> 16; h *= 0x7feb352du; h ^= h >> 15; h *= 0x846ca68bu; h ^= h >> 16;
    return float(h >> 8) * (1.0 / 16777216.0);
}
uniform float u_lod_bias;      // added to the mip level of every RSM lookup (< 0: a support nearer the sphere)
uniform bool u_lit_side;       // lit texels light only the part of a sample on their lit side (knob lit_side)
uniform bool u_solid;          // block samples inside the light's first occluder (passes/solid.py)
uniform sampler2DArray u_solid_map; // per RSM layer: x entry depth (min), y exit (max), z/w occupancy seen
                                    // along u/v (passes/solid.py); empty texels: z = w = 0
uniform int u_solid_max_level;
uniform float u_solid_bounds[MAX_LAYERS + 1];  // the solid pyramid's depth slabs (knob solid_slabs; default the layers')
uniform int u_solid_count;
uniform float u_solid_level_bias;
uniform bool u_solid_extra;    // solids add only what exceeds the layers' own opacity at the sample
uniform int u_solid_lookup;    // 0 'footprint' (2x2 texels weighted by overlap), 1 'texel' (the one containing uv)
vec3 u_solid_normal = vec3(0.0);  // receiver normal of the current pixel, set by the caller (lrsm_gather.frag) // added to the sample's level for the solid lookup
uniform int u_solid_self;      // no receiver occluding itself: 0 off, 1 'texel' (a solid texel that also holds the
                               // apex never blocks), 2 'plane' (a sample sphere reaching behind the receiver's
                               // tangent plane never meets solid: it may be inside the receiver itself)

// Opacity of one solid interval for a sample sphere of radius r at depth z: the matter inside the
// sample's cube of side 2r is a box with extents (fractions of 2r) c.w along u, c.z along v (c.z:
// share of v-rows holding matter, what a cone along u sees) and h = the share of [z - r, z + r] inside
// [entry, exit] along the ray; its projected area along the unit cone axis ldir (light view space),
// relative to the cube's face: |ldir.x| h c.z + |ldir.y| h c.w + |ldir.z| c.z c.w (clamped to 1).
float solidShare(vec4 c, float z, float r, vec3 ldir) {
    if (max(c.z, c.w) <= 0.0) return 0.0;
    float h = max(min(z + r, c.y) - max(z - r, c.x), 0.0) / max(2.0 * r, 1e-20);
    vec3 a = abs(ldir);
    return clamp(a.x * h * c.z + a.y * h * c.w + a.z * c.z * c.w, 0.0, 1.0);
}

// Opacity of the solid intervals at sample (uv, z) with footprint radius r and mip level lod; ouv is
// the cone apex's RSM position (no receiver occluding itself, 'texel': a texel that also holds the apex is
// skipped); ldir the cone axis in light view space.
//   u_solid_lookup 0 ('footprint'): the 2x2 texels of level ceil(lod) that the footprint square
//     [uv - r, uv + r] overlaps (at that level it spans at most two texels per axis), each weighted by
//     the overlap: a support of the sample's size instead of the one to four footprints of one texel;
//   u_solid_lookup 1 ('texel'): the one texel of level ceil(lod) containing uv.
float solidInterval(ivec2 tq, int level, ivec2 size, vec2 ouv, float z, float r, vec3 ldir, int k, out vec4 c) {
    c = texelFetch(u_solid_map, ivec3(tq, k), level);
    COUNT_FETCH(6, 1);
    if (u_solid_self == 1) {
        ivec2 to = clamp(ivec2(ouv * vec2(size)), ivec2(0), size - 1);
        if (tq == to) c = vec4(0.0);
    }
    return 0.0;
}

float solidOpacity(vec2 uv, float z, float r, float lod, vec2 ouv, vec3 ldir, float r_uv) {
    // the slabs the sample's depth range overlaps (as the layers: only z's slab without u_overlap_layers)
    int l0 = slabOf(u_overlap_layers ? z - r : z, u_solid_bounds, u_solid_count);
    int l1 = u_overlap_layers ? slabOf(z + r, u_solid_bounds, u_solid_count) : l0;
    int level = clamp(int(ceil(lod + u_solid_level_bias)), 0, u_solid_max_level);
    // the level's size from level 0's (GL: max(size >> level, 1)): textureSize at a per-pixel level is
    // not to be trusted on llvmpipe (the image changed with unrelated code around it, most likely one lane's level served the whole SIMD vector;
    // images changed with unrelated code around it, tests/test_program_variants.py)
    ivec2 size = max(textureSize(u_solid_map, 0).xy >> level, ivec2(1));
    vec2 fs = vec2(size);
    float total = 0.0;
    for (int k = l0; k <= l1; ++k) {   // the layers the sample's depth range overlaps
        if (u_solid_lookup == 1) {
            vec4 c;
            ivec2 tq = clamp(ivec2(uv * fs), ivec2(0), size - 1);
            solidInterval(tq, level, size, ouv, z, r, ldir, k, c);
            total += solidShare(c, z, r, ldir);
            continue;
        }
        // footprint square in texel units at this level, and the 2x2 block it starts in
        vec2 lo = uv * fs - r_uv * fs, hi = uv * fs + r_uv * fs;
        ivec2 t0 = ivec2(floor(lo));
        vec2 w1 = clamp((hi - vec2(t0 + 1)) / max(hi - lo, vec2(1e-20)), 0.0, 1.0);  // share in the 2nd texel
        vec2 w0 = 1.0 - w1;
        vec4 c00, c10, c01, c11;
        solidInterval(clamp(t0, ivec2(0), size - 1), level, size, ouv, z, r, ldir, k, c00);
        solidInterval(clamp(t0 + ivec2(1, 0), ivec2(0), size - 1), level, size, ouv, z, r, ldir, k, c10);
        solidInterval(clamp(t0 + ivec2(0, 1), ivec2(0), size - 1), level, size, ouv, z, r, ldir, k, c01);
        solidInterval(clamp(t0 + ivec2(1, 1), ivec2(0), size - 1), level, size, ouv, z, r, ldir, k, c11);
        // merge: entry min / exit max over the texels that overlap and hold matter; seen along u (z):
        // rows weighted by their share, max along u; seen along v (w): columns weighted, max along v
        vec4 m = vec4(1e30, -1e30, 0.0, 0.0);
        vec4 cs[4] = vec4[4](c00, c10, c01, c11);
        float wu[2] = float[2](w0.x, w1.x), wv[2] = float[2](w0.y, w1.y);
        for (int q = 0; q < 4; ++q) {
            float wq = wu[q & 1] * wv[q >> 1];
            if (wq > 0.0 && max(cs[q].z, cs[q].w) > 0.0) { m.x = min(m.x, cs[q].x); m.y = max(m.y, cs[q].y); }
        }
        m.z = wv[0] * max(wu[0] > 0.0 ? c00.z : 0.0, wu[1] > 0.0 ? c10.z : 0.0)
            + wv[1] * max(wu[0] > 0.0 ? c01.z : 0.0, wu[1] > 0.0 ? c11.z : 0.0);
        m.w = wu[0] * max(wv[0] > 0.0 ? c00.w : 0.0, wv[1] > 0.0 ? c01.w : 0.0)
            + wu[1] * max(wv[0] > 0.0 ? c10.w : 0.0, wv[1] > 0.0 ? c11.w : 0.0);
        total += solidShare(m, z, r, ldir);
    }
    return clamp(total, 0.0, 1.0);  // the layers' slabs are disjoint along the ray
}

// Opacity at which a cone counts as fully blocked.  Named here, mirrored in renderers/lrsm/passes/gather.py.
const float ALPHA_DONE = 0.995;
// Coverage below which a mip texel is treated as empty (fp16 mip noise is ~1e-3 of the max).
const float COVERAGE_EPS = 1e-4;

// erf, Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7).
float erf_as(float x) {
    float s = sign(x);
    x = abs(x);
    float t = 1.0 / (1.0 + 0.3275911 * x);
    float y = 1.0 - (((((1.061405429 * t - 1.453152027) * t) + 1.421413741) * t - 0.284496736) * t + 0.254829592) * t * exp(-x * x);
    return s * y;
}

float normal_cdf(float x, float mu, float sigma) {
    return 0.5 * (1.0 + erf_as((x - mu) / (sigma * 1.41421356237)));
}

float normal_pdf(float x, float mu, float sigma) {
    float t = (x - mu) / sigma;
    return exp(-0.5 * t * t) / (sigma * 2.50662827463);
}

float depthShare(float d1, float d2, float mu, float sigma) {
    if (!u_occlusion) return 1.0;
    if (u_g_form == 0) return clamp(normal_cdf(d2, mu, sigma) - normal_cdf(d1, mu, sigma), 0.0, 1.0);
    return clamp(abs(normal_pdf(d1, mu, sigma) - normal_pdf(d2, mu, sigma)), 0.0, 1.0);
}

// World point on the light ray through q at linear light depth zs.
vec3 onLightRay(vec3 q, float z, float zs) {
    if (u_rsm_ortho == 1) return q + u_light_direction * (zs - z);
    return u_light_position + (q - u_light_position) * (zs / max(z, 1e-20));
}

// knob cone_spread: the facing textures weighted by the cone's own directions, not by its axis's |dir_i|:
// per axis the RMS of the directions' component, sqrt(E[w_i^2]), split between the facing side the
// axis's sign selects and the opposite one by the cone's share of directions on each side
// (coneDirectionMoments, cones.glsl; VCT's aniso_blend = "spread" is the same idea).
uniform bool u_cone_spread;
uniform bool u_march_jitter;   // knob march_jitter: per pixel and cone, a random phase of the samples along the cone
uniform float u_march_phase;   // knob march_phase in [0, 1): one phase for every cone (0: the paper's d_0 = start)

vec3 traceCone(vec3 o, vec3 dir, float tan_half) {
    vec3 L = vec3(0.0);
    float A = 0.0;
    float d = u_start;
    // the samples are d_i = d_0 q^i (q = 1 + 2 step tan): d_0 = start q^u, u uniform in [0, 1), moves them all
    // by a random fraction of one step, so a thin surface between two samples is met by some pixels'
    // samples instead of by all or none (aliasing along the cone becomes noise the blur removes)
    // march_phase p shifts them all alike (d_0 = start q^p): where the samples fall is an arbitrary choice
    float phase = u_march_phase;
    if (u_march_jitter) phase = fract(phase + ditherUniform(g_dither_px, g_dither_cone, 1000));
    if (phase > 0.0) d = u_start * pow(1.0 + 2.0 * u_step * tan_half, phase);
    vec2 ouv = vec2(-1.0);  // apex in the RSM (solid self-test); outside the frustum: never equal
    float oz;
    if (u_solid && !lightProject(o, ouv, oz)) ouv = vec2(-1.0);
    float cos_n = dot(dir, u_solid_normal);  // the sample sphere stays in front of the receiver's plane
                                             // while d cos_n > r (o is already offset along the normal)
    vec3 ldir = mat3(u_rsm_view) * dir;  // cone axis in light view space: x along u, y along v, z along the ray
    vec3 fdir = u_facing_frame * dir;    // cone axis along the facing textures' axes
    vec3 w_front = abs(fdir), w_back = vec3(0.0);  // facing weights per axis: the axis's side, the other side
    if (u_cone_spread) {
        vec3 m, q;
        coneDirectionMoments(fdir, tan_half, m, q);
        vec3 rms = sqrt(m);
        w_front = rms * q;
        w_back = rms * (1.0 - q);
    }
    for (int i = 0; i < u_max_steps; ++i) {
        if (d >= u_d_max || A >= ALPHA_DONE) break;
        COUNT_SAMPLE();
        float s = 2.0 * d * tan_half;
        vec3 q = o + dir * d;
        vec2 uv;
        float z;
        if (lightProject(q, uv, z)) {
            float texel = rsmTexelWorld(z);
            float lod = clamp(log2(max(s / max(texel, 1e-20), 1.0)) + u_lod_bias, 0.0, u_rsm_max_lod);
            // the level the layer arrays are read at (the solid pyramid keeps lod: its own texelFetch rule)
            float lod_tex = u_mip_dither
                ? min(floor(lod) + (ditherUniform(g_dither_px, g_dither_cone, i) < fract(lod) ? 1.0 : 0.0), u_rsm_max_lod)
                : lod;
            float r = 0.5 * s;
            float d1 = z - r, d2 = z + r;
            int l0 = u_overlap_layers ? layerOf(d1) : layerOf(z);
            int l1 = u_overlap_layers ? layerOf(d2) : l0;
            float w = (u_falloff == 1) ? clamp(1.0 - d / u_d_max, 0.0, 1.0) : 1.0;
            float a_here = 0.0;  // opacity of this sample's layer surfaces (solid knob, issue 15)
            for (int l = l0; l <= l1; ++l) {
                vec4 m = textureLod(u_rsm_moments, vec3(uv, float(l)), lod_tex);
                COUNT_FETCH(3, 1);
                float c = m.z;
                if (c < COVERAGE_EPS) continue;
                // depth share first: a layer whose surfaces lie (nearly) wholly outside the sample's depth
                // window adds (almost) nothing below (alpha_f, alpha <= G), so its facing and glossy texels are
                // not read: G == 0 exactly (both ends of the window beyond ~4 sigma on one side, where erf
                // rounds to +-1) changes nothing bit for bit; knob g_skip also skips G < g_skip for the
                // 'cdf' form (the 'paper' form's G is a density, not a share: exact zeros only)
                float b = u_layer_bounds[l];
                float mu = m.x / c;
                float sigma = sqrt(max(m.y / c - mu * mu, u_min_sigma * u_min_sigma));
                float g = depthShare(d1 - b, d2 - b, mu, sigma);
                if (u_g_skip >= 0.0 && (g <= 0.0 || (u_g_form == 0 && g < u_g_skip))) continue;
                // lit_side: the facing surfaces here are lit from the light, so their front is on the light's
                // side along the light ray through q.  While the sample's centre is in front of their mean
                // depth mu they count fully; once it is behind, only the part of the sphere still in front,
                // front = (mu - (z - r)) / r, can receive them: the rest was reached by rays that crossed the
                // surface's depth elsewhere (past its edge, e.g. through a gap and on under a one-sided floor).
                // Applied per axis with weight ray_axis^2 (a floor under a top-down light fully, a wall grazed
                // by it not at all).
                vec3 side_w = vec3(1.0);
                if (u_lit_side) {
                    float front = clamp(2.0 * (m.x / c + u_layer_bounds[l] - d1) / max(d2 - d1, 1e-20), 0.0, 1.0);
                    vec3 ray = (u_light_type == LIGHT_DIRECTIONAL) ? u_light_direction : normalize(q - u_light_position);
                    ray = u_facing_frame * ray;
                    side_w = vec3(1.0) - ray * ray * (1.0 - front);
                }
                // projected areas / radiance of the surfaces facing the receiver (f) and facing away (b)
                vec3 frgb = vec3(0.0), brgb = vec3(0.0);
                float fa = 0.0, ba = 0.0;
                vec3 fa_axis = vec3(0.0);             // per-axis facing area, reused by the glossy senders below
                // glossy senders here need every axis's facing area (their normal): read in this loop, not
                // re-read in theirs (a second, nested lookup cost cornell-glossy's gather 222 -> 185 ms)
                bool senders_here = u_glossy_senders && u_coverage == 1 && m.w > 0.0;
                uint present = u_skip_empty_layers ? layer_present[l] : 0xFFu;
                for (int ax = 0; ax < 3; ++ax) {
                    float da = abs(fdir[ax]);
                    float wf = w_front[ax], wo = w_back[ax];  // = da, 0 without cone_spread
                    // cost knob: an axis the cone (nearly) does not move along weighs da <= cone_axis_cutoff
                    bool skipped = wf + wo <= cone_axis_cutoff;
                    if (skipped && !senders_here) continue;
                    int fs = fdir[ax] > 0.0 ? 1 : 0;  // a cone going +axis sees surfaces with n_axis < 0
                    float base_layer = float(6 * l + 2 * ax);
                    // an array layer no surface wrote is 0 at every level: its lookup is skipped (same sums)
                    bool front_here = ((present >> uint(2 * ax + fs)) & 1u) != 0u;
                    bool back_here = ((present >> uint(2 * ax + 1 - fs)) & 1u) != 0u;
                    vec4 tf = vec4(0.0);
                    if (front_here) {
                        tf = textureLod(u_rsm_directional, vec3(uv, base_layer + float(fs)), lod_tex);
                        COUNT_FETCH(4, 1);
                    }
                    fa_axis[ax] = tf.a;
                    if (skipped) continue;  // read for the senders' normal only
                    frgb += wf * side_w[ax] * tf.rgb;
                    fa += wf * side_w[ax] * tf.a;
                    if (u_cone_spread && wo > 0.0 && back_here) {  // the cone's rays going the other way along this axis
                        vec4 to = textureLod(u_rsm_directional, vec3(uv, base_layer + float(1 - fs)), lod_tex);
                        COUNT_FETCH(4, 1);
                        frgb += wo * side_w[ax] * to.rgb;
                        fa += wo * side_w[ax] * to.a;
                    }
                    if ((u_backface_occlusion || u_coverage == 0) && back_here) {
                        vec4 tb = textureLod(u_rsm_directional, vec3(uv, base_layer + float(1 - fs)), lod_tex);
                        COUNT_FETCH(4, 1);
                        brgb += da * tb.rgb;
                        ba += da * tb.a;
                    }
                }
                float alpha_f, alpha;
                vec3 le;
                if (u_coverage == 1) {
                    if (fa <= 0.0 && !u_backface_occlusion) continue;
                    alpha_f = clamp(g * fa, 0.0, 1.0);
                    le = fa > 0.0 ? frgb / fa : vec3(0.0);
                    alpha = u_backface_occlusion ? clamp(alpha_f + g * ba, 0.0, 1.0) : alpha_f;
                    // m.w = GGX alpha x coverage of glossy senders (> 0 wherever one is, lrsm_rsm.frag): a texel
                    // without any reads no glossy texel (its glossy coverage is 0 too; the same image bit for bit)
                    if (u_glossy_senders && fa > 0.0 && m.w > 0.0) {
                        vec4 gt = textureLod(u_rsm_glossy, vec3(uv, float(l)), lod_tex);
                        COUNT_FETCH(5, 1);
                        if (gt.a > COVERAGE_EPS) {
                            // sender normal from the surfaces facing the cone: along axis ax they face -sign(dir)
                            vec3 ns = vec3(0.0);
                            for (int ax = 0; ax < 3; ++ax) {
                                int fs = fdir[ax] > 0.0 ? 1 : 0;
                                ns[ax] = (fs == 1) ? -fa_axis[ax] : fa_axis[ax];  // every axis read above
                            }
                            ns = normalize(transpose(u_facing_frame) * ns);  // back to world axes
                            vec3 ps = onLightRay(q, z, mu + b);
                            vec3 to_l = (u_light_type == LIGHT_DIRECTIONAL) ? -u_light_direction : normalize(u_light_position - ps);
                            vec3 to_r = normalize(o - ps);
                            float ag = m.w / gt.a;
                            float a_eff = sqrt(ag * ag + 0.25 * tan_half * tan_half);
                            le += (gt.rgb / c) * ggx_eval(ns, to_r, to_l, a_eff);
                        }
                    }
                } else {
                    // paper: mean normal facing test, light-space coverage as the opacity
                    bool front = fa > ba;
                    if (!front && !u_backface_occlusion) continue;
                    alpha = clamp(g * c, 0.0, 1.0);
                    alpha_f = front ? alpha : 0.0;
                    le = (frgb + brgb) / max(fa + ba, 1e-20);
                }
                if (u_step != 1.0 && alpha > 0.0) {
                    // opacity correction (as in volume rendering): the opacities above hold for spheres that
                    // just touch (step 1); at step s a sample stands for s diameters: 1 - (1 - alpha)^s
                    float corrected = 1.0 - pow(max(1.0 - alpha, 0.0), u_step);
                    alpha_f *= corrected / alpha;
                    alpha = corrected;
                }
                L += (1.0 - A) * alpha_f * w * le;
                A += (1.0 - A) * alpha;
                a_here = 1.0 - (1.0 - a_here) * (1.0 - alpha);
            }
            if (u_solid && (u_solid_self != 2 || d * cos_n > r)) {
                float a_s = solidOpacity(uv, z, r, lod, ouv, ldir, r / max(texel * float(textureSize(u_solid_map, 0).x), 1e-20));
                // u_solid_extra: only the opacity the layers' surfaces at this sample do not already give
                if (u_solid_extra) a_s = max(a_s - a_here, 0.0);
                A += (1.0 - A) * a_s;
            }
        }
        d += u_step * s;
    }
    return L;
}
