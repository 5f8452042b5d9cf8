#version 450 core
// Solid-interval pyramid (issue 15): level 0 from the slots of lrsm_solid.frag (interval u_interval),
// level L from L - 1.
// Texel: x = entry (min over the footprint), y = exit (max), z = occupancy, w = 1 where level 0 is solid.
//   occupancy: u_max_filter true: max over the four children (a thin occluder keeps occupancy 1 at
//   every level: it does not fade), false: their mean (the box filter of the layered RSM's mips).
// An empty texel is (EMPTY_ENTRY, -EMPTY_ENTRY, 0, 0).
layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, binding = 0) buffer SolidSlots { uint slots[]; };
layout(rgba32f, binding = 0) uniform readonly image2D u_src;
layout(rgba32f, binding = 1) uniform writeonly image2D u_dst;

uniform int u_level;        // level written
uniform int u_interval;     // 0 or 1: which interval of the slots this texture holds
uniform int u_size;         // its size in texels
uniform int u_rsm_size;     // level-0 size
uniform float u_max_thickness;  // longest entry-exit interval kept (world units along the ray)
uniform bool u_max_filter;

const float EMPTY_ENTRY = 1e30;
const uint EMPTY_SLOT = 0xFFFFFFFFu;

void main() {
    ivec2 t = ivec2(gl_GlobalInvocationID.xy);
    if (t.x >= u_size || t.y >= u_size) return;
    vec4 o = vec4(EMPTY_ENTRY, -EMPTY_ENTRY, 0.0, 0.0);
    if (u_level == 0) {
        int base = 4 * (t.y * u_rsm_size + t.x) + 2 * u_interval;
        uint e = slots[base], x = slots[base + 1];
        if (e != EMPTY_SLOT && x != EMPTY_SLOT) {
            float ze = uintBitsToFloat(e), zx = uintBitsToFloat(x);
            if (zx - ze <= u_max_thickness) o = vec4(ze, zx, 1.0, 1.0);
        }
    } else {
        float occ_sum = 0.0, occ_max = 0.0;
        for (int k = 0; k < 4; ++k) {
            vec4 c = imageLoad(u_src, 2 * t + ivec2(k & 1, k >> 1));
            if (c.z > 0.0) { o.x = min(o.x, c.x); o.y = max(o.y, c.y); }
            occ_sum += c.z;
            occ_max = max(occ_max, c.z);
        }
        o.z = u_max_filter ? occ_max : 0.25 * occ_sum;
        o.w = 0.0;
    }
    imageStore(u_dst, t, o);
}
