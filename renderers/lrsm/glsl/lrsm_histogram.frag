#version 450 core
// Depth histogram of ALL surface fragments seen from the light (no depth test): input of the
// layer split (renderers/lrsm/layers.py).  One atomic add per fragment.
#include "common.glsl"
#include "material.glsl"
#include "lrsm_lightspace.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;

layout(std430, binding = 0) buffer Histogram { uint bins[]; };
uniform int u_bins;          // number of bins
uniform vec2 u_depth_range;  // (lo, hi) linear light depth covered by the bins, world units

void main() {
    if (material_cut(v_uv)) discard;
    float z = lightDepth(v_world);
    float t = (z - u_depth_range.x) / max(u_depth_range.y - u_depth_range.x, 1e-20);
    int b = clamp(int(t * float(u_bins)), 0, u_bins - 1);
    atomicAdd(bins[b], 1u);
}
