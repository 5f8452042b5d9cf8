#version 450 core
// Interleaved cone sampling, step 3: the gather result back from k x k sub-images to image order
// (inverse of lrsm_deinterleave.frag): pixel s reads fragment (s mod k) * B + s / k.
#include "counters.glsl"
layout(location = 0) out vec4 o_color;

uniform sampler2D u_source;   // rgba32f gather in sub-image layout
uniform int u_k;
uniform ivec2 u_block;

void main() {
    COUNTERS_BEGIN();
    ivec2 s = ivec2(gl_FragCoord.xy);
    o_color = texelFetch(u_source, (s % u_k) * u_block + s / u_k, 0);
    COUNT_FETCH(3, 1);
    COUNTERS_FLUSH();
}
