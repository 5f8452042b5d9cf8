#version 450 core
// Direct lighting from the scene's one light: bsdf_eval(n_s, wi, wo) * incident * visibility.
#include "brdf.glsl"
#include "light.glsl"
#include "shadow.glsl"
uniform sampler2D u_g_position;
uniform sampler2D u_g_normal;
uniform sampler2D u_g_albedo;
uniform sampler2D u_g_geometry;
uniform vec3 u_camera_position;
layout(location = 0) out vec4 o_color;
void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 P = texelFetch(u_g_position, px, 0);
    if (P.w == 0.0) { o_color = vec4(0.0, 0.0, 0.0, 1.0); return; }
    vec3 p = P.xyz;
    vec3 n = texelFetch(u_g_normal, px, 0).xyz;
    vec4 A = texelFetch(u_g_albedo, px, 0);
    vec4 G = texelFetch(u_g_geometry, px, 0);
    vec3 wi = normalize(u_camera_position - p);
    vec3 wo; float dist;
    vec3 Li = light_incident(p, wo, dist);
    vec3 f = bsdf_eval(n, wi, wo, A.rgb, A.w, G.w);
    vec3 ng = G.xyz * (dot(G.xyz, wo) >= 0.0 ? 1.0 : -1.0);  // offset towards the light side
    float vis = shadow_visibility(p, ng);
    // alpha = shadow-map visibility (read by the parity edge mask), 1 for background
    o_color = vec4(f * Li * vis, vis);
}
