#version 450 core
// Direct lighting from the scene's one light: bsdf_eval(n_s, wi, wo) * incident * visibility.
#include "brdf.glsl"
#include "light.glsl"
#include "shadow.glsl"
#include "gbuffer.glsl"
#include "counters.glsl"
uniform vec3 u_camera_position;
layout(location = 0) out vec4 o_color;
void main() {
    COUNTERS_BEGIN();
    GSample g = gbuffer_fetch(ivec2(gl_FragCoord.xy));
    COUNT_GBUFFER(4);
    if (!g.covered) { o_color = vec4(0.0, 0.0, 0.0, 1.0); COUNTERS_FLUSH(); return; }
    vec3 wi = normalize(u_camera_position - g.position);
    vec3 wo; float dist;
    vec3 Li = light_incident(g.position, wo, dist);
    vec3 f = bsdf_eval(g.normal, wi, wo, g.albedo, g.glossy_weight, g.glossy_alpha);
    vec3 ng = g.geometric_normal * (dot(g.geometric_normal, wo) >= 0.0 ? 1.0 : -1.0);  // towards the light side
    float vis = shadow_visibility(g.position, ng);
    // alpha = shadow-map visibility (read by the parity edge mask), 1 for background
    o_color = vec4(f * Li * vis, vis);
    COUNTERS_FLUSH();
}
