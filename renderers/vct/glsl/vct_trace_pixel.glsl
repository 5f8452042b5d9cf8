// One pixel's voxel cone trace (Crassin et al. 2011), shared by the full-screen trace (trace.frag) and the
// full-resolution re-trace of the pixels a half-resolution trace's upsample lists (vct_retrace.comp, knob
// edge_retrace).  The header of trace.frag describes the compositing and the lighting.
#ifndef VCT_TRACE_PIXEL_GLSL
#define VCT_TRACE_PIXEL_GLSL
#include "common.glsl"
#include "cones.glsl"
#include "voxel_grid.glsl"
// COUNT_* macros: empty unless compiled with COUNTERS (passes/trace.py)
#include "counters.glsl"

uniform sampler2D u_g_position;   // G-buffer of renderers/gl/passes/gbuffer.py
uniform sampler2D u_g_normal;
uniform sampler2D u_g_albedo;     // w = glossy weight
uniform sampler2D u_g_geometry;   // w = glossy alpha
uniform sampler3D u_voxels;       // isotropic texture and its box-filtered mips (u_aniso == 0)
uniform int u_aniso;              // 1: sample the six directional textures instead
uniform int u_aniso_norm;         // 1: renormalise the dir^2 blend over the axes that hold surfaces
uniform int u_aniso_blend;        // 0 dir^2 on opacities (Crassin et al.), 1 |dir| on optical depths
uniform int u_opacity_interp;     // 0 textures hold (a L, a), 1 (tau L, tau) (voxel_grid.glsl)
uniform sampler3D u_aniso0;       // ray directions +x, -x, +y, -y, +z, -z (resolve.comp, mipmap_aniso.comp)
uniform sampler3D u_aniso1;
uniform sampler3D u_aniso2;
uniform sampler3D u_aniso3;
uniform sampler3D u_aniso4;
uniform sampler3D u_aniso5;
uniform sampler3D u_aniso_axes;    // rgb: per axis, both signs' stored opacity (or optical depth) summed
uniform vec3 u_camera_position;
uniform float u_step;             // fraction of the cone diameter
uniform float u_lod_bias;         // mip level offset from log2(diameter / voxel) (knob lod_bias)
uniform float u_start_offset;     // voxels
uniform float u_normal_offset;    // voxels
uniform float u_max_distance;     // world units
uniform int u_specular;           // 1: trace the specular cone on glossy pixels
uniform float u_max_lod;          // coarsest mip level
uniform int u_grid_border;        // 0 stop, 1 empty, 2 clamp (renderers/vct/config.py GRID_BORDERS)


// Opacity at which a cone stops (further samples change the result by < 1%).
const float OPACITY_DONE = 0.99;
// Widest specular cone half-angle, radians (just under 90 deg, keeps tan() finite).
const float MAX_CONE_HALF_ANGLE = 1.5;

// Stored texel (u_opacity_interp: (a L, a) or (tau L, tau), voxel_grid.glsl) -> (tau L, tau), the
// optical depth of one texel crossing.
vec4 as_depth(vec4 s) {
    return u_opacity_interp == 1 ? s : opacity_to_depth(s, TAU_SOLID);
}
vec4 as_opacity(vec4 s) {
    return u_opacity_interp == 1 ? depth_to_opacity(s) : s;
}

// Pre-filtered voxel value seen by a ray travelling along dir at mip level lod, as (tau L, tau) per
// texel length.
// u_aniso_blend 0 "dir2" (Crassin et al. 2011): the directional textures' opacities weighted by
// dir^2.  Renormalised (u_aniso_norm, with the occupancy models): a texture whose axis holds no
// surface at all (both signs transparent: a floor seen along x) drops out of the dir^2 weights
// instead of counting as empty space, so an opaque one-sided voxel crossed obliquely from its front
// stays opaque (alpha 1 instead of dir_axis^2) and shows its full Lambertian radiance.
// u_aniso_blend 1 "projected": optical depths weighted by |dir_i|.  A surface layer perpendicular
// to axis i with opacity a_i along i (its coverage of the cross-section) is crossed by a ray along
// dir over a path 1/|dir_i| texels long; tau_i |dir_i| per texel of path gives it the same opacity
// a_i at every angle (its projected area grows as |dir_i| and so does the cross-section it covers),
// and an opaque wall stays opaque however obliquely a cone meets it.  Empty axes add nothing, so
// no renormalisation is needed.
// u_aniso_blend 2 "spread": as "dir2" renormalised, but weighted by the second moments of the cone's
// own directions instead of its axis's, each axis's weight split between the texture its axis faces
// and the opposite one by the cone's share of directions on each side (coneDirectionMoments,
// cones.glsl).
const float AXIS_EMPTY = 1e-3;
vec3 g_cone_moment = vec3(0.0);  // the traced cone's coneDirectionMoments (set once per cone by trace_cone)
vec3 g_cone_side = vec3(1.0);
// Every voxel lookup of a sample goes through here, so the work counters count the lookups that run
// (the counted variant, -DCOUNTERS), whatever the blend reads.
vec4 voxelLookup(sampler3D t, vec3 uvw, float lod) {
    COUNT_FETCH(3, 1);
    return textureLod(t, uvw, lod);
}

