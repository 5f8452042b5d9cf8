#version 450 core
// Reflective shadow map texel = one virtual point light (Dachsbacher & Stamminger 2005):
//   flux    = diffuse albedo * incident flux through the texel [W]
//             spot: I f(theta) * texel solid angle = (I f / d^2) * (texel_scale * z)^2 * cos(theta)
//             sun:  E * texel area                  = E * texel_scale^2
//   normal  = unit shading normal (w = 1 where a surface was drawn)
//   position= world position (w = 1 where a surface was drawn)
// Surfaces are one-sided like Mitsuba's diffuse BSDF: a texel lit from behind reflects nothing.
#include "common.glsl"
#include "light.glsl"
#include "material.glsl"

uniform mat4 u_rsm_view;          // world -> light view
uniform float u_rsm_texel_scale;  // LightView.texel_scale for this map size
uniform int u_rsm_ortho;          // 1 for a directional light

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
layout(location = 0) out vec4 o_flux;
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec4 o_position;

void main() {
    if (material_cut(v_uv)) discard;
    vec3 n = normalize(v_normal);
    vec3 to_light;
    float dist;
    vec3 incident = light_incident(v_world, to_light, dist);
    float area_perp;  // texel footprint area perpendicular to the light ray, world units^2
    if (u_rsm_ortho == 1) {
        area_perp = u_rsm_texel_scale * u_rsm_texel_scale;
    } else {
        float z = -(u_rsm_view * vec4(v_world, 1.0)).z;
        float cos_axis = max(dot(-to_light, u_light_direction), 0.0);
        area_perp = (u_rsm_texel_scale * z) * (u_rsm_texel_scale * z) * cos_axis;
    }
    float facing = dot(n, to_light) > 0.0 ? 1.0 : 0.0;
    vec3 albedo = (1.0 - u_glossy_weight) * material_albedo(v_uv);
    o_flux = vec4(albedo * incident * (area_perp * facing), 1.0);
    o_normal = vec4(n, 1.0);
    o_position = vec4(v_world, 1.0);
}
