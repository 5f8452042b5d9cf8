#version 450 core
// Voxel cone tracing (Crassin et al. 2011) over the pre-filtered 3D texture (premultiplied
// radiance, opacity; renderers/vct/glsl/resolve.comp), front to back:
//   c += (1 - a) * c_s;   a += (1 - a) * a_s
// (anisotropic pre-filtering: sample_voxels) with a_s corrected for the step length (a_s' = 1 - (1 - a_s)^(step / diameter)).
// Diffuse:  L = (1 - w) * albedo * sum_k weight_k * L_k over the shared cone set (cones.glsl).
// Specular: + w * L_spec, one cone along the mirror direction, half-angle 2 atan(alpha_GGX)
//           (the GGX half-vector lobe holds half its energy within tan(theta_h) < alpha).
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
uniform sampler3D u_aniso0;       // ray directions +x, -x, +y, -y, +z, -z (resolve.comp, mipmap_aniso.comp)
uniform sampler3D u_aniso1;
uniform sampler3D u_aniso2;
uniform sampler3D u_aniso3;
uniform sampler3D u_aniso4;
uniform sampler3D u_aniso5;
uniform vec3 u_camera_position;
uniform float u_step;             // fraction of the cone diameter
uniform float u_start_offset;     // voxels
uniform float u_normal_offset;    // voxels
uniform float u_max_distance;     // world units
uniform int u_specular;           // 1: trace the specular cone on glossy pixels
uniform float u_max_lod;          // coarsest mip level

in vec2 v_uv;
layout(location = 0) out vec4 o_indirect;

// Opacity at which a cone stops (further samples change the result by < 1%).
const float OPACITY_DONE = 0.99;
// Widest specular cone half-angle, radians (just under 90 deg, keeps tan() finite).
const float MAX_CONE_HALF_ANGLE = 1.5;

// Pre-filtered voxel value seen by a ray travelling along dir at mip level lod: directional
// textures weighted by dir^2 (Crassin et al. 2011).
vec4 sample_voxels(vec3 uvw, float lod, vec3 dir) {
    if (u_aniso == 0) return textureLod(u_voxels, uvw, lod);
    float al = lod;
    vec3 w = dir * dir;
    vec4 s = w.x * (dir.x > 0.0 ? textureLod(u_aniso0, uvw, al) : textureLod(u_aniso1, uvw, al))
           + w.y * (dir.y > 0.0 ? textureLod(u_aniso2, uvw, al) : textureLod(u_aniso3, uvw, al))
           + w.z * (dir.z > 0.0 ? textureLod(u_aniso4, uvw, al) : textureLod(u_aniso5, uvw, al));
    return s;
}

vec3 trace_cone(vec3 origin, vec3 dir, float tan_half) {
    vec3 c = vec3(0.0);
    float a = 0.0;
    float extent = u_vox_size * float(u_vox_res);
    float t = u_start_offset * u_vox_size;
    while (t < u_max_distance && a < OPACITY_DONE) {
        float dia = max(u_vox_size, 2.0 * t * tan_half);
        float lod = log2(dia / u_vox_size);
        if (lod > u_max_lod) break;
        vec3 uvw = (origin + t * dir - u_vox_origin) / extent;
        if (any(lessThan(uvw, vec3(0.0))) || any(greaterThan(uvw, vec3(1.0)))) break;
        vec4 s = sample_voxels(uvw, lod, dir);
        COUNT_SAMPLE();
        COUNT_FETCH(3, u_aniso == 0 ? 1 : 3);
        float step_len = u_step * dia;
        if (s.a > 0.0) {
            float as = 1.0 - pow(1.0 - min(s.a, 1.0), u_step);
            c += (1.0 - a) * s.rgb * (as / s.a);
            a += (1.0 - a) * as;
        }
        t += step_len;
    }
    return c;
}

void main() {
    COUNTERS_BEGIN();
    vec4 gp = texture(u_g_position, v_uv);
    COUNT_GBUFFER(1);
    if (gp.w < 0.5) { o_indirect = vec4(0.0); COUNTERS_FLUSH(); return; }
    vec3 x = gp.xyz;
    vec3 n = normalize(texture(u_g_normal, v_uv).xyz);
    vec4 ga = texture(u_g_albedo, v_uv);
    float glossy_alpha = texture(u_g_geometry, v_uv).w;
    COUNT_GBUFFER(3);
    vec3 origin = x + n * (u_normal_offset * u_vox_size);
    mat3 frame = tangentFrame(n);
    vec3 Ld = vec3(0.0);
    for (int k = 0; k < u_cone_count; ++k)
        Ld += coneWeight(k) * trace_cone(origin, coneDirection(k, frame), u_cone_tan_half);
    vec3 L = (1.0 - ga.w) * ga.rgb * Ld;
    if (u_specular == 1 && ga.w > 0.0) {
        vec3 v = normalize(u_camera_position - x);
        vec3 r = reflect(-v, n);
        if (dot(r, n) > 0.0) {
            float tan_half = tan(min(2.0 * atan(glossy_alpha), MAX_CONE_HALF_ANGLE));
            L += ga.w * trace_cone(origin, r, tan_half);
        }
    }
    o_indirect = vec4(L, 1.0);
    COUNTERS_FLUSH();
}