vec4 sample_voxels(vec3 uvw, float lod, vec3 dir) {
    if (u_aniso == 0) return as_depth(voxelLookup(u_voxels, uvw, lod));
    vec4 sx = dir.x > 0.0 ? voxelLookup(u_aniso0, uvw, lod) : voxelLookup(u_aniso1, uvw, lod);
    vec4 sy = dir.y > 0.0 ? voxelLookup(u_aniso2, uvw, lod) : voxelLookup(u_aniso3, uvw, lod);
    vec4 sz = dir.z > 0.0 ? voxelLookup(u_aniso4, uvw, lod) : voxelLookup(u_aniso5, uvw, lod);
    if (u_aniso_blend == 1) {
        vec3 w = abs(dir);
        return w.x * as_depth(sx) + w.y * as_depth(sy) + w.z * as_depth(sz);
    }
    if (u_aniso_blend == 2) {
        vec4 ox = as_opacity(dir.x > 0.0 ? voxelLookup(u_aniso1, uvw, lod) : voxelLookup(u_aniso0, uvw, lod));
        vec4 oy = as_opacity(dir.y > 0.0 ? voxelLookup(u_aniso3, uvw, lod) : voxelLookup(u_aniso2, uvw, lod));
        vec4 oz = as_opacity(dir.z > 0.0 ? voxelLookup(u_aniso5, uvw, lod) : voxelLookup(u_aniso4, uvw, lod));
        sx = as_opacity(sx);
        sy = as_opacity(sy);
        sz = as_opacity(sz);
        vec3 m = g_cone_moment * step(vec3(AXIS_EMPTY), vec3(sx.a + ox.a, sy.a + oy.a, sz.a + oz.a));
        float norm = m.x + m.y + m.z;
        if (norm <= 0.0) return vec4(0.0);
        m /= norm;
        vec3 q = g_cone_side;
        vec4 o = m.x * mix(ox, sx, q.x) + m.y * mix(oy, sy, q.y) + m.z * mix(oz, sz, q.z);
        return opacity_to_depth(o, TAU_SOLID);
    }
    vec3 w = dir * dir;
    sx = as_opacity(sx);
    sy = as_opacity(sy);
    sz = as_opacity(sz);
    if (u_aniso_norm == 1) {
        // one lookup of the axis-occupancy texture (both signs' stored alpha summed per axis, filtered
        // like them) instead of the three opposite-sign textures: the same test, 4 lookups a sample, not 6
        w *= step(vec3(AXIS_EMPTY), voxelLookup(u_aniso_axes, uvw, lod).rgb);
        float norm = w.x + w.y + w.z;
        if (norm <= 0.0) return vec4(0.0);
        w /= norm;
    }
    return opacity_to_depth(w.x * sx + w.y * sy + w.z * sz, TAU_SOLID);
}

// How the last traced cone ended (read by the CONE_TRANSMITTANCE diagnostic, passes/trace.py):
// its final opacity and why it stopped (0 opaque or max distance, 1 left the grid, 2 wider than the grid).
float g_cone_alpha = 0.0;
int g_cone_end = 0;

