// Light-space mapping of the layered RSM: the light camera of renderers/gl/lights.py:light_view at the
// RSM's resolution, with the same LINEAR light depth convention as the core's shadow map
// (renderers/gl/glsl/shadow.glsl): spot = distance along the light axis, directional = distance along
// the light direction from the near plane.  Its matrices are u_rsm_* and NOT shadow.glsl's
// u_light_view / u_light_proj: the core's map may use another frustum (a directional map is fitted to
// the camera's view), and the attribute pass looks the core's map up with the core's matrices.
#include "shadow.glsl"

uniform mat4 u_rsm_view;           // world -> RSM light view (looks down -Z)
uniform mat4 u_rsm_proj;           // RSM light view -> clip
uniform int u_rsm_ortho;           // 1 for a directional light
uniform float u_rsm_near;          // near plane (subtracted from an orthographic depth)
uniform float u_rsm_texel_scale;   // world size of one RSM texel (level 0): ortho constant, perspective x depth

// World size of one level-0 RSM texel at linear light depth z.
float rsmTexelWorld(float z) {
    return (u_rsm_ortho == 1) ? u_rsm_texel_scale : u_rsm_texel_scale * max(z, 0.0);
}

float rsmLinearDepth(vec3 pv) {
    return (u_rsm_ortho == 1) ? (-pv.z - u_rsm_near) : -pv.z;
}

// Linear light depth of world point p.
float lightDepth(vec3 p) {
    return rsmLinearDepth((u_rsm_view * vec4(p, 1.0)).xyz);
}

// Project world point p into the RSM: uv in [0,1]^2 (GL convention, (0,0) = first texel row)
// and its linear light depth z.  False outside the light frustum (no RSM data there).
bool lightProject(vec3 p, out vec2 uv, out float z) {
    vec3 pv = (u_rsm_view * vec4(p, 1.0)).xyz;
    z = rsmLinearDepth(pv);
    vec4 clip = u_rsm_proj * vec4(pv, 1.0);
    uv = vec2(0.0);
    if (clip.w <= 0.0) return false;
    uv = clip.xy / clip.w * 0.5 + 0.5;
    return z >= 0.0 && all(greaterThanEqual(uv, vec2(0.0))) && all(lessThanEqual(uv, vec2(1.0)));
}
