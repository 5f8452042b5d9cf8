// The scene's BSDF exactly as Mitsuba 3 evaluates it (Twin: tests/oracle.py::bsdf_eval):
//   blendbsdf(weight=w, diffuse(albedo), roughconductor(material='none', distribution='ggx', alpha))
//   eval = (1 - w) * albedo/pi * cos_o  +  w * D(h) * G(wi, wo, h) / (4 cos_i)
// Mitsuba's naming: wi = direction towards the viewer, wo = direction towards the light, both unit,
// in world space here; n = unit shading normal.  eval() INCLUDES the cosine foreshortening cos_o
// (Mitsuba's BSDF::eval convention).  Both lobes are one-sided: 0 unless cos_i > 0 and cos_o > 0.
//   D: GGX (include/mitsuba/render/microfacet.h, eval), 0 where D*cos(theta_m) <= 1e-20
//   G: separable Smith, G1(v, m) = 2 / (1 + sqrt(1 + alpha^2 tan^2(theta_v))), 1 at normal incidence,
//      0 if dot(v, m) * cos(theta_v) <= 0 (microfacet.h, smith_g1)
//   F = 1 (material 'none', specular_reflectance 1)
#include "common.glsl"

float ggx_D(float cos_m, float alpha) {
    float a2 = alpha * alpha;
    float c2 = cos_m * cos_m;
    float s2 = max(1.0 - c2, 0.0);
    float t = s2 / a2 + c2;
    float d = 1.0 / (PI * a2 * t * t);
    return (d * cos_m > 1e-20) ? d : 0.0;
}

// v: direction, m: microfacet normal, cos_v = dot(n, v), v_dot_m = dot(v, m)
float smith_g1(float cos_v, float v_dot_m, float alpha) {
    float xy_alpha_2 = alpha * alpha * max(1.0 - cos_v * cos_v, 0.0);
    if (xy_alpha_2 == 0.0) return (v_dot_m * cos_v <= 0.0) ? 0.0 : 1.0;
    float tan_theta_alpha_2 = xy_alpha_2 / (cos_v * cos_v);
    float g = 2.0 / (1.0 + sqrt(1.0 + tan_theta_alpha_2));
    return (v_dot_m * cos_v <= 0.0) ? 0.0 : g;
}

// GGX conductor lobe, F = 1, including cos_o.
float ggx_eval(vec3 n, vec3 wi, vec3 wo, float alpha) {
    float cos_i = dot(n, wi);
    float cos_o = dot(n, wo);
    if (cos_i <= 0.0 || cos_o <= 0.0) return 0.0;
    vec3 h = normalize(wi + wo);
    float D = ggx_D(dot(n, h), alpha);
    if (D == 0.0) return 0.0;
    float G = smith_g1(cos_i, dot(wi, h), alpha) * smith_g1(cos_o, dot(wo, h), alpha);
    return D * G / (4.0 * cos_i);
}

// Lambert lobe including cos_o.
vec3 diffuse_eval(vec3 n, vec3 wi, vec3 wo, vec3 albedo) {
    float cos_i = dot(n, wi);
    float cos_o = dot(n, wo);
    if (cos_i <= 0.0 || cos_o <= 0.0) return vec3(0.0);
    return albedo * (INV_PI * cos_o);
}

// Full material: (1 - w) * diffuse + w * ggx, including cos_o.
vec3 bsdf_eval(vec3 n, vec3 wi, vec3 wo, vec3 albedo, float glossy_weight, float glossy_alpha) {
    vec3 f = (1.0 - glossy_weight) * diffuse_eval(n, wi, wo, albedo);
    if (glossy_weight > 0.0) f += vec3(glossy_weight * ggx_eval(n, wi, wo, glossy_alpha));
    return f;
}
