#version 450 core
// Full-resolution re-trace of the pixels the half-resolution trace's upsample could not reconstruct (knob
// edge_retrace, renderers/vct/passes/retrace.py; LRSM's edge_regather is the same rule): one invocation
// per pixel of the list the upsample appended (renderers/gl/glsl/pixel_list.glsl), each running the trace's
// own tracePixel on the full-resolution G-buffer and overwriting the upsampled value.
#include "vct_trace_pixel.glsl"
#include "pixel_list.glsl"
layout(local_size_x = PIXEL_LIST_GROUP) in;  // one work group per PIXEL_LIST_GROUP appends (the dispatch's count)

layout(rgba32f, binding = 0) uniform writeonly image2D u_target;  // the upsampled indirect, overwritten in place

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= min(pl_count, uint(pl_items.length()))) return;
    COUNTERS_BEGIN();
    ivec2 px = pixelListItem(i);
    imageStore(u_target, px, tracePixel(px));
    COUNTERS_FLUSH();
}
