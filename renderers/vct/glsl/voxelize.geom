#version 450 core
// Dominant-axis projection (Crassin & Green 2012): each triangle is rasterised onto the grid face
// its normal is closest to, at u_raster_res = resolution * voxel_supersample pixels per side, so it
// covers the most fragments and no voxel column is skipped along the depth axis.
#include "voxel_grid.glsl"

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

in vec3 v_world[];
in vec2 v_uv[];
out vec3 g_grid;                 // grid coordinates in voxels, [0, res]^3
out vec2 g_uv;
flat out float g_area_per_frag;  // triangle area of one fragment, in voxel face areas
flat out vec3 g_normal;          // unit face normal (winding), for the projected areas

uniform int u_raster_res;

void main() {
    vec3 nf = cross(v_world[1] - v_world[0], v_world[2] - v_world[0]);
    float len = length(nf);
    if (len <= 0.0) return;
    vec3 an = abs(nf / len);
    int axis = (an.x >= an.y && an.x >= an.z) ? 0 : ((an.y >= an.z) ? 1 : 2);
    float cos_dom = an[axis];
    float s = float(u_raster_res) / float(u_vox_res);  // fragments per voxel along an axis
    for (int i = 0; i < 3; ++i) {
        vec3 g = (v_world[i] - u_vox_origin) / u_vox_size;
        vec3 q = (axis == 0) ? g.yzx : ((axis == 1) ? g.zxy : g.xyz);  // xy: raster plane, z: depth
        gl_Position = vec4(q.xy / float(u_vox_res) * 2.0 - 1.0, q.z / float(u_vox_res) * 2.0 - 1.0, 1.0);
        g_grid = g;
        g_uv = v_uv[i];
        g_area_per_frag = 1.0 / (s * s * cos_dom);
        g_normal = nf / len;
        EmitVertex();
    }
    EndPrimitive();
}
