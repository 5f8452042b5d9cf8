#version 450 core
// Dominant-axis projection (Crassin & Green 2012): each triangle is rasterised onto the grid face
// its normal is closest to, at u_raster_res = resolution * voxel_supersample pixels per side, so it
// covers the most fragments and no voxel column is skipped along the depth axis.
// u_conservative == 1: conservative rasterisation in the geometry shader (Hasselgren et al. 2005,
// as in Crassin & Green 2012 and jose-villegas/VCTRenderer): every edge is pushed out by the
// half-pixel box, the fragment shader clips the over-estimate to the triangle's bounding box grown
// by half a pixel, so every pixel the triangle touches gets a fragment.  Attributes of the moved
// vertices are the plane's linear extrapolation (barycentrics w.r.t. the original triangle).
#include "voxel_grid.glsl"

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

in vec3 v_world[];
in vec2 v_uv[];
out vec3 g_grid;                 // grid coordinates in voxels, [0, res]^3
out vec2 g_uv;
flat out float g_area_per_frag;  // triangle area of one fragment, in voxel face areas
flat out vec3 g_normal;          // unit face normal (winding), for the projected areas
flat out vec4 g_aabb;            // NDC bounding box of the triangle grown by half a pixel (conservative)

flat out int g_axis;             // dominant axis (the raster's depth)
flat out vec2 g_tri[3];          // the original triangle in window pixels, counter-clockwise
uniform int u_raster_res;
uniform int u_conservative;

void main() {
    vec3 w[3] = vec3[3](u_vox_frame * v_world[0], u_vox_frame * v_world[1], u_vox_frame * v_world[2]);  // grid frame
    vec3 nf = cross(w[1] - w[0], w[2] - w[0]);
    float len = length(nf);
    if (len <= 0.0) return;
    vec3 an = abs(nf / len);
    int axis = (an.x >= an.y && an.x >= an.z) ? 0 : ((an.y >= an.z) ? 1 : 2);
    float cos_dom = an[axis];
    float s = float(u_raster_res) / float(u_vox_res);  // fragments per voxel along an axis
    vec3 g[3];
    vec3 ndc[3];
    for (int i = 0; i < 3; ++i) {
        g[i] = (w[i] - u_vox_origin) / u_vox_size;
        vec3 q = (axis == 0) ? g[i].yzx : ((axis == 1) ? g[i].zxy : g[i].xyz);  // xy: raster plane, z: depth
        ndc[i] = q / float(u_vox_res) * 2.0 - 1.0;
    }
    vec3 bary[3] = vec3[3](vec3(1, 0, 0), vec3(0, 1, 0), vec3(0, 0, 1));
    vec2 p[3] = vec2[3](ndc[0].xy, ndc[1].xy, ndc[2].xy);
    float hp = 1.0 / float(u_raster_res);  // half a pixel in NDC
    g_aabb = vec4(min(p[0], min(p[1], p[2])) - hp, max(p[0], max(p[1], p[2])) + hp);
    float area2 = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
    if (u_conservative == 1 && abs(area2) > 1e-12) {
        // edge lines a.x + c = 0 oriented so the triangle is on the negative side, pushed out by
        // hp (|a.x| + |a.y|): the half-pixel box's support along the edge normal
        float orient = area2 > 0.0 ? 1.0 : -1.0;
        vec3 line[3];
        for (int i = 0; i < 3; ++i) {
            vec2 a = p[i], b = p[(i + 1) % 3];
            vec2 nrm = orient * vec2(b.y - a.y, a.x - b.x);
            line[i] = vec3(nrm, -dot(nrm, a) - hp * (abs(nrm.x) + abs(nrm.y)));
        }
        for (int i = 0; i < 3; ++i) {
            // new vertex i = intersection of the pushed edges (i-1, i) and (i, i+1)
            vec3 x = cross(line[(i + 2) % 3], line[i]);
            if (abs(x.z) < 1e-20) continue;
            vec2 q = x.xy / x.z;
            // barycentrics of q w.r.t. the original triangle
            float l1 = ((q.x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (q.y - p[0].y)) / area2;
            float l2 = ((p[1].x - p[0].x) * (q.y - p[0].y) - (q.x - p[0].x) * (p[1].y - p[0].y)) / area2;
            bary[i] = vec3(1.0 - l1 - l2, l1, l2);
        }
    }
    for (int i = 0; i < 3; ++i) {
        vec3 b = bary[i];
        vec3 q = b.x * ndc[0] + b.y * ndc[1] + b.z * ndc[2];
        gl_Position = vec4(q, 1.0);
        g_grid = b.x * g[0] + b.y * g[1] + b.z * g[2];
        g_uv = b.x * v_uv[0] + b.y * v_uv[1] + b.z * v_uv[2];
        g_area_per_frag = 1.0 / (s * s * cos_dom);
        g_normal = nf / len;
        g_axis = axis;
        for (int k = 0; k < 3; ++k) {
            int j = area2 > 0.0 ? k : 2 - k;
            g_tri[k] = (p[j] * 0.5 + 0.5) * float(u_raster_res);
        }
        EmitVertex();
    }
    EndPrimitive();
}
