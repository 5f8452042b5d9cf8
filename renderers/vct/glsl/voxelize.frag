#version 450 core
// Accumulate the surface area of each voxel and, per ray direction, the area projected along it of
// the surfaces facing that direction (fixed point, atomic):
// opacities and the flux -> radiance normalisation of the resolve pass come from them.
// Conservative mode (voxelize.geom): a fragment whose centre lies outside the original triangle
// (the half-pixel ring of the over-estimate) adds no area, only the smallest fixed-point unit to
// its voxel's area and facing slots: the voxel is marked occupied without biasing the area sums.
#include "voxel_grid.glsl"
#include "material.glsl"

layout(std430, binding = 0) buffer Voxels { uint vox[]; };

in vec3 g_grid;
in vec2 g_uv;
in vec3 g_bary;
flat in float g_area_per_frag;
flat in vec3 g_normal;
flat in vec4 g_aabb;

uniform int u_raster_res;
uniform int u_conservative;

void main() {
    bool inside = true;
    if (u_conservative == 1) {
        vec2 ndc = gl_FragCoord.xy / float(u_raster_res) * 2.0 - 1.0;
        if (any(lessThan(ndc, g_aabb.xy)) || any(greaterThan(ndc, g_aabb.zw))) discard;
        inside = all(greaterThanEqual(g_bary, vec3(0.0)));
    }
    if (material_cut(g_uv)) discard;
    ivec3 v = ivec3(floor(g_grid));
    if (!voxel_inside(v)) discard;
    int base = VOXEL_UINTS * voxel_index(v);
    if (!inside) {
        atomicAdd(vox[base + VOX_AREA], 1u);
        for (int i = 0; i < 3; ++i)
            if (abs(g_normal[i]) > 0.0) atomicAdd(vox[base + VOX_PROJ + facing_slot(i, g_normal[i])], 1u);
        return;
    }
    float a = g_area_per_frag * AREA_SCALE;
    atomicAdd(vox[base + VOX_AREA], uint(a + 0.5));
    for (int i = 0; i < 3; ++i) {
        uint q = uint(a * abs(g_normal[i]) + 0.5);
        if (q > 0u) atomicAdd(vox[base + VOX_PROJ + facing_slot(i, g_normal[i])], q);
    }
}
