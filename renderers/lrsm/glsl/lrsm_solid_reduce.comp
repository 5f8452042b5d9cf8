#version 450 core
// Solid-interval pyramid per RSM layer (issue 15): level 0 from the slots of lrsm_solid.frag, each of
// the (up to two) intervals clipped to the layer's depth slab [b_l, b_{l+1}) (so a coarse texel merges
// only matter of similar depth: the entry-exit span of a merged texel is at most one slab), level L from
// L - 1.  Texel: x = entry (min over the footprint), y = exit (max), z = occupancy seen
// along the light-space u axis, w = along v (u_filter 0 'directional'); or z = w = occupancy (1 'max':
// max of the four children, a thin occluder never fades; 2 'mean': their mean, the RSM's box filter).
// Directional: z = share of the texel's v-rows holding matter somewhere along u = mean over the child
// rows of the max along u (a thin wall along v keeps z = 1 at every level, a wall along u halves), w
// likewise with u and v swapped; the gather weights them by the cone direction (lrsm_cone.glsl).
// An empty texel is (EMPTY_ENTRY, -EMPTY_ENTRY, 0, 0).
#include "lrsm_layers.glsl"
#include "lrsm_solid_slots.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(rgba32f, binding = 0) uniform readonly image2DArray u_src;
layout(rgba32f, binding = 1) uniform writeonly image2DArray u_dst;

uniform int u_level;        // level written
uniform int u_size;         // its size in texels
uniform int u_rsm_size;     // level-0 size
uniform float u_max_thickness;  // longest entry-exit interval kept (world units along the ray)
uniform int u_filter;       // 0 directional, 1 max, 2 mean

const float EMPTY_ENTRY = 1e30;
const uint EMPTY_SLOT = 0xFFFFFFFFu;

void main() {
    ivec2 t = ivec2(gl_GlobalInvocationID.xy);
    int layer = int(gl_GlobalInvocationID.z);
    if (t.x >= u_size || t.y >= u_size || layer >= u_layer_count) return;
    vec4 o = vec4(EMPTY_ENTRY, -EMPTY_ENTRY, 0.0, 0.0);
    if (u_level == 0) {
        // one invocation per texel and all layers (dispatched with one z slice): the texel's slots are read
        // once, and only the layers an interval overlaps are stored -- the level was filled with the empty
        // texel beforehand by a buffer copy (passes/solid.py).  Per-layer invocations storing every texel
        // made this level ~90 % of the pass (77 of 84 ms, Cornell 512^2 x 8 layers, llvmpipe)
        vec2 iv[2];
        int valid = 0;
        for (int k = 0; k < 2; ++k) {
            int base = 6 * (t.y * u_rsm_size + t.x) + 3 * k;
            uint e = solid_slots[base], x = solid_slots[base + 1], n = solid_slots[base + 2];
            if (e == EMPTY_SLOT || x == EMPTY_SLOT || x >= n) continue;
            float ze = uintBitsToFloat(e), zx = uintBitsToFloat(x);
            if (zx - ze > u_max_thickness) continue;
            iv[valid++] = vec2(ze, zx);
        }
        for (int l = 0; l < u_layer_count; ++l) {
            float lo = (l == 0) ? -EMPTY_ENTRY : u_layer_bounds[l];
            float hi = (l == u_layer_count - 1) ? EMPTY_ENTRY : u_layer_bounds[l + 1];
            vec4 ol = vec4(EMPTY_ENTRY, -EMPTY_ENTRY, 0.0, 0.0);
            for (int k = 0; k < valid; ++k) {
                float a = max(iv[k].x, lo), b = min(iv[k].y, hi);
                if (a < b) ol = vec4(min(ol.x, a), max(ol.y, b), 1.0, 1.0);
            }
            if (ol.z > 0.0) imageStore(u_dst, ivec3(t, l), ol);
        }
        return;
    } else {
        vec4 c[4];
        for (int k = 0; k < 4; ++k) {
            c[k] = imageLoad(u_src, ivec3(2 * t + ivec2(k & 1, k >> 1), layer));  // k & 1: along u, k >> 1: along v
            if (max(c[k].z, c[k].w) > 0.0) { o.x = min(o.x, c[k].x); o.y = max(o.y, c[k].y); }
        }
        if (u_filter == 0) {
            o.z = 0.5 * (max(c[0].z, c[1].z) + max(c[2].z, c[3].z));
            o.w = 0.5 * (max(c[0].w, c[2].w) + max(c[1].w, c[3].w));
        } else if (u_filter == 1) {
            o.z = o.w = max(max(c[0].z, c[1].z), max(c[2].z, c[3].z));
        } else {
            o.z = o.w = 0.25 * (c[0].z + c[1].z + c[2].z + c[3].z);
        }
    }
    imageStore(u_dst, ivec3(t, layer), o);
}
