#version 450 core
// Layered RSM generation, one program for both sub-passes (u_pass), so the depth of a fragment is
// computed by the very same code in both:
//   u_pass == 0: per (layer, texel) keep the nearest fragment depth (atomicMin in an SSBO; each
//                fragment belongs to exactly ONE layer, the one containing its light depth), so one
//                draw fills all K layers without a layered depth buffer.
//   u_pass == 1: the fragment that won its slot writes its attributes into the layer's texels:
//       directional (rgba16f, 6 array layers per RSM layer: 6 l + 2 axis + (n_axis < 0)): the surface
//           seen along +-x, +-y, +-z.  For axis i and sign s the texel holds
//           a_i = area * max(s n_i, 0)  (alpha)  and  a_i * L_exit  (rgb),
//           with area = 1 / |cos(n, light ray)| (at most u_max_area) the surface area per unit texel
//           area and L_exit = (1-w) albedo E_light / pi * lit the Lambertian exitant radiance.  The mip
//           average of a_i projected on a direction gives the share of the footprint the surfaces
//           cover seen from there, separately for surfaces facing either way (as anisotropic voxels).
//       moments (rgba32f): x = z', y = z'^2, z = 1 (coverage), with z' = z - b_k (depth inside the layer),
//           w = GGX alpha of a glossy sender (0 otherwise)
//       glossy (rgba16f, K layers): rgb = w_glossy * E_perp * lit (the incident term I f / d^2 or E of a
//           glossy surface lit from its front side), a = 1 for a glossy sender: the gather evaluates
//           the GGX lobe towards each receiver (lrsm_cone.glsl)
//   Everything is premultiplied by coverage (= 1 here) so mip-maps average it correctly; a texel
//   no surface reaches stays 0 (coverage 0).  "lit": nearest surface along the light ray, tested
//   with the core's shadow map (u_lit_test == 0) or with the layers themselves (1: no nearer layer
//   holds a surface at this texel).
//   Sub-pass 1 also ORs into layer_present[layer] which of the layer's arrays it writes a non-zero texel
//   to: bit 2 i + s the directional layer 6 l + 2 i + s, bit 6 the glossy layer, bit 7 the moments (any
//   surface); a clear bit is an exact zero layer at every mip level, whose lookups the gather skips (knob
//   skip_empty_layers, lrsm_cone.glsl).
#include "common.glsl"
#include "light.glsl"
#include "material.glsl"
#include "lrsm_lightspace.glsl"
#include "lrsm_layers.glsl"
#include "lrsm_solid_slots.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;

layout(std430, binding = 0) buffer DepthSlots { uint slots[]; };
layout(rgba16f, binding = 0) uniform writeonly image2DArray u_img_directional;
layout(rgba32f, binding = 1) uniform writeonly image2DArray u_img_moments;
layout(rgba16f, binding = 2) uniform writeonly image2DArray u_img_glossy;
layout(std430, binding = 4) buffer LayerPresent { uint layer_present[]; };

uniform int u_pass;
uniform int u_rsm_size;
uniform int u_lit_test;    // 0: core shadow map, 1: layers
uniform float u_max_area;  // cap of the area factor 1 / |cos| for surfaces grazing the light rays
uniform mat3 u_facing_frame;  // world -> the facing textures' axes (knob facing_axes; identity = world axes)
uniform bool u_solid_slots;   // knob solid: sub-pass u_pass also fills row u_pass of the solid slots (lrsm_solid_slots.glsl)

const uint EMPTY_SLOT = 0xFFFFFFFFu;
const float HALF_ZERO = 2.98023224e-8;  // 2^-25: the largest float a half-float store rounds to 0

void main() {
    if (material_cut(v_uv)) discard;
    precise float z = lightDepth(v_world);
    int layer = layerOf(z);
    float zr = max(z - u_layer_bounds[layer], 0.0);
    uint key = floatBitsToUint(zr);           // order-preserving for zr >= 0
    ivec2 t = ivec2(gl_FragCoord.xy);
    int base = t.y * u_rsm_size + t.x;
    int slot = layer * u_rsm_size * u_rsm_size + base;
    if (u_solid_slots) {  // before any discard: the solid rows see every fragment
        vec3 sray = (u_rsm_ortho == 1) ? u_light_direction : normalize(v_world - u_light_position);
        solidSlotsRow(u_pass, base, z, v_normal, sray);
    }
    if (u_pass == 0) {
        atomicMin(slots[slot], key);
        return;
    }
    if (slots[slot] != key) discard;          // not the nearest surface of this layer at this texel
    vec3 n = normalize(v_normal);
    vec3 to_light;
    float dist;
    vec3 e = light_incident(v_world, to_light, dist);
    float cos_l = dot(n, to_light);
    float lit = 0.0;
    if (cos_l > 0.0) {
        if (u_lit_test == 0) {
            lit = shadow_visibility(v_world, n);
        } else {
            lit = 1.0;
            for (int l = 0; l < layer; ++l)
                if (slots[l * u_rsm_size * u_rsm_size + base] != EMPTY_SLOT) { lit = 0.0; break; }
        }
    }
    vec3 albedo = material_albedo(v_uv) * (1.0 - u_glossy_weight);
    vec3 l_exit = albedo * e * (max(cos_l, 0.0) * lit * INV_PI);
    vec3 ray = (u_rsm_ortho == 1) ? u_light_direction : normalize(v_world - u_light_position);
    float area = min(1.0 / max(abs(dot(n, ray)), 1e-6), u_max_area);
    vec3 nf = u_facing_frame * n;
    bool glossy = u_glossy_weight > 0.0;
    uint present = glossy ? 0xC0u : 0x80u;
    for (int i = 0; i < 3; ++i) {
        float ap = area * max(nf[i], 0.0), am = area * max(-nf[i], 0.0);
        imageStore(u_img_directional, ivec3(t, 6 * layer + 2 * i), vec4(l_exit * ap, ap));
        imageStore(u_img_directional, ivec3(t, 6 * layer + 2 * i + 1), vec4(l_exit * am, am));
        // a texel is stored as half floats: a value <= 2^-25 stores 0 under round-to-nearest-even and under
        // round-toward-zero alike, so a layer whose every component stayed below it is an exact zero layer
        if (max(ap, max(l_exit.r, max(l_exit.g, l_exit.b)) * ap) > HALF_ZERO) present |= 1u << uint(2 * i);
        if (max(am, max(l_exit.r, max(l_exit.g, l_exit.b)) * am) > HALF_ZERO) present |= 1u << uint(2 * i + 1);
    }
    if ((layer_present[layer] & present) != present) atomicOr(layer_present[layer], present);
    // w > 0 exactly where a glossy sender is (the gather skips the glossy texel where w = 0): alpha >= 1e-6
    imageStore(u_img_moments, ivec3(t, layer), vec4(zr, zr * zr, 1.0, glossy ? max(u_glossy_alpha, 1e-6) : 0.0));
    vec3 e_glossy = (glossy && cos_l > 0.0) ? u_glossy_weight * e * lit : vec3(0.0);
    imageStore(u_img_glossy, ivec3(t, layer), vec4(e_glossy, glossy ? 1.0 : 0.0));
}
