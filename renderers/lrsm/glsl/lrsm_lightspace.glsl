// Light-space mapping shared by the LRSM passes: the core's shadow-map camera (same view/projection
// matrices, same LINEAR light depth as renderers/gl/glsl/shadow.glsl), at the RSM's resolution.
#include "shadow.glsl"

uniform float u_rsm_texel_scale;   // world size of one RSM texel (level 0): ortho constant, perspective x depth

// World size of one level-0 RSM texel at linear light depth z.
float rsmTexelWorld(float z) {
    return (u_shadow_ortho == 1) ? u_rsm_texel_scale : u_rsm_texel_scale * max(z, 0.0);
}

// Linear light depth of world point p.
float lightDepth(vec3 p) {
    return shadow_linear_depth((u_light_view * vec4(p, 1.0)).xyz);
}

// Project world point p into the light map: uv in [0,1]^2 (GL convention, (0,0) = first texel row)
// and its linear light depth z.  False outside the light frustum (no RSM data there).
bool lightProject(vec3 p, out vec2 uv, out float z) {
    vec3 pv = (u_light_view * vec4(p, 1.0)).xyz;
    z = shadow_linear_depth(pv);
    vec4 clip = u_light_proj * vec4(pv, 1.0);
    uv = vec2(0.0);
    if (clip.w <= 0.0) return false;
    uv = clip.xy / clip.w * 0.5 + 0.5;
    return z >= 0.0 && all(greaterThanEqual(uv, vec2(0.0))) && all(lessThanEqual(uv, vec2(1.0)));
}