vec3 trace_cone(vec3 origin, vec3 dir, float tan_half) {
    origin = u_vox_frame * origin;  // world -> the grid's frame (identity for the world-aligned grid)
    dir = u_vox_frame * dir;
    if (u_aniso_blend == 2) coneDirectionMoments(dir, tan_half, g_cone_moment, g_cone_side);
    g_cone_end = 0;
    vec3 c = vec3(0.0);
    float a = 0.0;
    float extent = u_vox_size * float(u_vox_res);
    float t = u_start_offset * u_vox_size;
    // u_grid_border 3 "exit": as "stop", but a step that would leave the grid is shortened to end
    // just inside it, so the last stretch of the volume (a wall on its border) is sampled once
    vec3 inv = 1.0 / dir;
    vec3 lo_t = (u_vox_origin - origin) * inv, hi_t = (u_vox_origin + extent - origin) * inv;
    vec3 far_t = max(lo_t, hi_t);
    float t_exit = min(far_t.x, min(far_t.y, far_t.z)) * (1.0 - 1e-4);
    bool exit_sampled = false;
    float step_frac = u_step;   // length of the step that led to this sample / diameter
    while (t < u_max_distance && a < OPACITY_DONE) {
        float dia = max(u_vox_size, 2.0 * t * tan_half);
        float lod = log2(dia / u_vox_size);
        if (lod > u_max_lod) {
            g_cone_end = 2;
            break;
        }
        vec3 uvw = (origin + t * dir - u_vox_origin) / extent;
        // u_grid_border: 0 "stop" (the cone ends when its axis leaves the grid); 1 "empty" (it ends
        // when its whole footprint has left; samples near a face get the share a zero border would
        // leave: 1 a texel from the face, 0.5 on it, 0 beyond); 2 "clamp" (as 1, reading the border
        // voxels replicated outward: a closed exterior, walls on the border act as thick walls)
        float margin = (u_grid_border > 0 ? 0.5 * dia : 0.0) / extent;
        if (any(lessThan(uvw, vec3(-margin))) || any(greaterThan(uvw, vec3(1.0 + margin)))) {
            g_cone_end = 1;
            break;
        }
        // u_lod_bias < 0 reads a finer level than the footprint's: a trilinear lookup at level
        // log2(d / voxel) spreads over +-1 texel = +-d, twice the sample's sphere; at bias -1 its
        // support is the sphere's diameter.  The step's optical depth counts the texels it crosses at
        // the level read (step / texel), so a wall's opacity does not depend on the level.
        // (bias 0, a compiled constant, takes 1 exactly: Crassin's trace bit for bit, not exp2(log2(x)))
        float lod_read = max(lod + u_lod_bias, 0.0);
        float texels_per_dia = u_lod_bias == 0.0 ? 1.0 : dia / (u_vox_size * exp2(lod_read));
        vec4 s = sample_voxels(clamp(uvw, vec3(0.0), vec3(1.0)), lod_read, dir);
        if (u_grid_border == 1) {
            vec3 beyond = max(-uvw, uvw - 1.0) * extent;  // signed distance past the nearer face, world
            vec3 share = clamp(0.5 - beyond / dia, 0.0, 1.0);
            s *= share.x * share.y * share.z;
        }
        COUNT_SAMPLE();
        float step_len = u_step * dia;
        if (s.a > 0.0) {
            // s = (tau L, tau) per texel length: opacity of this step 1 - exp(-tau step / texel)
            // (step_frac * texels_per_dia = step / texel at the level read)
            float as = 1.0 - exp(-s.a * step_frac * texels_per_dia);
            c += (1.0 - a) * s.rgb * (as / s.a);
            a += (1.0 - a) * as;
        }
        step_frac = u_step;
        if (u_grid_border == 3 && t + step_len > t_exit) {
            if (exit_sampled || t >= t_exit) {
                g_cone_end = 1;
                break;
            }
            step_frac = max(t_exit - t, 0.0) / step_len * u_step;
            step_len = t_exit - t;
            exit_sampled = true;
        }
        t += step_len;
    }
    g_cone_alpha = a;
    return c;
}

#ifdef ONLY_CONE
uniform int u_only_cone;  // the one diffuse cone traced (VCTRenderer.cone_images); no specular cone
#endif

// The surface at G-buffer pixel px (false where there is none): its position x, its unit normal n and the
// diffuse cones' origin, pushed off it by u_normal_offset voxels.
bool pixelSurface(ivec2 px, out vec3 x, out vec3 n, out vec3 origin) {
    vec4 gp = texelFetch(u_g_position, px, 0);
    COUNT_GBUFFER(1);
    if (gp.w < 0.5) return false;
    x = gp.xyz;
    n = normalize(texelFetch(u_g_normal, px, 0).xyz);
    COUNT_GBUFFER(1);
    origin = x + n * (u_normal_offset * u_vox_size);
    return true;
}

// The indirect light (rgb; a = 1) of G-buffer pixel px: the diffuse cone set and, on glossy pixels, the
// specular cone.  A pixel without a surface gives 0.
vec4 tracePixel(ivec2 px) {
    vec3 x, n, origin;
    if (!pixelSurface(px, x, n, origin)) return vec4(0.0);
    vec4 ga = texelFetch(u_g_albedo, px, 0);
    float glossy_alpha = texelFetch(u_g_geometry, px, 0).w;
    COUNT_GBUFFER(2);
    mat3 frame = tangentFrame(n);
    vec3 Ld = vec3(0.0);
    for (int k = 0; k < u_cone_count; ++k) {
#ifdef ONLY_CONE
        if (k != u_only_cone) continue;
#endif
        Ld += coneWeight(k) * trace_cone(origin, coneDirection(k, frame), u_cone_tan_half);
    }
    vec3 L = (1.0 - ga.w) * ga.rgb * Ld;
#ifndef ONLY_CONE
    if (u_specular == 1 && ga.w > 0.0) {
        vec3 v = normalize(u_camera_position - x);
        vec3 r = reflect(-v, n);
        if (dot(r, n) > 0.0) {
            float tan_half = tan(min(2.0 * atan(glossy_alpha), MAX_CONE_HALF_ANGLE));
            L += ga.w * trace_cone(origin, r, tan_half);
        }
    }
#endif
    return vec4(L, 1.0);
}
#endif
