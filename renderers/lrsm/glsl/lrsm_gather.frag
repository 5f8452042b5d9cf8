#version 450 core
// LRSM final gather (the paper's pass 2): every pixel of the (possibly subsampled) G-buffer runs
// gatherPixel (lrsm_gather_pixel.glsl).  renderers/lrsm/passes/gather.py.
#include "lrsm_gather_pixel.glsl"

in vec2 v_uv;
layout(location = 0) out vec4 o_indirect;

void main() {
    COUNTERS_BEGIN();
    o_indirect = gatherPixel(ivec2(gl_FragCoord.xy));
    COUNTERS_FLUSH();
}
