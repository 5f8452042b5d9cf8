#version 450 core
// Full-resolution re-gather of the pixels the half-resolution upsample could not reconstruct (knob
// edge_regather, renderers/lrsm/passes/regather.py): one invocation per pixel of the list the upsample
// appended (renderers/gl/glsl/pixel_list.glsl), each running the gather's own gatherPixel on the
// full-resolution G-buffer and overwriting the upsampled value.  A compute pass, so the work is
// proportional to the listed pixels (a masked full-screen draw would shade every 2x2 quad or SIMD
// block a listed pixel touches).
#include "lrsm_gather_pixel.glsl"
#include "pixel_list.glsl"
layout(local_size_x = PIXEL_LIST_GROUP) in;  // one work group per PIXEL_LIST_GROUP appends (the dispatch's count)

layout(rgba32f, binding = 0) uniform writeonly image2D u_target;  // the upsampled indirect, overwritten in place

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= min(pl_count, uint(pl_items.length()))) return;
    COUNTERS_BEGIN();
    ivec2 px = pixelListItem(i);
    imageStore(u_target, px, gatherPixel(px));
    COUNTERS_FLUSH();
}
