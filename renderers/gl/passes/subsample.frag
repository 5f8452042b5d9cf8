#version 450 core
// Nearest subsampling of the core's G-buffer for an indirect pass at 1/u_scale resolution (LRSM
// gather_scale, VCT trace_scale):
// low-res pixel q takes full-res pixel q * u_scale + u_offset (clamped to the image), unaveraged, so
// every low-res sample is a real surface point with its own normal and material (an average across a
// silhouette would be a point on no surface).  renderers/gl/passes/subsample.py.
in vec2 v_uv;
layout(location = 0) out vec4 o_position;
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec4 o_albedo;
layout(location = 3) out vec4 o_geometry;

uniform sampler2D u_g_position;
uniform sampler2D u_g_normal;
uniform sampler2D u_g_albedo;
uniform sampler2D u_g_geometry;
uniform int u_scale;                 // 2 or 4
uniform int u_offset;                // full-res pixel offset of a low-res sample inside its block

void main() {
    ivec2 size = textureSize(u_g_position, 0);
    ivec2 src = min(ivec2(gl_FragCoord.xy) * u_scale + ivec2(u_offset), size - 1);
    o_position = texelFetch(u_g_position, src, 0);
    o_normal = texelFetch(u_g_normal, src, 0);
    o_albedo = texelFetch(u_g_albedo, src, 0);
    o_geometry = texelFetch(u_g_geometry, src, 0);
}
