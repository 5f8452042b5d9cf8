// Shadow-map lookup (see renderers/gl/passes/shadowmap.py).  The map stores the LINEAR light depth
// (spot: distance along the light axis, directional: distance along the light direction from the
// near plane), in world units.  Bias is expressed in shadow-map texels of world size at the receiver
// depth, so one knob works for any scene scale.
#include "counters.glsl"
uniform sampler2D u_shadow_map;    // R32F linear light depth, NEAREST
uniform mat4 u_light_view;         // world -> light view (looks down -Z)
uniform mat4 u_light_proj;         // light view -> clip
uniform int u_shadow_ortho;        // 1 for a directional (orthographic) map
uniform float u_shadow_texel_scale;// world size of one texel: ortho: constant; perspective: times depth
uniform float u_shadow_depth_bias; // in texels
uniform float u_shadow_normal_bias;// in texels, along the geometric normal
uniform float u_shadow_slope_bias; // in texels per unit tan(angle between normal and light)
uniform float u_shadow_near;       // light near plane (world units; subtracted for ortho depth)
uniform int u_shadow_pcf;          // 0: hard, 1: PCF
uniform float u_shadow_pcf_radius; // PCF kernel radius in texels

// PCF taps away from the lookup centre compare against the receiver plane extrapolated to the tap:
// the extra bias is |offset| * tan(angle between normal and light) texels, tan clamped to this.
const float SHADOW_MAX_SLOPE = 8.0;

float shadow_texel_world(float depth) {
    return (u_shadow_ortho == 1) ? u_shadow_texel_scale : u_shadow_texel_scale * depth;
}

// Linear light depth of a light-view-space point.
float shadow_linear_depth(vec3 pv) {
    return (u_shadow_ortho == 1) ? (-pv.z - u_shadow_near) : -pv.z;
}

// Visibility in [0, 1] of world point p with geometric normal ng (facing the light side or not).
float shadow_visibility(vec3 p, vec3 ng) {
    vec3 pv0 = (u_light_view * vec4(p, 1.0)).xyz;
    float texel = shadow_texel_world(max(shadow_linear_depth(pv0), 0.0));
    vec3 pw = p + ng * (u_shadow_normal_bias * texel);
    vec3 pv = (u_light_view * vec4(pw, 1.0)).xyz;
    vec4 clip = u_light_proj * vec4(pv, 1.0);
    if (clip.w <= 0.0) return 1.0;
    vec3 ndc = clip.xyz / clip.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return 1.0;
    vec3 to_light_v = (u_shadow_ortho == 1) ? vec3(0.0, 0.0, 1.0) : normalize(-pv);
    float c = abs(dot(normalize(mat3(u_light_view) * ng), to_light_v));
    float slope = min(sqrt(max(1.0 - c * c, 0.0)) / max(c, 1e-4), SHADOW_MAX_SLOPE);
    float d = shadow_linear_depth(pv) - (u_shadow_depth_bias + u_shadow_slope_bias * slope) * texel;
    if (u_shadow_pcf == 0) {
        COUNT_FETCH(3, 1);  // shadow-map tap
        return (d <= texture(u_shadow_map, uv).r) ? 1.0 : 0.0;
    }
    vec2 ts = 1.0 / vec2(textureSize(u_shadow_map, 0));
    float r = max(u_shadow_pcf_radius, 0.5);
    int n = int(ceil(r));
    float sum = 0.0, wsum = 0.0;
    for (int y = -n; y <= n; ++y)
        for (int x = -n; x <= n; ++x) {
            vec2 o = vec2(x, y);
            if (dot(o, o) > r * r + 0.5) continue;
            float dt = d - length(o) * slope * texel;
            COUNT_FETCH(3, 1);  // shadow-map tap
            sum += (dt <= texture(u_shadow_map, uv + o * ts).r) ? 1.0 : 0.0;
            wsum += 1.0;
        }
    return sum / wsum;
}
