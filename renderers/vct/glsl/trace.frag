#version 450 core
// Voxel cone tracing (Crassin et al. 2011) over the pre-filtered 3D texture (premultiplied
// radiance, opacity; renderers/vct/glsl/resolve.comp), front to back:
//   c += (1 - a) * c_s;   a += (1 - a) * a_s
// (anisotropic pre-filtering: sample_voxels) with a_s = 1 - exp(-tau_s step / diameter) from the sample's
// optical depth per texel (= 1 - (1 - a_s)^(step / diameter) for an opacity-interpolated sample).
// Diffuse:  L = (1 - w) * albedo * sum_k weight_k * L_k over the shared cone set (cones.glsl).
// Specular: + w * L_spec, one cone along the mirror direction, half-angle 2 atan(alpha_GGX)
//           (the GGX half-vector lobe holds half its energy within tan(theta_h) < alpha).
#include "vct_trace_pixel.glsl"

in vec2 v_uv;
layout(location = 0) out vec4 o_indirect;

void main() {
    COUNTERS_BEGIN();
#ifdef CONE_TRANSMITTANCE
    // Diagnostic: the cosine-weighted share of the diffuse cone set that ends unblocked,
    // sum_k w_k (1 - a_k), in total (r), for cones that left the grid (g), for cones wider than the
    // grid (b); a closed box gives 0 wherever it is truly closed.
    vec3 x, n, origin;
    if (!pixelSurface(ivec2(gl_FragCoord.xy), x, n, origin)) { o_indirect = vec4(0.0); COUNTERS_FLUSH(); return; }
    mat3 frame = tangentFrame(n);
    vec3 tr = vec3(0.0);
    for (int k = 0; k < u_cone_count; ++k) {
        trace_cone(origin, coneDirection(k, frame), u_cone_tan_half);
        float open = coneWeight(k) * (1.0 - g_cone_alpha);
        tr += vec3(open, g_cone_end == 1 ? open : 0.0, g_cone_end == 2 ? open : 0.0);
    }
    o_indirect = vec4(tr, 1.0);
#else
    o_indirect = tracePixel(ivec2(gl_FragCoord.xy));
#endif
    COUNTERS_FLUSH();
}
